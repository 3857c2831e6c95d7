"""The privileged oracle: it reads the env's hidden state and tracks far better than any other row."""

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs import BacklashTrackingEnv, CustomPlant
from backlash_envs.rollout import run_batch, run_episode
from backlash_envs.suites import make_suite
from baselines import make_policy

EX1 = "backlash_envs/Example1-v0"
ARM = "backlash_envs/RobotArm-v0"
MOTOR = "backlash_envs/MotorArm-v0"


@pytest.mark.parametrize("env_id", [EX1, ARM, MOTOR])
def test_oracle_tracks_the_paper_scenario_almost_exactly(env_id):
    env = gym.make(env_id, duration=12.0)
    _, metrics = run_episode(env, make_policy("oracle", env), seed=0)
    assert metrics["diverged"] == 0.0 and metrics["max_abs_ss"] < 1e-4 and metrics["tv_rate"] < 50.0


def test_oracle_on_the_batched_env_acts_as_on_single_envs():
    suite = make_suite("validation", 3)
    envs = gym.make_vec(ARM, num_envs=3, vectorization_mode="vector_entry_point", duration=12.0, **suite.env_kwargs)
    trajectory, metrics = run_batch(envs, make_policy("oracle", envs), list(suite.seeds))
    for i, seed in enumerate(suite.seeds):
        env = gym.make(ARM, duration=12.0, **suite.env_kwargs)
        single, single_metrics = run_episode(env, make_policy("oracle", env), seed=seed)
        np.testing.assert_allclose(trajectory["v"][1:20, i], single["v"][1:20], rtol=1e-6, atol=1e-6)
        assert metrics[i]["max_abs_ss"] < 1e-4 and single_metrics["max_abs_ss"] < 1e-4


@pytest.mark.parametrize("env_id", [EX1, MOTOR])
def test_the_oracle_reads_the_episodes_true_plant_and_friction_single_and_batched(env_id):
    # The model the policies are told is wrong by a quarter and a friction no model has acts: the
    # oracle, privileged, integrates the episode's true plant and tracks as on the nominal one.
    kwargs = {"randomize": {"plant": ("scale", 1.25, 1.25)}, "friction": {"coulomb": 0.5, "viscous": 0.2}, "duration": 12.0}
    env = gym.make(env_id, **kwargs)
    _, metrics = run_episode(env, make_policy("oracle", env), seed=0)
    assert metrics["diverged"] == 0.0 and metrics["max_abs_ss"] < 1e-4
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    _, batch = run_batch(envs, make_policy("oracle", envs), [0, 1])
    assert max(m["max_abs_ss"] for m in batch) < 1e-4


def test_exact_inverse_holds_the_actuator_in_its_gap_without_a_jump():
    env = gym.make(EX1)
    policy = make_policy("oracle", env)
    backlash = {"m_l": 0.8, "m_r": 1.05, "b_l": -3.0, "b_r": 4.0}
    # u = 2.1 is held by any v in [2.1 / 0.8 - 3, 2.1 / 1.05 + 4] = [-0.375, 6]: the last input 1.0 stays.
    assert policy._inverse(2.1, 2.1, 1.0, backlash, np) == pytest.approx(1.0)
    assert policy._inverse(2.1, 2.1, 9.0, backlash, np) == pytest.approx(6.0)
    assert policy._inverse(2.1, 2.1, -2.0, backlash, np) == pytest.approx(-0.375)
    assert policy._inverse(3.15, 2.1, 1.0, backlash, np) == pytest.approx(3.15 / 1.05 + 4.0)
    assert policy._inverse(1.0, 2.1, 1.0, backlash, np) == pytest.approx(1.0 / 0.8 - 3.0)
    # A change of the output by at most hold_tolerance is a hold, not a move.
    loose = make_policy("oracle", env, hold_tolerance=0.5)
    assert loose._inverse(2.5, 2.0, 1.0, backlash, np) == loose._inverse(1.5, 2.0, 1.0, backlash, np) == pytest.approx(1.0)
    assert loose._inverse(2.5 + 1e-9, 2.0, 1.0, backlash, np) == pytest.approx((2.5 + 1e-9) / 1.05 + 4.0)
    # The single env's path stays on floats, in the namespace it is given (the core's inverse in it).
    from backlash_envs.array_ops import SCALAR

    assert type(policy._inverse(2.1, 2.1, 9.0, backlash, SCALAR)) is float
    assert isinstance(policy._inverse(np.array([2.1]), np.array([2.1]), np.array([9.0]), backlash, np), np.ndarray)


