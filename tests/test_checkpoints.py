"""A training run checkpoints at each validation point and resumes after a SIGKILL."""

import csv
import json
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from agents.common.checkpoints import CHECKPOINT_DIR, STATE_FILE
from agents.common.fingerprint import probe_error, read_probe
from agents.common.loading import load_agent

ENV = "backlash_envs/Example1Randomized-v1"
BACKLASH = [sys.executable, "-m", "agents.cli"]


def tiny_sac(tmp_path, steps=1500, interval=300, backend=None):
    path = tmp_path / "sac.yml"
    settings = {"policy": "MlpPolicy", "n_timesteps": steps, "learning_starts": 100, "buffer_size": 5000, "batch_size": 32}
    settings |= {} if backend is None else {"backend": backend}
    settings |= {"normalize": "{'norm_obs': True, 'norm_reward': False}"}
    settings |= {"validation_scenarios": 2, "validation_interval": interval, "policy_kwargs": "dict(net_arch=[16, 16])"}
    path.write_text(yaml.safe_dump({ENV: settings}))
    return path


def curve(folder):
    with open(folder / "learning_curve.csv") as handle:
        return [int(row["timesteps"]) for row in csv.DictReader(handle)]


def wait_for_checkpoint(process, state, past):
    # Until the run has written a checkpoint past step ``past`` (it is still running then).
    deadline = time.time() + 300
    while time.time() < deadline and process.poll() is None:
        if state.is_file() and json.loads(state.read_text())["num_timesteps"] > past:
            return
        time.sleep(0.1)
    raise AssertionError(process.communicate()[1][-2000:])


