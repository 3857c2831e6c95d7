"""A trained SB3 model behind the baselines' interface: raw env observations in, env actions out."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.config import check_algo
from agents.common.deterministic_forward import deterministic_forward, recurrent_deterministic_forward
from agents.common.model_files import (
    LEGACY_STATS_FILE,
    METADATA_FILE,
    MODEL_FILE,
    STATS_FILE,
    check_files,
    load_model,
    read_normalization,
    trained_seeds,
)


def algorithm_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib) class of ``algo``.

    :param algo: ``ppo``, ``sac``, ``td3`` or ``ppo_lstm`` (sb3-contrib's ``RecurrentPPO``, RL Zoo's name).
    """
    from stable_baselines3 import PPO, SAC, TD3

    if check_algo(algo) == "ppo_lstm":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    return {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]


def observation_scaling(normalizer: Any, size: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    """``(mean, var, clip_obs, epsilon)`` of a ``VecNormalize``, copied; the identity when it does
    not normalise observations (``norm_obs=False``) or when there is none.

    :param normalizer: the run's ``VecNormalize``, or any ``VecEnv``.
    :param size: the observation's length.
    """
    if not getattr(normalizer, "norm_obs", False):
        return np.zeros(size), np.ones(size), np.inf, 0.0
    rms = normalizer.obs_rms
    return rms.mean.copy(), rms.var.copy(), float(normalizer.clip_obs), float(normalizer.epsilon)


@contextmanager
def one_torch_thread(if_imported: bool = False) -> Iterator[None]:
    """Run inference on one torch thread, restoring the count after: small MLPs on small batches are
    fastest so (threads contend with each other and with the env), and independent jobs run in
    parallel as processes instead (:mod:`agents.executors`).

    :param if_imported: do nothing unless torch is imported already (the policies were loaded and
        none of them uses torch: a controller's run never imports it).
    """
    if if_imported and "torch" not in sys.modules:
        yield
        return
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def is_recurrent(model: Any) -> bool:
    """Whether ``model`` carries a recurrent state between steps (``RecurrentPPO``).

    :param model: an SB3 model.
    """
    return hasattr(model.policy, "lstm_actor")


class AgentPolicy:
    """Normalises observations with the statistics saved at training, asks the model, and maps its
    action from [-1, 1] back to ``[-v_max, v_max]``.

    :param model: the SB3 model.
    :param obs_mean: observation mean of the normalisation.
    :param obs_var: observation variance of the normalisation.
    :param clip_obs: the normalised observation's bound.
    :param epsilon: added to the variance.
    :param v_max: the env's action bound.
    :param metadata: how the model was made.
    """

    def __init__(
        self, model: Any, obs_mean: np.ndarray, obs_var: np.ndarray, clip_obs: float, epsilon: float, v_max: float, metadata: dict[str, Any]
    ) -> None:
        self.model, self.metadata = model, metadata
        self._mean, self._scale = obs_mean, 1.0 / np.sqrt(obs_var + epsilon)
        self._clip, self.v_max = clip_obs, v_max
        # A recurrent model's LSTM state, one row per observation of the current batch.
        self._recurrent: Any = None
        self._rows: int | None = None
        # The deterministic action without SB3's per-step overhead, where the policy allows it.
        self._deterministic = None if is_recurrent(model) else deterministic_forward(model.policy)
        self._recurrent_step = recurrent_deterministic_forward(model.policy) if is_recurrent(model) else None

    @classmethod
    def load(cls, folder: str | Path) -> AgentPolicy:
        """Load a model folder written by ``backlash train``.

        :param folder: holds ``model.zip``, ``normalization.json`` and ``metadata.json`` (with every
            file's SHA-256, checked before anything is read; :mod:`agents.common.model_files`).
        :raises FileNotFoundError: naming a missing file.
        :raises ValueError: naming a file that cannot be read.
        """
        folder = Path(folder)
        if not (folder / STATS_FILE).is_file() and (folder / LEGACY_STATS_FILE).is_file():
            raise ValueError(
                f"{folder / LEGACY_STATS_FILE} is a pickle, which this version never loads (it could run code); "
                f"the folder needs {STATS_FILE}: retrain it with this version of backlash train"
            )
        if not (folder / MODEL_FILE).is_file() and (seeds := trained_seeds(folder)):
            raise FileNotFoundError(
                f"{folder} is a grid written by backlash train --seeds (seeds {', '.join(map(str, seeds))}), not a model folder: "
                f"name one seed's folder, e.g. {folder / f'seed{seeds[0]}'}"
            )
        for name in (MODEL_FILE, STATS_FILE, METADATA_FILE):
            if not (folder / name).is_file():
                raise FileNotFoundError(f"model file missing: {folder / name}")
        try:
            metadata = json.loads((folder / METADATA_FILE).read_text())
            algo = check_algo(metadata["algo"])
        except (ValueError, KeyError, TypeError) as error:
            raise ValueError(f"cannot read {folder / METADATA_FILE}: {error}") from error
        check_files(folder, metadata)
        try:
            model = load_model(algorithm_class(algo), folder / MODEL_FILE, metadata.get("policy", "MlpPolicy"))
        except Exception as error:  # SB3 raises many kinds on a corrupt zip
            raise ValueError(f"cannot load model {folder / MODEL_FILE}: {error}") from error
        scaling = read_normalization(folder / STATS_FILE, int(model.observation_space.shape[0]))
        return cls(model, *scaling, float(metadata["v_max"]), metadata)

    def reset(self) -> None:
        """Forget the recurrent state (``ppo_lstm``); the MLP policies have none."""
        self._recurrent = None

    def raw_action(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> np.ndarray:
        """The model's action in [-1, 1] for raw observations (normalised here).

        :param observation: shape ``(obs_dim,)`` or ``(N, obs_dim)``.
        :param state: passed to the model.
        :param episode_start: passed to the model.
        :param deterministic: use the mean action.
        """
        obs = np.asarray(observation, dtype=np.float64)
        normalised = np.clip((obs - self._mean) * self._scale, -self._clip, self._clip).astype(np.float32)
        if not is_recurrent(self.model):
            return np.clip(self._feed_forward(normalised, deterministic), -1.0, 1.0)
        # The policy keeps its LSTM state per row, as the baselines keep theirs; a new batch layout starts afresh.
        rows = 1 if obs.ndim == 1 else obs.shape[0]
        if rows != self._rows:
            self._recurrent, self._rows, episode_start = None, rows, np.ones(rows, dtype=bool)
        starts = np.zeros(rows, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool).reshape(rows)
        batch = normalised.reshape(rows, -1)
        if deterministic and self._recurrent_step is not None:
            action = self._recurrent_action(batch, starts)
        else:
            state = None if self._recurrent is None else tuple(np.asarray(part) for part in self._recurrent)
            action, self._recurrent = self.model.predict(batch, state=state, episode_start=starts, deterministic=deterministic)
        return np.clip(action, -1.0, 1.0).reshape((1,) if obs.ndim == 1 else (rows, 1))

    def _recurrent_action(self, batch: np.ndarray, starts: np.ndarray) -> np.ndarray:
        # RecurrentPPO's predict, one step, its LSTM states kept as tensors (the same arithmetic).
        import torch

        policy = self.model.policy
        if policy.training:
            policy.set_training_mode(False)
        assert self._recurrent_step is not None
        if self._recurrent is not None and not isinstance(self._recurrent[0], torch.Tensor):
            self._recurrent = tuple(torch.as_tensor(state, dtype=torch.float32) for state in self._recurrent)
        with torch.no_grad():
            output, self._recurrent = self._recurrent_step(torch.as_tensor(batch), self._recurrent, torch.as_tensor(starts))
        action = output.numpy().reshape(-1, *self.model.action_space.shape)
        return np.clip(action, self.model.action_space.low, self.model.action_space.high)

    def _feed_forward(self, normalised: np.ndarray, deterministic: bool) -> np.ndarray:
        # SB3's ``predict`` without its per-call overhead (the training-mode switch, the space
        # checks, and for a deterministic action the distribution: agents.common.deterministic_forward),
        # the same arithmetic: the policy's ``_predict``, then its squash or clip.
        import torch

        policy = self.model.policy
        if policy.training:
            policy.set_training_mode(False)
        batch = torch.as_tensor(normalised.reshape(-1, *self.model.observation_space.shape))
        with torch.no_grad():
            output = (
                self._deterministic(batch)
                if deterministic and self._deterministic is not None
                else policy._predict(batch, deterministic=deterministic)
            )
        action = output.numpy().reshape(-1, *self.model.action_space.shape)
        action = policy.unscale_action(action) if policy.squash_output else np.clip(action, self.model.action_space.low, self.model.action_space.high)
        return action if normalised.ndim == 2 else action[0]

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """SB3's ``predict`` on raw env observations.

        :param observation: shape ``(obs_dim,)`` or ``(N, obs_dim)``.
        :param state: passed to the model.
        :param episode_start: passed to the model.
        :param deterministic: use the mean action.
        :return: env actions of shape ``(1,)`` or ``(N, 1)``, and the model's state.
        """
        return (self.raw_action(observation, state, episode_start, deterministic) * self.v_max).astype(np.float32), None
