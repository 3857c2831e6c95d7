"""The adaptive MPC (``adaptive_nmpc``): its estimator finds a wrong plant's coefficients from the
tracking motion, it beats ``nmpc`` where the model is wrong, and its constants are checked."""

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.plants import CustomPlant
from backlash_envs.tracking_env import BacklashTrackingEnv
from baselines import make_policy
from baselines.adaptive_nmpc import AdaptiveNMPC
from baselines.constants import AdaptiveNMPCConstants

pytest.importorskip("casadi")

# The arm 30 % heavier and 20 % slower to turn than its keywords say, every episode.
WRONG_ARM = {"randomize": {"M": (2.6, 2.6), "J": (1.2, 1.2)}}


def run(env, policy, steps):
    obs, _ = env.reset(seed=[1, 2])
    errors = []
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, _, info = env.step(action)
        assert not terminated.any()
        errors.append(info["e"])
    return np.array(errors)


def test_the_estimator_finds_the_arms_true_gravity_and_inertia_from_the_tracking_motion():
    env = gym.make_vec("backlash_envs/RobotArm-v1", num_envs=2, vectorization_mode="vector_entry_point", duration=12.0, **WRONG_ARM)
    policy = make_policy("adaptive_nmpc", env)
    run(env, policy, 1200)
    estimated = policy.estimates()
    # What the motion identifies: the input gain 1 / J and the gravity term M g l / J (M and l only as a product).
    np.testing.assert_allclose(1.0 / estimated["J"], 1.0 / 1.2, rtol=0.05)
    np.testing.assert_allclose(estimated["M"] * 9.8 * estimated["l"] / estimated["J"], 2.6 * 9.8 / 1.2, rtol=0.05)


@pytest.mark.slow
def test_it_beats_nmpc_on_a_plant_its_model_gets_wrong_and_both_know_only_the_nominal():
    kwargs = {"randomize": {"J": (1.2, 1.2), "L": (1.15, 1.15), "R": (0.85, 0.85)}, "duration": 12.0}
    errors = {}
    for name in ("nmpc", "adaptive_nmpc"):
        env = gym.make_vec("backlash_envs/MotorArm-v1", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
        errors[name] = np.sqrt(np.mean(run(env, make_policy(name, env), 1200)[800:] ** 2))
    assert errors["adaptive_nmpc"] < 0.3 * errors["nmpc"]


def test_a_single_observation_gets_the_batchs_action_for_its_row():
    single = gym.make("backlash_envs/RobotArmRandomized-v1", **WRONG_ARM)
    batch = gym.make_vec("backlash_envs/RobotArmRandomized-v1", num_envs=2, vectorization_mode="vector_entry_point", **WRONG_ARM)
    one, many = make_policy("adaptive_nmpc", single), make_policy("adaptive_nmpc", batch)
    obs, _ = batch.reset(seed=[4, 5])
    single_obs, _ = single.reset(seed=4)
    np.testing.assert_array_equal(single_obs, obs[0])
    for _ in range(30):
        actions, _ = many.predict(obs)
        action, _ = one.predict(single_obs)
        np.testing.assert_allclose(action, actions[0], rtol=1e-9, atol=1e-9)
        obs, *_ = batch.step(actions)
        single_obs, *_ = single.step(action)


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"prior_spread": 0.0}, r"^prior_spread must be > 0 \(every entry\), got 0.0$"),
        ({"coefficient_drift": -1e-3}, r"^coefficient_drift must be >= 0, got -0.001$"),
        ({"measurement_std": float("nan")}, r"^measurement_std must be a finite number or a tuple of them, got nan$"),
        ({"bound": 1.0}, r"^bound must be > 1, got 1.0$"),
        ({"horizon": 1}, r"^horizon must be an integer >= 2, got 1$"),
    ],
)
def test_bad_adaptive_constants_are_refused_by_name(keywords, message):
    with pytest.raises(ValueError, match=message):
        AdaptiveNMPCConstants(**keywords)


def test_a_plant_of_one_state_is_refused_in_one_line():
    env = BacklashTrackingEnv(plant=CustomPlant(1, lambda x: -x), reference=lambda t: (0.0, 0.0))
    with pytest.warns(UserWarning, match="generic"):
        with pytest.raises(ValueError, match=r"^adaptive_nmpc estimates a plant's coefficients and needs n >= 2: CustomPlant has \['input_gain'\]$"):
            make_policy("adaptive_nmpc", env)
    assert AdaptiveNMPC.estimated == ()  # the class's own; each policy sets its plant's
