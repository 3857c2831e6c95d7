"""RL Zoo trains on the package's hyperparameter files (needs the ``[zoo]`` extra)."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rl_zoo3", reason="RL Zoo is an extra: pip install -e '.[zoo]'")

ROOT = Path(__file__).resolve().parent.parent


def test_rl_zoo_trains_from_the_shipped_hyperparameters(tmp_path):
    command = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "sac",
        "--env",
        "backlash_envs/RobotArm-v1",
        "--gym-packages",
        "backlash_envs",
        "-c",
        str(ROOT / "agents" / "hyperparams" / "sac.yml"),
        "-n",
        "300",
        "-f",
        str(tmp_path),
        "--seed",
        "1",
        "--eval-freq",
        "-1",
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert list(tmp_path.glob("sac/backlash_envs-RobotArm-v1_1/backlash_envs-RobotArm-v1.zip"))
