"""The rewards' documented values, computed by hand from their docstrings: v0's
(:class:`TrackingReward`) and v1's (:class:`LogTrackingReward`), and the ``reward`` keyword's forms."""

import math

import gymnasium as gym
import numpy as np
import pytest

from backlash_envs.array_ops import NUMPY, SCALAR
from backlash_envs.rewards import LogTrackingReward, TrackingReward, make_reward

REWARD = TrackingReward()
LOG = LogTrackingReward()
DT = 0.01


@pytest.mark.parametrize(("error", "tracking"), [(0.0, 1.0), (0.01, 0.8), (-0.01, 0.8), (0.02, 0.5), (0.04, 0.2)])
def test_the_tracking_factor_is_one_over_one_plus_the_squared_scaled_error(error, tracking):
    assert REWARD(error, 0.0, DT, SCALAR) == pytest.approx(tracking, rel=1e-12)


def test_the_chatter_costs_of_the_docstring():
    # A smooth tracker's 20 to 50 /s loses 1 to 2.5 %; a jump of 7 in one step (700 /s) 35 %;
    # bang-bang (1e4 /s, beyond the scale) exactly half: the cost saturates at chatter_weight.
    assert REWARD(0.0, 20.0 * DT, DT, SCALAR) == pytest.approx(0.99)
    assert REWARD(0.0, 50.0 * DT, DT, SCALAR) == pytest.approx(0.975)
    assert REWARD(0.0, 7.0, DT, SCALAR) == pytest.approx(0.65)
    assert REWARD(0.0, -100.0, DT, SCALAR) == REWARD(0.0, 1e4 * DT, DT, SCALAR) == pytest.approx(0.5)
    # Both factors multiply: 0.8 at |e| = 0.01 times 0.65 for the jump.
    assert REWARD(0.01, 7.0, DT, SCALAR) == pytest.approx(0.8 * 0.65)


def test_the_scales_move_the_half_points():
    custom = TrackingReward(error_scale=0.1, chatter_weight=1.0, chatter_scale=50.0)
    assert custom(0.1, 0.0, DT, SCALAR) == pytest.approx(0.5)
    assert custom(0.0, 25.0 * DT, DT, SCALAR) == pytest.approx(0.5)
    assert custom(0.0, 50.0 * DT, DT, SCALAR) == 0.0


def test_arrays_give_the_scalar_values_elementwise():
    errors, changes = np.array([0.0, 0.01, 0.02, 0.3]), np.array([0.0, 7.0, 0.5, 100.0])
    batch = REWARD(errors, changes, DT, np)
    assert np.allclose(batch, [REWARD(e, dv, DT, SCALAR) for e, dv in zip(errors, changes)], rtol=0, atol=1e-15)
    assert np.all((batch >= 0.0) & (batch <= 1.0))


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"error_scale": 0.0}, "error_scale must be a finite number > 0, got 0.0"),
        ({"chatter_scale": -1.0}, "chatter_scale must be a finite number > 0, got -1.0"),
        ({"chatter_weight": float("inf")}, "chatter_weight must be a finite number"),
        ({"chatter_weight": 1.5}, "chatter_weight must be in [0, 1], got 1.5"),
        ({"chatter_weight": -0.1}, "chatter_weight must be in [0, 1], got -0.1"),
        (
            {"scale": 1.0, "error_scale": 0.1},
            "reward has unknown keys ['scale']; accepted: error_floor, error_ceiling, chatter_weight, chatter_scale (v1) or "
            "error_scale, chatter_weight, chatter_scale (v0)",
        ),
        ([0.02, 0.5], "reward must be a mapping of error_floor, error_ceiling, chatter_weight, chatter_scale (or v0's error_scale, "),
        ({"error_floor": 0.0}, "error_floor must be a finite number > 0, got 0.0"),
        ({"error_floor": 1e-3, "error_ceiling": 1e-3}, "error_ceiling must be > error_floor = 0.001, got 0.001"),
        ({"error_ceiling": float("nan")}, "error_ceiling must be a finite number, got nan"),
        ({"error_floor": 1e-6, "error_scale": 0.02}, "reward mixes v1's keys (error_floor, error_ceiling, chatter_weight, chatter_scale) with v0's"),
    ],
)
def test_bad_weights_are_refused_by_name_with_the_accepted_range(spec, message):
    with pytest.raises(ValueError) as raised:
        make_reward(spec)
    assert str(raised.value).startswith(message)


