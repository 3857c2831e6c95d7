"""The realistic variants: each checked against an independent expectation, off by default, and a bad
value refused with an error naming it (the batched env under each: tests/test_vector_env.py)."""

import math

import gymnasium as gym
import numpy as np
import pytest

from backlash_envs import BacklashTrackingEnv
from backlash_envs.plants import CustomPlant

EX1, ARM = "backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0"
GAP = {"m_l": 1.0, "m_r": 1.0, "b_l": -3.0, "b_r": 4.0}


def step_all(env, actions):
    env.reset(seed=0)
    return [env.step(np.array([a], dtype=np.float32)) for a in actions]


def test_a_delayed_command_reaches_the_actuator_d_periods_late():
    actions = [20.0, -15.0, 30.0, 5.0, -40.0, 10.0, 0.0, 25.0]
    delayed = step_all(gym.make(ARM, input_delay=2), actions)
    shifted = step_all(gym.make(ARM), [0.0, 0.0] + actions[:-2])
    for (*_, info), (*_, info_ref) in zip(delayed, shifted):
        assert info["u"] == info_ref["u"] and np.array_equal(info["x"], info_ref["x"])
    # The policy sees the command it gave, not the one the actuator got.
    names = gym.make(ARM).unwrapped.obs_names
    assert [float(step[0][names.index("v_prev")]) for step in delayed] == actions


def test_the_delay_line_restarts_empty_at_reset():
    env = gym.make(ARM, input_delay=3)
    step_all(env, [30.0] * 5)
    env.reset(seed=0)
    info = [env.step(np.zeros(1, dtype=np.float32))[4] for _ in range(3)]
    assert all(entry["u"] == 0.0 for entry in info)  # zeros in the line, not the last episode's 30s


def test_a_step_load_is_the_arms_equation_with_a_constant_added():
    amplitude = 3.0
    loaded = step_all(gym.make(ARM, disturbance={"kind": "step", "amplitude": amplitude, "onset": 0.0}), [8.0] * 50)
    # (58) with the load written into f_2 by hand: q'' = (u - D q' - M g l sin q) / J + d.
    arm = CustomPlant(2, lambda x: np.stack([np.zeros_like(x[0]), -2.0 * x[1] - 2.0 * 9.8 * np.sin(x[0]) + amplitude]), x0=(0.3, 0.1))
    by_hand = step_all(BacklashTrackingEnv(plant=arm, backlash={"m_l": 1.0, "m_r": 1.1, "b_l": -3.0, "b_r": 4.0}), [8.0] * 50)
    for (_, _, _, _, info), (_, _, _, _, info_ref) in zip(loaded, by_hand):
        np.testing.assert_allclose(info["x"], info_ref["x"], rtol=1e-12, atol=1e-12)


def test_a_sine_load_is_sampled_at_each_period_start():
    # x2' = u + d with u = 0 (v stays in the gap): x2 gains exactly dt * d(t_k) per period.
    plant = CustomPlant(2, lambda x: np.zeros_like(x), x0=(0.0, 0.0))
    spec = {"kind": "sine", "amplitude": 2.0, "frequency": 3.0, "phase": 0.5}
    env = BacklashTrackingEnv(plant=plant, backlash=GAP, disturbance=spec, dt=0.05, x_limit=1e3)
    steps = step_all(env, [0.0] * 20)
    x2 = np.array([0.0] + [info["x"][1] for *_, info in steps])
    t = 0.05 * np.arange(20)
    np.testing.assert_allclose(np.diff(x2), 0.05 * 2.0 * np.sin(3.0 * t + 0.5), rtol=1e-12, atol=1e-15)


def test_a_step_load_before_its_onset_changes_nothing():
    quiet = step_all(gym.make(ARM), [5.0] * 80)
    loaded = step_all(gym.make(ARM, disturbance={"kind": "step", "amplitude": 5.0, "onset": 0.5}), [5.0] * 80)
    assert [info["x"].tolist() for *_, info in quiet[:50]] == [info["x"].tolist() for *_, info in loaded[:50]]
    assert not np.array_equal(quiet[50][4]["x"], loaded[50][4]["x"])  # the period starting at t = 0.5 s


def test_quantised_states_are_multiples_of_the_resolution_near_the_truth():
    q = 0.01
    env = gym.make(EX1, quantization=q)
    names = env.unwrapped.obs_names
    for obs, _, _, _, info in step_all(env, np.linspace(-30, 30, 40)):
        measured = obs[[names.index("x1"), names.index("x2")]].astype(np.float64)
        np.testing.assert_allclose(measured / q, np.round(measured / q), atol=1e-3)
        assert np.all(np.abs(measured - info["x"]) <= q / 2 + 1e-6)
        assert obs[names.index("e")] == pytest.approx(measured[0] - obs[names.index("yr")], abs=1e-6)


@pytest.mark.parametrize(("sign", "intercept"), [(1.0, 4.0), (-1.0, 3.0)], ids=["right line", "left line"])
def test_wear_moves_the_engagement_of_a_slow_ramp_where_the_grown_gap_puts_it(sign, intercept):
    # v = +-c t engages a line when c t = |b| (1 + r t), at t* = |b| / (c - |b| r).
    c, r, dt = 2.0, 0.1, 0.001
    plant = CustomPlant(2, lambda x: np.zeros_like(x), x0=(0.0, 0.0))
    env = BacklashTrackingEnv(plant=plant, backlash=GAP, backlash_drift=r, dt=dt, duration=10.0, x_limit=1e6, v_max=20.0)
    env.reset(seed=0)
    # Bounded: a gap that never engaged would fail here, not hang.
    k = next(k for k in range(10_000) if env.step(np.array([sign * c * k * dt], dtype=np.float32))[4]["u"] != 0.0)
    assert k * dt == pytest.approx(intercept / (c - intercept * r), abs=2 * dt)  # 2.5 s and 1.76 s; without wear 2 and 1.5 s


