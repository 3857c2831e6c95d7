"""A model folder as data: nothing in it is unpickled, and every file is checked against the SHA-256
that ``metadata.json`` records for it.

- ``normalization.json``: the observation normaliser's statistics (mean, variance, clip, epsilon),
  numbers only, in place of SB3's pickled ``VecNormalize``.
- ``model.zip``: SB3's archive. Its tensors are read with ``torch.load(weights_only=True)`` (SB3's
  own choice); its ``data`` entry is JSON, but SB3 stores some objects in it as cloudpickle strings.
  :func:`load_model` hands SB3 a replacement for every one of them (``custom_objects``), built from
  the JSON's plain fields and the folder's metadata, so SB3 never unpickles anything from the file.
- ``metadata.json`` lists ``files``: name -> SHA-256 of every other file; :func:`check_files` refuses
  a folder whose files are missing, truncated, tampered with or mismatched, naming the file.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

MODEL_FILE, STATS_FILE, METADATA_FILE = "model.zip", "normalization.json", "metadata.json"
#: An imitation agent's network (:mod:`agents.imitation`), in place of an SB3 model file.
NETWORK_FILE = "network.npz"


def holds_model(folder: Path) -> bool:
    """Whether ``folder`` holds a finished model: an SB3 model file or an imitation agent's network.

    :param folder: a model folder.
    """
    return (folder / MODEL_FILE).is_file() or (folder / NETWORK_FILE).is_file()


#: The pickled normaliser of earlier versions, refused at load.
LEGACY_STATS_FILE = "vecnormalize.pkl"


def sha256(path: Path) -> str:
    """The hex SHA-256 of a file's bytes.

    :param path: the file.
    """
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_digests(folder: Path) -> dict[str, str]:
    """Name -> SHA-256 of every file of ``folder`` but ``metadata.json``, sorted by name.

    :param folder: a model folder.
    """
    return {path.name: sha256(path) for path in sorted(folder.iterdir()) if path.is_file() and path.name != METADATA_FILE}


def check_files(folder: Path, metadata: dict[str, Any]) -> None:
    """Check every file ``metadata["files"]`` lists against its SHA-256.

    :param folder: a model folder.
    :param metadata: its ``metadata.json``.
    :raises ValueError: naming the folder if it lists no digests, or the file that is missing or
        whose bytes differ from the recorded ones.
    """
    files = metadata.get("files")
    if not isinstance(files, dict) or MODEL_FILE not in files or STATS_FILE not in files:
        raise ValueError(f"{folder / METADATA_FILE} lists no SHA-256 of {MODEL_FILE} and {STATS_FILE}: not a model folder this version can trust")
    for name, expected in files.items():
        path = folder / Path(name).name
        if not path.is_file():
            raise ValueError(f"{path} is missing (metadata.json lists it)")
        if sha256(path) != expected:
            raise ValueError(f"{path} does not match the SHA-256 in metadata.json: the file was changed, truncated or replaced")


def write_normalization(normalizer: Any, path: Path) -> None:
    """Write a ``VecNormalize``'s observation statistics as JSON (the identity when it does not
    normalise observations, or when there is none).

    :param normalizer: the run's ``VecNormalize``, or any ``VecEnv``.
    :param path: the ``normalization.json`` to write.
    """
    if getattr(normalizer, "norm_obs", False):
        rms = normalizer.obs_rms
        stats = {
            "norm_obs": True,
            "mean": rms.mean.tolist(),
            "var": rms.var.tolist(),
            "clip_obs": float(normalizer.clip_obs),
            "epsilon": float(normalizer.epsilon),
        }
    else:
        stats = {"norm_obs": False}
    path.write_text(json.dumps(stats, indent=1))


def read_normalization(path: Path, size: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    """``(mean, var, clip_obs, epsilon)`` from ``normalization.json`` (the identity if it does not normalise).

    :param path: the file.
    :param size: the observation's length.
    :raises ValueError: naming the file if it is not such statistics for ``size`` entries.
    """
    try:
        stats = json.loads(path.read_text())
        if not stats["norm_obs"]:
            return np.zeros(size), np.ones(size), math.inf, 0.0
        mean, var = np.asarray(stats["mean"], dtype=np.float64), np.asarray(stats["var"], dtype=np.float64)
        clip, epsilon = float(stats["clip_obs"]), float(stats["epsilon"])
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"cannot read normalisation statistics {path}: {error}") from error
    if mean.shape != (size,) or var.shape != (size,) or not (np.all(np.isfinite(mean)) and np.all(var >= 0.0)):
        raise ValueError(f"cannot read normalisation statistics {path}: expected {size} finite means and variances >= 0")
    return mean, var, clip, epsilon


def _box(entry: dict[str, Any], name: str) -> Any:
    from gymnasium import spaces

    try:
        shape, dtype = tuple(int(size) for size in entry["_shape"]), np.dtype(entry["dtype"])
        low = np.array([float(item) for item in entry["low"].strip("[]").split()], dtype=dtype).reshape(shape)
        high = np.array([float(item) for item in entry["high"].strip("[]").split()], dtype=dtype).reshape(shape)
        return spaces.Box(low, high, shape, dtype=dtype)
    except (KeyError, ValueError, TypeError) as error:
        raise ValueError(f"the model's {name} is not a readable Box: {error}") from error


def safe_custom_objects(path: Path, algo_class: Any, policy: str) -> dict[str, Any]:
    """A replacement for every object ``model.zip`` stores pickled, so that SB3 unpickles none.

    The policy class is the algorithm's own for ``policy`` (a name such as ``MlpPolicy``), the
    spaces are rebuilt from the JSON's plain ``_shape``, ``low``, ``high`` and ``dtype``, and what
    inference never reads (schedules, buffers' classes, the last rollout's observations) gets a
    neutral value that SB3's set-up accepts.

    :param path: the ``model.zip``.
    :param algo_class: the SB3 class that loads it.
    :param policy: the policy's alias.
    :raises ValueError: on a ``data`` entry that is not JSON, or a pickled object with no safe replacement.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as error:
        raise ValueError(f"cannot read {path}: {error}") from error
    if policy not in algo_class.policy_aliases:
        raise ValueError(f"{path}: unknown policy {policy!r} for {algo_class.__name__}; valid: {sorted(algo_class.policy_aliases)}")
    neutral: dict[str, Any] = {
        "policy_class": algo_class.policy_aliases[policy],
        "lr_schedule": lambda _: 0.0,
        "clip_range": 0.2,
        "clip_range_vf": None,
        "train_freq": 1,
        "action_noise": None,
        "replay_buffer_class": None,
        "rollout_buffer_class": None,
        "_last_obs": None,
        "_last_episode_starts": None,
        "_last_original_obs": None,
        "_last_lstm_states": None,
        "ep_info_buffer": None,
        "ep_success_buffer": None,
    }
    custom: dict[str, Any] = {}
    for key, value in data.items():
        if not (isinstance(value, dict) and ":serialized:" in value):
            continue
        if key in ("observation_space", "action_space"):
            custom[key] = _box(value, key)
        elif key in neutral:
            custom[key] = neutral[key]
        else:
            raise ValueError(f"{path}: its data holds a pickled {key!r}, which this loader does not replace (nothing is unpickled)")
    return custom


