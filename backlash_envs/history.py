"""The observation history of the envs' ``history=K`` option, rebuilt from plain observations.

An agent trained with ``history=K`` sees, after ``e`` and ``v_prev``, the ``e`` and ``v_prev`` of
the K observations before. :class:`ObservationHistory` rebuilds those entries from the stream of
plain observations (``history=0``), one row per env, so that such an agent can act on the plain
env too, and strips them again for a policy that reads only the plain layout.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from backlash_envs.checks import check_int_at_least


class ObservationHistory:
    """Adds and removes the ``e_lag1..K, v_lag1..K`` entries of the observation layout.

    As the envs do, a row's history starts filled with the episode's first ``e`` and ``v = 0``
    and then shifts in the ``e`` and ``v_prev`` of each observation before the current one. The
    rebuilt entries equal the env's own without observation noise (with noise, the env starts
    from the noiseless initial error).

    :param plain_names: ``obs_names`` of the env without history.
    :param history: ``K >= 1``.
    """

    def __init__(self, plain_names: Sequence[str], history: int) -> None:
        self.history = check_int_at_least("history", history, 1)
        names = list(plain_names)
        if "e" not in names or "v_prev" not in names:
            raise ValueError(f"plain_names must name 'e' and 'v_prev', got {names}")
        self._e, self._v = names.index("e"), names.index("v_prev")
        self._at = self._v + 1
        self.plain_size, self.full_size = len(names), len(names) + 2 * self.history
        self._lags: np.ndarray | None = None  # (rows, 2K): e lags, then v lags
        self._previous: np.ndarray | None = None

    def reset(self) -> None:
        """Forget every row's history."""
        self._lags = self._previous = None

    def extend(self, observation: Any, episode_start: Any = None) -> np.ndarray:
        """The observation(s) with the history entries inserted after ``v_prev``.

        :param observation: plain observation(s), ``(plain_size,)`` or ``(N, plain_size)``.
        :param episode_start: per-row flags; a true flag (or a new batch size) starts that row afresh.
        :raises ValueError: on an observation of another size.
        """
        obs = np.asarray(observation, dtype=np.float32)
        if obs.shape[-1] != self.plain_size or obs.ndim not in (1, 2):
            raise ValueError(f"observation must have shape ({self.plain_size},) or (N, {self.plain_size}), got {obs.shape}")
        rows = obs.reshape(-1, self.plain_size)
        k = self.history
        starts = np.zeros(len(rows), dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool).reshape(-1)
        if self._lags is None or self._previous is None or len(self._lags) != len(rows):
            self._lags, starts = np.zeros((len(rows), 2 * k), dtype=np.float32), np.ones(len(rows), dtype=bool)
        else:
            shifted = self._lags.copy()
            shifted[:, 1:k], shifted[:, 0] = self._lags[:, : k - 1], self._previous[:, self._e]
            shifted[:, k + 1 :], shifted[:, k] = self._lags[:, k:-1], self._previous[:, self._v]
            self._lags = shifted
        self._lags[starts, :k] = rows[starts, self._e, None]
        self._lags[starts, k:] = 0.0
        self._previous = rows.copy()
        full = np.concatenate([rows[:, : self._at], self._lags, rows[:, self._at :]], axis=1)
        return full[0] if obs.ndim == 1 else full

    def strip(self, observation: Any) -> np.ndarray:
        """The plain observation(s): the history entries removed.

        :param observation: observation(s) with history, ``(full_size,)`` or ``(N, full_size)``.
        :raises ValueError: on an observation of another size.
        """
        obs = np.asarray(observation, dtype=np.float32)
        if obs.shape[-1] != self.full_size:
            raise ValueError(f"observation must have {self.full_size} entries, got shape {obs.shape}")
        return np.delete(obs, np.s_[self._at : self._at + 2 * self.history], axis=-1)
