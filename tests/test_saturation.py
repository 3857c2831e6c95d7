"""The saturation-aware schemes: the compensating filters, the paper's law when no limit is active,
large initial errors, one failing row of a batch, and the targets on the held-out test list."""

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.rollout import run_batch
from backlash_envs.suites import make_suite
from baselines import make_policy
from baselines.factory import preset_constants
from baselines.saturation import step_compensator

EX1 = "backlash_envs/Example1-v0"
ARM = "backlash_envs/RobotArm-v0"


def test_compensator_settles_where_its_inputs_put_it_and_stays_at_zero_without_them():
    k, dt = (60.0, 30.0), 0.01
    xi = [0.0, 0.0]
    assert step_compensator(xi, [0.0], 0.0, k, dt) == [0.0, 0.0]
    for _ in range(2000):
        xi = step_compensator(xi, [0.3], 6.0, k, dt)
    assert xi[1] == pytest.approx(6.0 / 30.0) and xi[0] == pytest.approx((xi[1] + 0.3) / 60.0)
    once = step_compensator([1.0, 0.0], [0.0], 0.0, k, dt)
    assert once[0] == pytest.approx(math.exp(-0.6))


@pytest.mark.parametrize(("robust", "paper"), [("scheme1_aw", "scheme1"), ("scheme2_aw", "scheme2")])
def test_without_an_active_limit_the_robust_scheme_is_the_papers(robust, paper):
    # The paper preset's constants, limits out of reach, observations near the reference: no limit
    # is ever active, so every action must equal the paper's law.
    env = gym.make(EX1)
    constants = {field.name: getattr(preset_constants(paper, EX1), field.name) for field in dataclasses.fields(preset_constants(paper, EX1))}
    robust_policy = make_policy(robust, env, **constants, alpha_max=1e6)
    paper_policy = make_policy(paper, env)
    rng = np.random.default_rng(1)
    for k in range(40):
        t = 0.01 * k
        yr, yr_d1, yr_d2 = math.sin(t), math.cos(t), -math.sin(t)
        x1 = yr + 0.002 * rng.standard_normal()
        x2 = yr_d1 + 0.002 * rng.standard_normal()
        obs = np.array([x1, x2, yr, yr_d1, yr_d2, x1 - yr, 0.0], dtype=np.float32)
        expected, _ = paper_policy.predict(obs)
        assert abs(expected[0]) < 50.0
        np.testing.assert_allclose(robust_policy.predict(obs)[0], expected, rtol=1e-12, atol=1e-12)
    assert np.all(robust_policy.adaptive_state()["xi"] == 0.0)


@pytest.mark.parametrize("env_id", [EX1, ARM])
def test_large_initial_errors_break_scheme1_but_not_scheme1_aw(env_id):
    errors = np.array([-2.0, -1.5, 1.5, 2.0])
    x0 = np.stack([errors, np.full_like(errors, 0.1)], axis=1)
    results = {}
    for name in ("scheme1", "scheme1_aw"):
        envs = gym.make_vec(env_id, num_envs=len(errors), vectorization_mode="vector_entry_point")
        trajectory, metrics = run_batch(envs, make_policy(name, envs), [0] * len(errors), options={"x0": x0})
        results[name] = (trajectory, metrics)
    assert results["scheme1"][0]["diverged"].all()
    assert set(results["scheme1"][0]["reason"]) == {"left the state bound"}
    assert not results["scheme1_aw"][0]["diverged"].any()
    assert max(m["max_abs_ss"] for m in results["scheme1_aw"][1]) < 0.03


def test_a_batch_goes_on_when_scheme2_gives_up_on_one_row():
    env = gym.make(EX1)
    policy = make_policy("scheme2", env, eta_max=0.2)
    calm = np.array([0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0], dtype=np.float32)
    wild = np.array([3.0, -2.0, 0.0, 1.0, 0.0, 3.0, 0.0], dtype=np.float32)
    actions, _ = policy.predict(np.stack([wild, calm, calm]))
    assert policy.failed.tolist() == [True, False, False]
    assert "Nussbaum" in policy.failure_reasons[0]
    assert actions[0, 0] == 0.0 and np.all(np.isfinite(actions))
    policy.predict(np.stack([calm, calm, calm]), episode_start=np.array([True, False, False]))
    assert policy.failed.tolist() == [False, False, False]
    with pytest.raises(OverflowError, match="eta"):
        make_policy("scheme2", env, eta_max=0.2).predict(wild)


def test_a_failed_row_is_a_diverged_episode_with_its_reason():
    suite = make_suite("validation", 6)
    envs = gym.make_vec(ARM, num_envs=len(suite), vectorization_mode="vector_entry_point", duration=3.0, **suite.env_kwargs)
    trajectory, metrics = run_batch(envs, make_policy("scheme2", envs, eta_max=5.0), list(suite.seeds))
    failed = [i for i, reason in enumerate(trajectory["reason"]) if reason.startswith("NussbaumOverflowError")]
    assert failed and len(failed) < len(suite)
    assert all(metrics[i]["diverged"] == 1.0 for i in failed)
    assert all(trajectory["length"][i] < trajectory["length"].max() for i in failed)


@pytest.mark.parametrize("env_id", [EX1, ARM])
@pytest.mark.parametrize(("name", "diverged_share", "median", "p90"), [("scheme1_aw", 0.0, 0.02, 0.03), ("scheme2_aw", 0.02, 0.05, 0.08)])
def test_robust_schemes_meet_their_targets_on_the_test_list(env_id, name, diverged_share, median, p90):
    # Presets were tuned on the validation list; this is the held-out test list (100 scenarios).
    suite = make_suite("test")
    envs = gym.make_vec(env_id, num_envs=len(suite), vectorization_mode="vector_entry_point", **suite.env_kwargs)
    trajectory, metrics = run_batch(envs, make_policy(name, envs), list(suite.seeds))
    errors = np.array([np.inf if m["diverged"] else m["max_abs_ss"] for m in metrics])
    assert trajectory["diverged"].mean() <= diverged_share
    assert np.median(errors) <= median and np.percentile(errors, 90) <= p90


def test_the_command_filter_is_a_dirty_derivative_starting_at_rest():
    # tau a' = alpha - a by backward Euler gives rate = (alpha - a) / (tau + dt): its response to a unit
    # step of alpha is (tau / (tau + dt))^k / (tau + dt), and to a ramp, the ramp's slope once settled.
    env = gym.make("backlash_envs/MotorArm-v0")
    policy = make_policy("scheme1_aw", env)
    tau, dt = 0.05, env.unwrapped.dt
    state = {"alpha_filter": [0.0, 0.0], "alpha_fresh": [1.0]}
    assert policy._filter_rate(state, 0, 0.7, tau) == 0.0  # the first sample sets the filter's state
    state["alpha_fresh"][0] = 0.0
    rates = [policy._filter_rate(state, 0, 1.7, tau) for _ in range(5)]
    np.testing.assert_allclose(rates, [(tau / (tau + dt)) ** k / (tau + dt) for k in range(5)], rtol=1e-12)
    state = {"alpha_filter": [0.0, 0.0], "alpha_fresh": [1.0]}
    for k in range(400):
        rate = policy._filter_rate(state, 1, -3.0 * k * dt, tau)
        state["alpha_fresh"][0] = 0.0
    assert rate == pytest.approx(-3.0, rel=1e-9) and state["alpha_filter"][0] == 0.0
