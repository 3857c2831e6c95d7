"""Running independent jobs: in-process one after another, or as Ray tasks.

A job is a plain function of its inputs that writes its own result folder atomically; a grid is a
list of such jobs. The executor is a choice, not a second code path: the same function runs in
both. ``ray=True`` starts a local Ray instance with one worker per core, bound to loopback only
(Ray's single-machine mode); ``address="HOST:PORT"`` joins an existing cluster (``ray start --head``).
A task whose worker dies (killed, out of memory) is run again, up to :data:`RETRIES` times: a job
writes its result atomically and a training job resumes from its checkpoint, so a retry finishes
what the dead worker started and the results equal those of an uninterrupted run.
"""

from __future__ import annotations

import logging
import os
import socket
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from tqdm import tqdm

#: How often Ray runs a task again after its worker died.
RETRIES = 3


def run_jobs(
    function: Callable[[Any], Any],
    jobs: Sequence[Any],
    ray: bool = False,
    address: str | None = None,
    progress: bool = True,
    description: str = "jobs",
) -> list[Any]:
    """``[function(job) for job in jobs]``, in-process or as Ray tasks, in the jobs' order.

    :param function: the job function (importable at module level, for Ray).
    :param jobs: its inputs.
    :param ray: run on a new local Ray instance (one worker per core).
    :param address: run on the Ray cluster at ``HOST:PORT`` (implies Ray).
    :param progress: show a progress bar.
    :param description: the bar's label.
    :raises ValueError: if Ray is asked for but not installed.
    """
    if not ray and address is None:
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
