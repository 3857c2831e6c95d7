"""A compiled training run, for one seed or several vmapped: the loop between the compiled program's
calls, which validates, checkpoints and writes the model folders as :mod:`agents.training.train` does.

The program advances every seed by a chunk of vector steps (SAC) or rollouts (PPO) per call, sized
to about a second of work, so that Ctrl-C and SIGTERM, which Python delivers between calls, end a
run within about a second. At each validation point every seed's networks are copied into SB3's
model (:mod:`~agents.compiled.export`), scored on the validation list by the NumPy env, and the
seed's checkpoint is written: its whole state (networks, optimisers, replay, envs, normaliser,
key) as msgpack arrays, data only. A run resumes from a checkpoint with the same arguments and
settings; the seeds of one program resume from the same step.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.checkpoints import new_checkpoint, partial_folder, read_checkpoint, restore_validation, swap_in, validation_state
from agents.common.config import TrainingConfig
from agents.common.model_files import run_fields
from agents.common.names import COMPILED_ALGOS
from agents.training.validation_callback import Validation, points

#: The algorithms the compiled loop trains (named in :mod:`agents.common.names`, which imports nothing).
ALGOS = COMPILED_ALGOS
#: A checkpoint's file of the compiled run's state.
STATE_ARRAYS = "compiled_state.msgpack"
#: The wall time a call of the program aims at, s: the longest an interrupt waits.
CHUNK_SECONDS = 1.0
#: Where compiled programs are kept between runs (JAX's persistent cache), unless the user set
#: ``JAX_COMPILATION_CACHE_DIR``: a grid's, a resumed run's and a benchmark's programs compile once.
CACHE_DIR = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "backlash-envs" / "jax"


def use_compilation_cache() -> None:
    """Keep compiled programs on disk (:data:`CACHE_DIR`), unless JAX was told another place."""
    import jax

    if not jax.config.jax_compilation_cache_dir:  # type: ignore[attr-defined]
        jax.config.update("jax_compilation_cache_dir", str(CACHE_DIR))


def learner(algo: str, config: TrainingConfig) -> tuple[Any, int]:
    """The compiled algorithm of a run and the env steps of one of its units (a vector step, a rollout).

    :param algo: one of :data:`ALGOS`.
    :param config: the run's settings.
    :raises ValueError: on settings the loop does not run, naming them.
    """
    from agents.compiled.common import EnvSteps
    from backlash_envs import gymnax

    env, params = gymnax.make(config.env_id, **config.env_kwargs)
    steps = EnvSteps(env, params, config.n_envs)
    if algo == "sac":
        from agents.compiled.sac import SAC, SACSettings

        return SAC(steps, SACSettings.from_kwargs(config.n_envs, config.algo_kwargs, config.normalize)), config.n_envs
    if algo == "td3":
        from agents.compiled.td3 import TD3, TD3Settings

        return TD3(steps, TD3Settings.from_kwargs(config.n_envs, config.algo_kwargs, config.normalize)), config.n_envs
    from agents.compiled.ppo import PPO, PPOSettings

    settings = PPOSettings.from_kwargs(config.n_envs, config.algo_kwargs, config.normalize)
    if (settings.n_steps * config.n_envs) % settings.batch_size:
        raise ValueError(
            f"backend jax runs PPO with batch_size dividing n_steps x n_envs, got {settings.batch_size} and {settings.n_steps} x {config.n_envs}; use --backend sb3"
        )
    return PPO(steps, settings), settings.n_steps * config.n_envs


def exported(algo: str, one: Any) -> tuple[dict[str, Any], Any]:
    """One seed's networks as :meth:`~agents.compiled.export.TorchModel.load` takes them, and its
    observation statistics (``None`` when it does not normalise them).

    :param algo: one of :data:`ALGOS`.
    :param one: the seed's state (host arrays).
    """
    if algo == "sac":
        return {"actor": one.actor, "critics": _unstack(one.critics), "targets": _unstack(one.targets), "log_ent": one.log_ent}, one.stats
    if algo == "td3":
        return {"actor": one.actor, "actor_target": one.actor_target, "critics": _unstack(one.critics), "targets": _unstack(one.targets)}, one.stats
    return one.params, one.obs_stats


def _unstack(stack: list[dict[str, Any]]) -> list[list[dict[str, Any]]]:
    # The critics' stacked layers, (2, ...), as two lists of layers.
    return [[{name: value[index] for name, value in layer.items()} for layer in stack] for index in range(2)]


def train_compiled(
    algo: str,
    outs: list[Path],
    seeds: list[int],
    config: TrainingConfig,
    budget: int,
    runs: list[dict[str, Any]],
    progress: bool,
    command: str | None,
    make_policy: Callable[..., Any],
    finish: Callable[..., dict[str, Any]],
) -> list[dict[str, Any]]:
    """Train ``seeds`` in one compiled program and write each seed's model folder.

    :param algo: one of :data:`ALGOS`.
    :param outs: each seed's model folder (locked by the caller; none exists).
    :param seeds: the seeds.
    :param config: the settings (``backend`` ``jax``).
    :param budget: env steps per seed.
    :param runs: what identifies each seed's run (its checkpoints').
    :param progress: show a bar of env steps over every seed.
    :param command: the command line to record.
    :param make_policy: ``(model, normalizer, v_max, config) -> policy`` of a model in training
        (:func:`agents.training.train.policy_of`).
    :param finish: ``(staging, out, validation, config, fields, v_max) -> metadata``, which turns a
        trained seed's partial folder into its model folder (:func:`agents.training.train.finish_run`).
    :return: each seed's metadata.
    :raises ValueError: if the seeds' checkpoints are at different steps (the caller groups them).
    """
    import jax
    import jax.numpy as jnp
    from tqdm import tqdm

    from agents.compiled.export import TorchModel, normalizer

    use_compilation_cache()
    algorithm, per_unit = learner(algo, config)
    stagings = [partial_folder(out) for out in outs]
    resumed = [read_checkpoint(staging, run) if staging.is_dir() else None for staging, run in zip(stagings, runs)]
    if len({None if state is None else state["num_timesteps"] for state in resumed}) > 1:
        raise ValueError("the seeds of one compiled run resume from the same step: train the others apart")
    for staging, state in zip(stagings, resumed):
        if state is None:
            shutil.rmtree(staging, ignore_errors=True)
            staging.mkdir(parents=True)
    v_max = float(algorithm.steps.v_max)
    interval = config.validation_interval or max(budget // 10, 2048)
    validations = [
        Validation(
            config.env_id,
            lambda model, norm: make_policy(model, norm, v_max, config),
            interval,
            staging / "best",
            config.validation_scenarios,
            config.env_kwargs,
            tv_bound=config.validation_tv_bound,
        )
        for staging in stagings
    ]
    state = jax.jit(jax.vmap(algorithm.init))(jax.vmap(jax.random.PRNGKey)(jnp.asarray(seeds, dtype=jnp.uint32)))
    done, before = 0, 0.0
    checkpoints = [one for one in resumed if one is not None]
    if checkpoints:
        state = _restore(state, [Path(one["folder"]) for one in checkpoints])
        for validation, one in zip(validations, checkpoints):
            restore_validation(validation, one)
        done, before = int(checkpoints[0]["num_timesteps"]) // per_unit, float(checkpoints[0]["elapsed_s"])
        # The words of the other paths' line (agents.training.train), for one seed or several.
        which = f"seed {seeds[0]} from its checkpoint" if len(seeds) == 1 else f"seeds {_names(seeds)} from their checkpoints"
        print(f"resumed {algo} {config.env_id} {which} at step {done * per_unit} of {budget}", file=sys.stderr)
    advance = jax.jit(jax.vmap(algorithm.advance, in_axes=(0, None, None)), donate_argnums=0)
    twins = [TorchModel(algo, config.env_id, config.env_kwargs, config.algo_kwargs) for _ in seeds]
    total = math.ceil(budget / per_unit)
    bar = (
        tqdm(
            total=budget * len(seeds),
            initial=done * per_unit * len(seeds),
            desc=f"{algo} {config.env_id} seeds {_names(seeds)}",
            unit="step",
            dynamic_ncols=True,
        )
        if progress
        else None
    )
    start, chunk = time.time(), 1 if algo == "ppo" else 64

    def validate(final: bool) -> None:
        # Every seed scored side by side in one batched env; then each seed's checkpoint.
        host = jax.device_get(state)
        seeds_state = [jax.tree.map(lambda leaf, index=index: leaf[index], host) for index in range(len(seeds))]
        models, norms = [], []
        for twin, one in zip(twins, seeds_state):
            params, stats = exported(algo, one)
            models.append(twin.load(params, done * per_unit))
            norms.append(normalizer(stats, _normalizes(algorithm)))
        points(validations, models, norms, done * per_unit)
        if final:
            return
        elapsed = before + time.time() - start
        for validation, staging, run, one in zip(validations, stagings, runs, seeds_state):
            fresh = new_checkpoint(staging)
            _write_arrays(fresh / STATE_ARRAYS, one)
            swap_in(staging, {"run": run, "num_timesteps": done * per_unit, "elapsed_s": elapsed, "validation": validation_state(validation)})

    try:
        while done < total:
            due_at = math.ceil(validations[0]._next / per_unit)
            count = max(1, min(chunk, total - done, due_at - done))
            called = time.perf_counter()
            state = jax.block_until_ready(advance(state, done, count))
            took = time.perf_counter() - called
            done += count
            # About a second per call (the first one compiles): what an interrupt waits at most.
            chunk = max(1, int(count * CHUNK_SECONDS / max(took, 1e-3)))
            if bar is not None:
                bar.update(count * per_unit * len(seeds))
            if all(validation.due(done * per_unit) for validation in validations):
                validate(final=False)
        if not validations[0].curve or validations[0].curve[-1]["timesteps"] != done * per_unit:
            validate(final=True)
    finally:
        if bar is not None:
            bar.close()  # before an interrupt's line
    wall = before + time.time() - start
    results = []
    for seed, out, staging, validation, checkpoint in zip(seeds, outs, stagings, validations, resumed):
        resumed_from = None if checkpoint is None else checkpoint["num_timesteps"]
        fields = run_fields(algo, config.env_id, seed, budget, wall, command, resumed_from, trained_with_seeds=list(seeds))
        results.append(finish(staging, out, validation, config, fields, v_max))
    return results


def _names(seeds: list[int]) -> str:
    return " ".join(str(seed) for seed in seeds)


def _normalizes(algorithm: Any) -> bool:
    return bool(getattr(algorithm.settings, "normalize_obs", False))


def _write_arrays(path: Path, state: Any) -> None:
    # Every leaf of the state in order, as msgpack arrays (Flax's format; no pickle).
    import jax
    from flax import serialization

    leaves = jax.tree.leaves(state)
    path.write_bytes(serialization.msgpack_serialize({str(index): np.asarray(leaf) for index, leaf in enumerate(leaves)}))


def _restore(template: Any, folders: list[Path]) -> Any:
    # Each seed's checkpointed leaves, checked against a new state's and stacked over the seeds.
    import jax
    import jax.numpy as jnp
    from flax import serialization

    leaves, treedef = jax.tree.flatten(template)
    seeds = []
    for folder in folders:
        path = folder / STATE_ARRAYS
        if not path.is_file():
            raise ValueError(f"{path} is missing: the checkpoint is not of a compiled (--backend jax) run")
        arrays = serialization.msgpack_restore(path.read_bytes())
        if len(arrays) != len(leaves):
            raise ValueError(f"{path} holds {len(arrays)} arrays, the run's state {len(leaves)}: not this run's checkpoint")
        for index, leaf in enumerate(leaves):
            saved = arrays[str(index)]
            if saved.shape != leaf.shape[1:] or saved.dtype != leaf.dtype:
                raise ValueError(f"{path}: array {index} is {saved.dtype}{list(saved.shape)}, the run's {leaf.dtype}{list(leaf.shape[1:])}")
        seeds.append([arrays[str(index)] for index in range(len(leaves))])
    return jax.tree.unflatten(treedef, [jnp.stack([seed[index] for seed in seeds]) for index in range(len(leaves))])
