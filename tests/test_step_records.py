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
        assert type(info["u"]) is float and type(info["e"]) is float


def test_run_batch_records_integer_lengths():
    envs = gym.make_vec("backlash_envs/Example1-v0", num_envs=2, vectorization_mode="vector_entry_point", duration=0.5)
    trajectory, _ = run_batch(envs, make_policy("pid", envs), [0, 1])
    assert trajectory["length"].dtype == np.int64 and trajectory["length"].tolist() == [51, 51]  # the initial sample and 50 steps
