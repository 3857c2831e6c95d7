"""Running independent jobs: in-process one after another, in worker processes of this machine, or
as Ray tasks.

A job is a plain function of its inputs that writes its own result folder atomically; a grid is a
list of such jobs. The executor is a choice, not a second code path: the same function runs in
each. ``workers=N`` runs the jobs in ``N`` fresh worker processes (spawned, so nothing of the
caller's threads or torch state is inherited; the function and each job travel by cloudpickle, so
a lambda or a script's function works too, and a script that asks for workers guards its entry point
with ``if __name__ == "__main__":``, as for any spawned process); a worker that dies ends the run
with an error saying so, and an interrupt ends the workers with it. ``ray=True`` starts a local Ray instance with one worker per core, bound to loopback only
(Ray's single-machine mode); ``address="HOST:PORT"`` joins an existing cluster (``ray start --head``).
A task whose worker dies (killed, out of memory) is run again, up to :data:`RETRIES` times: a job
writes its result atomically and a training job resumes from its checkpoint, so a retry finishes
what the dead worker started and the results equal those of an uninterrupted run.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from typing import Any

import cloudpickle
from tqdm import tqdm

#: How often Ray runs a task again after its worker died.
RETRIES = 3


class WorkerDied(RuntimeError):
    """A worker process of :func:`run_jobs` ended without its job's result (killed, out of memory)."""


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform has one)."""
    affinity = getattr(os, "sched_getaffinity", None)
    return len(affinity(0)) if affinity is not None else os.cpu_count() or 1


def check_workers(workers: int) -> int:
    """``workers`` if it is an integer >= 1.

    :param workers: worker processes.
    :raises ValueError: naming the parameter and the accepted range otherwise.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1 (this machine has {available_cores()} cores), got {workers!r}")
    return workers


def run_jobs(
    function: Callable[[Any], Any],
    jobs: Sequence[Any],
    ray: bool = False,
    address: str | None = None,
    progress: bool = True,
    description: str = "jobs",
    workers: int = 1,
) -> list[Any]:
    """``[function(job) for job in jobs]``, in-process, in worker processes or as Ray tasks, in the jobs' order.

    :param function: the job function (importable at module level, for Ray).
    :param jobs: its inputs.
    :param ray: run on a new local Ray instance (one worker per core).
    :param address: run on the Ray cluster at ``HOST:PORT`` (implies Ray).
    :param progress: show a progress bar.
    :param description: the bar's label.
    :param workers: without Ray, run the jobs in this many worker processes (1: in this process).
    :raises ValueError: if Ray is asked for but not installed, or on ``workers < 1``.
    :raises WorkerDied: if a worker process died.
    """
    check_workers(workers)
    if not ray and address is None:
        if workers > 1 and len(jobs) > 1:
            return _run_in_processes(function, jobs, min(workers, len(jobs)), progress, description)
        # The bar as a context, so that an interrupt closes it before the command's last line.
        with tqdm(total=len(jobs), desc=description, disable=not progress) as bar:
            return [_step(bar, function(job)) for job in jobs]
    with ray_session(address) as ray_module:
        task = ray_module.remote(num_cpus=1, max_retries=RETRIES)(function)
        pending = [task.remote(job) for job in jobs]
        index = {ref: i for i, ref in enumerate(pending)}
        results: dict[int, Any] = {}
        remaining = list(pending)
        with tqdm(total=len(pending), desc=f"{description} (ray)", disable=not progress) as bar:
            while remaining:
                done, remaining = ray_module.wait(remaining, num_returns=1)
                for ref in done:
                    results[index[ref]] = ray_module.get(ref)
                    bar.update()
        return [results[i] for i in range(len(pending))]


def _step(bar: Any, result: Any) -> Any:
    bar.update()
    return result


#: The thread pools of the numeric libraries a worker process uses: one thread each, since the
#: workers already fill the cores (two workers of two BLAS threads on two cores took twice as long
#: for the small matrices of a policy's step). A value the user set is kept.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def worker_threads() -> dict[str, str]:
    """The thread variables a worker process is given: one thread for each of :data:`THREAD_VARIABLES`
    that the environment does not set."""
    return {name: "1" for name in THREAD_VARIABLES if name not in os.environ}


@contextmanager
def _one_thread_each() -> Iterator[None]:
    # Spawned workers take the environment as it is when each starts (at the pool's first submits).
    added = worker_threads()
    os.environ.update(added)
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


