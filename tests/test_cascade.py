"""The servo engineer's cascade on the two-mass drive (:mod:`baselines.cascade`): its stated tuning
rule, its anti-windup, and the gap's inverse that takes the load to the reference across the gap."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401  (registers the ids)
from backlash_envs.array_ops import SCALAR
from backlash_envs.plants import TwoMassDrive
from backlash_envs.rollout import run_episode
from baselines import make_policy
from baselines.cascade import Cascade
from baselines.constants import CascadeConstants
from baselines.policy import EnvFacts

DRIVE = "backlash_envs/TwoMassDriveRandomized-v1"


def test_the_gains_follow_the_stated_rule_from_the_nominal_plant():
    env = gym.make(DRIVE, J_M=0.004, J_L=0.008, K_S=900.0)
    for ratios in [{}, {"speed_ratio": 5.0, "integral_ratio": 2.0, "position_ratio": 8.0}]:
        policy = make_policy("cascade", env, **ratios)
        c = policy.constants
        speed = math.sqrt(900.0 / 0.008) / c.speed_ratio
        assert policy.speed_gain == pytest.approx(0.012 * speed, rel=1e-12) and policy.inertia == pytest.approx(0.012, rel=1e-12)
        assert policy.position_gain == pytest.approx(speed / c.position_ratio, rel=1e-12)
        assert policy.integral_gain == pytest.approx(policy.speed_gain * speed / c.integral_ratio, rel=1e-12)
    assert make_policy("cascade", env).constants == CascadeConstants() and make_policy("cascade_gap", env).constants.gap_inverse


def test_one_command_by_hand():
    env = gym.make(DRIVE)
    plant = env.unwrapped.plant
    for gap_inverse in (False, True):
        policy = Cascade(EnvFacts.of(env), CascadeConstants(gap_inverse=gap_inverse), plant)
        obs = {"x3": 0.2, "x4": 1.5, "yr": 0.25, "yr_d1": 2.0, "yr_d2": -3.0}
        friction = plant.F_c * math.tanh(2.0 / plant.width) + plant.B_L * 2.0
        target = 0.25
        if gap_inverse:
            load = plant.J_L * -3.0 + friction
            target += 0.5 * (plant.gap_r - plant.gap_l) + 0.5 * (plant.gap_r + plant.gap_l) * math.tanh(load / 0.05) + load / plant.K_S
        error = 2.0 + policy.position_gain * (target - 0.2) - 1.5
        state = {"integral": [0.1]}
        u = policy.control(obs, state, SCALAR)
        assert u == pytest.approx(policy.speed_gain * error + policy.integral_gain * 0.1 + policy.inertia * -3.0 + friction, rel=1e-9)
        assert state["integral"][0] == pytest.approx(0.1 + env.unwrapped.dt * error, rel=1e-12)


def test_the_integral_stops_while_the_torque_is_saturated_and_pushed_further():
    env = gym.make(DRIVE)
    policy = make_policy("cascade", env)
    state = {"integral": [0.0]}
    far = {"x3": -5.0, "x4": 0.0, "yr": 0.0, "yr_d1": 0.0, "yr_d2": 0.0}  # far behind: u clipped to v_max
    assert policy.control(far, state, SCALAR) == env.unwrapped.v_max and state["integral"][0] == 0.0
    near = {"x3": -1e-4, "x4": 0.0, "yr": 0.0, "yr_d1": 0.0, "yr_d2": 0.0}
    policy.control(near, state, SCALAR)
    assert state["integral"][0] > 0.0


def test_the_gaps_inverse_halves_the_steady_error_the_plain_cascade_leaves():
    env = gym.make(DRIVE, duration=1.2)  # the steady state from 0.6 s: a reversal and a half
    seeds = (200, 201, 202, 203)
    metrics = {name: [run_episode(env, make_policy(name, env), seed=seed)[1] for seed in seeds] for name in ("cascade", "cascade_gap", "zero")}
    assert not any(m["diverged"] for rows in metrics.values() for m in rows)
    errors = {name: [m["rmse_ss"] for m in rows] for name, rows in metrics.items()}
    assert np.median(errors["cascade_gap"]) < 0.5 * np.median(errors["cascade"]) < 0.1 * np.median(errors["zero"])
    assert all(gap < plain for gap, plain in zip(errors["cascade_gap"], errors["cascade"]))
    assert 0.01 < np.median(errors["cascade"]) < 0.05  # about a gap's edge behind


def test_the_cascade_refuses_a_plant_without_a_motor_a_gap_and_a_load():
    env = gym.make("backlash_envs/RobotArm-v1")
    with pytest.raises(ValueError, match="the cascade steers a two-mass drive's motor \\(TwoMassDrive\\), not a RobotArm$"):
        Cascade(EnvFacts.of(env), CascadeConstants(), env.unwrapped.plant)
    assert isinstance(gym.make(DRIVE).unwrapped.plant, TwoMassDrive)
    for name, value in [("speed_ratio", 0.0), ("torque_width", -1.0)]:
        with pytest.raises(ValueError, match=f"{name} must be > 0"):
            CascadeConstants(**{name: value})
    with pytest.raises(ValueError, match="gap_inverse must be True or False"):
        CascadeConstants(gap_inverse=1)


def test_a_fresh_cascade_starts_its_integral_at_zero_and_stops_it_exactly_at_saturation():
    env = gym.make(DRIVE)
    policy, plant = make_policy("cascade", env), env.unwrapped.plant
    obs, _ = env.reset(seed=4)
    names = env.unwrapped.obs_names
    view = {name: float(obs[names.index(name)]) for name in ("x3", "x4", "yr", "yr_d1", "yr_d2")}
    rate = view["yr_d1"]
    friction = plant.F_c * math.tanh(rate / plant.width) + plant.B_L * rate
    error = rate + policy.position_gain * (view["yr"] - view["x3"]) - view["x4"]
    expected = policy.speed_gain * error + policy.inertia * view["yr_d2"] + friction  # the integral is 0
    assert policy.predict(obs)[0][0] == np.float32(np.clip(expected, -env.unwrapped.v_max, env.unwrapped.v_max))
    bound = env.unwrapped.v_max
    at_rest = {"x3": 0.0, "x4": -1.0, "yr": 0.0, "yr_d1": 0.0, "yr_d2": 0.0}  # a speed error of exactly 1
    just_over = (bound + 0.1 - policy.speed_gain) / policy.integral_gain  # u = v_max + 0.1: saturated by a little
    state = {"integral": [just_over]}
    assert policy.control(at_rest, state, SCALAR) == bound and state["integral"][0] == just_over
    state = {"integral": [1e6]}  # saturated with no speed error: nothing to integrate, no division
    assert policy.control({**at_rest, "x4": 0.0}, state, SCALAR) == bound and state["integral"][0] == 1e6
