"""Residual RL: the residual task on both envs, its zero start, and a loaded residual agent."""

import gymnasium as gym
import numpy as np
import pytest
import yaml

import backlash_envs  # noqa: F401
from agents.common.loading import load_agent
from agents.methods.residual import ResidualVectorWrapper, ResidualWrapper, combine
from agents.training.train import train
from backlash_envs.rollout import run_batch, run_episode
from baselines import make_policy

ARM = "backlash_envs/RobotArm-v1"
TINY = {
    "residual": "scheme1_aw",
    "n_envs": 2,
    "n_timesteps": 300,
    "policy": "MlpPolicy",
    "normalize": True,
    "learning_starts": 100,
    "buffer_size": 1000,
    "batch_size": 32,
    "policy_kwargs": "dict(net_arch=[16])",
    "validation_interval": 300,
    "validation_scenarios": 2,
}


def test_combine_bounds_the_correction_and_the_input():
    np.testing.assert_allclose(combine(np.array([[1.0], [45.0], [0.0]]), [[0.5], [1.0], [-3.0]], 10.0, 50.0), [[6.0], [50.0], [-10.0]])
    with pytest.raises(ValueError, match="finite"):
        combine(np.zeros((1, 1)), [[np.nan]], 10.0, 50.0)


def test_a_zero_residual_is_its_base_exactly():
    env = ResidualWrapper(gym.make(ARM), "scheme1_aw")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (8,) and env.action_space.high[0] == 1.0
    rewards, done = [], False
    while not done:
        obs, reward, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        rewards.append(reward)
        done = terminated or truncated
    plain = gym.make(ARM)
    trajectory, _ = run_episode(plain, make_policy("scheme1_aw", plain), seed=0)
    np.testing.assert_array_equal(np.array(rewards), trajectory["reward"][1:])


@pytest.mark.parametrize("mode", ["SameStep", "NextStep"])
def test_the_batched_residual_task_equals_single_ones(mode):
    seeds, steps = [3, 4], 130  # 1.2 s episodes: every env resets once on the way
    batched = ResidualVectorWrapper(gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point", duration=1.2, autoreset_mode=mode))
    singles = [ResidualWrapper(gym.make(ARM, duration=1.2)) for _ in seeds]
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (steps, 2, 1)).astype(np.float32)
    obs, _ = batched.reset(seed=seeds)
    single_obs = [env.reset(seed=seed)[0] for env, seed in zip(singles, seeds)]
    pending = [False, False]
    for k in range(steps):
        # NumPy (batch) and math (single) round the last bits differently; the loop carries them along.
        np.testing.assert_allclose(obs, np.stack(single_obs), rtol=1e-4, atol=1e-4)
        obs, reward, terminated, truncated, info = batched.step(actions[k])
        for i, env in enumerate(singles):
            if mode == "NextStep" and pending[i]:
                single_obs[i], _ = env.reset()
                pending[i] = False
                continue
            single_obs[i], _, done_term, done_trunc, _ = env.step(actions[k, i])
            if done_term or done_trunc:
                if mode == "SameStep":
                    single_obs[i], _ = env.reset()
                else:
                    pending[i] = True
        if mode == "SameStep" and (terminated | truncated).any():
            assert info["final_obs"][np.flatnonzero(terminated | truncated)[0]].shape == (8,)


@pytest.mark.slow
def test_a_trained_residual_agent_runs_its_base_inside(tmp_path):
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": TINY}))
    metadata = train("sac", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", progress=False, hyperparams=path)
    assert metadata["base"] == "scheme1_aw" and metadata["residual_scale"] == 10.0
    agent = load_agent(tmp_path / "m")
    assert agent.metadata["base"] == "scheme1_aw"
    envs = gym.make_vec(ARM, num_envs=3, vectorization_mode="vector_entry_point", duration=11.0, randomize=True)
    trajectory, metrics = run_batch(envs, agent, [7, 8, 9])
    assert not trajectory["diverged"].any() and all(np.isfinite(m["rmse_ss"]) for m in metrics)
    env = gym.make(ARM)
    obs, _ = env.reset(seed=0)
    first, _ = agent.predict(obs)
    agent.predict(obs * 1.5)
    agent.reset()
    assert first.shape == (1,) and agent.predict(obs)[0] == pytest.approx(first)


def test_residual_base_must_read_only_its_observation(tmp_path):
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": TINY}))
    with pytest.raises(ValueError, match="hidden state"):
        train("sac", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", progress=False, hyperparams=path, residual="oracle")
    with pytest.raises(ValueError, match="unknown policy"):
        train("sac", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", progress=False, hyperparams=path, residual="mpc")


@pytest.mark.slow
def test_a_residual_agent_with_history_acts_on_either_observation(tmp_path):
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": {**TINY, "env_kwargs": {"history": 3}}}))
    metadata = train("sac", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", progress=False, hyperparams=path)
    assert metadata["env_kwargs"] == {"history": 3} and np.isfinite(metadata["evaluation"]["rmse_ss"])
    agent = load_agent(tmp_path / "m")
    envs = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point", duration=6.0, history=3)
    trajectory, _ = run_batch(envs, agent, [1, 2])
    assert trajectory["v"].shape[1] == 2 and not trajectory["diverged"].any()
    # On the plain env it rebuilds the history itself and acts as on the env with history.
    plain_envs = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point", duration=6.0)
    plain_trajectory, _ = run_batch(plain_envs, agent, [1, 2])
    np.testing.assert_allclose(plain_trajectory["v"], trajectory["v"], rtol=1e-5, atol=1e-4)


def test_a_shipped_residual_agent_trained_on_v0_loads_on_v1_without_the_old_ids_warning():
    import warnings

    from agents.common.pretrained import load_pretrained

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # its base is built on v0's id on purpose: no warning reaches the user
        policy = load_pretrained("residual_sac", "backlash_envs/RobotArm-v1", 0)
    assert hasattr(policy, "predict")
