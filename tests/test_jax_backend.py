"""The JAX training path (``--backend sbx``): its model file is SB3's and acts as the JAX model did;
its checkpoints restore the JAX state; what it cannot train is refused in one line."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from agents.common.config import load_config
from agents.training.sbx_backend import TorchTwin, restore_jax_state, save_jax_state, zero_jax_residual
from agents.training.train import make_training_env, model_class_of

ENV = "backlash_envs/Example1Randomized-v1"


def settings(tmp_path, algo, **extra):
    path = tmp_path / f"{algo}.yml"
    common = {"policy": "MlpPolicy", "backend": "sbx", "normalize": "{'norm_obs': True, 'norm_reward': False}"}
    common |= {"validation_scenarios": 2, "validation_interval": 400}
    if algo == "sac":
        common |= {"n_timesteps": 800, "learning_starts": 100, "buffer_size": 5000, "batch_size": 32, "policy_kwargs": "dict(net_arch=[16, 16])"}
    else:
        common |= {"n_envs": 4, "n_timesteps": 1024, "n_steps": 64, "batch_size": 64, "n_epochs": 2}
        common |= {"policy_kwargs": "dict(log_std_init=-2, net_arch=dict(pi=[16, 16], vf=[16, 16]))"}
    path.write_text(yaml.safe_dump({ENV: common | extra}))
    return path


def built(tmp_path, algo, **extra):
    config = load_config(algo, ENV, settings(tmp_path, algo, **extra))
    venv = make_training_env(config, 0)
    cls, kwargs = model_class_of(algo, config)
    return config, venv, cls(config.policy, venv, seed=0, device="cpu", **kwargs), kwargs


@pytest.mark.parametrize("algo", ["sac", "ppo"])
@pytest.mark.slow
def test_the_torch_twin_acts_as_the_jax_model(tmp_path, algo):
    from agents.common.agent_policy import algorithm_class

    config, venv, model, kwargs = built(tmp_path, algo)
    assert type(model).__module__.startswith("sbx.")
    model.learn(600)
    twin = TorchTwin(algorithm_class(algo), config.policy, venv, kwargs).update(model)
    observations = np.random.default_rng(1).normal(size=(64, venv.observation_space.shape[0])).astype(np.float32)
    jax_actions, _ = model.predict(observations, deterministic=True)
    torch_actions, _ = twin.predict(observations, deterministic=True)
    assert type(twin).__module__.startswith("stable_baselines3.") and twin.num_timesteps == model.num_timesteps
    assert np.max(np.abs(jax_actions - torch_actions)) < 1e-5
    # The weights moved in training: a twin of the untrained model acts otherwise.
    fresh = built(tmp_path, algo)[2]
    assert np.max(np.abs(fresh.predict(observations, deterministic=True)[0] - torch_actions)) > 1e-3


def test_a_residual_jax_actor_starts_at_zero(tmp_path):
    _, venv, model, _ = built(tmp_path, "sac")
    zero_jax_residual(model)
    actions, _ = model.predict(np.random.default_rng(2).normal(size=(8, venv.observation_space.shape[0])).astype(np.float32), deterministic=True)
    assert np.array_equal(actions, np.zeros_like(actions))


def test_a_jax_checkpoint_restores_networks_optimisers_and_keys(tmp_path):
    import jax

    _, _, model, _ = built(tmp_path, "sac")
    model.learn(300)
    save_jax_state(model, tmp_path)
    fresh = built(tmp_path, "sac")[2]
    restore_jax_state(fresh, tmp_path)
    for part in ("actor_state", "qf_state"):
        for saved, restored in zip(jax.tree_util.tree_leaves(getattr(model.policy, part)), jax.tree_util.tree_leaves(getattr(fresh.policy, part))):
            assert np.array_equal(np.asarray(saved), np.asarray(restored)), part
    assert np.array_equal(np.asarray(model.key), np.asarray(fresh.key)) and np.array_equal(
        np.asarray(model.policy.noise_key), np.asarray(fresh.policy.noise_key)
    )
    with pytest.raises(ValueError, match="not of a JAX run"):
        restore_jax_state(fresh, tmp_path / "elsewhere")


@pytest.mark.slow
def test_backlash_train_on_jax_ships_an_sb3_model(tmp_path):
    from agents.common.fingerprint import probe_error, read_probe
    from agents.common.loading import load_agent

    out = tmp_path / "run"
    command = [sys.executable, "-m", "agents.cli", "train", "--algo", "sac", "--env", ENV, "--out", str(out), "--no-progress"]
    result = subprocess.run(command + ["--hyperparams", str(settings(tmp_path, "sac"))], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    metadata = json.loads((out / "metadata.json").read_text())
    assert metadata["backend"] == "sbx" and {"jax", "sbx_rl"} <= set(metadata["versions"])
    assert curve_steps(out) == [400, 800]
    agent = load_agent(out)
    assert type(agent.model).__module__.startswith("stable_baselines3.")
    assert probe_error(agent, read_probe(out)) <= 1e-6


def curve_steps(folder):
    import csv

    with open(folder / "learning_curve.csv") as handle:
        return [int(row["timesteps"]) for row in csv.DictReader(handle)]


@pytest.mark.parametrize(
    ("algo", "extra", "message"),
    [
        ("td3", {}, "backend sbx trains sac or ppo, not 'td3'"),
        ("ppo", {"use_sde": True}, "backend sbx has no use_sde"),
        ("sac", {"backend": "jaxx"}, "backend"),
    ],
)
def test_what_the_jax_path_cannot_train_is_refused(tmp_path, algo, extra, message):
    path = tmp_path / "h.yml"
    entry = {"policy": "MlpPolicy", "backend": "sbx", "n_timesteps": 1000} | extra
    path.write_text(yaml.safe_dump({ENV: entry}))
    with pytest.raises(ValueError, match=message):
        load_config(algo, ENV, path)


def test_the_command_line_backend_overrides_the_file(tmp_path):
    assert load_config("sac", ENV, settings(tmp_path, "sac"), backend="sb3").backend == "sb3"
    assert load_config("sac", ENV, settings(tmp_path, "sac")).backend == "sbx"
    # The shipped file: v0's entries on SBX (SAC's default), v1's on the compiled path (issue 50).
    assert load_config("sac", ENV.replace("-v1", "-v0")).backend == "sbx"
    assert load_config("sac", ENV).backend == "jax"
