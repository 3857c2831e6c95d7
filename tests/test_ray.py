"""Grids on Ray: a real local instance (loopback only), the same results as in-process."""

import importlib.util
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from agents.benchmark.comparison import compare
from agents.executors import ray_session, run_jobs

pytestmark = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is an extra: pip install -e '.[ray]'")


@pytest.fixture(scope="module")
def local_ray():
    with ray_session() as ray:
        yield ray


def test_local_instance_listens_on_loopback_only(local_ray):
    assert local_ray.get_runtime_context().gcs_address.startswith("127.0.0.1:")
    assert all(node["NodeManagerAddress"] == "127.0.0.1" for node in local_ray.nodes())


def test_jobs_on_ray_equal_jobs_in_process(local_ray):
    # A job function must be importable by the workers: a module-level function of an installed module.
    jobs = [f"  line {k}\n    indented {k}" for k in range(7)]
    assert run_jobs(textwrap.dedent, jobs, ray=True, progress=False) == run_jobs(textwrap.dedent, jobs, progress=False)


def test_compare_on_ray_writes_what_compare_in_process_writes(local_ray, tmp_path):
    arguments = (["backlash_envs/RobotArm-v0"], ["pid", "scheme1_aw", "oracle"], 3)
    compare(*arguments, tmp_path / "local", progress=False)
    compare(*arguments, tmp_path / "ray", progress=False, ray=True)
    for name in ("results.csv", "episodes.csv"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()


def test_a_second_process_joins_the_instance_with_address(local_ray, tmp_path):
    address = local_ray.get_runtime_context().gcs_address
    command = [
        str(Path(sys.executable).parent / "backlash"),
        "compare",
        "--envs",
        "backlash_envs/RobotArm-v0",
        "--policies",
        "pid",
        "--scenarios",
        "2",
        "--out",
        str(tmp_path / "joined"),
        "--address",
        address,
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert (tmp_path / "joined" / "results.csv").is_file()
