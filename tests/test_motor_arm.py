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
            lambda _, y: physical_rates(y[0], y[1], y[2], voltage, p), (0.0, base.dt), [q, q_rate, current], rtol=1e-11, atol=1e-12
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