@pytest.mark.slow
def test_a_killed_or_interrupted_run_resumes_from_its_last_checkpoint(tmp_path):
    import signal

    out, partial = tmp_path / "run", tmp_path / ".run.partial"
    command = BACKLASH + ["train", "--algo", "sac", "--env", ENV, "--out", str(out), "--hyperparams", str(tiny_sac(tmp_path))]
    state = partial / CHECKPOINT_DIR / STATE_FILE
    # Killed (no cleanup at all) once a checkpoint past the first validation point exists.
    first = subprocess.Popen(command + ["--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_checkpoint(first, state, 300)
    first.kill()
    first.wait()
    assert not out.exists()
    killed_at = json.loads(state.read_text())["num_timesteps"]
    assert 600 <= killed_at < 1500
    # Resumed, then interrupted after its next checkpoint: its line names the checkpoint it kept.
    second = subprocess.Popen(command + ["--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_checkpoint(second, state, killed_at)
    second.send_signal(signal.SIGINT)
    _, stderr = second.communicate(timeout=120)
    checkpointed = json.loads(state.read_text())["num_timesteps"]
    assert second.returncode == 130 and killed_at < checkpointed < 1500, stderr[-2000:]
    assert f"from its checkpoint at step {killed_at} of 1500" in stderr
    assert stderr.strip().splitlines()[-1] == (
        f"backlash train: interrupted (SIGINT); nothing unfinished was kept but the last checkpoint "
        f"({partial} at step {checkpointed} of 1500); the same command resumes from it"
    )
    third = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert third.returncode == 0, third.stderr[-2000:]
    assert f"from its checkpoint at step {checkpointed} of 1500" in third.stderr
    # Its bar counts the whole budget, from the checkpoint's step on (tqdm's first frame).
    assert f"| {checkpointed}/1500 [" in third.stderr and "| 0/" not in third.stderr, third.stderr[:2000]
    metadata = json.loads((out / "metadata.json").read_text())
    assert metadata["resumed_from_step"] == checkpointed and metadata["timesteps"] == 1500
    # The curve goes on from each checkpoint: its points before it are the earlier runs', none repeated.
    points = curve(out)
    assert points == sorted(set(points)) and points[0] == 300 and points[-1] == 1500 and {killed_at, checkpointed} <= set(points)
    # No checkpoint is left in the finished model, and the model passes its own checks.
    assert not (out / CHECKPOINT_DIR).exists() and sorted(metadata["files"]) == sorted(p.name for p in out.iterdir() if p.name != "metadata.json")
    assert probe_error(load_agent(out), read_probe(out)) <= 1e-6 and not partial.exists()


@pytest.mark.slow
def test_a_checkpoint_of_another_run_is_not_resumed(tmp_path):
    # On SB3's backend, which starts faster: which checkpoint a run takes does not depend on it.
    out = tmp_path / "run"
    base = BACKLASH + ["train", "--algo", "sac", "--env", ENV, "--out", str(out), "--no-progress"]
    partial = tmp_path / ".run.partial"
    first = subprocess.Popen(
        base + ["--hyperparams", str(tiny_sac(tmp_path, backend="sb3"))], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    state = partial / CHECKPOINT_DIR / STATE_FILE
    wait_for_checkpoint(first, state, 0)
    first.kill()
    first.wait()
    # Another budget is another run: it starts from step 0.
    second = subprocess.run(base + ["--hyperparams", str(tiny_sac(tmp_path, steps=600, backend="sb3"))], capture_output=True, text=True, timeout=600)
    assert second.returncode == 0, second.stderr[-2000:]
    assert "from its checkpoint" not in second.stderr and "resumed_from_step" not in json.loads((out / "metadata.json").read_text())


def test_restored_state_equals_the_saved_one(tmp_path):
    from agents.common.checkpoints import read_checkpoint, restore_checkpoint, save_checkpoint
    from agents.common.config import load_config
    from agents.training.train import make_training_env, model_class_of
    from agents.training.validation_callback import ValidationCallback

    # SB3's torch state (SAC's default backend is SBX: its state is tests/test_jax_backend.py's).
    config = load_config("sac", ENV, tiny_sac(tmp_path, backend="sb3"))
    venv = make_training_env(config, 0)
    cls, kwargs = model_class_of("sac", config)
    model = cls(config.policy, venv, seed=0, device="cpu", **kwargs)
    model.learn(300)
    validation = ValidationCallback(ENV, None, 500, tmp_path / "best")
    validation.curve, validation.best, validation._next = [{"timesteps": 250, "rmse_ss_iqm": 0.5}], {"timesteps": 250}, 750
    run = {"algo": "sac", "seed": 0}
    save_checkpoint(tmp_path, model, venv, validation, run, 12.5)
    assert read_checkpoint(tmp_path, {"algo": "sac", "seed": 1}) is None
    state = read_checkpoint(tmp_path, run)
    fresh_venv = make_training_env(config, 0)
    fresh = cls(config.policy, fresh_venv, seed=7, device="cpu", **kwargs)
    other = ValidationCallback(ENV, None, 500, tmp_path / "best")
    restore_checkpoint(state, fresh, fresh_venv, other, 0)
    for name, tensor in model.policy.state_dict().items():
        assert np.array_equal(tensor.numpy(), fresh.policy.state_dict()[name].numpy()), name
    assert float(fresh.log_ent_coef.detach()) == float(model.log_ent_coef.detach()) and fresh.num_timesteps == model.num_timesteps == 300
    size = model.replay_buffer.pos
    assert size == 300 and fresh.replay_buffer.pos == size
    assert np.array_equal(model.replay_buffer.observations[:size], fresh.replay_buffer.observations[:size])
    assert np.array_equal(venv.obs_rms.mean, fresh_venv.obs_rms.mean) and venv.obs_rms.count == fresh_venv.obs_rms.count
    assert (other.curve, other.best, other._next) == (validation.curve, validation.best, 750)
    actor_state = model.actor.optimizer.state_dict()["state"]
    restored = fresh.actor.optimizer.state_dict()["state"]
    assert actor_state.keys() == restored.keys() and all(np.array_equal(actor_state[k]["exp_avg"], restored[k]["exp_avg"]) for k in actor_state)


@pytest.fixture(autouse=True)
def _in_the_repository(monkeypatch):
    from pathlib import Path

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
