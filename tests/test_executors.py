"""Jobs in worker processes: the in-process results in the jobs' order, errors as in-process, a
dead worker as a clear error (never a hang), bad worker counts refused by name."""

import os
import signal
import textwrap

import pytest

from agents.evaluation.comparison import compare
from agents.executors import WorkerDied, available_cores, check_workers, run_jobs

ARM = "backlash_envs/RobotArm-v1"


def slow_square(job):
    # Later jobs finish first, so a result put back by completion order would be out of place.
    import time

    time.sleep(0.05 * (4 - job % 4))
    return job * job


def test_jobs_in_processes_equal_jobs_in_process_in_their_order():
    jobs = [f"  line {k}\n    indented {k}" for k in range(5)]
    assert run_jobs(textwrap.dedent, jobs, workers=2, progress=False) == run_jobs(textwrap.dedent, jobs, progress=False)
    assert run_jobs(slow_square, list(range(8)), workers=3, progress=False) == [k * k for k in range(8)]


def test_a_lambda_and_its_closure_travel_to_the_workers():
    offset = 10
    assert run_jobs(lambda job: job + offset, [1, 2, 3], workers=2, progress=False) == [11, 12, 13]


def fail_on_three(job):
    if job == 3:
        raise ValueError(f"job {job} is bad")
    return job


def test_a_job_that_raises_raises_its_error_in_the_caller():
    with pytest.raises(ValueError, match="job 3 is bad"):
        run_jobs(fail_on_three, [1, 2, 3, 4], workers=2, progress=False)


def die_on_two(job):
    if job == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return job


def test_a_killed_worker_ends_the_run_with_an_error_not_a_hang():
    with pytest.raises(WorkerDied, match="worker process died"):
        run_jobs(die_on_two, [1, 2, 3], workers=2, progress=False)


@pytest.mark.parametrize("workers", [0, -1, True, 1.5, "2"])
def test_bad_worker_counts_are_refused_by_name(workers):
    with pytest.raises(ValueError, match=r"workers must be an integer >= 1"):
        run_jobs(textwrap.dedent, ["a"], workers=workers, progress=False)
    assert check_workers(1) == 1 and available_cores() >= 1


@pytest.mark.slow
def test_compare_in_two_processes_writes_what_compare_in_process_writes(tmp_path):
    arguments = ([ARM], ["pid", "scheme1_aw", "oracle"], 3)
    compare(*arguments, tmp_path / "one", progress=False)
    compare(*arguments, tmp_path / "two", progress=False, workers=2)
    for name in ("results.csv", "episodes.csv", "results.md"):
        assert (tmp_path / "two" / name).read_bytes() == (tmp_path / "one" / name).read_bytes()


def test_compare_refuses_bad_workers_before_making_its_folder(tmp_path):
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        compare([ARM], ["pid"], 1, tmp_path / "out", progress=False, workers=0)
    assert not (tmp_path / "out").exists()


def _thread_settings(_):
    return {name: os.environ.get(name) for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}


def test_workers_run_their_numeric_libraries_on_one_thread_unless_the_user_said_otherwise(monkeypatch):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    seen = run_jobs(_thread_settings, [0, 1], progress=False, workers=2)
    assert seen == [{"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "3", "MKL_NUM_THREADS": "1"}] * 2
    # The caller's own environment is as it was, and a run in this process changes nothing.
    assert "OPENBLAS_NUM_THREADS" not in os.environ and os.environ["OMP_NUM_THREADS"] == "3"
    assert run_jobs(_thread_settings, [0], progress=False, workers=1)[0]["OPENBLAS_NUM_THREADS"] is None
