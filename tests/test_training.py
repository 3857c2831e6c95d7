import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import backlash_envs  # noqa: F401
from agents.agent_policy import AgentPolicy
from agents.fingerprint import probe_error, read_probe
from agents.training import train
from backlash_envs.rollout import run_episode

ENV = "backlash_envs/RobotArm-v0"
COMMON = {"policy": "MlpPolicy", "normalize": "{'norm_obs': True, 'norm_reward': False}", "policy_kwargs": "dict(net_arch=[16])"}
TINY = {
    "ppo": {**COMMON, "n_envs": 2, "n_timesteps": 256, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "sac": {**COMMON, "n_timesteps": 200, "learning_starts": 50, "buffer_size": 1000, "batch_size": 32},
    "td3": {**COMMON, "n_timesteps": 200, "learning_starts": 50, "buffer_size": 1000, "batch_size": 32, "noise_type": "normal", "noise_std": 0.1},
}
METADATA_KEYS = {"algo", "env_id", "command", "seed", "timesteps", "wall_time_s", "versions", "commit", "evaluation", "evaluation_band", "v_max", "env_kwargs"}


def tiny_hyperparams(tmp_path, algo):
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({ENV: TINY[algo]}))
    return path


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_train_save_load_evaluate(tmp_path, algo):
    out = tmp_path / "model"
    metadata = train(algo, ENV, out, seed=1, progress=False, hyperparams=tiny_hyperparams(tmp_path, algo), command="test")
    assert sorted(path.name for path in out.iterdir()) == ["metadata.json", "model.zip", "probe.json", "vecnormalize.pkl"]
    saved = json.loads((out / "metadata.json").read_text())
    assert METADATA_KEYS <= set(saved) and saved["timesteps"] == TINY[algo]["n_timesteps"] and saved["seed"] == 1
    assert {"torch", "stable_baselines3", "gymnasium", "numpy", "python"} <= set(saved["versions"])
    assert set(saved["evaluation"]) >= {"rmse", "rmse_ss", "max_abs_ss", "tv_rate", "diverged"}
    policy = AgentPolicy.load(out)
    env = gym.make(ENV)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (1,) and abs(action[0]) <= 50.0
    assert policy.predict(np.tile(obs, (3, 1)))[0].shape == (3, 1)
    # Reloaded on the machine that trained it, the agent reproduces its probe and metrics exactly.
    assert probe_error(policy, read_probe(out)) == 0.0
    _, metrics = run_episode(env, policy, seed=0)
    for key, value in metadata["evaluation"].items():
        if key in metrics and np.isfinite(metrics[key]):
            assert metrics[key] == pytest.approx(value, rel=1e-6, abs=1e-9)
    for low, high in saved["evaluation_band"].values():
        assert low is None or low <= high


def test_existing_output_is_never_overwritten(tmp_path):
    out = tmp_path / "model"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="model"):
        train("ppo", ENV, out, progress=False, hyperparams=tiny_hyperparams(tmp_path, "ppo"))
    assert (out / "keep.txt").read_text() == "mine"


def test_interrupted_run_leaves_no_finished_model(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(PPO, "learn", interrupted)
    out = tmp_path / "model"
    with pytest.raises(KeyboardInterrupt):
        train("ppo", ENV, out, progress=False, hyperparams=tiny_hyperparams(tmp_path, "ppo"))
    assert not out.exists()
    assert not any((path / "model.zip").exists() for path in tmp_path.iterdir() if path.is_dir())


def test_missing_and_corrupt_model_files_are_named(tmp_path):
    out = tmp_path / "model"
    train("sac", ENV, out, progress=False, hyperparams=tiny_hyperparams(tmp_path, "sac"))
    (out / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="model.zip"):
        AgentPolicy.load(out)
    (out / "vecnormalize.pkl").unlink()
    with pytest.raises(FileNotFoundError, match="vecnormalize.pkl"):
        AgentPolicy.load(out)


def test_tensorboard_logging_when_asked(tmp_path):
    train("ppo", ENV, tmp_path / "model", progress=False, hyperparams=tiny_hyperparams(tmp_path, "ppo"), tensorboard=tmp_path / "tb")
    assert any((tmp_path / "tb").iterdir())
