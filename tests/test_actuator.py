import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from backlash_envs.actuator import AsymmetricBacklash, backlash_update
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
