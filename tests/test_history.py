"""The observation history rebuilt from plain observations equals the env's own history option."""

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.history import ObservationHistory
from backlash_envs.tracking_env import unwrap_tracking_env

ARM = "backlash_envs/RobotArm-v0"


@pytest.mark.parametrize("observe_u", [False, True])
def test_rebuilt_history_equals_the_envs_on_a_single_env(observe_u):
    plain, full = gym.make(ARM, observe_u=observe_u), gym.make(ARM, observe_u=observe_u, history=3)
    history = ObservationHistory(unwrap_tracking_env(plain).obs_names, 3)
    rng = np.random.default_rng(0)
    for episode in range(2):
        obs, _ = plain.reset(seed=episode)
        expected, _ = full.reset(seed=episode)
        start = True
        for _ in range(40):
            rebuilt = history.extend(obs, episode_start=np.array([start]))
            np.testing.assert_array_equal(rebuilt, expected)
            np.testing.assert_array_equal(history.strip(rebuilt), obs)
            action = rng.uniform(-50.0, 50.0, 1).astype(np.float32)
            obs, *_ = plain.step(action)
            expected, *_ = full.step(action)
            start = False


def test_rebuilt_history_follows_each_row_of_a_batch_through_its_resets():
    kwargs = {"num_envs": 2, "vectorization_mode": "vector_entry_point", "duration": 0.3, "autoreset_mode": "SameStep"}
    plain, full = gym.make_vec(ARM, **kwargs), gym.make_vec(ARM, history=2, **kwargs)
    history = ObservationHistory(plain.unwrapped.template.obs_names, 2)
    obs, _ = plain.reset(seed=[1, 2])
    expected, _ = full.reset(seed=[1, 2])
    starts = np.ones(2, dtype=bool)
    rng = np.random.default_rng(1)
    for _ in range(70):  # 30-step episodes: both rows reset twice
        np.testing.assert_allclose(history.extend(obs, starts), expected, rtol=1e-6, atol=1e-6)
        actions = rng.uniform(-50.0, 50.0, (2, 1)).astype(np.float32)
        obs, _, terminated, truncated, _ = plain.step(actions)
        expected, *_ = full.step(actions)
        starts = terminated | truncated


def test_wrong_sizes_and_layouts_are_named():
    history = ObservationHistory(unwrap_tracking_env(gym.make(ARM)).obs_names, 2)
    with pytest.raises(ValueError, match=r"shape \(7,\)"):
        history.extend(np.zeros(9))
    with pytest.raises(ValueError, match="11 entries"):
        history.strip(np.zeros(7))
    with pytest.raises(ValueError, match="history"):
        ObservationHistory(["x1", "e", "v_prev"], 0)
    with pytest.raises(ValueError, match="v_prev"):
        ObservationHistory(["x1", "e"], 2)
