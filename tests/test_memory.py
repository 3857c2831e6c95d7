"""Memory: the env's observation history, and a recurrent agent (sb3-contrib's RecurrentPPO)."""

import gymnasium as gym
import numpy as np
import pytest
import yaml

import backlash_envs  # noqa: F401
from agents.common.loading import load_agent
from agents.training.train import train
from backlash_envs.rollout import run_batch
from baselines import make_policy

EX1, ARM = "backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1"


def test_history_appends_the_last_errors_and_inputs():
    env = gym.make(EX1, history=3)
    names = env.unwrapped.obs_names
    assert names[7:] == ["e_lag1", "e_lag2", "e_lag3", "v_lag1", "v_lag2", "v_lag3"]
    assert env.observation_space.high[names.index("v_lag2")] == 50.0
    obs, _ = env.reset(seed=0)
    first_e = obs[names.index("e")]
    np.testing.assert_allclose(obs[7:10], first_e)
    np.testing.assert_allclose(obs[10:], 0.0)
    seen = [obs]
    for v in (3.0, -2.0, 5.0):
        obs, *_ = env.step(np.array([v], dtype=np.float32))
        seen.append(obs)
    e, v_prev = names.index("e"), names.index("v_prev")
    np.testing.assert_allclose(obs[7:10], [seen[2][e], seen[1][e], seen[0][e]])
    np.testing.assert_allclose(obs[10:], [seen[2][v_prev], seen[1][v_prev], seen[0][v_prev]])


def test_batched_history_equals_single_envs_and_restarts_with_an_episode():
    seeds, steps = [5, 6], 29
    batch = gym.make_vec(EX1, num_envs=2, vectorization_mode="vector_entry_point", history=4, randomize=True, duration=0.3)
    singles = [gym.make(EX1, history=4, randomize=True, duration=0.3) for _ in seeds]
    obs, _ = batch.reset(seed=seeds)
    single = [env.reset(seed=seed)[0] for env, seed in zip(singles, seeds)]
    rng = np.random.default_rng(0)
    for _ in range(steps):
        np.testing.assert_allclose(obs, np.stack(single), rtol=1e-5, atol=1e-5)
        actions = rng.uniform(-5.0, 5.0, (2, 1)).astype(np.float32)
        obs, *_ = batch.step(actions)
        single = [env.step(action)[0] for env, action in zip(singles, actions)]
    batch.step(np.zeros((2, 1)))  # the last step of the episode
    obs, *_ = batch.step(np.zeros((2, 1)))  # next-step autoreset: a new episode, a new history
    np.testing.assert_allclose(obs[:, 11:], 0.0)
    np.testing.assert_allclose(obs[:, 7:11], obs[:, [5]].repeat(4, axis=1))


def test_baselines_read_their_entries_by_name_whatever_the_history():
    envs = gym.make_vec(ARM, num_envs=3, vectorization_mode="vector_entry_point", history=6, duration=11.0, randomize=True)
    trajectory, metrics = run_batch(envs, make_policy("scheme1_aw", envs), [1, 2, 3])
    assert not trajectory["diverged"].any() and max(m["max_abs_ss"] for m in metrics) < 0.05


def test_a_recurrent_agent_keeps_its_state_per_row(tmp_path):
    entry = {
        "n_envs": 2,
        "n_timesteps": 256,
        "policy": "MlpLstmPolicy",
        "normalize": True,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": "dict(lstm_hidden_size=8, net_arch=dict(pi=[8], vf=[8]))",
        "validation_interval": 256,
        "validation_scenarios": 2,
    }
    path = tmp_path / "ppo_lstm.yml"
    path.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": entry}))
    train("ppo_lstm", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", progress=False, hyperparams=path)
    agent = load_agent(tmp_path / "m")
    rows = np.random.default_rng(0).normal(0.0, 0.5, (6, 3, 7)).astype(np.float32)
    batched = [agent.predict(step, episode_start=np.array([k == 0] * 3))[0] for k, step in enumerate(rows)]
    singles = []
    for i in range(3):
        agent.reset()
        singles.append([agent.predict(step[i], episode_start=np.array([k == 0]))[0] for k, step in enumerate(rows)])
    for k in range(6):
        for i in range(3):
            np.testing.assert_allclose(batched[k][i], singles[i][k], rtol=1e-5, atol=1e-4)
    # The state matters: the same observation after another history gives another action.
    agent.reset()
    fresh = agent.predict(rows[0, 0], episode_start=np.array([True]))[0]
    agent.predict(rows[1, 0] * 5.0)
    assert not np.allclose(agent.predict(rows[0, 0])[0], fresh)
    with pytest.raises(ValueError, match="algo"):
        train("a2c", "backlash_envs/RobotArmRandomized-v1", tmp_path / "x", progress=False, hyperparams=path)


@pytest.mark.slow
def test_an_agent_trained_with_history_is_scored_and_compared_on_envs_with_history(tmp_path):
    from agents.evaluation.jobs import evaluate_suite

    entry = {
        "n_envs": 2,
        "n_timesteps": 200,
        "policy": "MlpPolicy",
        "normalize": True,
        "learning_starts": 50,
        "buffer_size": 500,
        "batch_size": 16,
        "policy_kwargs": "dict(net_arch=[8])",
        "validation_interval": 200,
        "validation_scenarios": 2,
        "env_kwargs": {"history": 3},
    }
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": entry}))
    metadata = train("sac", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", progress=False, hyperparams=path)
    assert metadata["env_kwargs"] == {"history": 3} and load_agent(tmp_path / "m").model.observation_space.shape == (13,)
    rows, _ = evaluate_suite([ARM], [str(tmp_path / "m")], 2, progress=False)
    assert len(rows) == 3 and all(np.isfinite(row["rmse"]) for row in rows)
