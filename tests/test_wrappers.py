import numpy as np
import pytest


def test_recorder_collects_the_episode():
    import gymnasium as gym

    from backlash_envs import TrajectoryRecorder

    env = TrajectoryRecorder(gym.make("backlash_envs/Example1-v0", duration=1.0))
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.array([2.0], dtype=np.float32))
        done = terminated or truncated
    trajectory = env.trajectory()
    assert len(trajectory["t"]) == 101 and trajectory["x"].shape == (101, 2)
    np.testing.assert_allclose(trajectory["e"], trajectory["x"][:, 0] - trajectory["yr"])
    result = env.metrics(t_ss=0.5)
    assert result["peak_v"] == pytest.approx(2.0) and result["diverged"] == 0.0
    assert result["max_abs_ss"] == pytest.approx(np.max(np.abs(trajectory["e"][50:])))


def test_the_recorder_keeps_each_observation_and_reward_as_returned():
    import gymnasium as gym

    from backlash_envs import TrajectoryRecorder

    env = TrajectoryRecorder(gym.make("backlash_envs/RobotArm-v0", duration=0.05))
    assert env.trajectory() == {}  # nothing before the first reset
    obs, _ = env.reset(seed=3)
    seen, rewards = [obs], [0.0]
    for v in (5.0, -5.0, 10.0):
        obs, reward, *_ = env.step(np.array([v], dtype=np.float32))
        seen.append(obs)
        rewards.append(reward)
    trajectory = env.trajectory()
    np.testing.assert_array_equal(trajectory["obs"], seen)
    np.testing.assert_array_equal(trajectory["reward"], rewards)
    assert trajectory["reward"][0] == 0.0 and all(0.0 < r <= 1.0 for r in rewards[1:])
    assert trajectory["reward"].dtype == np.float64
