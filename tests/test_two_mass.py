"""The two-mass drive with gear play (:class:`~backlash_envs.plants.TwoMassDrive`): its coupling is
the Modelica Standard Library's ElastoBacklash rule, the env integrates each of the rule's branches
up to its switch so that a closed-loop episode agrees with scipy's event-locating integration to
1e-6, the single, batched and JAX envs step it alike, and the servo engineer's cascade steers it."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import backlash_envs  # noqa: F401  (registers the ids)
from backlash_envs import core
from backlash_envs.array_ops import NUMPY, SCALAR
from backlash_envs.integrators import integrate, rk4_hold
from backlash_envs.plants import TwoMassDrive
from backlash_envs.rollout import run_episode
from baselines import make_policy

BASE, RANDOMIZED = "backlash_envs/TwoMassDrive-v1", "backlash_envs/TwoMassDriveRandomized-v1"


def elasto_backlash(phi: float, w: float, c: float, d: float, left: float, right: float) -> float:
    """Modelica.Mechanics.Rotational.Components.ElastoBacklash's torque, transcribed on its own."""
    if phi > right:
        tau_c, tau_d = c * (phi - right), d * w
        return 0.0 if tau_c + tau_d <= 0.0 else tau_c + min(tau_c, tau_d)
    if phi < left:
        tau_c, tau_d = c * (phi - left), d * w
        return 0.0 if tau_c + tau_d >= 0.0 else tau_c + max(tau_c, tau_d)
    return 0.0


def test_the_coupling_is_modelicas_elasto_backlash_rule_on_every_branch():
    plant = TwoMassDrive(K_S=650.0, C_S=0.4, gap_l=0.015, gap_r=0.035)
    rng = np.random.default_rng(0)
    twists, rates = rng.uniform(-0.06, 0.08, 4000), rng.uniform(-40.0, 40.0, 4000)
    modes = set()
    for phi, w in zip(twists, rates):
        x = [0.3, -0.5 * w, 0.3 + phi, 0.5 * w]  # twist phi and its rate w, about any load state
        expected = elasto_backlash(phi, w, 650.0, 0.4, -0.015, 0.035)
        assert plant.twist_torque(x, SCALAR) == pytest.approx(expected, rel=1e-12, abs=1e-12)
        modes.add(plant.mode(x, SCALAR))
    assert modes == {0.0, 1.0, 2.0, 3.0, 4.0}
    batch = plant.twist_torque([np.full(4000, 0.3), -0.5 * rates, 0.3 + twists, 0.5 * rates], NUMPY)
    np.testing.assert_array_equal(batch, [plant.twist_torque([0.3, -0.5 * w, 0.3 + p, 0.5 * w], SCALAR) for p, w in zip(twists, rates)])


def test_the_torque_is_continuous_and_never_pulls_the_sides_together():
    plant = TwoMassDrive()
    for w in (-3.0, -0.01, 0.0, 0.02, 5.0):
        for edge, side in ((plant.gap_r, 1.0), (-plant.gap_l, -1.0)):
            for offset in (-1e-9, 0.0, 1e-9):
                torque = plant.twist_torque([0.0, 0.0, edge + offset, w], SCALAR)
                assert abs(torque) <= 2 * plant.K_S * 1e-9 + 1e-12  # 0 at the edge: no jump at contact
            inside = plant.twist_torque([0.0, 0.0, edge + side * 0.01, w], SCALAR)
            assert side * inside >= 0.0  # pushes the load away from the motor's side, never pulls


def _switches(plant):
    # Every switching function of the rule: the gap's edges, and tau_c = +-tau_d on each side.
    def twist(x):
        return x[2] - x[0]

    def damper(x):
        return plant.C_S * (x[3] - x[1])

    functions = []
    for edge in (plant.gap_r, -plant.gap_l):
        functions += [
            lambda t, x, e=edge: twist(x) - e,
            lambda t, x, e=edge: plant.K_S * (twist(x) - e) - damper(x),
            lambda t, x, e=edge: plant.K_S * (twist(x) - e) + damper(x),
        ]
    for function in functions:
        function.terminal = True
    return functions


