"""``nmpc`` on the two-mass drive (:mod:`baselines.drive_mpc`): its rounded model of the gap, its
EKF that finds the load across the gap from the motor's measurements, and the loop on every path."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401  (registers the ids)
from backlash_envs.array_ops import NUMPY
from backlash_envs.rollout import run_episode
from baselines import make_policy
from baselines.constants import DriveAdaptiveNMPCConstants, DriveNMPCConstants
from baselines.drive_mpc import DriveAdaptiveNMPC, DriveNMPC, SmoothedDrive, model_substeps, smooth_ramp, smooth_step
from baselines.policy import EnvFacts

pytest.importorskip("casadi")

BASE, RANDOMIZED = "backlash_envs/TwoMassDrive-v1", "backlash_envs/TwoMassDriveRandomized-v1"


def _torque(plant, phi, rate):
    # The coupling's torque at twist phi and twist rate ``rate`` (the load at rest at 0): from the motor's equation.
    x = [np.zeros_like(phi), np.zeros_like(phi), phi, rate]
    return -np.asarray(plant.derivatives(x, 0.0, NUMPY)[3]) / plant.input_gain


def test_the_rounded_gap_is_the_rule_away_from_its_edges_and_never_pulls():
    drive = gym.make(BASE).unwrapped.plant
    model = SmoothedDrive(drive, 1e-3)  # wider than the default: its tails show
    phi = np.linspace(-0.1, 0.1, 2001)
    for rate in (0.0, 0.5, -0.5):
        exact, rounded = _torque(drive, phi, np.full_like(phi, rate)), _torque(model, phi, np.full_like(phi, rate))
        far = np.minimum(np.abs(phi - drive.gap_r), np.abs(phi + drive.gap_l)) > 0.01
        # Far from the edges: within the rounding's spring (K_S times its width) of ElastoBacklash's torque.
        assert np.max(np.abs(rounded - exact)[far]) < drive.K_S * 1e-3
        inside = (phi > -drive.gap_l + 0.01) & (phi < drive.gap_r - 0.01)
        assert np.max(np.abs(rounded[inside])) < 0.1 * drive.F_c  # the rounding's tail, a tenth of the friction
    # Leaving the contact fast (the damper against the spring): the rule gives 0, the model a push of at
    # most its rounding, and a pull (the other edge's tail) of at most a twentieth of the friction.
    phi, rate = np.full(50, drive.gap_r + 1e-3), np.linspace(-50.0, -6.0, 50)
    assert np.all(_torque(drive, phi, rate) == 0.0)
    assert np.all(_torque(model, phi, rate) > -0.05 * drive.F_c) and np.all(_torque(model, phi, rate) < drive.K_S * 1e-3)
    mirrored = _torque(model, -phi + drive.gap_r - drive.gap_l, -rate)  # the left edge, leaving as fast
    assert np.all(mirrored < 0.05 * drive.F_c) and np.all(mirrored > -drive.K_S * 1e-3)
    z = np.linspace(-0.02, 0.02, 401)
    with np.errstate(over="raise", invalid="raise", divide="raise"):  # finite at any twist
        ramp, step = smooth_ramp(z, 1e-3, np), smooth_step(z, 1e-3, np)
        assert np.all(np.isfinite(smooth_ramp(np.array([-1e150, 0.0, 1e150]), 1e-3, np)))
    assert np.all(ramp > 0.0) and np.max(ramp - np.maximum(z, 0.0)) == pytest.approx(0.5e-3)
    assert np.allclose(np.gradient(ramp, z), step, atol=1e-3)  # the step is the ramp's slope
    # The tail is algebraic: the contact felt from the gap's middle, as the plan's derivatives need.
    assert smooth_step(-0.025, 1e-3, np) > 1e-4


def test_the_models_rk4_resolves_the_shafts_resonance_by_its_rule():
    drive = gym.make(BASE).unwrapped.plant
    omega = math.sqrt(drive.K_S * (1.0 / drive.J_M + 1.0 / drive.J_L))
    assert model_substeps(drive, 1e-3) == math.ceil(omega * 1e-3 / 0.15) == 4
    assert model_substeps(drive, 1e-2) == 36 and model_substeps(drive, 1e-5) == 1
    assert make_policy("nmpc", gym.make(BASE)).substeps == 4 and make_policy("nmpc", gym.make(BASE, dt=5e-4)).substeps == 2


def test_the_ekf_finds_the_load_across_the_gap_from_the_motor_alone():
    env = gym.make(RANDOMIZED, duration=0.6)
    plant = env.unwrapped.plant
    gap, centre = plant.gap_l + plant.gap_r, 0.5 * (plant.gap_r - plant.gap_l)
    for seed in (7, 8):
        policy = make_policy("nmpc", env)
        obs, info = env.reset(seed=seed)
        errors, naive, twists = [], [], []
        for _ in range(600):
            before = info["x"]  # the state the observation shows, which the estimate is of
            action, _ = policy.predict(obs)
            estimate = policy.estimates()
            errors.append([float(estimate["theta_L"][0]) - before[0], float(estimate["theta_M"][0]) - before[2]])
            naive.append(before[2] - centre - before[0])  # the load put at the gap's centre behind the motor
            twists.append(before[2] - before[0])
            obs, _, _, _, info = env.step(action)
        errors, naive = np.abs(np.array(errors)[200:]), np.abs(np.array(naive)[200:])
        # After the first 0.2 s the load's angle is known to a twentieth of the gap half the time, and
        # to a third of it nine times in ten (it is not seen while it crosses the gap), ten times nearer
        # than the gap's centre; the motor's angle to its encoder.
        assert np.median(errors[:, 0]) < 0.05 * gap and np.percentile(errors[:, 0], 90) < 0.3 * gap
        assert np.median(errors[:, 0]) < 0.1 * np.median(naive)
        assert np.max(errors[:, 1]) < 1e-3
        assert np.ptp(twists) > 0.5 * gap  # the episode crossed the gap


def test_nmpc_on_the_drive_beats_the_servo_cascades_on_training_draws():
    env = gym.make(RANDOMIZED, duration=1.2)  # the steady state from 0.6 s
    seeds = (300, 301, 302, 303)
    errors = {name: [run_episode(env, make_policy(name, env), seed=seed)[1] for seed in seeds] for name in ("nmpc", "cascade_gap")}
    assert not any(m["diverged"] for m in errors["nmpc"])
    rmse = {name: np.median([m["rmse_ss"] for m in metrics]) for name, metrics in errors.items()}
    assert rmse["nmpc"] < rmse["cascade_gap"]


def test_the_drive_mpc_reads_the_motor_and_with_the_loads_encoder_its_estimate_is_the_measurement():
    assert make_policy("nmpc", gym.make(RANDOMIZED)).required_entries()[:2] == ["x3", "x4"]
    measured = gym.make(RANDOMIZED, load_encoder=True)
    policy = make_policy("nmpc", measured)
    assert policy.required_entries()[:4] == ["x1", "x2", "x3", "x4"]
    obs, _ = measured.reset(seed=5)
    for _ in range(50):
        action, _ = policy.predict(obs)
        obs, _, _, _, info = measured.step(action)
    # Every state measured: the estimate is the measurement, to the encoder's step.
    estimate = policy.estimates()
    assert abs(float(estimate["theta_L"][0]) - info["x"][0]) < 1e-4


def test_what_the_drives_nmpc_does_not_read_is_refused_by_name():
    env = gym.make(BASE)
    for keywords, message in [
        ({"d_gain": 0.3}, "d_gain: the drive's nmpc does not read it"),
        ({"deadband": 0.1}, "deadband: the drive's nmpc does not read it"),
        ({"rounding": 0.0}, "rounding must be > 0"),
        ({"speed_walk": -1.0}, "speed_walk must be > 0"),
    ]:
        with pytest.raises(ValueError, match=message):
            make_policy("nmpc", env, **keywords)
    with pytest.raises(ValueError, match="delay: the predictor models the backlash at the plant's input"):
        make_policy("nmpc_told", gym.make(BASE, input_delay=2))
    with pytest.raises(ValueError, match="bound must be > 1"):
        make_policy("adaptive_nmpc", env, bound=1.0)
    other = gym.make("backlash_envs/Example1-v1")
    with pytest.raises(ValueError, match="DriveNMPC steers a two-mass drive \\(TwoMassDrive\\), not a Example1$"):
        DriveNMPC(EnvFacts.of(other), DriveNMPCConstants(), other.unwrapped.plant)
    with pytest.raises(ValueError, match="DriveAdaptiveNMPC steers a two-mass drive \\(TwoMassDrive\\), not a Example1$"):
        DriveAdaptiveNMPC(EnvFacts.of(other), DriveAdaptiveNMPCConstants(), other.unwrapped.plant)


@pytest.mark.slow
def test_the_adaptive_drive_mpc_learns_a_load_friction_no_model_has_and_none_where_there_is_none():
    found = {}
    # A Coulomb friction of 0.1 Nm on the load beyond the nominal 0.2 (the friction split's kind), told to no policy.
    for extra in (0.1, 0.0):
        env = gym.make_vec(BASE, num_envs=2, vectorization_mode="vector_entry_point", duration=1.5, friction={"coulomb": extra})
        policy = make_policy("adaptive_nmpc", env)
        assert policy.estimated == ("J_M", "J_L", "K_S", "C_S", "gap_l", "gap_r", "F_c", "B_L") and policy.size == 4 + 8 + 4
        start = policy.estimates()
        assert start["J_M"][0] == 0.005 and start["coulomb"][0] == 0.0
        obs, _ = env.reset(seed=[1, 2])
        for _ in range(1500):
            action, _ = policy.predict(obs)
            obs, _, terminated, _, _ = env.step(action)
            assert not terminated.any()
        estimated = policy.estimates()
        # The load's extra friction: the Coulomb level and the load's own F_c beyond its nominal 0.2.
        found[extra] = estimated["coulomb"] + estimated["F_c"] - 0.2
        for index, name in enumerate(policy.estimated):  # no coefficient at its bound
            assert np.all(estimated[name] > 1.01 * policy.nominal[index] / 3.0) and np.all(estimated[name] < 0.99 * 3.0 * policy.nominal[index])
    assert np.all(found[0.1] > 0.05) and np.all(found[0.1] < 0.15)
    assert np.all(np.abs(found[0.0]) < 0.02)
