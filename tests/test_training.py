import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import backlash_envs  # noqa: F401
from agents.common.agent_policy import AgentPolicy
from agents.common.fingerprint import probe_error, read_probe
from agents.training.train import train
from backlash_envs.rollout import run_episode

ENV = "backlash_envs/RobotArm-v1"
COMMON = {
    "policy": "MlpPolicy",
    "normalize": "{'norm_obs': True, 'norm_reward': False}",
    "policy_kwargs": "dict(net_arch=[16])",
    "validation_interval": 100,
    "validation_scenarios": 3,
}
TINY = {
    "ppo": {**COMMON, "n_envs": 2, "n_timesteps": 256, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "sac": {**COMMON, "n_timesteps": 200, "learning_starts": 50, "buffer_size": 1000, "batch_size": 32},
    "td3": {**COMMON, "n_timesteps": 200, "learning_starts": 50, "buffer_size": 1000, "batch_size": 32, "noise_type": "normal", "noise_std": 0.1},
}
METADATA_KEYS = {
    "algo",
    "env_id",
    "command",
    "seed",
    "timesteps",
    "wall_time_s",
    "versions",
    "commit",
    "evaluation",
    "evaluation_band",
    "v_max",
    "env_kwargs",
    "selected",
}


def tiny_hyperparams(tmp_path, algo):
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({ENV: TINY[algo]}))
    return path


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
@pytest.mark.slow
def test_train_save_load_evaluate(tmp_path, monkeypatch, algo):
    import tempfile

    out, temporary = tmp_path / "model", tmp_path / "tmp"
    temporary.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temporary))
    metadata = train(algo, ENV, out, seed=1, progress=False, hyperparams=tiny_hyperparams(tmp_path, algo), command="test")
    assert not list(temporary.glob("SB3-*"))  # SB3's logger made an empty folder there per run
    assert sorted(path.name for path in out.iterdir()) == ["learning_curve.csv", "metadata.json", "model.zip", "normalization.json", "probe.json"]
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
    (out / "normalization.json").unlink()
    with pytest.raises(FileNotFoundError, match="normalization.json"):
        AgentPolicy.load(out)


@pytest.mark.slow
def test_tensorboard_logging_when_asked(tmp_path):
    train("ppo", ENV, tmp_path / "model", progress=False, hyperparams=tiny_hyperparams(tmp_path, "ppo"), tensorboard=tmp_path / "tb")
    assert any((tmp_path / "tb").iterdir())


def test_training_on_the_distribution_keeps_its_curve_and_ships_the_best_point(tmp_path):
    from agents.training.model_selection import read_curve

    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": {**TINY["sac"], "n_envs": 2, "n_timesteps": 400}}))
    metadata = train("sac", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", seed=2, progress=False, hyperparams=path)
    curve = read_curve(tmp_path / "m")
    assert [point["timesteps"] for point in curve] == [100, 200, 300, 400]
    best = min(curve, key=lambda point: (point["diverged_rate"], point["rmse_ss_iqm"]))
    assert metadata["selected"]["timesteps"] == best["timesteps"] and metadata["selected"]["split"] == "validation"
    # The paper-scenario evaluation runs on the task's base id.
    assert metadata["evaluation"]["env_id"] == ENV


@pytest.mark.slow
def test_grid_trains_each_seed_once_and_resumes(tmp_path):
    from agents.training.grid import TrainJob, train_grid

    jobs = [TrainJob("ppo", ENV, seed, str(tmp_path / f"seed{seed}"), hyperparams=str(tiny_hyperparams(tmp_path, "ppo"))) for seed in (0, 1)]
    first = train_grid(jobs, progress=False)
    assert [result["skipped"] for result in first] == [False, False]
    (tmp_path / "seed1" / "model.zip").unlink()  # as if seed 1 had been interrupted before finishing
    import shutil

    shutil.rmtree(tmp_path / "seed1")
    again = train_grid(jobs, progress=False)
    assert [result["skipped"] for result in again] == [True, False]
    assert json.loads((tmp_path / "seed0" / "metadata.json").read_text())["seed"] == 0


def test_training_seeds_stay_below_the_held_out_range(tmp_path):
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 2\*\*31\)"):
        train("ppo", ENV, tmp_path / "m", seed=2**32, progress=False, hyperparams=tiny_hyperparams(tmp_path, "ppo"))
