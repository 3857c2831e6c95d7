"""The third plant: the arm of (58) with its motor's armature, checked against its physical equations."""

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import backlash_envs  # noqa: F401  (registers the ids)
from backlash_envs.array_ops import SCALAR
from backlash_envs.plants import MotorArm, make_plant

MOTOR = "backlash_envs/MotorArm-v0"


def physical_rates(q, q_rate, current, voltage, p):
    """The drive as Dawson et al. write it, in physical variables, with nothing taken from the package."""
    q_accel = (p["K_t"] * current - p["D"] * q_rate - p["M"] * p["g"] * p["l"] * np.sin(q)) / p["J"]
    current_rate = (voltage - p["R"] * current - p["K_b"] * q_rate) / p["L"]
    return q_rate, q_accel, current_rate


def test_the_right_hand_side_is_the_drives_equations_at_a_point():
    p = {"J": 1.5, "D": 0.7, "M": 1.2, "l": 0.8, "g": 9.81, "K_t": 2.0, "K_b": 0.5, "L": 0.4, "R": 3.0}
    plant = MotorArm(**p)
    q, q_rate, current, voltage = 0.7, -1.3, 2.5, 4.0
    # The state's third component is the torque per inertia, K_t i / J.
    x = [q, q_rate, p["K_t"] * current / p["J"]]
    dq, q_accel, current_rate = physical_rates(q, q_rate, current, voltage, p)
    got = plant.derivatives(x, voltage, SCALAR)
    np.testing.assert_allclose(got, [dq, q_accel, p["K_t"] * current_rate / p["J"]], rtol=1e-12)
    # By hand at the defaults: x' = (x2, x3 - 2 x2 - 19.6 sin x1, u - x3 - x2).
    default = MotorArm().derivatives([0.5, 1.0, 3.0], 10.0, SCALAR)
    np.testing.assert_allclose(default, [1.0, 3.0 - 2.0 - 19.6 * np.sin(0.5), 10.0 - 3.0 - 1.0], rtol=1e-12)


@pytest.mark.parametrize("dt", [0.01, 1e-3])
def test_the_env_follows_an_independent_integration_of_the_drive(dt):
    params = {"K_t": 2.0, "L": 0.5, "R": 1.5}
    env = gym.make(MOTOR, dt=dt, observe_u=True, **params)
    obs, info = env.reset(seed=0)
    base = env.unwrapped
    p = {"J": 1.0, "D": 2.0, "M": 2.0, "l": 1.0, "g": 9.8, "K_b": 1.0, **params}
    rng = np.random.default_rng(3)
    q, q_rate, current = 0.3, 0.1, 0.0
    steps = int(round(2.0 / dt))
    for _ in range(steps):
        action = np.clip(-20.0 * obs[0] - 5.0 * obs[1] - obs[2] + rng.normal(0.0, 10.0), -40.0, 40.0)
        obs, _, terminated, _, info = env.step(np.array([action], dtype=np.float32))
        assert not terminated
        # The actuator's output, held over the period, drives the physical equations.
        voltage = info["u"]
        solution = solve_ivp(
            lambda _, y, held=voltage: physical_rates(y[0], y[1], y[2], held, p), (0.0, base.dt), [q, q_rate, current], rtol=1e-11, atol=1e-12
        )
        q, q_rate, current = solution.y[:, -1]
        np.testing.assert_allclose(info["x"], [q, q_rate, p["K_t"] * current / p["J"]], rtol=1e-6, atol=1e-7)
        # Keep the comparison one step long: each period starts from the env's state.
        q, q_rate, current = info["x"][0], info["x"][1], info["x"][2] * p["J"] / p["K_t"]


