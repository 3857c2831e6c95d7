"""Checkpoints of a training run at each validation point, and resuming from the last one.

A run trains in its hidden ``.<out>.partial`` folder (:mod:`agents.training.train`); at every
validation point it writes ``checkpoint/`` there: the networks and optimisers
(``parameters.pt``, ``torch.save`` of state dicts, read back with ``weights_only=True``; a JAX
run's in ``jax_state.msgpack``, Flax's msgpack: :mod:`agents.training.sbx_backend`), an off-policy algorithm's replay buffer (``replay_buffer.npz``, arrays only), the normaliser's
statistics and the step counters, the validation curve's state and the random generators' states
(``state.json``, ``rng.npz``). Nothing in it is a pickle. A new checkpoint is written beside the
old one and swapped in by renames, so a kill at any moment leaves the last complete one.

``backlash train`` rerun with the same arguments (same algorithm, task, seed, budget and
settings: the ``run`` key) finds the checkpoint and goes on from its step. What a resumed run does
not carry over: the episodes in progress (the envs start new ones, seeded ``seed + step``) and an
on-policy algorithm's partial rollout; so its result equals an uninterrupted run's in distribution,
not bit for bit.
"""

from __future__ import annotations

import json
import random
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from agents.training.sbx_backend import is_jax_model, restore_jax_state, save_jax_state

#: The folder of the last complete checkpoint, inside the run's partial folder.
CHECKPOINT_DIR = "checkpoint"
STATE_FILE = "state.json"
PARAMETERS_FILE = "parameters.pt"
BUFFER_FILE = "replay_buffer.npz"
RNG_FILE = "rng.npz"
#: The replay buffer's arrays that a checkpoint keeps (those it has).
BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def partial_folder(out: str | Path) -> Path:
    """The hidden folder a run trains in beside its model folder ``out``: ``.<name>.partial``.

    :param out: the model folder.
    """
    folder = Path(out)
    return folder.parent / f".{folder.name}.partial"


def save_checkpoint(folder: Path, model: Any, venv: Any, validation: Any, run: dict[str, Any], elapsed: float) -> Path:
    """Write the run's checkpoint into ``folder / checkpoint``, replacing the last one only when complete.

    :param folder: the run's partial folder.
    :param model: the SB3 model.
    :param venv: its training ``VecEnv`` (a ``VecNormalize``).
    :param validation: the run's :class:`~agents.training.validation_callback.ValidationCallback`.
    :param run: what identifies the run (a resumed run must have the same).
    :param elapsed: the run's training time so far, s.
    :return: the checkpoint's folder.
    """
    import torch

    fresh = new_checkpoint(folder)
    _, variables = model._get_torch_save_params()
    torch.save(
        {"params": model.get_parameters(), "variables": {name: _getattr(model, name).detach().clone() for name in variables}},
        fresh / PARAMETERS_FILE,
    )
    if is_jax_model(model):
        save_jax_state(model, fresh)
    buffer = getattr(model, "replay_buffer", None)
    if buffer is not None:
        arrays = {name: getattr(buffer, name) for name in BUFFER_ARRAYS if isinstance(getattr(buffer, name, None), np.ndarray)}
        np.savez(fresh / BUFFER_FILE, **arrays, position=np.array([buffer.pos, int(buffer.full)]))
    np.savez(fresh / RNG_FILE, torch=torch.get_rng_state().numpy())
    state = {
        "run": run,
        "num_timesteps": int(model.num_timesteps),
        "n_updates": int(getattr(model, "_n_updates", 0)),
        "episode_num": int(getattr(model, "_episode_num", 0)),
        "elapsed_s": float(elapsed),
        "validation": validation_state(validation),
        "normalizer": _normalizer_state(venv),
        "numpy_rng": _numpy_state(),
        "python_rng": _python_state(),
    }
    return swap_in(folder, state)


def new_checkpoint(folder: Path) -> Path:
    """An empty folder beside the run's last checkpoint, to write the next one into.

    :param folder: the run's partial folder.
    """
    fresh = folder / f"{CHECKPOINT_DIR}.new"
    shutil.rmtree(fresh, ignore_errors=True)
    fresh.mkdir(parents=True)
    return fresh


def swap_in(folder: Path, state: dict[str, Any]) -> Path:
    """Finish the checkpoint of :func:`new_checkpoint` with its ``state.json`` (``run``,
    ``num_timesteps``, ``elapsed_s``, ``validation``, ...) and make it the last one, by renames.

    :param folder: the run's partial folder.
    :param state: the checkpoint's state.
    :return: the checkpoint's folder.
    """
    fresh = folder / f"{CHECKPOINT_DIR}.new"
    (fresh / STATE_FILE).write_text(json.dumps(state))
    current, old = folder / CHECKPOINT_DIR, folder / f"{CHECKPOINT_DIR}.old"
    shutil.rmtree(old, ignore_errors=True)
    if current.exists():
        current.rename(old)
    fresh.rename(current)
    shutil.rmtree(old, ignore_errors=True)
    return current


