"""The installed ``backlash`` console script, run as a new user runs it: one subprocess per command."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

BACKLASH = Path(sys.executable).parent / "backlash"
ARM = "backlash_envs/RobotArm-v1"


def backlash(*argv, cwd=None):
    assert BACKLASH.is_file(), f"the console script is not installed beside {sys.executable}: pip install -e ."
    return subprocess.run([str(BACKLASH), *map(str, argv)], capture_output=True, text=True, timeout=600, cwd=cwd)


def test_list():
    result = backlash("list")
    assert result.returncode == 0, result.stderr
    for name in ("backlash_envs/Example1-v1", ARM, "scheme1", "pid", "sac"):
        assert name in result.stdout


@pytest.mark.slow
def test_train_with_progress_bar_then_evaluate(tmp_path):
    # The shipped hyperparameters with the least budget they take (one rollout, 8 envs x 1024 steps:
    # a smaller one is refused), progress bar on (the default).
    model = tmp_path / "model"
    refused = backlash("train", "--algo", "ppo", "--env", ARM, "--timesteps", "64", "--out", model)
    assert refused.returncode == 2 and "below one rollout (n_steps x n_envs = 8192)" in refused.stderr and not model.exists()
    result = backlash("train", "--algo", "ppo", "--env", ARM, "--timesteps", "8192", "--out", model)
    assert result.returncode == 0, result.stderr[-2000:]
    assert {"model.zip", "normalization.json", "metadata.json", "probe.json"} <= {path.name for path in model.iterdir()}
    assert "ppo backlash_envs/RobotArm-v1" in result.stderr  # the bar's label
    assert json.loads((model / "metadata.json").read_text())["timesteps"] == 8192
    result = backlash("evaluate", "--policies", "pid", model, "--envs", ARM, "--scenarios", "1")
    assert result.returncode == 0, result.stderr[-2000:]
    assert (
        "| RobotArm-v1 | pid | the observation | 1 | 1 |" in result.stdout and f"| RobotArm-v1 | {model} | the observation | 1 | 1 |" in result.stdout
    )


def test_compare_one_scenario(tmp_path):
    out = tmp_path / "results"
    result = backlash("compare", "--envs", ARM, "--policies", "pid", "zero", "--scenarios", "0", "--out", out)
    assert result.returncode == 0, result.stderr[-2000:]
    assert {"results.csv", "episodes.csv", "results.md", "paper_scenario_RobotArm-v1.png"} <= {path.name for path in out.iterdir()}
    with open(out / "results.csv") as handle:
        assert [row["policy"] for row in csv.DictReader(handle)] == ["pid", "zero"]


def test_reproduce_short(tmp_path):
    result = backlash("reproduce", "--out", tmp_path / "r", "--dt", "0.01", "--duration", "11")
    assert result.returncode == 0, result.stderr[-2000:]
    assert (tmp_path / "r" / "fig3_example1_scheme1.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (("train", "--algo", "dqn", "--env", ARM), "algo"),
        (("compare", "--scenarios", "-1", "--policies", "zero"), "scenarios"),
        (("train", "--algo", "ppo", "--env", ARM, "--seed", "-3"), "seed"),
        (("evaluate", "--envs", "CartPole-v1"), "env id"),
        (("train", "--algo", "ppo", "--env", ARM, "--timesteps", "many"), "--timesteps"),
    ],
)
def test_bad_argument_exits_non_zero_naming_it(tmp_path, argv, named):
    result = backlash(*argv, cwd=tmp_path)
    assert result.returncode != 0 and named in result.stderr
    assert not any(tmp_path.iterdir())
