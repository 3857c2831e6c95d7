"""The paper schemes' own laws at a point, each against the paper's equations written out here:
Scheme I's smooth inverse (8)/(17) and its estimate's law (25), Scheme II's Nussbaum gain and its
guard, the saturation-aware schemes' compensating filters."""

import copy
import math

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.array_ops import SCALAR
from baselines import make_policy
from baselines.scheme2 import NussbaumOverflowError

EX1 = "backlash_envs/Example1-v0"


@pytest.fixture
def env():
    return gym.make(EX1).unwrapped


def papers_inverse(u, rate, backlash, kappa):
    """(8)-(10): ``BI(u) = (u/m_r + B_r) X_r(u') + (u/m_l + B_l) X_l(u')``."""
    x_r = (1.0 + math.tanh(kappa * rate)) / 2.0
    x_l = (1.0 - math.tanh(kappa * rate)) / 2.0
    return (u / backlash.m_r + backlash.b_r) * x_r + (u / backlash.m_l + backlash.b_l) * x_l, x_r, x_l


def test_scheme1s_inverse_with_the_true_parameters_is_the_papers_smooth_inverse_at_the_filtered_rate(env):
    backlash = env.nominal_backlash
    policy = make_policy("scheme1", env, kappa=0.7, tau_d=0.04)
    state = policy.initial_state()
    # (11)-(13): theta = (m, -m B_r, -m B_l) with m = m_r.
    state["theta"] = [backlash.m_r, -backlash.m_r * backlash.b_r, -backlash.m_r * backlash.b_l]
    rate = 0.0  # the first sample starts the derivative filter at u_d itself
    for u_d, previous in ((1.3, None), (2.1, 1.3), (1.2, None)):
        if previous is not None:
            rate = (u_d - previous) / (0.04 + env.dt)  # the dirty derivative from the filter's state, here u_d's last value
        v, x_r, x_l, scale = policy.smooth_inverse(u_d, state, SCALAR)
        expected, expected_r, expected_l = papers_inverse(u_d, rate, backlash, 0.7)
        assert v == pytest.approx(expected, rel=1e-12)
        assert (x_r, x_l) == pytest.approx((expected_r, expected_l), rel=1e-12)
        assert scale == pytest.approx(expected_r + backlash.m_r / backlash.m_l * expected_l, rel=1e-12)
        if previous is not None:
            break
    # The filter's state after the second sample: a_2 = a_1 + rate dt.
    assert state["ud_filter"][0] == pytest.approx(1.3 + rate * env.dt, rel=1e-12) and state["ud_fresh"][0] == 0.0


def test_scheme1s_estimate_takes_one_euler_step_of_25_and_keeps_its_floor(env):
    gamma_theta = np.array([[2e-3, 5e-4, 0.0], [5e-4, 1e-3, 2e-4], [0.0, 2e-4, 3e-3]])
    policy = make_policy("scheme1", env, Gamma_theta=gamma_theta, gamma=2.0, sigma=0.1, theta_floor=0.2)
    theta = np.array([0.9, -3.5, 2.8])
    z_n, v, x_r, x_l, scale = 0.4, 3.0, 0.7, 0.3, 0.7 + 1.05 * 0.3
    state = {"theta": list(theta)}
    policy.adapt_theta(z_n, v, x_r, x_l, scale, state, SCALAR)
    # (25): thhat' = Gamma_theta (gamma z_n w_d - sigma thhat), w_d = (v, X_r, X_l) / (X_r + r X_l) (16).
    w_d = np.array([v, x_r, x_l]) / scale
    np.testing.assert_allclose(state["theta"], theta + env.dt * gamma_theta @ (2.0 * z_n * w_d - 0.1 * theta), rtol=1e-12)
    state = {"theta": [0.2, -3.5, 2.8]}
    policy.adapt_theta(-50.0, v, x_r, x_l, scale, state, SCALAR)  # a step that would take thhat_1 below its floor
    assert state["theta"][0] == 0.2


