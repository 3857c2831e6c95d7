"""``backlash train``: an SB3 agent on a backlash env, saved with its normalisation and metadata.

The run writes into a hidden temporary folder beside ``out`` and renames it to ``out`` only when
everything is saved, so an interrupted run leaves nothing that looks like a finished model. At each
validation point it checkpoints there (:mod:`agents.common.checkpoints`), and the same command run
again resumes from the last checkpoint instead of starting over.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import platform
import shutil
import sys
import time
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import RescaleAction

import backlash_envs
from agents.common.agent_policy import AgentPolicy, algorithm_class, observation_scaling
from agents.common.backends import BACKENDS, Backend
from agents.common.checkpoints import CHECKPOINT_DIR, partial_folder, read_checkpoint, restore_checkpoint, save_checkpoint
from agents.common.config import TrainingConfig, load_config
from agents.common.fingerprint import make_probe, paper_episode, rounding_band, write_probe
from agents.common.loading import load_agent
from agents.common.locks import folder_lock
from agents.common.model_files import METADATA_FILE, MODEL_FILE, STATS_FILE, current_commit, file_digests, json_ready, run_fields
from agents.common.progress import ProgressBar
from agents.common.vec_env_adapter import NativeVecEnv
from agents.methods.residual import ResidualVectorWrapper, ResidualWrapper, base_record, with_base, zero_residual
from agents.training.model_selection import observation_kwargs
from agents.training.sbx_backend import TorchTwin, jax_class, zero_jax_residual
from agents.training.validation_callback import ValidationCallback
from backlash_envs.registration import base_env_id
from backlash_envs.suites import check_training_seed
from backlash_envs.tracking_env import unwrap_tracking_env


def make_training_env(config: TrainingConfig, seed: int) -> Any:
    """The SB3 ``VecEnv`` a config trains on: ``n_envs`` envs, actions in [-1, 1], observations
    normalised (``VecNormalize``). Several envs run as the native batched env through
    :class:`~agents.common.vec_env_adapter.NativeVecEnv`; one runs in a ``DummyVecEnv``. With
    ``config.residual``, each env is the residual task on top of that baseline (:mod:`agents.methods.residual`).

    :param config: the settings.
    :param seed: the base seed.
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize

    base = config.residual
    venv: VecEnv
    if config.n_envs > 1:
        wrap = None if base is None else partial(ResidualVectorWrapper, base=base, scale=config.residual_scale)
        venv = VecMonitor(NativeVecEnv(config.env_id, config.n_envs, config.env_kwargs, wrap=wrap))
        venv.seed(seed)
    else:
        wrapper = (
            partial(RescaleAction, min_action=np.float32(-1.0), max_action=np.float32(1.0))
            if base is None
            else partial(ResidualWrapper, base=base, scale=config.residual_scale)
        )
        venv = make_vec_env(config.env_id, n_envs=1, seed=seed, env_kwargs=config.env_kwargs, wrapper_class=wrapper)
    # Always a VecNormalize, so every model folder has its statistics file (the identity without ``normalize``).
    return VecNormalize(venv, **(config.normalize if config.normalize is not None else {"norm_obs": False, "norm_reward": False}))