def load_model(algo_class: Any, path: Path, policy: str) -> Any:
    """Load ``model.zip`` with SB3 on the CPU, unpickling nothing (:func:`safe_custom_objects`).

    :param algo_class: the SB3 class.
    :param path: the ``model.zip``.
    :param policy: the policy's alias.
    """
    return algo_class.load(path, device="cpu", custom_objects=safe_custom_objects(path, algo_class, policy))


def trained_seeds(parent: Path) -> list[int]:
    """The seeds ``k`` whose ``parent/seed<k>`` holds a finished model, ascending.

    :param parent: a grid's folder (``backlash train --seeds ... --out parent``).
    """
    if not parent.is_dir():
        return []
    found = (re.fullmatch(r"seed(\d+)", path.name) for path in parent.iterdir() if holds_model(path))
    return sorted(int(match.group(1)) for match in found if match)


def run_fields(
    algo: str, env_id: str, seed: int, budget: int, wall: float, command: str | None, resumed_from: int | None = None, **extra: Any
) -> dict[str, Any]:
    """A trained run's own metadata, before the settings' and the files': what ran, for how long.

    :param algo: the algorithm.
    :param env_id: the id trained on.
    :param seed: the seed.
    :param budget: env steps.
    :param wall: the run's wall time, s (a resumed run's includes its earlier part).
    :param command: the command line (default: this process's).
    :param resumed_from: the checkpoint's step a resumed run started from.
    :param extra: further fields (a compiled program's ``trained_with_seeds``).
    """
    fields = {
        "algo": algo,
        "env_id": env_id,
        "command": command if command is not None else " ".join(sys.argv),
        "seed": seed,
        "timesteps": budget,
        "wall_time_s": round(wall, 1),
        **extra,
    }
    return fields | ({"resumed_from_step": int(resumed_from)} if resumed_from is not None else {})


def current_commit() -> str:
    """The git commit of this checkout, or ``unknown`` (no git, or not a checkout)."""
    try:
        result = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return result.stdout.strip() if result.returncode == 0 else "unknown"


def json_ready(value: Any) -> Any:
    """``value`` with every non-finite float of its nested dictionaries as ``None``: JSON has no NaN, and
    a metric that is undefined (an episode shorter than t_ss) is written as null.

    :param value: a float, a dictionary of them, or anything else (returned as it is).
    """
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