def validation_state(validation: Any) -> dict[str, Any]:
    """What a checkpoint keeps of a run's :class:`~agents.training.validation_callback.Validation`.

    :param validation: the run's validation.
    """
    return {"curve": validation.curve, "best": validation.best, "next": int(validation._next)}


def restore_validation(validation: Any, state: dict[str, Any]) -> None:
    """Put a run's validation where the checkpoint's ``state`` left it.

    :param validation: the run's validation, new.
    :param state: from :func:`read_checkpoint`.
    """
    validation.curve, validation.best, validation._next = state["validation"]["curve"], state["validation"]["best"], state["validation"]["next"]


def read_checkpoint(folder: Path, run: dict[str, Any]) -> dict[str, Any] | None:
    """The state of the run's last checkpoint in ``folder``, or ``None`` if there is none for this run.

    :param folder: the run's partial folder.
    :param run: what identifies the run.
    """
    for name in (CHECKPOINT_DIR, f"{CHECKPOINT_DIR}.old"):
        path = folder / name / STATE_FILE
        try:
            state = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if state.get("run") == json.loads(json.dumps(run)):
            return {**state, "folder": str(folder / name)}
    return None


def restore_checkpoint(state: dict[str, Any], model: Any, venv: Any, validation: Any, seed: int) -> None:
    """Put a freshly built model, its envs and its validation callback where the checkpoint left them.

    :param state: from :func:`read_checkpoint`.
    :param model: the SB3 model, built as at the run's start.
    :param venv: its training ``VecEnv``.
    :param validation: the run's validation callback.
    :param seed: the run's seed (the envs are reseeded with ``seed + step``).
    """
    import torch

    folder = Path(state["folder"])
    saved = torch.load(folder / PARAMETERS_FILE, map_location="cpu", weights_only=True)
    model.set_parameters(saved["params"], exact_match=True, device="cpu")
    for name, value in saved["variables"].items():
        _getattr(model, name).data.copy_(value)
    if is_jax_model(model):
        restore_jax_state(model, folder)
    buffer = getattr(model, "replay_buffer", None)
    if buffer is not None and (folder / BUFFER_FILE).is_file():
        with np.load(folder / BUFFER_FILE) as arrays:
            for name in BUFFER_ARRAYS:
                if name in arrays:
                    getattr(buffer, name)[...] = arrays[name]
            buffer.pos, buffer.full = int(arrays["position"][0]), bool(arrays["position"][1])
    with np.load(folder / RNG_FILE) as arrays:
        torch.set_rng_state(torch.from_numpy(arrays["torch"]))
    model.num_timesteps = state["num_timesteps"]
    model._n_updates = state["n_updates"]
    model._episode_num = state["episode_num"]
    _restore_normalizer(venv, state["normalizer"])
    # SB3 samples its replay buffer from NumPy's global generator (seeded by set_random_seed).
    np.random.set_state(_numpy_tuple(state["numpy_rng"]))  # noqa: NPY002
    random.setstate(_python_tuple(state["python_rng"]))
    restore_validation(validation, state)
    venv.seed(seed + state["num_timesteps"])


def _getattr(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def _normalizer_state(venv: Any) -> dict[str, Any]:
    state: dict[str, Any] = {}
    for name in ("obs_rms", "ret_rms"):
        rms = getattr(venv, name, None)
        if rms is not None:
            state[name] = {"mean": np.asarray(rms.mean).tolist(), "var": np.asarray(rms.var).tolist(), "count": float(rms.count)}
    return state


def _restore_normalizer(venv: Any, state: dict[str, Any]) -> None:
    for name, values in state.items():
        rms = getattr(venv, name)
        rms.mean = np.asarray(values["mean"], dtype=np.float64).reshape(np.shape(rms.mean))
        rms.var = np.asarray(values["var"], dtype=np.float64).reshape(np.shape(rms.var))
        rms.count = values["count"]


def _numpy_state() -> list[Any]:
    kind, keys, position, has_gauss, cached = np.random.get_state()  # noqa: NPY002  (SB3's global generator)
    return [kind, np.asarray(keys).tolist(), int(position), int(has_gauss), float(cached)]


def _numpy_tuple(state: list[Any]) -> tuple[Any, ...]:
    kind, keys, position, has_gauss, cached = state
    return (kind, np.asarray(keys, dtype=np.uint32), position, has_gauss, cached)


def _python_state() -> list[Any]:
    version, internal, gauss = random.getstate()
    return [version, list(internal), gauss]


def _python_tuple(state: list[Any]) -> tuple[Any, ...]:
    version, internal, gauss = state
    return (version, tuple(internal), gauss)