def train(
    algo: str,
    env_id: str,
    out: str | Path,
    timesteps: int | None = None,
    seed: int = 0,
    tensorboard: str | Path | None = None,
    progress: bool = True,
    hyperparams: str | Path | None = None,
    command: str | None = None,
    residual: str | None = None,
    residual_scale: float | None = None,
    wait: bool = False,
    backend: str | None = None,
) -> dict[str, Any]:
    """Train ``algo`` on ``env_id`` and save it in ``out``.

    The run scores the model on the validation list every ``validation_interval`` steps (default:
    a tenth of the budget, at least 2048; :mod:`agents.training.model_selection`), writes the curve, and ships the best point's
    model. Nothing is read from the test list.

    :param algo: ``ppo``, ``sac``, ``td3`` or ``ppo_lstm``.
    :param env_id: a registered env id (the ``Randomized`` ones train on the distribution).
    :param out: the model folder to create; must not exist.
    :param timesteps: the budget (default: the hyperparameter file's ``n_timesteps``).
    :param seed: the seed of the algorithm and the envs, in ``[0, 2**31)``.
    :param tensorboard: a TensorBoard log folder, if wanted.
    :param progress: show a progress bar.
    :param hyperparams: a YAML file to read instead of ``agents/hyperparams/<algo>.yml``.
    :param command: the command line to record (default: ``sys.argv``).
    :param residual: train a residual agent on top of this baseline (:mod:`agents.methods.residual`).
    :param residual_scale: the residual correction's bound (default :data:`agents.methods.residual.DEFAULT_SCALE`).
    :param wait: if another process is training into ``out``, wait for it (then ``out`` exists and
        this raises ``FileExistsError``) instead of raising :class:`~agents.common.locks.FolderBusy`.
    :param backend: ``sb3`` (torch), ``sbx`` (JAX updates, :mod:`agents.training.sbx_backend`) or ``jax``
        (the compiled loop, :mod:`agents.compiled`); default: the hyperparameter file's ``backend``,
        else :data:`~agents.common.config.DEFAULT_BACKENDS`'. Either way the model file is SB3's.
    :return: the metadata written.
    :raises FileExistsError: if ``out`` exists.
    :raises agents.common.locks.FolderBusy: if another process is training into ``out`` and ``wait`` is false.
    """
    config = load_config(algo, env_id, hyperparams, residual, residual_scale, backend)
    seed = check_training_seed(seed)
    budget = int(timesteps if timesteps is not None else config.n_timesteps)
    if budget < 1:
        raise ValueError(f"timesteps must be >= 1, got {budget}")
    model_class, algo_kwargs = model_class_of(algo, config)
    check_budget(budget, model_class, algo_kwargs, config.n_envs)
    if config.path.compiled and tensorboard is not None:
        raise ValueError("tensorboard: backend jax writes no TensorBoard log (its curve is learning_curve.csv); use --backend sb3 for one")
    out = Path(out)
    with folder_lock(out, wait):
        if out.exists():
            raise FileExistsError(f"output folder {out} exists; choose another --out (a model is never overwritten)")
        try:
            if config.path.compiled:
                return train_jax(algo, [out], [seed], config, budget, progress, command)[0]
            return _train(algo, env_id, out, config, timesteps, seed, tensorboard, progress, command)
        except BaseException:
            _keep_only_the_checkpoint(partial_folder(out), run_identity(algo, env_id, seed, budget, config), budget)
            raise


def train_jax(
    algo: str, outs: list[Path], seeds: list[int], config: TrainingConfig, budget: int, progress: bool, command: str | None
) -> list[dict[str, Any]]:
    """Train several seeds in one compiled program (:mod:`agents.compiled.run`), the caller holding their folders' locks.

    :param algo: ``sac`` or ``ppo``.
    :param outs: each seed's model folder.
    :param seeds: the seeds.
    :param config: the settings (``backend`` ``jax``).
    :param budget: env steps per seed.
    :param progress: show a progress bar.
    :param command: the command line to record.
    :return: each seed's metadata.
    """
    from agents.compiled.run import train_compiled
    from agents.training.sbx_backend import signals_deferred

    with signals_deferred():
        import jax  # noqa: F401  (jaxlib's import must not meet a signal: agents.training.sbx_backend.signals_deferred)
    runs = [run_identity(algo, config.env_id, seed, budget, config) for seed in seeds]
    return train_compiled(algo, outs, seeds, config, budget, runs, progress, command, policy_of, finish_run)


def keep_checkpoints(outs: list[Path], algo: str, seeds: list[int], budget: int, config: TrainingConfig) -> None:
    """After an unfinished run: each seed's partial folder kept only if it holds a checkpoint of its own.

    :param outs: the seeds' model folders.
    :param algo: the algorithm.
    :param seeds: the seeds.
    :param budget: env steps per seed.
    :param config: the settings.
    """
    for out, seed in zip(outs, seeds):
        _keep_only_the_checkpoint(partial_folder(out), run_identity(algo, config.env_id, seed, budget, config), budget)


