"""The examples a user starts from, run as the user runs them: each in a subprocess."""

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.rollout import run_batch

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
BACKLASH = Path(sys.executable).parent / "backlash"
ARM = "backlash_envs/RobotArm-v1"


def run(*argv, cwd=ROOT, env=None):
    result = subprocess.run([str(arg) for arg in argv], capture_output=True, text=True, timeout=600, cwd=cwd, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout


def test_the_controller_of_ones_own_fits_in_sixty_lines_and_gets_its_card():
    assert len((EXAMPLES / "sliding_mode.py").read_text().splitlines()) <= 60
    out = run(BACKLASH, "score", "examples/sliding_mode.py:make_policy", "--envs", ARM, "--scenarios", "3", "--no-progress")
    assert "| **examples/sliding_mode.py:make_policy** (yours) |" in out
    mine = next(line for line in out.splitlines() if "(yours)" in line)
    assert "| 0.00 [" in mine  # no episode of the paper's scenario or the 3 test scenarios diverged
    # The shipped rows, an agent marked with the version it trained on until its v1 retraining.
    for shipped in ("| scheme1_aw |", "| sac", "| zero |"):
        assert shipped in out


def test_the_controller_scores_by_its_module_path_too():
    env = dict(os.environ, PYTHONPATH=str(EXAMPLES))
    out = run(BACKLASH, "score", "sliding_mode:make_policy", "--envs", ARM, "--scenarios", "1", "--no-progress", env=env)
    assert "| **sliding_mode:make_policy** (yours) |" in out


def test_a_plant_and_a_reference_of_ones_own():
    out = run(sys.executable, EXAMPLES / "custom_plant.py")
    lines = dict(line.split(maxsplit=1) for line in out.splitlines())
    assert set(lines) == {"scheme1_aw", "pid", "uncompensated"}
    assert "diverged=False" in lines["scheme1_aw"]
    rmse = float(lines["scheme1_aw"].split()[0].split("=")[1])
    assert rmse < 0.02  # the adaptive scheme tracks the move on a plant it was never tuned for


@pytest.mark.slow
def test_training_sac_with_sb3_directly_then_scoring_it(tmp_path):
    out = run(sys.executable, EXAMPLES / "train_sac.py", "--timesteps", "300", "--scenarios", "1", cwd=tmp_path)
    assert (tmp_path / "runs" / "examples" / "sac_example1.zip").is_file()
    assert out.count("| **train_sac.py:make_policy** (yours) |") == 2  # one card section per task


def test_compare_puts_a_builtin_and_ones_own_controller_in_one_table(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(EXAMPLES))
    out = run(
        BACKLASH,
        "compare",
        "--policies",
        "scheme1_aw",
        "sliding_mode:make_policy",
        "--envs",
        ARM,
        "--scenarios",
        "1",
        "--out",
        tmp_path / "c",
        env=env,
    )
    assert (
        "| RobotArm-v1 | scheme1_aw | the observation, the nominal slopes | 1 | 1 |" in out
        and "| RobotArm-v1 | sliding_mode:make_policy | the observation | 1 | 1 |" in out
    )


def test_training_ppo_without_sb3_on_the_native_batched_env_then_scoring_it(tmp_path):
    # The CleanRL-style loop: two rollouts of 16 envs x 64 steps, saved as a state dict, scored.
    import importlib.util

    spec = importlib.util.spec_from_file_location("cleanrl_ppo", EXAMPLES / "cleanrl_ppo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    stats = module.train(2048, num_envs=16, steps=64, out=tmp_path / "ppo.pt")
    assert 0.0 <= stats["mean_reward_per_step"] <= 1.0 and (tmp_path / "ppo.pt").is_file()
    module.MODEL = tmp_path / "ppo.pt"
    envs = gym.make_vec("backlash_envs/Example1-v1", num_envs=2, vectorization_mode="vector_entry_point", duration=1.0)
    policy = module.make_policy(envs)
    obs, _ = envs.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (2, 1) and np.all(np.abs(action) <= 50.0)
    trajectory, _ = run_batch(envs, policy, [0, 1])
    assert trajectory["v"].shape[1] == 2