def _exact_period(plant, x, u, dt):
    # solve_ivp on the true piecewise right-hand side, stopped at every switch and restarted past it.
    events, start = _switches(plant), 0.0
    while start < dt:
        solution = solve_ivp(lambda t, y: plant.derivatives(list(y), u, np), (start, dt), x, method="DOP853", rtol=1e-12, atol=1e-12, events=events)
        x, reached = solution.y[:, -1], solution.t[-1]
        if solution.status != 1 or reached >= dt:
            break
        nudge = min(1e-12, dt - reached)  # off the switch, where its function is 0
        x, start = x + nudge * np.asarray(plant.derivatives(list(x), u, np)), reached + nudge
    return x


@pytest.mark.parametrize(("policy", "seed"), [("cascade", 7), ("cascade_gap", 3)])
def test_a_closed_loop_episode_agrees_with_scipys_event_locating_integration_to_1e_6(policy, seed):
    env = gym.make(RANDOMIZED)
    base = env.unwrapped
    ours, theirs = make_policy(policy, env), make_policy(policy, env)
    obs, _ = env.reset(seed=seed)
    plant, params = base.episode_plant, base.params
    reference = core.episode_reference(params, base.state.scenario)
    x, state = np.array(base.state.x), base.state
    env_states, exact_states = [], []
    for k in range(params.max_steps):
        obs, *_, info = env.step(ours.predict(obs)[0])
        # The same controller closes the loop on the exactly integrated plant.
        v = float(theirs.predict(core.observe(params, state, None, SCALAR)[0])[0][0])
        x = _exact_period(plant, x, v, params.dt)
        ref = reference.derivatives((k + 1) * params.dt, plant.n, SCALAR)
        state = core.EnvState([float(c) for c in x], v, v, k + 1, False, ref, float(x[plant.sensed]) - ref[0], (), (), [], state.scenario)
        env_states.append(info["x"])
        exact_states.append(x.copy())
    env_states, exact_states = np.array(env_states), np.array(exact_states)
    relative = np.abs(env_states - exact_states).max(axis=0) / np.abs(exact_states).max(axis=0)
    assert relative.max() < 1e-6, relative
    # The episode crossed the gap: the twist visited both contacts.
    twist = exact_states[:, 2] - exact_states[:, 0]
    assert twist.max() > plant.gap_r and twist.min() < -plant.gap_l


def test_locating_the_switches_gives_rk4s_fourth_order_where_plain_rk4_loses_it():
    plant, dt = TwoMassDrive(), 1e-3
    rng = np.random.default_rng(0)
    torques = 0.8 * np.sin(2 * np.pi * np.arange(300) * dt) + 0.3 * rng.standard_normal(300)

    def run(step, substeps):
        x = [0.0] * 4
        for u in torques:
            x = step(plant, x, float(u), dt, substeps, SCALAR)
        return np.array(x)

    fine = run(integrate, 320)
    located = [np.abs(run(integrate, s) - fine).max() for s in (10, 20)]
    plain = [np.abs(run(rk4_hold, s) - fine).max() for s in (10, 20)]
    assert located[0] / located[1] > 10.0  # 16 for a fourth-order method
    assert plain[0] / plain[1] < 10.0 and plain[1] > 20 * located[1]


def drive_actions(duration: float = 0.4) -> tuple[list[np.ndarray], np.ndarray]:
    """``cascade_gap``'s actions on three training scenarios of the batched env, and the states."""
    envs = gym.make_vec(RANDOMIZED, num_envs=3, vectorization_mode="vector_entry_point", duration=duration)
    policy = make_policy("cascade_gap", envs)
    obs, _ = envs.reset(seed=[0, 1, 2])
    actions, states = [], []
    for _ in range(envs.max_steps):
        action, _ = policy.predict(obs)
        obs, _, _, _, info = envs.step(action)
        actions.append(action)
        states.append(info["x"])
    return actions, np.array(states)


def test_the_single_and_batched_envs_step_the_drive_bit_for_bit():
    # (The JAX env: tests/test_gymnax.py, which keeps JAX out of the mutation runs' processes.)
    actions, batched = drive_actions()
    for row, seed in enumerate([0, 1, 2]):
        env = gym.make(RANDOMIZED, duration=0.4)
        env.reset(seed=seed)
        single = [env.step(action[row])[4]["x"] for action in actions]
        np.testing.assert_array_equal(np.array(single), batched[:, row])


