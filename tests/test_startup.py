"""A command imports what it runs: ``--help``, ``list``, an argument error and a controller's
``score`` import neither torch nor Stable-Baselines3 (each run in a fresh interpreter)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("torch", "stable_baselines3", "sb3_contrib", "ray")

PROBE = """
import json, sys
from agents.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as stop:
    code = stop.code
print(json.dumps({{"code": code, "loaded": [name for name in {!r} if name in sys.modules]}}), file=sys.stderr)
""".format(HEAVY + ("numpy", "gymnasium"))


def run(*argv):
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, cwd=ROOT, timeout=300)
    return json.loads(done.stderr.strip().splitlines()[-1]), done


@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        ["compare", "--help"],
        ["train", "--help"],
        ["list"],
        ["train", "--algo", "nope", "--env", "Example1Randomized-v1"],
        ["train", "--algo", "sac", "--env", "Example1Randomized-v1", "--seed", "-1"],
        ["compare", "--envs", "Nope-v1"],
        ["score", "examples/sliding_mode.py"],
        ["score", "examples/sliding_mode.py:make_policy", "--envs", "Example1-v1", "--scenarios", "1", "--workers", "1", "--no-progress"],
    ],
)
def test_a_command_that_runs_no_network_imports_no_torch(argv):
    report, done = run(*argv)
    assert not set(report["loaded"]) & set(HEAVY), (argv, report, done.stderr[-500:])
    assert report["code"] in (0, 2), (argv, done.stderr[-500:])


def test_help_imports_not_even_numpy():
    report, _ = run("--help")
    assert report == {"code": 0, "loaded": []}