def test_a_kind_named_alone_takes_its_default_parameters():
    assert gym.make(EX1, disturbance="sine").unwrapped.disturbance.spec == {"amplitude": 1.0, "frequency": 1.0, "phase": 0.0}
    assert gym.make(EX1, disturbance="step").unwrapped.disturbance.spec == {"amplitude": 1.0, "onset": 5.0}


def test_every_variant_is_off_by_default():
    env = gym.make(EX1).unwrapped
    assert env.delay.periods == 0 and env.disturbance is None and env.quantization == 0.0 and not env.wear.active


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"input_delay": -1}, "input_delay must be an integer >= 0"),
        ({"input_delay": 1.5}, "input_delay"),
        ({"input_delay": True}, "input_delay must be an integer >= 0"),
        ({"disturbance": "ramp"}, r"disturbance\['kind'\] must be one of \['step', 'sine'\]"),
        ({"disturbance": {"amplitude": 2.0}}, r"^disturbance\['kind'\] must be one of \['step', 'sine'\], got None$"),
        ({"disturbance": 3.0}, r"^disturbance must be None, a kind \(step, sine\) or a mapping \{'kind': \.\.\., \*\*parameters\}, got 3\.0$"),
        ({"disturbance": {"kind": "step", "period": 2.0}}, r"has no parameters \['period'\]"),
        ({"disturbance": {"kind": "step", "onset": -1.0}}, r"disturbance\['onset'\] must be >= 0"),
        ({"disturbance": {"kind": "sine", "frequency": 0.0}}, r"disturbance\['frequency'\] must be > 0"),
        ({"disturbance": {"kind": "sine", "amplitude": (3.0, 1.0)}}, "low <= high"),
        ({"quantization": -0.1}, "quantization must be a resolution >= 0"),
        ({"quantization": math.nan}, r"^quantization must be a finite number, got nan$"),
        ({"backlash_drift": -0.01}, "backlash_drift must be >= 0"),
        ({"backlash_drift": (0.05, 0.01)}, "backlash_drift must be a finite"),
        ({"reference": {"kind": "point_to_point", "move_time": 0.0}}, "move_time"),
        ({"reference": {"kind": "point_to_point", "dwell": -1.0}}, "dwell must be >= 0"),
        ({"randomize": {"b_l": ("ratio", 1.0, 2.0)}}, "a relative range is"),
        ({"reference": "point_to_point", "randomize": {"frequency": (1.0, 2.0)}}, r"PointToPoint has no parameters \['frequency'\]"),
    ],
)
def test_bad_values_are_refused_naming_the_parameter(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(EX1, **kwargs)
    with pytest.raises(ValueError, match=message):
        gym.make_vec(EX1, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)


def test_ranged_parameters_are_drawn_per_reset_from_the_envs_generator():
    env = gym.make(ARM, disturbance={"kind": "step", "amplitude": (-10.0, 10.0), "onset": (5.0, 15.0)}, backlash_drift=(0.02, 0.05))
    draws = []
    for seed in (1, 2, 1):
        env.reset(seed=seed)
        inner = env.unwrapped
        draws.append((inner.state.scenario.load["amplitude"], inner.state.scenario.load["onset"], inner.state.scenario.wear_rate))
    assert draws[0] == draws[2] != draws[1]
    assert -10 <= draws[0][0] <= 10 and 5 <= draws[0][1] <= 15 and 0.02 <= draws[0][2] <= 0.05


def test_a_variants_parameters_are_checked_and_drawn_per_scenario():
    from backlash_envs.variants.delay import InputDelay
    from backlash_envs.variants.parameters import check_parameter, draw_parameters

    assert check_parameter("load", 2) == 2.0 and check_parameter("load", (1, 3)) == (1.0, 3.0)
    for value, message in (
        ("heavy", r"^load must be a number or a \(low, high\) range, got 'heavy'$"),
        (float("nan"), r"^load must be a finite number or a \(low, high\) range, got nan$"),
        (True, r"^load must be a finite number or a \(low, high\) range, got True$"),
        (-1.0, r"^load must be >= 0 \(a number or a \(low, high\) range\), got -1.0$"),
    ):
        with pytest.raises(ValueError, match=message):
            check_parameter("load", value, low=0.0)
    rng = np.random.default_rng(0)
    one = draw_parameters({"a": (1.0, 2.0), "b": 5.0}, rng)
    assert type(one["a"]) is float and 1.0 <= one["a"] <= 2.0 and one["b"] == 5.0
    assert draw_parameters({"a": (1.0, 2.0), "b": 5.0}, rng)["a"] != one["a"]  # a new draw from the same generator
    # The delay line starts at rest (zeros), copies a batch's commands, and hands them out in order.
    delay = InputDelay(2)
    assert delay.start() == [0.0, 0.0]
    line = delay.start(np.zeros(2))
    commands = np.array([1.0, 2.0])
    out, line = delay.push(line, commands)
    commands[:] = 9.0  # the caller reuses its array: the line kept its own copy
    np.testing.assert_array_equal(out, [0.0, 0.0])
    out, line = delay.push(line, np.array([3.0, 4.0]))
    out, line = delay.push(line, np.array([5.0, 6.0]))
    np.testing.assert_array_equal(out, [1.0, 2.0])
    assert delay.push([0.0, 7.0], 8)[1] == [7.0, 8] and InputDelay(0).push([], 3.0) == (3.0, [])
    assert type(delay.push([0.0, 7.0], 8.5)[1][-1]) is float  # the single env's floats stay floats (its hot loop)