def test_the_drive_observes_its_motor_and_the_load_encoder_adds_the_load():
    env = gym.make(BASE)
    obs, info = env.reset(seed=0)
    names = env.unwrapped.obs_names
    assert names == ["x3", "x4", "yr", "yr_d1", "yr_d2", "yr_d3", "yr_d4", "e", "v_prev"]
    for _ in range(300):
        obs, _, _, _, info = env.step(np.array([0.5], dtype=np.float32))
    x = info["x"]
    assert obs[names.index("x3")] == np.float32(x[2]) and obs[names.index("e")] == np.float32(x[2] - info["yr"])
    assert info["e"] == x[0] - info["yr"] and abs(x[2] - x[0]) > 0.01  # the load lags the motor across the gap
    encoder = gym.make(BASE, load_encoder=True)
    obs, _ = encoder.reset(seed=0)
    assert encoder.unwrapped.obs_names[:4] == ["x1", "x2", "x3", "x4"] and obs.shape == (11,)
    for _ in range(300):
        obs, _, _, _, info = encoder.step(np.array([0.5], dtype=np.float32))
    assert obs[encoder.unwrapped.obs_names.index("e")] == np.float32(info["e"])


def test_the_training_id_draws_the_gap_the_plant_and_where_the_motor_starts_in_the_gap():
    env = gym.make(RANDOMIZED)
    draws = []
    for seed in range(40):
        env.reset(seed=seed)
        plant, x0 = env.unwrapped.episode_plant, env.unwrapped.state.x
        assert -plant.gap_l < x0[2] - x0[0] < plant.gap_r and x0[1] == x0[3] == 0.0
        draws.append((plant.gap_l, plant.gap_r, plant.K_S, env.unwrapped.reference.frequency))
    draws = np.array(draws)
    nominal = np.array([0.02, 0.03, 700.0])
    assert np.all(np.abs(draws[:, :3] / nominal - 1.0) <= 0.1) and np.all(draws[:, :3].std(axis=0) > 0.03 * nominal)
    assert draws[:, 3].min() >= math.pi and draws[:, 3].max() <= 3 * math.pi
    assert env.unwrapped.plant.gap_l == 0.02  # the keywords stay the nominal plant the policies are told


def test_what_the_drive_does_not_take_is_refused_in_one_line():
    for kwargs, match in [
        ({"backlash": {"m_l": 1.0, "m_r": 1.0, "b_l": -1.0, "b_r": 1.0}}, "backlash must be None for TwoMassDrive"),
        ({"backlash_drift": 0.01}, "backlash_drift must be 0.0 for TwoMassDrive"),
        ({"randomize": {"b_r": (3.0, 4.0)}}, r"randomize: \['b_r'\] are the actuator backlash's"),
        ({"load_encoder": 1}, "load_encoder must be True or False"),
        ({"gap_l": -0.01}, "gap_l must be a finite number > 0"),
    ]:
        with pytest.raises(ValueError, match=match):
            gym.make(BASE, **kwargs)
    env = gym.make(BASE)
    for name in ("scheme1", "scheme2_aw", "pid", "oracle"):
        with pytest.raises(ValueError, match=f"policy '{name}' is written for the backlash at the plant's input"):
            make_policy(name, env)
    with pytest.raises(ValueError, match="delay: the predictor models the backlash at the plant's input"):
        make_policy("cascade", env, delay=2)
    with pytest.raises(ValueError, match="policy 'cascade' steers a two-mass drive's motor"):
        make_policy("cascade", gym.make("backlash_envs/Example1-v1"))


def test_a_load_friction_no_model_has_acts_on_the_drives_load():
    plain, rough = gym.make(BASE), gym.make(BASE, friction={"coulomb": 0.5, "width": 0.05})
    _, smooth_metrics = run_episode(plain, make_policy("cascade_gap", plain), seed=0)
    trajectory, rough_metrics = run_episode(rough, make_policy("cascade_gap", rough), seed=0)
    assert rough_metrics["rmse_ss"] > 1.2 * smooth_metrics["rmse_ss"] and not rough_metrics["diverged"]
    assert rough.unwrapped.episode_plant.piecewise and np.isfinite(trajectory["x"]).all()
