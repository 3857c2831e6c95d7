"""The reward's documented values, computed by hand from its docstring."""

import numpy as np
import pytest

from backlash_envs.array_ops import SCALAR
from backlash_envs.rewards import TrackingReward

REWARD = TrackingReward()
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
        ({"scale": 1.0, "error_scale": 0.1}, "reward has unknown keys ['scale']; accepted: error_scale, chatter_weight, chatter_scale"),
        ([0.02, 0.5], "reward must be a mapping of error_scale, chatter_weight, chatter_scale, got [0.02, 0.5]"),
    ],
)
def test_bad_weights_are_refused_by_name_with_the_accepted_range(spec, message):
    with pytest.raises(ValueError) as raised:
        TrackingReward.from_spec(spec)
    assert str(raised.value).startswith(message)


def test_a_spec_takes_each_weight_by_name_and_the_ends_of_the_weights_range():
    spec = {"error_scale": 0.05, "chatter_weight": 0.25, "chatter_scale": 200.0}
    assert TrackingReward.from_spec(spec) == TrackingReward(0.05, 0.25, 200.0)
    assert TrackingReward.from_spec(None) == TrackingReward() and TrackingReward.from_spec(TrackingReward(0.1)) == TrackingReward(0.1)
    # A weight of 0 turns the chatter cost off, a weight of 1 lets it take the whole reward.
    assert TrackingReward(chatter_weight=0.0)(0.0, 100.0, 0.01, np) == 1.0
    assert TrackingReward(chatter_weight=1.0)(0.0, 100.0, 0.01, np) == 0.0
