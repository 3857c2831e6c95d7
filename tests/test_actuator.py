import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from backlash_envs.actuator import AsymmetricBacklash, backlash_update, inverse_command
from backlash_envs.array_ops import SCALAR

slopes = st.floats(0.5, 2.0)
left = st.floats(-5.0, -0.1)
right = st.floats(0.1, 5.0)


@st.composite
def backlash_and_inputs(draw):
    backlash = AsymmetricBacklash(draw(slopes), draw(slopes), draw(left), draw(right))
    bound = min(backlash.v_bound, 50.0) * 0.999
    inputs = draw(st.lists(st.floats(-bound, bound), min_size=1, max_size=40))
    return backlash, inputs


def run(backlash, inputs, u0=0.0):
    u, outputs = u0, []
    for v in inputs:
        u = backlash.update(u, v, SCALAR)
        outputs.append(u)
    return outputs


@pytest.mark.parametrize(
    "params, name",
    [
        ({"m_l": 0.0}, "m_l"),
        ({"m_r": -1.0}, "m_r"),
        ({"b_l": 0.0}, "b_l"),
        ({"b_r": 0.0}, "b_r"),
        ({"b_r": float("nan")}, "b_r"),
        ({"b_l": float("-inf")}, "b_l"),
    ],
)
def test_invalid_parameters_name_the_parameter(params, name):
    with pytest.raises(ValueError, match=rf"^{name} must be "):
        AsymmetricBacklash(**params)


def test_intersection_matches_the_paper():
    assert AsymmetricBacklash(1.0, 1.05, -3.0, 4.0).intersection == pytest.approx(144.0)
    assert AsymmetricBacklash(1.0, 1.1, -3.0, 4.0).intersection == pytest.approx(74.0)
    assert AsymmetricBacklash(1.0, 1.0, -3.0, 4.0).v_bound == np.inf
    backlash = AsymmetricBacklash(1.0, 1.05, -3.0, 4.0)
    v = backlash.intersection
    assert backlash.m_l * (v - backlash.b_l) == pytest.approx(backlash.m_r * (v - backlash.b_r))


def test_from_spec_rejects_unknown_keys():
    with pytest.raises(ValueError, match="unknown keys"):
        AsymmetricBacklash.from_spec({"m_l": 1.0, "slope": 2.0})
    with pytest.raises(ValueError, match=r"^backlash must be a mapping of m_l, m_r, b_l, b_r or an AsymmetricBacklash, got \(1, 2\)$"):
        AsymmetricBacklash.from_spec((1, 2))


def test_a_spec_round_trips_through_its_dict_and_json():
    import json

    backlash = AsymmetricBacklash(m_l=np.float32(1.5), m_r=2, b_l=np.int64(-3), b_r=np.float64(0.5))
    # Stored as Python floats, so that the dict serialises (NumPy scalars would not).
    assert all(type(value) is float for value in backlash.as_dict().values())
    assert json.loads(json.dumps(backlash.as_dict())) == {"m_l": 1.5, "m_r": 2.0, "b_l": -3.0, "b_r": 0.5}
    assert AsymmetricBacklash.from_spec(backlash.as_dict()) == backlash
    assert AsymmetricBacklash.from_spec({"m_l": 1.5, "m_r": 2.0, "b_l": -3.0, "b_r": 0.5}) == backlash
    assert AsymmetricBacklash.from_spec(backlash) is backlash


def test_the_update_keeps_the_namespace_of_its_inputs():
    backlash = AsymmetricBacklash()
    # The scalar path returns plain floats (the single env's hot loop); NumPy arrays stay arrays.
    assert type(backlash.update(0.0, 10.0, SCALAR)) is float
    assert isinstance(backlash.update(np.zeros(2), np.array([10.0, -10.0])), np.ndarray)


def test_update_follows_the_lines_and_holds():
    backlash = AsymmetricBacklash(1.0, 1.05, -3.0, 4.0)
    assert backlash.update(0.0, 2.0, SCALAR) == 0.0
    assert backlash.update(0.0, 6.0, SCALAR) == pytest.approx(1.05 * 2.0)
    assert backlash.update(2.1, 0.0, SCALAR) == pytest.approx(2.1)
    assert backlash.update(2.1, -2.0, SCALAR) == pytest.approx(1.0)


@given(backlash_and_inputs())
def test_scalar_and_array_updates_agree(case):
    backlash, inputs = case
    scalar = run(backlash, inputs)
    u = np.zeros(3)
    for k, v in enumerate(inputs):
        u = backlash_update(u, np.full(3, v), backlash.m_l, backlash.m_r, backlash.b_l, backlash.b_r)
        np.testing.assert_array_equal(u, scalar[k])


