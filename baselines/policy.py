"""The policy interface shared by every baseline, as Stable-Baselines3 has it.

A controller is written once over components (floats for one observation, arrays over the batch
for many); :class:`BaselinePolicy` reads the observation by name, keeps one adaptive state per
row, resets rows on ``episode_start`` and answers ``predict``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from backlash_envs.array_ops import SCALAR

State = dict[str, list[Any]]


@dataclass(frozen=True)
class EnvFacts:
    """What a controller may know of the env it is built for.

    :param env_id: the registered id (``None`` for an env made without ``gym.make``).
    :param obs_names: the observation's entry names.
    :param n: the plant's order.
    :param dt: the control period, s.
    :param v_max: the action bound.
    :param ratio: the nominal slope ratio ``r = m_r / m_l`` (Assumption 2).
    """

    env_id: str | None
    obs_names: tuple[str, ...]
    n: int
    dt: float
    v_max: float
    ratio: float

    @classmethod
    def of(cls, env: Any) -> EnvFacts:
        """Read the facts from a Gymnasium env (wrapped or not), a vector env or an SB3 ``VecEnv``.

        :param env: the env.
        :raises ValueError: if it is not a backlash env.
        """
        base = unwrapped_env(env)
        if not hasattr(base, "obs_names") or not hasattr(base, "plant"):
            raise ValueError(f"a baseline needs a backlash env (with obs_names and a plant), got {env!r}")
        spec = getattr(base, "spec", None)
        return cls(
            env_id=None if spec is None else spec.id,
            obs_names=tuple(base.obs_names),
            n=base.plant.n,
            dt=float(base.dt),
            v_max=float(base.v_max),
            ratio=float(base.nominal_backlash.ratio),
        )


def unwrapped_env(env: Any) -> Any:
    """The backlash env behind ``env``: the batched env behind the SB3 adapter, the first env of a
    ``SyncVectorEnv`` or an SB3 ``DummyVecEnv``, or ``env.unwrapped``.

    :param env: a Gymnasium env or vector env, or an SB3 ``VecEnv``.
    """
    if hasattr(env, "env_method"):  # a Stable-Baselines3 VecEnv
        return env.get_attr("unwrapped", [0])[0]
    if hasattr(env, "envs"):  # a Gymnasium SyncVectorEnv
        return env.envs[0].unwrapped
    return getattr(env, "unwrapped", env)


class BaselinePolicy(ABC):
    """``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, None)``.

    Subclasses name the observation entries they read, give their initial adaptive state, and
    implement :meth:`control`.

    :param facts: the env's facts.
    :raises ValueError: if the observation lacks an entry the controller needs.
    """

    def __init__(self, facts: EnvFacts) -> None:
        self.facts = facts
        missing = [name for name in self.required_entries() if name not in facts.obs_names]
        if missing:
            raise ValueError(f"{type(self).__name__} needs observation entries {missing}, missing from {list(facts.obs_names)}")
        self._index = {name: facts.obs_names.index(name) for name in self.required_entries()}
        self._initial = self.initial_state()
        self._state: State = {}
        self._layout: tuple[bool, int] | None = None
        self._failed = np.zeros(0, dtype=bool)
        self.failure_reasons: dict[int, str] = {}

    def required_entries(self) -> list[str]:
        """The observation entries the controller reads (default: states and ``yr, yr_d1``)."""
        return [f"x{i + 1}" for i in range(self.facts.n)] + ["yr", "yr_d1"]

    def initial_state(self) -> dict[str, list[float]]:
        """The adaptive state at an episode's start (default: none)."""
        return {}

    @abstractmethod
    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        """The actuator input for one observation (floats) or a batch (arrays); updates ``state`` in place.

        :param obs: the required entries by name.
        :param state: the adaptive state, updated in place.
        :param xp: the array namespace.
        """

    def reset(self) -> None:
        """Reset the adaptive state of every row."""
        self._layout = None

    @property
    def failed(self) -> np.ndarray:
        """Per row of the current batch, whether the controller gave up on it (its action is then 0
        until the row is reset); :attr:`failure_reasons` says why, by row."""
        return self._failed.copy()

    def fail_rows(self, mask: Any, reason: str) -> None:
        """Give up on the rows of ``mask`` of a batch: the others go on.

        :param mask: per row.
        :param reason: what went wrong, kept in :attr:`failure_reasons`.
        """
        new = np.asarray(mask, dtype=bool) & ~self._failed
        for i in np.flatnonzero(new):
            self.failure_reasons[int(i)] = reason
        self._failed |= new

    def adaptive_state(self) -> dict[str, np.ndarray]:
        """A copy of the current adaptive state: per key, shape ``(components,)`` or ``(components, N)``."""
        return {key: np.array(values, dtype=np.float64) for key, values in self._state.items()}

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The action for an observation of shape ``(obs_dim,)`` or a batch ``(N, obs_dim)``.

        :param observation: raw env observation(s).
        :param state: ignored (the adaptive state lives in the policy, one per row).
        :param episode_start: per-row flags; a true flag resets that row first.
        :param deterministic: ignored (the controllers are deterministic).
        :return: the action, shape ``(1,)`` or ``(N, 1)``, float32, and ``None``.
        :raises ValueError: on a wrong shape or a non-finite observation.
        """
        obs = observation if isinstance(observation, np.ndarray) else np.asarray(observation, dtype=np.float64)
        width = len(self.facts.obs_names)
        if obs.ndim not in (1, 2) or obs.shape[-1] != width:
            raise ValueError(f"observation must have shape ({width},) or (N, {width}), got {obs.shape}")
        single = obs.ndim == 1
        rows = 1 if single else obs.shape[0]
        values = obs.tolist() if single else obs.astype(np.float64)
        if not (all(map(math.isfinite, values)) if single else np.isfinite(values).all()):
            raise ValueError("observation must be finite")
        if self._layout != (single, rows):
            self._state = self._fresh_state(single, rows)
            self._layout = (single, rows)
            self._failed, self.failure_reasons = np.zeros(0 if single else rows, dtype=bool), {}
        elif episode_start is not None:
            self._reset_rows(np.asarray(episode_start, dtype=bool).reshape(-1), single)
        bound = self.facts.v_max
        if single:
            v = self.control({name: values[i] for name, i in self._index.items()}, self._state, SCALAR)
            if not math.isfinite(v):
                raise FloatingPointError(f"{type(self).__name__} computed a non-finite input v = {v}")
            return np.array([min(max(v, -bound), bound)], dtype=np.float32), None
        with np.errstate(all="ignore"):
            v = self.control({name: values[:, i] for name, i in self._index.items()}, self._state, np) + np.zeros(rows)
        self.fail_rows(~np.isfinite(v), f"{type(self).__name__} computed a non-finite input v")
        v = np.where(self._failed, 0.0, v)
        return np.clip(v, -bound, bound).astype(np.float32).reshape(rows, 1), None

    def _fresh_state(self, single: bool, rows: int) -> State:
        if single:
            return {key: list(values) for key, values in self._initial.items()}
        return {key: [np.full(rows, value) for value in values] for key, values in self._initial.items()}

    def _reset_rows(self, mask: np.ndarray, single: bool) -> None:
        if not mask.any():
            return
        if single:
            self._state = self._fresh_state(True, 1)
            return
        self._failed &= ~mask
        for i in np.flatnonzero(mask):
            self.failure_reasons.pop(int(i), None)
        for key, values in self._initial.items():
            for component, value in zip(self._state[key], values):
                component[mask] = value