def test_a_spec_takes_each_weight_by_name_and_the_ends_of_the_weights_range():
    spec = {"error_scale": 0.05, "chatter_weight": 0.25, "chatter_scale": 200.0}
    assert make_reward(spec) == TrackingReward(0.05, 0.25, 200.0)
    assert make_reward(TrackingReward(0.1)) == TrackingReward(0.1)
    # A weight of 0 turns the chatter cost off, a weight of 1 lets it take the whole reward.
    assert TrackingReward(chatter_weight=0.0)(0.0, 100.0, 0.01, np) == 1.0
    assert TrackingReward(chatter_weight=1.0)(0.0, 100.0, 0.01, np) == 0.0


@pytest.mark.parametrize(("error", "accuracy"), [(0.0, 1.0), (1e-5, 0.826), (1e-4, 0.666), (-1e-3, 0.5), (1e-2, 0.334), (0.1, 0.174), (1.0, 0.050)])
def test_the_log_accuracy_of_the_docstring(error, accuracy):
    assert LOG(error, 0.0, DT, SCALAR) == pytest.approx(accuracy, abs=5e-4)
    assert LOG(error, 0.0, DT, SCALAR) == pytest.approx(math.log1p(1.0 / (abs(error) + 1e-6)) / math.log1p(1e6), rel=1e-12)


def test_the_log_accuracy_has_a_slope_at_every_decade_from_1e_5_to_0_1_and_pays_halving_alike():
    errors = np.logspace(-5, -1, 41)
    accuracy = LOG(errors, np.zeros_like(errors), DT, np)
    assert np.all(np.diff(accuracy) < -0.01)  # every tenth of a decade costs more than 1 % of the reward
    # Halving the error gains about as much at 1e-4 as at 1e-2 (v0's gained 0.2 % and 2 % there).
    gains = [LOG(e / 2, 0.0, DT, SCALAR) - LOG(e, 0.0, DT, SCALAR) for e in (1e-4, 1e-2)]
    assert gains[0] == pytest.approx(gains[1], rel=0.1) and min(gains) > 0.045
    v0 = [REWARD(e / 2, 0.0, DT, SCALAR) - REWARD(e, 0.0, DT, SCALAR) for e in (1e-4, 1e-2)]
    assert v0[0] < 1e-4 < 0.1 < v0[1]


def test_the_log_rewards_chatter_factor_is_v0s_and_both_stay_in_the_unit_interval():
    for dv in (0.0, 20.0 * DT, 7.0, -100.0):
        assert LOG(3e-4, dv, DT, SCALAR) == pytest.approx(LOG(3e-4, 0.0, DT, SCALAR) * REWARD(0.0, dv, DT, SCALAR), rel=1e-12)
    errors, changes = np.array([0.0, 1e-7, 0.01, 5.0, -1e6]), np.array([0.0, 7.0, 0.5, 100.0, -3.0])
    batch = LOG(errors, changes, DT, NUMPY)
    assert np.allclose(batch, [LOG(e, dv, DT, SCALAR) for e, dv in zip(errors, changes)], rtol=1e-15, atol=0)
    assert np.all((batch >= 0.0) & (batch <= 1.0))


def test_make_reward_reads_each_form_by_its_keys_and_the_chatter_keys_alone_as_v1s():
    assert make_reward(None) == LogTrackingReward()
    assert make_reward({"error_floor": 1e-5, "error_ceiling": 0.5}) == LogTrackingReward(1e-5, 0.5)
    assert make_reward({"chatter_weight": 0.2}) == LogTrackingReward(chatter_weight=0.2)
    assert make_reward({"error_scale": 0.1}) == TrackingReward(0.1)
    assert make_reward(LOG) is LOG


@pytest.mark.parametrize(
    ("env_id", "expected"),
    [
        ("backlash_envs/RobotArm-v1", LogTrackingReward()),
        ("backlash_envs/MotorArmRandomized-v1", LogTrackingReward()),
        ("backlash_envs/Example1-v0", TrackingReward()),
        ("backlash_envs/RobotArmRandomized-v0", TrackingReward()),
    ],
)
def test_each_ids_reward_is_its_versions_and_the_env_pays_it(env_id, expected):
    env = gym.make(env_id)
    assert env.unwrapped.reward_fn == expected
    env.reset(seed=3)
    _, reward, *_, info = env.step(np.array([1.5], dtype=np.float32))
    assert reward == pytest.approx(expected(info["e"], 1.5, env.unwrapped.dt, SCALAR), rel=1e-12)


def test_make_reward_takes_every_key_of_a_form_at_once():
    assert make_reward({"error_floor": 1e-5, "error_ceiling": 2.0, "chatter_weight": 0.4, "chatter_scale": 500.0}) == LogTrackingReward(
        1e-5, 2.0, 0.4, 500.0
    )
    assert make_reward({"error_scale": 0.05, "chatter_weight": 0.4, "chatter_scale": 500.0}) == TrackingReward(0.05, 0.4, 500.0)
