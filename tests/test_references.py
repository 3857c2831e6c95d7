"""References: exact derivatives (against finite differences), the positioning family's shape, and
parameters drawn per scenario."""

import gymnasium as gym
import numpy as np
import pytest

from backlash_envs.randomization import DEFAULT_RANGES, DomainRandomization
from backlash_envs.references import PointToPoint, Sine, SumOfSines, make_reference
from backlash_envs.suites import DEFAULT_SIZES, HELD_OUT_FLOOR, OOD_SPLITS, make_suite


def finite_difference(reference, t, order, h=1e-5):
    return (reference.derivatives(t + h, order, np)[order - 1] - reference.derivatives(t - h, order, np)[order - 1]) / (2 * h)


@pytest.mark.parametrize("reference", [PointToPoint(1.3, 1.7, 0.6, 0.2), SumOfSines(amplitude=1.2, frequency=0.8, phase=0.3), Sine(0.7, 1.4, 2.0)])
def test_each_derivative_is_the_rate_of_the_one_below(reference):
    for t in np.linspace(0.05, 19.0, 57):
        for order in (1, 2, 3):  # the positioning move's fourth derivative jumps where a move starts
            expected = finite_difference(reference, float(t), order)
            assert reference.derivatives(float(t), order, np)[order] == pytest.approx(expected, rel=1e-4, abs=1e-3 * max(1.0, abs(expected)))


def test_a_positioning_move_rests_then_moves_to_each_level_in_turn():
    reference = PointToPoint(amplitude=2.0, move_time=1.0, dwell=0.5, offset=0.1, levels=(1.0, -1.0))
    values = {t: reference.derivatives(t, 3, np) for t in (0.0, 0.4, 1.5, 1.9, 3.0, 4.5)}
    assert values[0.0] == [0.1, 0.0, 0.0, 0.0] and values[0.4] == [0.1, 0.0, 0.0, 0.0]  # at rest at the offset
    assert values[1.5][0] == pytest.approx(2.1) and values[1.9][0] == pytest.approx(2.1)  # at level 1, standing still
    assert values[3.0][0] == pytest.approx(-1.9) and values[4.5][0] == pytest.approx(2.1)  # reversal, then cyclic
    # The first three derivatives are continuous where a move starts and ends (C3 smoothstep).
    for edge in (0.5, 1.5, 2.0, 3.0):
        before, after = reference.derivatives(edge - 1e-9, 3, np), reference.derivatives(edge + 1e-9, 3, np)
        np.testing.assert_allclose(before, after, atol=1e-5)


def test_arrays_of_parameters_give_one_reference_per_env():
    nominal = PointToPoint()
    batch = nominal.with_params(amplitude=np.array([1.0, 0.5]), move_time=np.array([2.0, 1.5]), dwell=np.array([1.0, 0.5]), offset=np.zeros(2))
    t = np.array([2.0, 1.2])
    together = batch.derivatives(t, 2, np)
    for i, params in enumerate(({"amplitude": 1.0, "move_time": 2.0, "dwell": 1.0}, {"amplitude": 0.5, "move_time": 1.5, "dwell": 0.5})):
        alone = PointToPoint(**params).derivatives(float(t[i]), 2, np)
        assert [value[i] for value in together] == pytest.approx(alone)
    with pytest.raises(ValueError, match=r"PointToPoint has no parameters \['frequency'\]"):
        nominal.with_params(frequency=1.0)


def test_a_sum_of_sines_is_the_sum_of_its_scaled_components():
    reference = SumOfSines((1.0, 0.5), (1.0, 2.3), (0.0, 1.0), offset=0.2, amplitude=1.5, frequency=0.8, phase=0.4)
    parts = [Sine(1.5 * 1.0, 0.8 * 1.0, 0.0 + 0.4), Sine(1.5 * 0.5, 0.8 * 2.3, 1.0 + 0.4)]
    for t in (0.0, 1.3, 7.7):
        expected = np.add(*(np.array(part.derivatives(t, 3, np)) for part in parts))
        expected[0] += 0.2
        np.testing.assert_allclose(reference.derivatives(t, 3, np), expected, rtol=1e-12, atol=1e-12)


def test_randomize_true_draws_the_reference_familys_own_parameters():
    env = gym.make("backlash_envs/Example1-v0", reference="point_to_point", randomize=True).unwrapped
    drawn = []
    for seed in range(20):
        env.reset(seed=seed)
        drawn.append((env.reference.amplitude, env.reference.move_time, env.reference.dwell))
    amplitude, move, dwell = np.array(drawn).T
    assert 0.5 <= amplitude.min() < amplitude.max() <= 1.5 and 1.5 <= move.min() and move.max() <= 3.0 and 0.5 <= dwell.min() <= dwell.max() <= 2.0
    assert isinstance(make_reference("point_to_point", 2), PointToPoint)


def test_relative_ranges_resolve_against_the_nominal_values():
    from backlash_envs.actuator import AsymmetricBacklash

    nominal = AsymmetricBacklash(m_l=1.0, m_r=1.05, b_l=-3.0, b_r=4.0)
    ranges = {**DEFAULT_RANGES, "b_l": ("scale", 1.5, 3.0), "x0": ("shift", -1.5, 1.5)}
    randomization = DomainRandomization(ranges, nominal, np.array([0.5, 0.4]), Sine())
    assert randomization.backlash["b_l"] == (-9.0, -4.5) and randomization.backlash["b_r"] == (3.0, 6.0)
    np.testing.assert_allclose(randomization.x0, [[-1.0, 2.0], [-1.1, 1.9]])
    assert randomization.backlash["m_r"] == (0.95, 1.10)


def test_each_out_of_distribution_split_is_its_own_held_out_list():
    seen = set(make_suite("validation").seeds) | set(make_suite("test").seeds)
    for name in OOD_SPLITS:
        suite = make_suite(name)
        assert len(suite) == DEFAULT_SIZES[name] == 100 and min(suite.seeds) >= HELD_OUT_FLOOR
        assert not seen & set(suite.seeds)
        seen |= set(suite.seeds)
        for env_id in ("backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0"):
            gym.make(env_id, **suite.env_kwargs).reset(seed=suite.seeds[0])