def test_scheme2s_nussbaum_gains_are_the_papers_functions(env):
    for eta in (0.0, 0.7, -2.0, 3.5):
        assert make_policy("scheme2", env).nussbaum(eta, SCALAR) == pytest.approx(eta**2 * math.cos(eta), abs=1e-15)
        gain = make_policy("scheme2", env, nussbaum="exp_eta_squared_cos").nussbaum(eta, SCALAR)
        assert gain == pytest.approx(math.exp(eta**2) * math.cos(eta), rel=1e-12)


def test_scheme2s_guard_passes_eta_up_to_its_bound_and_stops_it_beyond(env):
    policy = make_policy("scheme2", env, eta_max=2.0)
    assert policy.guard_eta(1.0, 2.0, SCALAR) == 2.0 and policy.guard_eta(1.0, -2.0, SCALAR) == -2.0
    for beyond in (2.0 + 1e-9, -2.0 - 1e-9, math.nan):
        with pytest.raises(NussbaumOverflowError, match=r"^Nussbaum argument eta left \[-eta_max, eta_max\] = \[-2\.0, 2\.0\]$"):
            policy.guard_eta(1.0, beyond, SCALAR)
    # A batch: the rows beyond the bound keep their eta and fail, with the reason; the others move.
    policy.predict(np.zeros((4, 7), dtype=np.float32))  # a batch of 4 rows
    eta = np.array([0.1, 0.2, 0.3, 0.4])
    new = policy.guard_eta(eta, np.array([2.0, 2.5, np.nan, -2.0]), np)
    np.testing.assert_array_equal(new, [2.0, 0.2, 0.3, -2.0])
    assert policy.failed.tolist() == [False, True, True, False]
    reason = "NussbaumOverflowError: Nussbaum argument eta left [-eta_max, eta_max] = [-2.0, 2.0]"
    assert policy.failure_reasons == {1: reason, 2: reason}


@pytest.mark.parametrize("name", ["scheme1_aw", "scheme2_aw"])
def test_the_compensating_filters_start_at_rest_and_carry_what_the_limits_withhold(env, name):
    policy = make_policy(name, env)
    state = policy.initial_state()
    assert state["xi"] == [0.0, 0.0]
    # A large error: alpha_1 sits at its limit and v at its bound.
    obs = {"x1": 3.0, "x2": 0.5, "yr": 0.0, "yr_d1": 0.0, "e": 3.0, "v_prev": 0.0}
    u_d, _, excess = policy.backstep(obs, copy.deepcopy(state), SCALAR, policy.limits, policy.constants.tau_alpha)
    if name == "scheme1_aw":
        # (17) at the first sample (rate 0: X_r = X_l = 1/2) with thhat = theta0, then the smooth model's
        # output for the clipped input less u_d: thhat_1 (v^c - v) / (X_r + r X_l).
        theta, scale = policy.constants.theta0, 0.5 + env.nominal_backlash.ratio * 0.5
        demanded = (scale * u_d - 0.5 * theta[1] - 0.5 * theta[2]) / theta[0]
        withheld = lambda v: theta[0] * (v - demanded) / scale  # noqa: E731
    else:
        eta = policy.constants.eta0
        demanded = eta * eta * math.cos(eta) * -u_d  # v = N(eta) Q, Q = -u_d; withheld in units of v
        withheld = lambda v: v - demanded  # noqa: E731
    v = policy.control(obs, state, SCALAR)
    assert abs(demanded) > env.v_max and v == math.copysign(env.v_max, demanded) and excess[0] != 0.0
    # xi_i' = -k_i xi_i + xi_{i+1} + (alpha_i^c - alpha_i), xi_n' = -k_n xi_n + withheld, from xi = 0, inputs held.
    k = policy.filter_gains
    gain = [(1.0 - math.exp(-k_i * env.dt)) / k_i for k_i in k]
    assert state["xi"] == pytest.approx([gain[0] * excess[0], gain[1] * withheld(v)], rel=1e-12)