@given(backlash_and_inputs())
def test_output_stays_between_the_two_lines(case):
    backlash, inputs = case
    for v, u in zip(inputs, run(backlash, inputs)):
        assert backlash.m_r * (v - backlash.b_r) - 1e-9 <= u <= backlash.m_l * (v - backlash.b_l) + 1e-9


@given(backlash_and_inputs())
def test_output_is_held_inside_the_gap(case):
    backlash, inputs = case
    u = 0.0
    for v in inputs:
        new = backlash.update(u, v, SCALAR)
        inside = backlash.m_r * (v - backlash.b_r) < u < backlash.m_l * (v - backlash.b_l)
        if inside:
            assert new == u
        u = new


@settings(max_examples=50)
@given(backlash_and_inputs(), st.integers(1, 20))
def test_rate_independence(case, refinement):
    backlash, inputs = case
    # A monotone input sweep ends where its endpoints say, however finely it is sampled.
    start, end = 0.0, inputs[-1]
    fine = np.linspace(start, end, refinement + 1)[1:]
    assert run(backlash, fine)[-1] == pytest.approx(backlash.update(0.0, end, SCALAR), abs=1e-9)
    # Repeating samples (a slower input) changes nothing.
    slow = [v for v in inputs for _ in range(3)]
    assert run(backlash, slow)[2::3] == run(backlash, inputs)


@pytest.mark.parametrize("case", range(20))
def test_the_inverse_command_reaches_its_target_or_holds_nearest_the_last_input(case):
    rng = np.random.default_rng(case)
    b = AsymmetricBacklash(m_l=rng.uniform(0.8, 1.2), m_r=rng.uniform(0.8, 1.2), b_l=-rng.uniform(0.5, 5), b_r=rng.uniform(0.5, 5))
    u, v_prev, band = rng.uniform(-20, 20, 64), rng.uniform(-30, 30, 64), rng.uniform(0.3, 0.6)
    target = u + rng.choice([-1.0, 1.0], 64) * rng.uniform(0, 1.0, 64)
    v = inverse_command(target, u, v_prev, b.m_l, b.m_r, b.b_l, b.b_r, band)
    # Within the lines' crossing (Assumption 1's |v| <= M): a gap of positive width at every output.
    inside = u / b.m_l + b.b_l < u / b.m_r + b.b_r
    assert inside.sum() > 20
    moved = (np.abs(target - u) > band) & inside
    # Within Assumption 1's bound |v| <= M, where the two lines do not cross, the target is reached.
    assert (np.abs(v) <= b.v_bound)[moved].sum() > 5
    reached = moved & (np.abs(v) <= b.v_bound)
    np.testing.assert_allclose(b.update(u, v)[reached], target[reached], rtol=1e-12, atol=1e-12)
    # Holding: the output stays, at the point of the gap nearest the last input.
    held = (np.abs(target - u) <= band) & inside
    assert held.sum() > 0
    np.testing.assert_allclose(b.update(u, v)[held], u[held], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(v[held], np.clip(v_prev, u / b.m_l + b.b_l, u / b.m_r + b.b_r)[held])
    # Floats give the arrays' answer, and a non-finite target a non-finite input.
    floats = [inverse_command(*row, b.m_l, b.m_r, b.b_l, b.b_r, band, SCALAR) for row in zip(target.tolist(), u.tolist(), v_prev.tolist())]
    np.testing.assert_array_equal(floats, v)
    assert math.isnan(inverse_command(math.nan, 1.0, 0.0, b.m_l, b.m_r, b.b_l, b.b_r, band, SCALAR))
    assert np.isnan(inverse_command(np.array([np.nan]), np.array([1.0]), np.array([0.0]), b.m_l, b.m_r, b.b_l, b.b_r, band)).all()


def test_the_inverse_command_holds_at_the_edge_of_its_band_and_crosses_past_it():
    b = AsymmetricBacklash()
    low, high = 1.0 / b.m_l + b.b_l, 1.0 / b.m_r + b.b_r
    for xp in (SCALAR, np):
        # Exactly a band away: held, at the last input clipped into the gap (inside, below, above it).
        assert inverse_command(1.5, 1.0, 0.0, b.m_l, b.m_r, b.b_l, b.b_r, 0.5, xp) == 0.0
        assert inverse_command(0.5, 1.0, low - 1.0, b.m_l, b.m_r, b.b_l, b.b_r, 0.5, xp) == low
        assert inverse_command(1.5, 1.0, high + 1.0, b.m_l, b.m_r, b.b_l, b.b_r, 0.5, xp) == high
        # Past it: on the right line to rise, on the left line to fall.
        assert inverse_command(1.75, 1.0, 0.0, b.m_l, b.m_r, b.b_l, b.b_r, 0.5, xp) == 1.75 / b.m_r + b.b_r
        assert inverse_command(0.25, 1.0, 0.0, b.m_l, b.m_r, b.b_l, b.b_r, 0.5, xp) == 0.25 / b.m_l + b.b_l
