"""The load friction (:mod:`backlash_envs.variants.friction`): its law, its stick and slip, its
integration against a fine-step reference, and its refusals. That every env path steps it alike is
``tests/test_core.py``'s property (the ``friction`` and ``model_error`` variants)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.array_ops import SCALAR
from backlash_envs.plants import CustomPlant, MotorArm
from backlash_envs.tracking_env import BacklashTrackingEnv
from backlash_envs.variants.friction import LoadFriction, smooth_sign

STRIBECK = {"coulomb": 1.0, "viscous": 0.3, "static": 1.6, "stribeck_velocity": 0.2, "width": 0.02}


def test_the_law_is_coulomb_with_a_stribeck_dip_plus_viscous():
    for w in (-2.0, -0.15, -1e-3, 0.0, 1e-3, 0.05, 0.3, 4.0):
        level = 1.0 + 0.6 * math.exp(-((w / 0.2) ** 2))
        assert LoadFriction.force(w, STRIBECK, SCALAR) == pytest.approx(level * math.tanh(w / 0.02) + 0.3 * w, rel=1e-12, abs=1e-15)
    w = np.linspace(-3.0, 3.0, 101)
    np.testing.assert_array_equal(LoadFriction.force(w, STRIBECK, np), [LoadFriction.force(float(v), STRIBECK, SCALAR) for v in w])
    assert smooth_sign(1e6, SCALAR) == 1.0 and smooth_sign(-1e6, SCALAR) == -1.0  # no overflow far out


def double_integrator(**kwargs):
    # x'' = u - F(x'), through an actuator of no gap: the friction is the only thing between u and the load.
    plant = CustomPlant(2, lambda x: np.zeros_like(x), x0=(0.0, 0.0))
    backlash = {"m_l": 1.0, "m_r": 1.0, "b_l": -1e-9, "b_r": 1e-9}
    return BacklashTrackingEnv(plant=plant, backlash=backlash, reference=lambda t: (0.0, 0.0, 0.0), **kwargs)


@pytest.mark.parametrize("u", [0.6, -0.9])
def test_an_input_below_the_static_level_sticks_and_one_above_it_slips(u):
    env = double_integrator(friction={"coulomb": 1.0, "static": 1.2, "width": 0.02})
    env.reset(seed=0)
    for _ in range(300):
        _, _, _, _, info = env.step(np.array([u]))
    # The smooth stick holds the load at the velocity where F(w) balances u; F >= F_c tanh(w / w_0), so |w| <= w_0 atanh(|u| / F_c).
    assert 0.02 * math.atanh(abs(u) / 1.2) <= abs(info["x"][1]) <= 0.02 * math.atanh(abs(u) / 1.0) and abs(info["x"][0]) < 0.1
    env = double_integrator(friction={"coulomb": 1.0, "static": 1.2, "width": 0.02})
    env.reset(seed=0)
    for _ in range(300):
        _, _, _, _, info = env.step(np.array([2.0 * u / abs(u)]))
    # Slipping at 2 against 1 (past the Stribeck dip): w' = 2 - 1 = 1, for 3 s.
    assert info["x"][1] == pytest.approx(3.0 * u / abs(u), rel=0.02)


@pytest.mark.parametrize("env_id", ["backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0", "backlash_envs/MotorArm-v0"])
def test_rk4_at_the_envs_step_follows_a_fine_step_reference_through_stick_and_slip(env_id):
    # A slow sine command: the load stops and starts again at every reversal of the velocity. The
    # reference's RK4 step is 50 times shorter: its own error is 50**4 = 6e6 times the env's.
    commands = 8.0 * np.sin(np.linspace(0.0, 6.0 * np.pi, 600))
    trajectories = []
    for substeps in (1, 50):
        env = gym.make(env_id, friction=STRIBECK | {"coulomb": 1.5, "static": 2.0}, substeps=substeps).unwrapped
        env.reset(seed=0)
        trajectories.append(np.array([env.step(np.array([v]))[4]["x"] for v in commands]))
    coarse, fine = trajectories
    assert np.abs(fine[:, 1]).min() < 0.02  # it does stick
    np.testing.assert_allclose(coarse, fine, atol=2e-4 * np.abs(fine).max())


def test_the_friction_opposes_the_link_on_the_motor_driven_arm():
    plant, params = MotorArm(J=2.0), dict(STRIBECK)
    env = gym.make("backlash_envs/MotorArm-v0", J=2.0, friction=params).unwrapped
    env.reset(seed=0)
    x, u = [0.3, 0.5, 1.0], 2.0
    with_friction = env.episode_plant.derivatives(x, u, SCALAR)
    without = plant.derivatives(x, u, SCALAR)
    force = LoadFriction.force(0.5, env.state.scenario.friction, SCALAR)
    assert with_friction == [without[0], without[1] - force / 2.0, without[2]]


def test_relative_levels_read_the_plants_typical_input_and_ranges_are_drawn_per_episode():
    env = gym.make("backlash_envs/MotorArm-v0", friction={"coulomb": ("typical", 0.05, 0.15), "viscous": ("typical", 0.02, 0.02)}).unwrapped
    levels = []
    for seed in range(20):
        env.reset(seed=seed)
        drawn = env.state.scenario.friction
        levels.append(drawn["coulomb"])
        assert drawn["static"] == drawn["coulomb"] and drawn["viscous"] == pytest.approx(0.02 * MotorArm.TYPICAL_INPUT)
    assert 0.05 * 15.0 <= min(levels) < max(levels) <= 0.15 * 15.0


@pytest.mark.parametrize(
    ("friction", "message"),
    [
        ({"coulumb": 1.0}, r"^friction has no parameters \['coulumb'\]; accepted: \['coulomb', 'viscous', 'static', 'stribeck_velocity', 'width'\]$"),
        ({"coulomb": -1.0}, r"^friction\['coulomb'\] must be >= 0 \(a number or a \(low, high\) range\), got -1.0$"),
        ({"width": 0.0}, r"^friction\['width'\] must be > 0 \(a number or a \(low, high\) range\), got 0.0$"),
        ({"stribeck_velocity": ("typical", 1.0, 2.0)}, r"^friction\['stribeck_velocity'\] must be a number or a \(low, high\) range"),
        ("coulomb", r"^friction must be None or a mapping of \['coulomb', 'viscous', 'static', 'stribeck_velocity', 'width'\]"),
        (
            {"coulomb": 5.0, "width": 1e-3},
            r"^friction\['width'\] must be >= 0.02 for RK4 steps of 0.01 s \(the stick's slope k F_s / w_0 times the step within 2.5\), "
            r"got 0.001; widen it or raise substeps$",
        ),
    ],
)
def test_bad_friction_is_refused_by_name(friction, message):
    with pytest.raises(ValueError, match=message):
        gym.make("backlash_envs/RobotArm-v0", friction=friction)


def test_the_stiffness_check_reads_the_lightest_drawn_inertia_and_the_substeps():
    stiff = {"coulomb": 2.0, "width": 0.01}
    gym.make("backlash_envs/RobotArm-v0", friction=stiff)  # h k F_s / w_0 = 2.0
    with pytest.raises(ValueError, match=r"^friction\['width'\] must be >= 0.0107 "):
        gym.make("backlash_envs/RobotArm-v0", friction=stiff, randomize={"J": (0.75, 1.0)})
    gym.make("backlash_envs/RobotArm-v0", friction=stiff, randomize={"J": (0.75, 1.0)}, substeps=2)


def test_the_stiffness_check_reads_the_static_level_where_it_is_above_the_coulomb_one():
    # h k F_s / w_0 with F_s the largest static level drawn: 2.0 passes, 2.0 * 1.3 does not.
    gym.make("backlash_envs/RobotArm-v0", friction={"coulomb": 1.0, "static": (1.5, 2.0), "width": 0.01})
    with pytest.raises(ValueError, match=r"^friction\['width'\] must be >= 0.0104 "):
        gym.make("backlash_envs/RobotArm-v0", friction={"coulomb": 1.0, "static": (1.5, 2.6), "width": 0.01})
    with pytest.raises(ValueError, match=r"^friction\['width'\] must be >= 0.0104 "):
        gym.make("backlash_envs/RobotArm-v0", friction={"coulomb": (1.0, 2.6), "width": 0.01})  # static: the Coulomb level
