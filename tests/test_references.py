"""References: exact derivatives (against finite differences), the positioning family's shape, and
parameters drawn per scenario."""

import re

import gymnasium as gym
import numpy as np
import pytest

from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.plants import Example1, MotorArm, RobotArm
from backlash_envs.randomization import DEFAULT_RANGES, DomainRandomization
from backlash_envs.references import CallableReference, PointToPoint, Sine, SumOfSines, make_reference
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
    env = gym.make("backlash_envs/Example1-v1", reference="point_to_point", randomize=True).unwrapped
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
        if name == "nominal_plant":  # test's scenarios with the exact plant (tests/test_suites.py)
            assert suite.seeds == make_suite("test").seeds
            continue
        assert not seen & set(suite.seeds)
        seen |= set(suite.seeds)
        for env_id in ("backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1"):
            gym.make(env_id, **suite.env_kwargs).reset(seed=suite.seeds[0])


ACCEPTED = "accepted: ['point_to_point', 'sine', 'sum_of_sines'], a Reference or a callable"


def test_a_reference_is_built_from_a_name_a_mapping_an_instance_or_a_function():
    assert isinstance(make_reference(None, 2), Sine) and isinstance(make_reference("point_to_point", 2), PointToPoint)
    sine = make_reference({"amplitude": 0.5, "frequency": 2.0}, 2)  # no kind: a sine
    assert (type(sine), sine.amplitude, sine.frequency) == (Sine, 0.5, 2.0)
    steps = make_reference({"kind": "sum_of_sines", "amplitudes": (1.0,), "frequencies": (3.0,)}, 2)
    assert steps.derivatives(0.1, 0, np)[0] == pytest.approx(np.sin(0.3))
    instance = PointToPoint()
    assert make_reference(instance, 3) is instance
    custom = make_reference(lambda t: np.array([t, 1.0, 0.0]), 2)
    assert custom.order == 2 and custom.derivatives(0.5, 2) == [0.5, 1.0, 0.0]
    with pytest.raises(ValueError, match=rf"^unknown reference 'square'; {re.escape(ACCEPTED)}$"):
        make_reference("square", 2)
    with pytest.raises(ValueError, match=rf"^unknown reference 3; {re.escape(ACCEPTED)}$"):
        make_reference(3, 2)
    with pytest.raises(ValueError, match=r"^invalid parameters \['period'\] for reference 'sine': "):
        make_reference({"kind": "sine", "period": 2.0}, 2)