def test_the_ids_are_order_three_behind_the_arms_backlash():
    env = gym.make(MOTOR).unwrapped
    assert env.plant.n == 3 and env.x_limit == 50.0
    assert env.nominal_backlash.as_dict() == {"m_l": 1.0, "m_r": 1.1, "b_l": -3.0, "b_r": 4.0}
    assert env.obs_names[:3] == ["x1", "x2", "x3"] and "yr_d3" in env.obs_names
    randomized = gym.make("backlash_envs/MotorArmRandomized-v0").unwrapped
    drawn = {tuple(np.round(randomized.reset(seed=seed)[0][:3], 6)) for seed in range(5)}
    assert len(drawn) == 5


@pytest.mark.parametrize("name", ["J", "D", "M", "l", "g", "K_t", "K_b", "L", "R"])
def test_a_non_positive_constant_is_refused_by_name(name):
    with pytest.raises(ValueError, match=name):
        make_plant("motor_arm", **{name: 0.0})


def run_on_test_list(name, count, **overrides):
    from backlash_envs.rollout import run_batch
    from backlash_envs.suites import make_suite
    from baselines import make_policy

    suite = make_suite("test", count)
    envs = gym.make_vec(MOTOR, num_envs=count, vectorization_mode="vector_entry_point", **suite.env_kwargs)
    _, metrics = run_batch(envs, make_policy(name, envs, **overrides), list(suite.seeds))
    return np.array([m["diverged"] for m in metrics]), np.array([m["max_abs_ss"] for m in metrics])


def test_the_saturation_aware_scheme_tracks_the_drive_only_with_its_command_filter():
    # Documented on the 100 test scenarios: 0 diverged, median max|e| (t >= 10 s) 0.028. On the
    # first 12 the median must stay within 0.04; without the rates fed forward it does not track.
    diverged, max_e = run_on_test_list("scheme1_aw", 12)
    assert not diverged.any() and np.median(max_e) < 0.04
    _, lagging = run_on_test_list("scheme1_aw", 12, tau_alpha=0.0)
    assert np.median(lagging) > 0.1


def test_the_pid_reads_the_current_through_its_acceleration_term():
    # Documented: median max|e| 0.12 with kdd = 5, 0.55 with the arm's PID that reads no current.
    _, with_current = run_on_test_list("pid", 12)
    _, without = run_on_test_list("pid", 12, kdd=0.0, kd=40.0)
    assert np.median(with_current) < 0.2 < 0.4 < np.median(without)


@pytest.mark.parametrize(
    ("name", "keyword", "value"), [("scheme1_aw", "tau_alpha", -0.1), ("scheme2_aw", "tau_alpha", float("nan")), ("pid", "kdd", -1.0)]
)
def test_bad_new_constants_are_refused_by_name(name, keyword, value):
    from baselines import make_policy

    with pytest.raises(ValueError, match=keyword):
        make_policy(name, gym.make(MOTOR), **{keyword: value})


def test_substeps_converge_at_fourth_order_to_the_held_input_solution():
    # The drive at a coarse period, its input held: k RK4 steps per period converge as h^4.
    errors = []
    p = {"J": 1.0, "D": 2.0, "M": 2.0, "l": 1.0, "g": 9.8, "K_t": 1.0, "K_b": 1.0, "L": 1.0, "R": 1.0}
    for substeps in (1, 2, 4):
        env = gym.make(MOTOR, dt=0.1, substeps=substeps, observe_u=True)
        env.reset(seed=0)
        worst, state = 0.0, [0.3, 0.1, 0.0]
        for k in range(10):
            _, _, _, _, info = env.step(np.array([20.0 * np.sin(0.7 * k)], dtype=np.float32))
            voltage = info["u"]
            exact = solve_ivp(lambda _, y, held=voltage: physical_rates(*y, held, p), (0.0, 0.1), state, rtol=1e-12, atol=1e-13).y[:, -1]
            worst = max(worst, float(np.max(np.abs(np.asarray(info["x"]) - exact))))
            state = list(info["x"])  # one period at a time, from the env's state
        errors.append(worst)
    assert errors[0] > errors[1] > errors[2] > 0.0
    assert 10.0 < errors[0] / errors[1] < 25.0 and 10.0 < errors[1] / errors[2] < 25.0
