"""A training grid: one job per seed, each writing one model folder, resumable.

``backlash train --algo A --env E --seeds 0 1 2 3 4 --out DIR`` writes ``DIR/seed<k>`` per seed.
A seed whose folder already holds a finished model is skipped; an interrupted run leaves only its
hidden ``.seed<k>.partial`` folder, whose last checkpoint the next run resumes from
(:mod:`agents.common.checkpoints`). Two grids on one folder
share the work: a seed another process is training (its lock, :mod:`agents.common.locks`) is left to
it on the first pass and waited for on the second, so no seed is trained twice and none is lost.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from agents.common.locks import FolderBusy
from agents.common.model_files import MODEL_FILE
from agents.executors import run_jobs


@dataclass(frozen=True)
class TrainJob:
    """One training run of a grid.

    :param algo: the algorithm.
    :param env_id: the env id trained on.
    :param seed: the training seed.
    :param out: the model folder.
    :param timesteps: the budget (``None``: the hyperparameter file's).
    :param hyperparams: a YAML file instead of the shipped one.
    :param command: the command line to record.
    :param threads: torch threads.
    :param residual: the base of a residual agent, or ``None``.
    :param residual_scale: the residual correction's bound.
    :param progress: show the run's own progress bar (env steps).
    :param wait: wait for another process that trains this seed, instead of leaving it.
    :param backend: the training library (``None``: the hyperparameter file's).
    """

    algo: str
    env_id: str
    seed: int
    out: str
    timesteps: int | None = None
    hyperparams: str | None = None
    command: str | None = None
    threads: int = 1
    residual: str | None = None
    residual_scale: float | None = None
    progress: bool = False
    wait: bool = False
    backend: str | None = None


def run_train_job(job: TrainJob) -> dict[str, Any]:
    """Train one seed unless its model exists.

    :param job: the run.
    :return: ``{"seed", "out", "skipped", "held"}`` (``held``: another process trains it) and, when
        trained, the wall time.
    """
    import torch

    from agents.training.train import train

    skipped = {"seed": job.seed, "out": job.out, "skipped": True, "held": False}
    if (Path(job.out) / MODEL_FILE).is_file():
        return skipped
    torch.set_num_threads(job.threads)
    try:
        metadata = train(
            job.algo,
            job.env_id,
            job.out,
            timesteps=job.timesteps,
            seed=job.seed,
            progress=job.progress,
            hyperparams=job.hyperparams,
            command=job.command,
            residual=job.residual,
            residual_scale=job.residual_scale,
            wait=job.wait,
            backend=job.backend,
        )
    except FolderBusy:
        return {**skipped, "skipped": False, "held": True}
    except FileExistsError:
        if (Path(job.out) / MODEL_FILE).is_file():  # another process finished it meanwhile
            return skipped
        raise
    return _trained(job, metadata)


def _trained(job: TrainJob, metadata: dict[str, Any]) -> dict[str, Any]:
    # A trained seed's result (:func:`run_train_job`'s), from the metadata its run wrote.
    return {
        "seed": job.seed,
        "out": job.out,
        "skipped": False,
        "held": False,
        "wall_time_s": metadata["wall_time_s"],
        "warning": metadata.get("warning"),
    }


def run_train_group(jobs: list[TrainJob]) -> list[dict[str, Any]]:
    """Train the seeds of one task and algorithm in compiled programs (``--backend jax``): the seeds
    whose checkpoints are at the same step (or that start afresh) in one vmapped program each.

    :param jobs: the runs, differing in seed and folder only.
    :return: each job's result, as :func:`run_train_job`'s.
    """
    from contextlib import ExitStack

    from agents.common.checkpoints import partial_folder, read_checkpoint
    from agents.common.config import load_config
    from agents.common.locks import folder_lock
    from agents.training.train import keep_checkpoints, run_identity, train_jax

    first = jobs[0]
    config = load_config(first.algo, first.env_id, first.hyperparams, first.residual, first.residual_scale, first.backend)
    budget = int(first.timesteps if first.timesteps is not None else config.n_timesteps)
    results: dict[int, dict[str, Any]] = {}
    with ExitStack() as locks:
        mine = []
        for job in jobs:
            skipped = {"seed": job.seed, "out": job.out, "skipped": True, "held": False}
            if (Path(job.out) / MODEL_FILE).is_file():
                results[job.seed] = skipped
                continue
            try:
                locks.enter_context(folder_lock(Path(job.out), job.wait))
            except FolderBusy:
                results[job.seed] = {**skipped, "skipped": False, "held": True}
                continue
            if Path(job.out).exists():  # another process finished it meanwhile
                results[job.seed] = skipped
                continue
            mine.append(job)
        groups: dict[int | None, list[TrainJob]] = {}
        for job in mine:
            staging = partial_folder(job.out)
            state = read_checkpoint(staging, run_identity(job.algo, job.env_id, job.seed, budget, config)) if staging.is_dir() else None
            groups.setdefault(None if state is None else int(state["num_timesteps"]), []).append(job)
        for group in groups.values():
            outs, seeds = [Path(job.out) for job in group], [job.seed for job in group]
            try:
                trained = train_jax(first.algo, outs, seeds, config, budget, first.progress, first.command)
            except BaseException:
                keep_checkpoints(outs, first.algo, seeds, budget, config)
                raise
            for job, metadata in zip(group, trained):
                results[job.seed] = _trained(job, metadata)
    return [results[job.seed] for job in jobs]


def train_grid(jobs: list[TrainJob], ray: bool = False, address: str | None = None, progress: bool = True) -> list[dict[str, Any]]:
    """Run every job (in-process or on Ray); finished seeds are skipped. In-process, the seeds of a
    compiled run (``--backend jax``) train together in one vmapped program (:func:`run_train_group`).

    :param jobs: the runs.
    :param ray: a local Ray instance, one worker per core.
    :param address: an existing Ray cluster.
    :param progress: show progress: in-process, each run's bar of env steps (and one over the runs
        when there are several); on Ray, a bar over the runs (the workers' bars would interleave).
    """
    in_process = not ray and address is None
    if in_process:
        jobs = [replace(job, progress=progress) for job in jobs]
    if in_process and _compiled(jobs):
        # One program for every seed (vmapped); a second pass waits for the seeds another process held.
        results = run_train_group(jobs)
        busy = [job for job, result in zip(jobs, results) if result["held"]]
        waited = run_train_group([replace(job, wait=True) for job in busy]) if busy else []
        by_seed = {result["seed"]: result for result in waited}
        return [by_seed.get(result["seed"], result) for result in results]
    bar = progress and (not in_process or len(jobs) > 1)
    results = run_jobs(run_train_job, jobs, ray=ray, address=address, progress=bar, description="train")
    # Second pass: the seeds another process held, waited for (then skipped, or trained if it died).
    held = [i for i, result in enumerate(results) if result["held"]]
    waited = run_jobs(run_train_job, [replace(jobs[i], wait=True) for i in held], ray=ray, address=address, progress=False) if held else []
    for i, result in zip(held, waited):
        results[i] = result
    return results


def _compiled(jobs: list[TrainJob]) -> bool:
    # Whether the jobs are seeds of one compiled (--backend jax) run.
    from agents.common.config import load_config

    if not jobs:
        return False
    first = jobs[0]
    same = all(replace(job, seed=first.seed, out=first.out) == first for job in jobs)
    return same and load_config(first.algo, first.env_id, first.hyperparams, first.residual, first.residual_scale, first.backend).path.compiled