def test_a_users_function_gives_its_values_for_one_time_or_many():
    reference = CallableReference(lambda t: [np.cos(t), -np.sin(t), -np.cos(t), np.sin(t)], order=2)
    assert reference.derivatives(0.3, 2) == pytest.approx([np.cos(0.3), -np.sin(0.3), -np.cos(0.3)])
    assert all(type(value) is float for value in reference.derivatives(0.3, 1))
    times = np.array([0.0, 0.5, 1.0])
    batch = reference.derivatives(times, 1, np)
    assert len(batch) == 2
    np.testing.assert_allclose(batch[0], np.cos(times))
    np.testing.assert_allclose(batch[1], -np.sin(times))
    np.testing.assert_allclose(reference(0.5, 2), [np.cos(0.5), -np.sin(0.5), -np.cos(0.5)])  # y_r(t) as an array
    for bad, message in (
        ("not callable", r"^reference must be callable t -> array, got 'not callable'$"),
        (lambda t: [0.0], r"^reference\(t\) must return y_r and its derivatives up to order 2 \(3 finite values\), got array\(\[0\.\]\)$"),
        (lambda t: [0.0, np.nan, 1.0], r"up to order 2 \(3 finite values\)"),
    ):
        with pytest.raises(ValueError, match=message):
            CallableReference(bad, order=2)
    with pytest.raises(ValueError, match=r"^order must be an integer >= 0, got -1$"):
        CallableReference(lambda t: [0.0], order=-1)
    assert CallableReference(lambda t: [1.0], order=0).derivatives(2.0, 0) == [1.0]


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Sine(amplitude=np.inf), r"^amplitude must be a finite number"),
        (lambda: Sine(frequency=0.0), r"^frequency must be a finite number > 0"),
        (lambda: Sine(phase=np.nan), r"^phase must be a finite number"),
        (lambda: Sine(offset=np.inf), r"^offset must be a finite number"),
        (
            lambda: SumOfSines(amplitudes=(1.0, 2.0), frequencies=(1.0,)),
            r"^amplitudes, frequencies and phases must be non-empty and of the same length$",
        ),
        (lambda: SumOfSines(amplitudes=(), frequencies=()), r"must be non-empty"),
        (lambda: SumOfSines(phases=(0.0,)), r"of the same length"),
        (lambda: SumOfSines(offset=np.inf), r"^offset must be"),
        (lambda: SumOfSines(amplitude=np.nan), r"^amplitude must be"),
        (lambda: SumOfSines(frequency=-1.0), r"^frequency must be a finite number > 0"),
        (lambda: SumOfSines(phase=np.inf), r"^phase must be"),
        (lambda: PointToPoint(amplitude=np.inf), r"^amplitude must be"),
        (lambda: PointToPoint(move_time=0.0), r"^move_time must be a finite number > 0"),
        (lambda: PointToPoint(dwell=-0.5), r"^dwell must be >= 0, got -0.5$"),
        (lambda: PointToPoint(dwell=np.inf), r"^dwell must be a finite number"),
        (lambda: PointToPoint(offset=np.nan), r"^offset must be"),
        (lambda: PointToPoint(levels=()), r"^levels must be a non-empty sequence of finite numbers, got \(\)$"),
        (lambda: PointToPoint(levels=(1.0, np.inf)), r"^levels must be a non-empty sequence of finite numbers"),
    ],
)
def test_bad_reference_parameters_are_refused_by_name(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_the_default_references_are_the_documented_ones():
    t = 0.7
    assert Sine().derivatives(t, 0, np)[0] == pytest.approx(np.sin(t))  # the paper's sin t
    assert SumOfSines().derivatives(t, 0, np)[0] == pytest.approx(np.sin(t) + 0.5 * np.sin(2.3 * t))
    moves = PointToPoint()  # levels 1, -1, 0.5, -0.5, 2 s moves, 1 s dwells
    assert [moves.derivatives(t, 0, np)[0] for t in (1.0, 3.0, 6.0, 9.0, 12.0)] == pytest.approx([0.0, 1.0, -1.0, 0.5, -0.5])
    assert Sine(0.5, 2.0, 1.0, 0.25).params() == {"amplitude": 0.5, "frequency": 2.0, "phase": 1.0, "offset": 0.25}
    with pytest.raises(ValueError, match=r"^Sine has no parameters \['dwell'\]; it has \['amplitude', 'frequency', 'phase', 'offset'\]$"):
        Sine().with_params(dwell=1.0)


NOMINAL_BACKLASH = AsymmetricBacklash(m_l=2.0, m_r=2.1, b_l=-3.0, b_r=4.0)


def ranges_of(ranges, reference=None, x0=(0.3, 0.1)):
    return DomainRandomization(ranges, NOMINAL_BACKLASH, np.array(x0), reference or Sine(0.7, 1.4, 2.0, 0.3))


def test_relative_ranges_scale_shift_or_ratio_the_nominal_value():
    drawn = ranges_of({"b_l": ("scale", 0.5, 2.0), "m_r": ("ratio", 0.9, 1.2), "offset": ("shift", -0.1, 0.2), "amplitude": (0.5, 1.0)})
    assert drawn.backlash == {"b_l": (-6.0, -1.5), "m_r": (1.8, 2.4)}
    assert drawn.reference["offset"] == pytest.approx((0.2, 0.5)) and drawn.reference["amplitude"] == (0.5, 1.0)
    assert drawn.backlash_bounds()["b_r"] == (4.0, 4.0)  # not randomised: its nominal value
    backlash, x0, reference = drawn.draw(np.random.default_rng(0), size=200)
    assert np.all((-6.0 <= backlash["b_l"]) & (backlash["b_l"] <= -1.5)) and np.all(backlash["m_l"] == 2.0)
    assert np.all((0.2 <= reference["offset"]) & (reference["offset"] <= 0.5)) and np.all(reference["frequency"] == 1.4)
    np.testing.assert_array_equal(x0, np.tile([[0.3], [0.1]], (1, 200)))  # x0 not randomised
    assert ranges_of({}).draw(np.random.default_rng(0))[2] == {}  # nothing of the reference drawn


def test_initial_state_ranges_shift_or_bound_each_state():
    np.testing.assert_allclose(ranges_of({"x0": ("shift", -1.0, 0.5)}).x0, [[-0.7, 0.8], [-0.9, 0.6]])
    np.testing.assert_array_equal(ranges_of({"x0": (-2.0, 2.0)}).x0, [[-2.0, 2.0], [-2.0, 2.0]])
    np.testing.assert_array_equal(ranges_of({"x0": [(0.0, 1.0), (-1.0, 0.0)]}).x0, [[0.0, 1.0], [-1.0, 0.0]])
    np.testing.assert_array_equal(ranges_of({}).x0, [[0.3, 0.3], [0.1, 0.1]])
    with pytest.raises(ValueError, match=r"^randomize\['x0'\] must be one \(low, high\), \('shift', low, high\), or 2 pairs with low <= high"):
        ranges_of({"x0": [(0.0, 1.0), (1.0, 0.0)]})


@pytest.mark.parametrize(
    ("ranges", "message"),
    [
        ([0.5, 1.5], r"^randomize must be True or a mapping of parameter ranges, got \[0.5, 1.5\]$"),
        ({"gap": (1, 2)}, r"^randomize has unknown keys \['gap'\]; accepted: \['m_l', 'm_r', 'b_l', 'b_r', 'x0', 'amplitude', "),
        (
            {"dwell": (0.5, 1.0)},
            r"^randomize: Sine has no parameters \['dwell'\] to draw; its parameters: \['amplitude', 'frequency', 'phase', 'offset'\]$",
        ),
        (
            {"b_l": ("ratio", 0.5, 2.0)},
            r"^randomize\['b_l'\]: a relative range is \('scale' \| 'shift', low, high\), or \('ratio', low, high\) for m_r",
        ),
        ({"m_r": ("scale", 0.5, 2.0)}, r"^randomize\['m_r'\]: a relative range is"),
        ({"b_l": ("scale", 2.0, 0.5)}, r"^randomize\['b_l'\] must be a finite \(low, high\) pair with low <= high"),
        ({"amplitude": (1.0, 0.5)}, r"^randomize\['amplitude'\] must be a finite"),
        ({"b_r": ("shift", -5.0, 1.0)}, r"^b_r must be > 0"),  # allows a gap that closes
        ({"m_l": (-1.0, 2.0)}, r"^m_l must be a finite number > 0"),
        ({"m_r": (0.0, 2.0)}, r"^m_r must be a finite number > 0"),
        ({"b_l": (-3.0, 0.5)}, r"^b_l must be < 0"),
    ],
)
def test_bad_ranges_are_refused_by_name(ranges, message):
    with pytest.raises(ValueError, match=message):
        ranges_of(ranges)


@pytest.mark.parametrize("reference", [Sine(0.7, 1.4, 2.0, 0.3), SumOfSines(amplitude=1.2, frequency=0.8, phase=0.3)])
def test_smooth_references_give_exact_derivatives_beyond_the_third(reference):
    # The sines' derivatives cycle with period four: the fourth and fifth close the cycle.
    for t in np.linspace(0.1, 9.0, 13):
        for order in (4, 5):
            expected = finite_difference(reference, float(t), order)
            assert reference.derivatives(float(t), order, np)[order] == pytest.approx(expected, rel=1e-4, abs=1e-3 * max(1.0, abs(expected)))


def test_an_offset_lifts_the_reference_and_the_repr_names_the_levels():
    assert Sine(0.5, 2.0, 1.0, 0.25).derivatives(0.3, 1, np) == pytest.approx([0.5 * np.sin(1.6) + 0.25, np.cos(1.6)])
    assert repr(PointToPoint(levels=(1, 2))) == "PointToPoint(amplitude=1.0, move_time=2.0, dwell=1.0, offset=0.0, levels=(1.0, 2.0))"
    moves = PointToPoint()
    values = moves(4.0, 3)  # y_r and its derivatives as an array
    assert values.dtype == np.float64 and values.shape == (4,) and values.tolist() == moves.derivatives(4.0, 3, np)


def test_the_gap_bound_holds_for_every_backlash_the_ranges_allow():
    ranges = ranges_of({"m_l": (0.9, 1.1), "m_r": ("ratio", 0.95, 1.1), "b_l": ("scale", 0.75, 1.5), "b_r": ("scale", 0.75, 1.5)})
    bounds = ranges.backlash_bounds()
    # |v*| over a grid of the box, corners included: the bound is below every one of them.
    grid = [np.linspace(*bounds[key], 7) for key in ("m_l", "m_r", "b_l", "b_r")]
    smallest = min(AsymmetricBacklash(ml, mr, bl, br).v_bound for ml in grid[0] for mr in grid[1] for bl in grid[2] for br in grid[3])
    assert 0.0 < ranges.v_bound() <= smallest
    # By hand (m_r from 0.95 to 1.1 times the nominal m_l = 2, the intercepts x0.75 to x1.5 of -3 and 4):
    # (m_r,lo b_r,lo - m_l,lo b_l,hi) / max(|m_r,hi - m_l,lo|, |m_l,hi - m_r,lo|).
    assert bounds["m_r"] == pytest.approx((1.9, 2.2)) and bounds["b_l"] == (-4.5, -2.25) and bounds["b_r"] == (3.0, 6.0)
    assert ranges.v_bound() == pytest.approx((1.9 * 3.0 - 0.9 * -2.25) / max(abs(2.2 - 0.9), abs(1.1 - 1.9)))
    parallel = DomainRandomization({}, AsymmetricBacklash(1.0, 1.0, -3.0, 4.0), np.zeros(2), Sine())
    assert parallel.v_bound() == np.inf  # equal slopes never meet


def test_a_positioning_reference_at_rest_has_no_derivative_of_any_order():
    moves = PointToPoint(amplitude=1.5, move_time=2.0, dwell=1.0)
    for t in (0.5, 3.4, 6.2):  # inside dwells
        assert moves.derivatives(t, 4, np)[1:] == [0.0, 0.0, 0.0, 0.0]
    assert moves.derivatives(1.5, 4, np)[4] != 0.0  # while moving, the fourth is not


def test_what_the_last_review_of_the_references_found():
    # Back-to-back moves (no dwell) are a positioning reference too.
    assert PointToPoint(dwell=0.0).derivatives(1.0, 0, np)[0] == pytest.approx(0.5)  # half-way through the first move
    # A user's function is checked at t = 0, where the episode starts.
    with pytest.raises(ValueError, match=r"finite values\)"):
        CallableReference(lambda t: [1.0 / t if t else np.inf, 0.0, 0.0], order=2)
    # A batch of scenarios draws one value per scenario, for every drawn parameter.
    backlash, x0, reference = ranges_of({"b_l": ("scale", 0.5, 2.0), "offset": (0.0, 1.0), "x0": (-1.0, 1.0)}).draw(np.random.default_rng(1), size=5)
    assert backlash["b_l"].shape == (5,) and reference["offset"].shape == (5,) and x0.shape == (2, 5)
    assert len(set(backlash["b_l"])) == 5 and len(set(reference["offset"])) == 5
    # Malformed ranges name their parameter.
    with pytest.raises(ValueError, match=r"^randomize\['x0'\] must be a finite \(low, high\) pair with low <= high, got \(1.0, 0.5\)$"):
        ranges_of({"x0": ("shift", 1.0, 0.5)})
    with pytest.raises(ValueError, match=r"^randomize\['offset'\] must be a \(low, high\) pair of numbers, got \('scale', 0.5\)$"):
        ranges_of({"offset": ("scale", 0.5)})


def test_a_reference_called_evaluates_in_the_scalar_namespace():
    # __call__ is the single env's path: Python's math, which refuses an infinite time instead of
    # NumPy's NaN and warning.
    np.testing.assert_array_equal(Sine()(0.5, 2), [np.sin(0.5), np.cos(0.5), -np.sin(0.5)])
    with pytest.raises(ValueError, match="math domain error"):
        Sine()(np.inf)


def test_a_move_starts_at_rest_in_every_derivative():
    # At the exact start of a move (raw = 0) the reference still dwells: every derivative is 0,
    # the fourth too (the smoothstep's fourth derivative is not 0 there).
    reference = PointToPoint(move_time=2.0, dwell=1.0)
    for start in (1.0, 4.0, 7.0):
        values = reference.derivatives(start, 4, np)
        assert values[1:] == [0.0, 0.0, 0.0, 0.0], start
        assert reference.derivatives(start + 1e-6, 4, np)[4] != 0.0


def test_a_callable_reference_of_non_numbers_is_a_value_error():
    with pytest.raises(ValueError, match="could not convert string to float"):
        CallableReference(lambda t: ["a", "b", "c"], 2)


def test_a_relative_range_that_overflows_is_refused_by_its_name():
    nominal = AsymmetricBacklash(1.0, 1.05, -3.0, 1e308)
    with pytest.raises(ValueError, match=r"^randomize\['b_r'\] must be a finite \(low, high\) pair"):
        DomainRandomization({"b_r": ("scale", 1.0, 1e308)}, AsymmetricBacklash(), np.zeros(2), Sine())
    with pytest.raises(ValueError, match=r"^randomize\['b_r'\] must be a finite \(low, high\) pair"):
        DomainRandomization({"b_r": ("shift", 0.0, 1.7e308)}, nominal, np.zeros(2), Sine())


def test_initial_state_ranges_are_float64_pairs_and_non_numbers_a_value_error():
    draws = DomainRandomization({"x0": [(0, 1), (0, 2)]}, AsymmetricBacklash(), np.zeros(2), Sine())
    assert draws.x0.dtype == np.float64 and draws.x0.tolist() == [[0.0, 1.0], [0.0, 2.0]]
    with pytest.raises(ValueError, match="could not convert string to float"):
        DomainRandomization({"x0": [("a", "b"), ("c", "d")]}, AsymmetricBacklash(), np.zeros(2), Sine())


def test_the_plants_coefficients_are_drawn_within_their_ranges_and_the_keywords_stay_nominal():
    env = gym.make("backlash_envs/MotorArm-v1", randomize={"M": (1.5, 2.5), "J": ("scale", 0.8, 1.2)}, R=2.0)
    draws = []
    for seed in range(40):
        env.reset(seed=seed)
        draws.append(env.unwrapped.episode_plant.coefficients())
        assert env.unwrapped.plant.coefficients() == MotorArm(R=2.0).coefficients()  # the nominal plant, what policies read
    for key, (low, high) in {"M": (1.5, 2.5), "J": (0.8, 1.2)}.items():
        values = [draw[key] for draw in draws]
        assert low <= min(values) < max(values) <= high and len(set(values)) == 40
    assert {draw["R"] for draw in draws} == {2.0} and {draw["L"] for draw in draws} == {1.0}


def test_one_plant_range_draws_every_coefficient_but_gravity_independently():
    ranges = DomainRandomization({"plant": ("scale", 0.75, 1.25), "D": (5.0, 6.0)}, AsymmetricBacklash(), np.zeros(3), Sine(), MotorArm())
    assert list(ranges.plant) == ["J", "D", "M", "l", "K_t", "K_b", "L", "R"]  # g is a constant of nature
    assert ranges.plant["D"] == (5.0, 6.0) and ranges.plant["L"] == (0.75, 1.25) and ranges.plant["M"] == (1.5, 2.5)
    drawn = ranges.draw_plant(np.random.default_rng(0), size=500)
    assert abs(np.corrcoef(drawn["J"], drawn["M"])[0, 1]) < 0.15  # independent
    signed = DomainRandomization({"plant": ("scale", 0.75, 1.25)}, AsymmetricBacklash(), np.zeros(2), Sine(), Example1(c_3=-1.0))
    assert signed.plant["c_3"] == (-1.25, -0.75) and signed.plant["input_gain"] == (0.75, 1.25)


@pytest.mark.parametrize(
    ("ranges", "message"),
    [
        (
            {"plant": (0.5, 1.5)},
            r"^randomize\['plant'\] must be a relative range \('scale' \| 'shift', low, high\) for every coefficient, got \(0.5, 1.5\)$",
        ),
        ({"J": (-1.0, 1.0)}, r"^randomize\['J'\]'s low end must be a finite number > 0, got -1.0$"),
        ({"zeta": (0.0, 1.0)}, r"^randomize has unknown keys \['zeta'\]; accepted: .*'J', 'D', 'M', 'l', 'g', 'plant'\]$"),
    ],
)
def test_bad_plant_ranges_are_refused_by_name(ranges, message):
    with pytest.raises(ValueError, match=message):
        DomainRandomization(ranges, AsymmetricBacklash(), np.zeros(2), Sine(), RobotArm())


def test_a_plant_range_without_a_plant_to_draw_is_refused():
    with pytest.raises(ValueError, match=r"^randomize\['plant'\]: the plant has no coefficients to draw$"):
        DomainRandomization({"plant": ("scale", 0.9, 1.1)}, AsymmetricBacklash(), np.zeros(2), Sine())
