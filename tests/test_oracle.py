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


def test_exact_inverse_holds_the_actuator_in_its_gap_without_a_jump():
    env = gym.make(EX1)
    policy = make_policy("oracle", env)
    backlash = {"m_l": 1.0, "m_r": 1.05, "b_l": -3.0, "b_r": 4.0}
    # u = 2.1 is held by any v in [2.1 - 3, 2.1 / 1.05 + 4] = [-0.9, 6]: the last input 1.0 stays.
    assert policy._inverse(2.1, 2.1, 1.0, backlash, np) == pytest.approx(1.0)
    assert policy._inverse(2.1, 2.1, 9.0, backlash, np) == pytest.approx(6.0)
    assert policy._inverse(3.15, 2.1, 1.0, backlash, np) == pytest.approx(3.15 / 1.05 + 4.0)
    assert policy._inverse(1.0, 2.1, 1.0, backlash, np) == pytest.approx(1.0 - 3.0)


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
