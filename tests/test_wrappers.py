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
