"""Grids on Ray: a real local instance (loopback only), the same results as in-process."""

import importlib.util
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from agents.evaluation.comparison import compare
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


@pytest.mark.slow
def test_compare_on_ray_writes_what_compare_in_process_writes(local_ray, tmp_path):
    arguments = (["backlash_envs/RobotArm-v1"], ["pid", "scheme1_aw", "oracle"], 3)
    compare(*arguments, tmp_path / "local", progress=False)
    compare(*arguments, tmp_path / "ray", progress=False, ray=True)
    for name in ("results.csv", "episodes.csv"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()


KILLER = """
import os, signal, pathlib
from baselines import make_policy as make_baseline

MARK = pathlib.Path({mark!r})


def make_policy(env):
    if not MARK.exists():  # the first worker to build it dies at once, as with kill -9
        MARK.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return make_baseline("pid", env)
"""


@pytest.mark.slow
def test_a_worker_killed_during_compare_is_retried_and_the_results_equal_in_process(local_ray, tmp_path):
    mark = tmp_path / "killed"
    factory = tmp_path / "killer.py"
    factory.write_text(KILLER.format(mark=str(mark)))
    arguments = (["backlash_envs/RobotArm-v1"], [f"{factory}:make_policy", "scheme1_aw"], 3)
    compare(*arguments, tmp_path / "ray", progress=False, ray=True)
    assert mark.is_file() and int(mark.read_text()) != os.getpid()  # a worker, not this process, was killed
    compare(*arguments, tmp_path / "local", progress=False)
    for name in ("results.csv", "episodes.csv"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()


def test_a_second_process_joins_the_instance_with_address(local_ray, tmp_path):
    result = backlash_compare(local_ray.get_runtime_context().gcs_address, tmp_path / "joined", None)
    assert result.returncode == 0, result.stderr[-2000:]
    assert (tmp_path / "joined" / "results.csv").is_file()


def ray_processes():
    """pid -> parent pid of every process running Ray's code."""
    found = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                command = (entry / "cmdline").read_bytes()
                parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            if b"site-packages/ray" in command or b"ray::" in command:
                found[int(entry.name)] = parent
    return found


@pytest.fixture
def token_head(tmp_path_factory):
    """A real Ray head started as ray start --head does for a user, on loopback, with a token; its
    processes (and only they) are ended by id afterwards."""
    import os
    import secrets
    import shutil
    import signal
    import socket
    import tempfile

    folder = tmp_path_factory.mktemp("head")
    token = folder / "token"
    token.write_text(secrets.token_hex(32))
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    env = dict(os.environ, RAY_AUTH_TOKEN_PATH=str(token), RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0")
    before = set(ray_processes())
    ray = str(Path(sys.executable).parent / "ray")
    temp_dir = tempfile.mkdtemp(prefix="rayhead", dir="/tmp")  # short: Ray's socket paths must fit 107 bytes
    started = subprocess.run(
        [
            ray,
            "start",
            "--head",
            "--port",
            str(port),
            "--node-ip-address",
            "127.0.0.1",
            "--num-cpus",
            "1",
            "--include-dashboard",
            "false",
            "--disable-usage-stats",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=180,
    )
    assert started.returncode == 0, started.stderr[-2000:]
    mine = set(ray_processes()) - before
    try:
        yield f"127.0.0.1:{port}", env
    finally:
        everything = ray_processes()
        family = set(mine)
        while True:
            more = {pid for pid, parent in everything.items() if parent in family} - family
            if not more:
                break
            family |= more
        for pid in family:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        shutil.rmtree(temp_dir, ignore_errors=True)


def backlash_compare(address, out, env):
    command = [
        str(Path(sys.executable).parent / "backlash"),
        "compare",
        "--envs",
        "backlash_envs/RobotArm-v1",
        "--policies",
        "pid",
        "--scenarios",
        "2",
    ]
    return subprocess.run([*command, "--out", str(out), "--address", address], capture_output=True, text=True, timeout=300, env=env)


@pytest.mark.slow
def test_a_head_started_with_a_token_serves_clients_with_that_token_only(token_head, tmp_path):
    import os

    address, env = token_head
    result = backlash_compare(address, tmp_path / "joined", env)
    assert result.returncode == 0, result.stderr[-2000:]
    assert (tmp_path / "joined" / "results.csv").is_file()
    stranger = {key: value for key, value in env.items() if key != "RAY_AUTH_TOKEN_PATH"} | {"HOME": str(tmp_path / "home")}
    os.makedirs(stranger["HOME"])
    refused = backlash_compare(address, tmp_path / "refused", stranger)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert f"backlash compare: error: cannot join the Ray cluster at {address}: " in refused.stderr  # Ray 2.61: AuthenticationError
    assert not (tmp_path / "refused").exists()


def test_nothing_listening_at_the_address_is_one_line_and_no_folder(tmp_path):
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]  # closed again: nothing listens there
    result = backlash_compare(f"127.0.0.1:{port}", tmp_path / "out", None)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"backlash compare: error: no Ray cluster answers at 127.0.0.1:{port} (Connection refused); start one with ray start --head (docs/cli) or run without --address"
    ]
    assert not (tmp_path / "out").exists()