def test_oracle_refuses_what_it_cannot_read():
    from stable_baselines3.common.env_util import make_vec_env

    with pytest.raises(ValueError, match="native batched env"):
        make_policy("oracle", make_vec_env(EX1, n_envs=3))
    with pytest.raises(ValueError, match="order 2 or 3"):
        make_policy("oracle", BacklashTrackingEnv(plant=CustomPlant(4, lambda x: -x), v_max=10.0))


def test_order_three_oracle_holds_its_surface_on_a_custom_chain():
    # A third-order chain of the class (1) with f_1 = sin x_1: y'' then needs the model's f_1' = cos(x_1) x_1'.
    plant = CustomPlant(3, lambda x: np.stack([0.5 * np.sin(x[0]), -x[1], -x[2]]), x0=(0.2, 0.0, 0.0))
    env = BacklashTrackingEnv(plant=plant, reference={"kind": "sine", "amplitude": 0.5}, duration=12.0)
    _, metrics = run_episode(env, make_policy("oracle", env, lam=10.0, c=20.0), seed=0)
    assert metrics["diverged"] == 0.0 and metrics["max_abs_ss"] < 1e-4


def chain_surface(x, reference, c):
    """The docstring's surface on the chain f = (0.5 sin x_1, -x_2, -x_3), its y'' derived by hand:
    y' = 0.5 sin x_1 + x_2, so y'' = 0.5 cos(x_1) (0.5 sin x_1 + x_2) - x_2 + x_3."""
    e, e_rate = x[0] - reference[0], 0.5 * np.sin(x[0]) + x[1] - reference[1]
    e_accel = 0.5 * np.cos(x[0]) * (0.5 * np.sin(x[0]) + x[1]) - x[1] + x[2] - reference[2]
    s_1 = e_rate + c.rate_max * np.tanh(c.lam * e / c.rate_max)
    return e_accel + c.lam * e_rate / np.cosh(c.lam * e / c.rate_max) ** 2 + c.lam * s_1


def example1_surface(x, reference, c):
    """The docstring's surface of order 2, with Example 1's x_1' = f_1(x_1) + x_2 of the model."""
    e, e_rate = x[0] - reference[0], EX1_PLANT.derivatives(np.asarray(x), 0.0, np)[0] - reference[1]
    return e_rate + c.rate_max * np.tanh(c.lam * e / c.rate_max)


EX1_PLANT = gym.make(EX1).unwrapped.plant
CHAIN = CustomPlant(3, lambda x: np.stack([0.5 * np.sin(x[0]), -x[1], -x[2]]), x0=(0.3, 0.0, 0.0))


@pytest.mark.parametrize(
    ("env", "surface", "dt"),
    [
        (gym.make(EX1, duration=1.0).unwrapped, example1_surface, 0.01),
        (BacklashTrackingEnv(plant=CHAIN, duration=1.0, dt=0.001), chain_surface, 0.001),
    ],
    ids=["order 2", "order 3"],
)
def test_each_unsaturated_step_shrinks_the_surface_by_exp_of_minus_c_dt(env, surface, dt):
    # The law: s_{k+1} = exp(-c dt) s_k, solved exactly for u on the model (the first steps saturate at v_max).
    policy = make_policy("oracle", env, lam=10.0, c=20.0)
    c = policy.constants
    obs, _ = env.reset(seed=0)

    def now():
        truth = env.privileged_state()
        return surface(truth["x"], truth["reference"].derivatives(truth["t"], env.plant.n - 1), c)

    checked = 0
    for _ in range(int(round(1.0 / dt))):
        before = now()
        action, _ = policy.predict(obs)
        obs, *_ = env.step(action)
        if abs(float(action[0])) < env.v_max and abs(before) > 1e-4:
            assert now() == pytest.approx(np.exp(-c.c * dt) * before, rel=1e-5, abs=1e-8)
            checked += 1
    assert checked > 10


def test_the_oracle_starts_from_rest_at_the_origin():
    # x_1 = 0 exactly at the first step: the model is evaluated at u = 0 there, never at 0 / x_1.
    env = gym.make(MOTOR, duration=2.0)
    policy = make_policy("oracle", env)
    obs, _ = env.reset(seed=0, options={"x0": [0.0, 0.0, 0.0]})
    for _ in range(200):
        action, _ = policy.predict(obs)
        obs, _, terminated, _, info = env.step(action)
        assert not terminated
    assert abs(info["e"]) < 1e-3


def test_the_oracle_names_what_it_needs_of_its_source():
    from baselines.factory import preset_constants
    from baselines.oracle import Oracle
    from baselines.policy import EnvFacts

    env = gym.make(EX1)
    with pytest.raises(ValueError, match=r"^the oracle needs a backlash env with privileged_state\(\), got 'an env'$"):
        Oracle(EnvFacts.of(env), preset_constants("oracle", EX1), "an env")