@pytest.mark.parametrize("name", ["scheme2", "scheme2_aw"])
def test_scheme2s_argument_follows_the_last_steps_error_on_the_third_order_plant(name):
    # eta' = gamma z_n Q with n = 3 (the saturation-aware scheme: zbar_3 = z_3 - xi_3, and xi starts at 0).
    env = gym.make("backlash_envs/MotorArm-v0").unwrapped
    policy = make_policy(name, env)
    obs = {"x1": 0.2, "x2": -0.4, "x3": 0.3, "yr": 0.0, "yr_d1": 0.5, "yr_d2": 0.0, "yr_d3": -0.5, "e": 0.2, "v_prev": 0.0}
    state = policy.initial_state()
    args = (policy.limits, policy.constants.tau_alpha) if name == "scheme2_aw" else ()
    alpha_n, terms, _ = policy.backstep(obs, copy.deepcopy(state), SCALAR, *args)
    eta = state["eta"][0]
    policy.control(obs, state, SCALAR)
    assert terms[-1][0] != terms[1][0]
    assert state["eta"][0] == pytest.approx(eta + env.dt * policy.constants.gamma * terms[-1][0] * -alpha_n, rel=1e-12)


@pytest.mark.parametrize("name", ["scheme1_aw", "scheme2_aw"])
def test_the_third_plants_saturation_aware_presets_run_their_command_filter(name):
    # Their presets set tau_alpha = 0.02: the first sample starts the filter at the limited alpha_i.
    env = gym.make("backlash_envs/MotorArm-v0").unwrapped
    policy = make_policy(name, env)
    assert policy.constants.tau_alpha == 0.02
    obs = {"x1": 0.2, "x2": -0.4, "x3": 0.3, "yr": 0.0, "yr_d1": 0.5, "yr_d2": 0.0, "yr_d3": -0.5, "e": 0.2, "v_prev": 0.0}
    state = policy.initial_state()
    assert state["alpha_filter"] == [0.0, 0.0] and state["alpha_fresh"] == [1.0]
    _, terms, _ = policy.backstep(obs, copy.deepcopy(state), SCALAR, policy.limits, 0.02)
    policy.control(obs, state, SCALAR)
    assert state["alpha_fresh"] == [0.0]
    # (15) at step 1 with y_r' fed forward, limited: the filter's state after its first sample (rate 0).
    c = policy.constants
    z, phi_sq, smooth_sign = terms[0]
    k, a, W, eps = c.step("k", 3)[0], c.step("a", 3)[0], c.step("W0", 3)[0], c.step("eps0", 3)[0]
    alpha_1 = -k * z - z * W * phi_sq / (2 * a**2) - eps * smooth_sign + obs["yr_d1"]
    limit = policy.limits[0]
    assert state["alpha_filter"][0] == pytest.approx(min(max(alpha_1, -limit), limit), rel=1e-12)
    assert state["alpha_filter"][1] != 0.0


def test_without_the_command_filter_no_filter_state_is_kept(env):
    policy = make_policy("scheme1_aw", env, tau_alpha=0.0)
    assert set(policy.initial_state()) == {"W", "eps", "theta", "ud_filter", "ud_fresh", "xi"}


def test_scheme1_aws_estimate_follows_the_last_steps_compensated_error_on_the_third_order_plant():
    # (25) on zbar_n = z_n - xi_n with n = 3 (xi starts at 0), at the first sample (X_r = X_l = 1/2).
    env = gym.make("backlash_envs/MotorArm-v0").unwrapped
    policy = make_policy("scheme1_aw", env)
    obs = {"x1": 0.2, "x2": -0.4, "x3": 0.3, "yr": 0.0, "yr_d1": 0.5, "yr_d2": 0.0, "yr_d3": -0.5, "e": 0.2, "v_prev": 0.0}
    state = policy.initial_state()
    _, terms, _ = policy.backstep(obs, copy.deepcopy(state), SCALAR, policy.limits, policy.constants.tau_alpha)
    v = policy.control(obs, state, SCALAR)
    c, theta = policy.constants, np.array(policy.constants.theta0)
    scale = 0.5 + env.nominal_backlash.ratio * 0.5
    w_d = np.array([v, 0.5, 0.5]) / scale
    expected = theta + env.dt * np.array(c.Gamma_theta) @ (c.gamma * terms[-1][0] * w_d - c.sigma * theta)
    expected[0] = max(expected[0], c.theta_floor)
    assert terms[-1][0] != terms[1][0]
    np.testing.assert_allclose(state["theta"], expected, rtol=1e-12)
