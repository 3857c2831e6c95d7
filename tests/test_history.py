"""The observation history rebuilt from plain observations equals the env's own history option."""

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.history import ObservationHistory
from backlash_envs.tracking_env import unwrap_tracking_env

ARM = "backlash_envs/RobotArm-v0"


@pytest.mark.parametrize(("observe_u", "lags"), [(False, 3), (True, 3), (False, 1)])
def test_rebuilt_history_equals_the_envs_on_a_single_env(observe_u, lags):
    plain, full = gym.make(ARM, observe_u=observe_u), gym.make(ARM, observe_u=observe_u, history=lags)
    history = ObservationHistory(unwrap_tracking_env(plain).obs_names, lags)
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
    history = ObservationHistory(plain.unwrapped.obs_names, 2)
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
    with pytest.raises(ValueError, match=r"^history must be an integer >= 1, got 0$"):
        ObservationHistory(["x1", "e", "v_prev"], 0)
    for names in (["x1", "e"], ["x1", "v_prev"]):
        with pytest.raises(ValueError, match=r"^plain_names must name 'e' and 'v_prev'"):
            ObservationHistory(names, 2)


NAMES = ["x1", "e", "v_prev"]  # the layout: x1, e, v_prev, then e_lag1..K and v_lag1..K after v_prev


def test_a_history_without_flags_keeps_shifting_and_restarts_on_reset_or_a_new_batch_size():
    history = ObservationHistory(NAMES, 2)
    first = history.extend(np.array([0.0, 0.5, 0.0]))
    np.testing.assert_array_equal(first, [0.0, 0.5, 0.0, 0.5, 0.5, 0.0, 0.0])  # filled with the first e, v = 0
    second = history.extend(np.array([0.1, 0.4, 7.0]))
    np.testing.assert_array_equal(second, np.array([0.1, 0.4, 7.0, 0.5, 0.5, 0.0, 0.0], dtype=np.float32))
    third = history.extend(np.array([0.2, 0.3, 8.0]))
    np.testing.assert_array_equal(third, np.array([0.2, 0.3, 8.0, 0.4, 0.5, 7.0, 0.0], dtype=np.float32))
    assert third.dtype == np.float32
    history.reset()
    np.testing.assert_array_equal(history.extend(np.array([0.0, 0.9, 1.0])), np.array([0.0, 0.9, 1.0, 0.9, 0.9, 0.0, 0.0], dtype=np.float32))
    # Three rows after one: each starts afresh.
    batch = history.extend(np.array([[0.0, 0.1, 1.0], [0.0, 0.2, 2.0], [0.0, 0.3, 3.0]]))
    np.testing.assert_array_equal(batch[:, 3:5], np.array([[0.1, 0.1], [0.2, 0.2], [0.3, 0.3]], dtype=np.float32))


def test_flags_as_numbers_or_a_column_restart_the_rows_they_mark():
    for flags in (np.array([0.0, 1.0]), np.array([[False], [True]]), [0, 1]):
        history = ObservationHistory(NAMES, 1)
        history.extend(np.array([[0.0, 0.1, 0.0], [0.0, 0.2, 0.0]]))
        got = history.extend(np.array([[0.0, 0.5, 3.0], [0.0, 0.6, 4.0]]), episode_start=flags)
        # Row 0 shifts in its previous e (and v_prev 0); row 1 starts afresh from its own e.
        np.testing.assert_allclose(got[:, 3:], [[0.1, 0.0], [0.6, 0.0]])


def test_strip_removes_the_history_of_each_row_of_a_batch():
    history = ObservationHistory(NAMES, 2)
    full = np.arange(14, dtype=np.float64).reshape(2, 7)
    stripped = history.strip(full)
    np.testing.assert_array_equal(stripped, [[0, 1, 2], [7, 8, 9]])
    assert stripped.dtype == np.float32