def _run_in_processes(function: Callable[[Any], Any], jobs: Sequence[Any], workers: int, progress: bool, description: str) -> list[Any]:
    with _one_thread_each():
        return _run_in_pool(function, jobs, workers, progress, description)


def _run_in_pool(function: Callable[[Any], Any], jobs: Sequence[Any], workers: int, progress: bool, description: str) -> list[Any]:
    payloads = [cloudpickle.dumps((function, job)) for job in jobs]
    results: dict[int, Any] = {}
    executor = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_sigint)
    try:
        with tqdm(total=len(jobs), desc=f"{description} ({workers} processes)", disable=not progress) as bar:
            futures: dict[Future[Any], int] = {executor.submit(_run_payload, payload): i for i, payload in enumerate(payloads)}
            remaining = set(futures)
            while remaining:
                done, remaining = wait(remaining, return_when=FIRST_COMPLETED)
                for future in done:
                    results[futures[future]] = _result(future)
                    bar.update()
    except BaseException:
        _end_workers(executor)
        raise
    executor.shutdown()
    return [results[i] for i in range(len(jobs))]


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group: the caller alone handles it (and ends the workers).
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_payload(payload: bytes) -> Any:
    # Bytes the calling process made a moment ago (_run_in_processes) and sent down the pool's own
    # pipe, which pickles every argument anyway: never a file, nothing a user was handed.
    function, job = cloudpickle.loads(payload)
    return function(job)


def _result(future: Future[Any]) -> Any:
    try:
        return future.result()
    except BrokenProcessPool:
        raise WorkerDied(
            "a worker process died (killed, or out of memory) while the jobs ran; run again, with fewer workers, or on Ray (which retries)"
        ) from None


def _end_workers(executor: ProcessPoolExecutor) -> None:
    # No waiting for running jobs: the workers are ended (ProcessPoolExecutor has no public way before Python 3.14).
    processes = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()


@contextmanager
def ray_session(address: str | None = None) -> Iterator[Any]:
    """Ray, initialised: a new local instance (one worker per core, loopback only) or the cluster
    at ``address``; one already running in this process is used as it is and left running.

    :param address: ``HOST:PORT`` of a running cluster, or ``None`` for a new local instance.
    :raises ValueError: if Ray is not installed.
    """
    ray_module = _import_ray(local=address is None)
    if ray_module.is_initialized():
        yield ray_module
        return
    if address is None:
        # address="local": always a new instance, never a cluster that ray start left on this machine.
        ray_module.init(
            address="local",
            num_cpus=os.cpu_count() or 1,
            include_dashboard=False,
            _node_ip_address="127.0.0.1",
            log_to_driver=False,
            logging_level=logging.WARNING,
        )
    else:
        check_reachable(address)
        try:
            ray_module.init(address=address, log_to_driver=False, logging_level=logging.WARNING)
        except Exception as error:  # Ray raises ConnectionError, AuthenticationError, RuntimeError (version) ...
            raise ValueError(
                f"cannot join the Ray cluster at {address}: {type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''} "
                "(is its token in RAY_AUTH_TOKEN_PATH, and are Ray and Python the cluster's versions? see docs/cli)"
            ) from None
    try:
        yield ray_module
    finally:
        ray_module.shutdown()


def check_reachable(address: str, timeout: float = 3.0) -> None:
    """Fail fast, before Ray retries for minutes, when nothing listens at ``address``.

    :param address: ``HOST:PORT``.
    :param timeout: seconds to wait for the connection.
    :raises ValueError: naming the address and what to do, if it is malformed or unreachable.
    """
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--address must be HOST:PORT of a Ray head (ray start --head --port PORT), got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as error:
        raise ValueError(
            f"no Ray cluster answers at {address} ({error.strerror or error}); start one with ray start --head (docs/cli) or run without --address"
        ) from None


def _import_ray(local: bool) -> Any:
    if local:
        # Ray's single-machine mode, read when Ray is first imported: every port stays on 127.0.0.1.
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    try:
        import ray
        from ray._private import ray_constants
    except ImportError as error:
        raise ValueError("--ray and --address need Ray: pip install -e '.[ray]'") from error
    if local and ray_constants.ENABLE_RAY_CLUSTER and not ray.is_initialized():
        raise ValueError("Ray was imported before its single-machine mode was set; set RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 before importing ray")
    return ray