def run_identity(algo: str, env_id: str, seed: int, budget: int, config: TrainingConfig) -> dict[str, Any]:
    """What a run's checkpoint must match to be resumed: the same arguments and settings.

    :param algo: the algorithm.
    :param env_id: the env id trained on.
    :param seed: the seed.
    :param budget: env steps.
    :param config: the settings.
    """
    return {
        "algo": algo,
        "env_id": env_id,
        "seed": seed,
        "timesteps": budget,
        "config": json.loads(json.dumps(dataclasses.asdict(config), default=repr)),
    }


#: What the interrupted runs of this process kept to resume from, a line each (the command line says it).
KEPT_CHECKPOINTS: list[str] = []


def _keep_only_the_checkpoint(staging: Path, run: dict[str, Any], budget: int) -> None:
    # A run that ends unfinished keeps its partial folder only if it holds a checkpoint of its own.
    state = read_checkpoint(staging, run) if staging.is_dir() else None
    if state is None:
        shutil.rmtree(staging, ignore_errors=True)
        return
    shutil.rmtree(staging / f"{CHECKPOINT_DIR}.new", ignore_errors=True)
    KEPT_CHECKPOINTS.append(f"{staging} at step {state['num_timesteps']} of {budget}")


def _train(
    algo: str,
    env_id: str,
    out: Path,
    config: TrainingConfig,
    timesteps: int | None,
    seed: int,
    tensorboard: str | Path | None,
    progress: bool,
    command: str | None,
) -> dict[str, Any]:
    budget = int(timesteps if timesteps is not None else config.n_timesteps)
    model_class, algo_kwargs = model_class_of(algo, config)
    staging = partial_folder(out)
    run = run_identity(algo, env_id, seed, budget, config)
    # A checkpoint of this very run (same arguments and settings) is resumed; anything else there is stale.
    resumed = read_checkpoint(staging, run) if staging.is_dir() else None
    if resumed is None:
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir(parents=True)
    venv = make_training_env(config, seed)
    model = model_class(
        config.policy,
        venv,
        seed=seed,
        verbose=0,
        device="cpu",
        tensorboard_log=None if tensorboard is None else str(tensorboard),
        **algo_kwargs,
    )
    if tensorboard is None:
        # Else SB3 makes a logger of its own, which leaves an empty folder in the temporary directory per run.
        from stable_baselines3.common.logger import Logger

        model.set_logger(Logger(folder=None, output_formats=[]))
    # What is validated and saved: the model itself, or a JAX model's torch twin (the same SB3 file).
    export = _exporter(algo, config, venv, algo_kwargs)
    if config.residual is not None:
        (zero_jax_residual if config.path.jax_model else zero_residual)(model)
    v_max = unwrap_tracking_env(gym.make(env_id)).v_max
    # Ten points over the budget, none closer than 2048 steps (a tiny budget still gets its final point).
    interval = config.validation_interval or max(budget // 10, 2048)
    before, remaining, start = 0.0, budget, time.time()
    validation = ValidationCallback(
        env_id,
        lambda trained, env: policy_of(export(trained), env, v_max, config),
        interval,
        staging / "best",
        config.validation_scenarios,
        config.env_kwargs,
        after_point=lambda callback: save_checkpoint(staging, model, venv, callback, run, before + time.time() - start),
        export=export,
        tv_bound=config.validation_tv_bound,
    )
    if resumed is not None:
        restore_checkpoint(resumed, model, venv, validation, seed)
        before, remaining = resumed["elapsed_s"], max(budget - resumed["num_timesteps"], 1)
        print(f"resumed {algo} {env_id} seed {seed} from its checkpoint at step {resumed['num_timesteps']} of {budget}", file=sys.stderr)
    bar = ProgressBar(f"{algo} {env_id} seed {seed}") if progress else None
    start = time.time()
    try:
        model.learn(total_timesteps=remaining, callback=[validation] + ([bar] if bar else []), reset_num_timesteps=resumed is None)
    finally:
        if bar is not None:
            bar.close()  # before an interrupt's line
    wall = before + time.time() - start
    fields = run_fields(algo, env_id, seed, budget, wall, command, None if resumed is None else resumed["num_timesteps"])
    return finish_run(staging, out, validation, config, fields, v_max)


def finish_run(staging: Path, out: Path, validation: Any, config: TrainingConfig, fields: dict[str, Any], v_max: float) -> dict[str, Any]:
    """Turn a trained run's partial folder into its model folder: the best validation point's model
    and normalisation, the curve, the metadata and the paper-scenario record; then rename it to ``out``.

    :param staging: the run's partial folder.
    :param out: the model folder.
    :param validation: the run's :class:`~agents.training.validation_callback.Validation`.
    :param config: the run's settings.
    :param fields: the run's own metadata (algo, env id, command, seed, budget, wall time, resume).
    :param v_max: the env's action bound.
    :return: the metadata written.
    :raises RuntimeError: if the run reached no validation point.
    """
    best = validation.best
    if best is None:
        raise RuntimeError("training ended before its first validation point")
    # Ship the best validation point's model and its normalisation.
    for name in (MODEL_FILE, STATS_FILE):
        (staging / "best" / name).rename(staging / name)
    shutil.rmtree(staging / "best")
    shutil.rmtree(staging / CHECKPOINT_DIR, ignore_errors=True)
    validation.write_curve(staging)
    metadata = {
        **fields,
        "n_envs": config.n_envs,
        "backend": config.backend,
        "env_kwargs": config.env_kwargs,
        "v_max": v_max,
        "policy": config.policy,
        "selected": {"split": "validation", **best},
        **(_base_settings(config) if config.residual is not None else {}),
        "versions": _versions(config.path),
        "commit": current_commit(),
    }
    if best["diverged_rate"] >= 1.0:
        metadata["warning"] = (
            f"the selected model (step {best['timesteps']}) diverged on every validation scenario: it has not learnt to track; "
            "train longer or check the hyperparameters"
        )
        print(f"warning: {out}: {metadata['warning']}", file=sys.stderr)
    metadata["files"] = file_digests(staging)
    (staging / METADATA_FILE).write_text(json.dumps(json_ready(metadata), indent=2))
    record_evaluation(staging, metadata)
    staging.rename(out)
    return metadata


def check_budget(budget: int, model_class: Any, algo_kwargs: dict[str, Any], n_envs: int) -> None:
    """Refuse a budget with which the algorithm would never update its networks.

    :param budget: the run's env steps.
    :param model_class: the SB3 class.
    :param algo_kwargs: its keywords (``learning_starts``, ``n_steps``; else the class's defaults).
    :param n_envs: the envs stepped together.
    :raises ValueError: with the numbers, for an off-policy budget at or below ``learning_starts``,
        or an on-policy one below one rollout (``n_steps x n_envs``).
    """
    import inspect

    defaults: dict[str, Any] = {}
    for cls in reversed(model_class.__mro__):  # a subclass (SmoothSAC) passes its parents' keywords on
        if "__init__" in vars(cls):
            defaults.update({name: p.default for name, p in inspect.signature(cls.__init__).parameters.items() if p.default is not p.empty})
    if "learning_starts" in defaults:
        starts = int(algo_kwargs.get("learning_starts", defaults["learning_starts"]))
        if budget <= starts:
            raise ValueError(
                f"timesteps {budget} is at or below learning_starts {starts}: no gradient step would run; give --timesteps above {starts}"
            )
    elif "n_steps" in defaults:
        rollout = int(algo_kwargs.get("n_steps", defaults["n_steps"])) * n_envs
        if budget < rollout:
            raise ValueError(
                f"timesteps {budget} is below one rollout (n_steps x n_envs = {rollout}): no update would run; give --timesteps of at least {rollout}"
            )


def _base_settings(config: TrainingConfig) -> dict[str, Any]:
    # The base the training envs were wrapped with: the preset of the task (the Randomized id's too).
    from baselines import make_policy

    base = make_policy(str(config.residual), gym.make(config.env_id))
    return {"base": config.residual, "residual_scale": config.residual_scale, "base_constants": base_record(str(config.residual), base)}


def model_class_of(algo: str, config: TrainingConfig) -> tuple[Any, dict[str, Any]]:
    """The SB3 class of a run and its constructor's keywords: :class:`~agents.methods.smoothing.SmoothSAC`
    for SAC with a ``smoothness`` key, told the residual scale when there is one; SBX's class with
    the ``sbx`` backend.

    :param algo: the algorithm.
    :param config: the run's settings.
    :raises ValueError: on ``smoothness`` with another algorithm.
    :raises ImportError: with the ``sbx`` backend, if SBX is not installed (in one line).
    """
    # A copy all the way down: SB3's constructors write into the dicts they are given (policy_kwargs),
    # and the run's settings, which identify its checkpoints, must stay as they were read.
    kwargs = copy.deepcopy(config.algo_kwargs)
    if config.path.compiled:  # the model files and the budget's check are SB3's class's
        return algorithm_class(algo), kwargs
    if config.path.jax_model:
        return jax_class(algo), kwargs
    if "smoothness" not in kwargs:
        return algorithm_class(algo), kwargs
    if algo != "sac":
        raise ValueError(f"smoothness is a SAC option (agents.methods.smoothing), got algo {algo!r}")
    from agents.methods.smoothing import SmoothSAC

    kwargs["residual_scale"] = config.residual_scale if config.residual is not None else None
    return SmoothSAC, kwargs


def _exporter(algo: str, config: TrainingConfig, venv: Any, algo_kwargs: dict[str, Any]) -> Any:
    # The identity for an SB3 model; for a JAX one, its torch twin with the weights of the moment.
    if not config.path.jax_model:
        return lambda model: model
    twin = TorchTwin(algorithm_class(algo), config.policy, venv, algo_kwargs)
    return twin.update


def policy_of(model: Any, venv: Any, v_max: float, config: TrainingConfig | None = None) -> Any:
    """A model in training as a policy on raw observations, with the run's current normalisation
    (copied, so evaluating it never updates the statistics); a residual agent with its base inside.

    :param model: the SB3 model.
    :param venv: its training ``VecEnv`` (a ``VecNormalize`` or not).
    :param v_max: the env's action bound.
    :param config: the run's settings (for a residual agent's base and scale).
    """
    agent = AgentPolicy(model, *observation_scaling(venv, int(venv.observation_space.shape[0])), v_max, {})
    if config is None or config.residual is None:
        return agent
    settings = {"env_id": config.env_id, "base": config.residual, "residual_scale": config.residual_scale, "env_kwargs": config.env_kwargs}
    return with_base(agent, settings)


def record_evaluation(folder: Path, metadata: dict[str, Any]) -> None:
    """Evaluate the saved agent on the paper's scenario and record what any machine can check:
    the metrics, their rounding band and the network's probe (:mod:`agents.common.fingerprint`).

    :param folder: the model folder (its ``metadata.json`` is rewritten).
    :param metadata: the metadata so far; updated in place.
    """
    policy = load_agent(folder)
    task, shape = base_env_id(metadata["env_id"]), observation_kwargs(metadata["env_kwargs"])
    observations, metrics = paper_episode(policy, task, shape)
    metadata["evaluation"] = {"scenario": "paper", "env_id": task, "seed": 0, **metrics}
    metadata["evaluation_band"] = rounding_band(policy, task, env_kwargs=shape)
    write_probe(folder, make_probe(policy, observations))
    metadata["files"] = file_digests(folder)  # the probe is new: every file's SHA-256 again
    (folder / METADATA_FILE).write_text(json.dumps(json_ready(metadata), indent=2))


def _versions(path: Backend = BACKENDS["sb3"]) -> dict[str, str]:
    import stable_baselines3
    import torch

    versions = {
        "python": platform.python_version(),
        "backlash_envs": backlash_envs.__version__,
        "gymnasium": gym.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "numpy": np.__version__,
    }
    if path.libraries:
        from importlib.metadata import version

        versions |= {name.replace("-", "_"): version(name) for name in path.libraries}
    return versions
