"""What the single env's step and the batched rollout record: Python floats in the infos, integer lengths."""

import gymnasium as gym
import numpy as np

import backlash_envs  # noqa: F401
from backlash_envs.rollout import run_batch
from baselines import make_policy


def test_the_step_info_holds_python_floats():
    env = gym.make("backlash_envs/RobotArm-v0")
    env.reset(seed=0)
    for action in (8.0, -8.0, 0.0):
        _, _, _, _, info = env.step(np.array([action], dtype=np.float32))
        assert type(info["u"]) is float and type(info["e"]) is float and type(info["v"]) is float and type(info["yr"]) is float
        assert type(info["diverged"]) is bool and info["x"].dtype == np.float64 and info["x"].tolist() == env.unwrapped.state.x


def test_the_batched_steps_info_is_a_copy_that_a_caller_may_change():
    envs = gym.make_vec("backlash_envs/RobotArm-v1", num_envs=3, vectorization_mode="vector_entry_point")
    envs.reset(seed=[0, 1, 2])
    *_, info = envs.step(np.full((3, 1), 8.0))
    state = envs.unwrapped.state if hasattr(envs, "unwrapped") else envs.state
    before = (state.u.copy(), state.v.copy(), state.diverged.copy())
    assert info["yr"].shape == (3,)
    for key in ("u", "v", "yr", "diverged", "x"):
        info[key][...] = 0
    np.testing.assert_array_equal(state.u, before[0])
    np.testing.assert_array_equal(state.v, before[1])
    np.testing.assert_array_equal(state.diverged, before[2])
    assert np.all(state.u != 0.0) and np.all(state.v == 8.0)


def test_run_batch_records_integer_lengths():
    envs = gym.make_vec("backlash_envs/Example1-v0", num_envs=2, vectorization_mode="vector_entry_point", duration=0.5)
    trajectory, _ = run_batch(envs, make_policy("pid", envs), [0, 1])
    assert trajectory["length"].dtype == np.int64 and trajectory["length"].tolist() == [51, 51]  # the initial sample and 50 steps
