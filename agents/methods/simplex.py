"""A simplex architecture: a learned policy drives while the tracking error stays in a bound, and a
proven controller takes over when it leaves it (Sha, "Using simplicity to control complexity",
IEEE Software 2001; Seto et al., 1998).

The fallback (``scheme1_aw`` by default) runs on every step, whoever drives, so that its adaptive
state follows the plant and it is ready when it takes over. The supervisor hands over when
``|e| > bound`` and hands back once ``|e| <= back * bound`` has held for ``dwell`` seconds
(hysteresis, so that it does not chatter between the two). Its settings are chosen on the
``validation`` list only (``agents/hyperparams/simplex_sac.yml`` records how).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from backlash_envs.checks import check_positive


class SimplexPolicy:
    """``predict`` of the learned policy, or of the fallback controller, row by row.

    :param learned: the learned policy (any ``predict`` on raw observations).
    :param fallback: the controller that takes over (a baseline built for the env).
    :param e_index: the position of ``e`` in the observation.
    :param dt: the control period, s.
    :param bound: the error bound that triggers the hand-over, > 0.
    :param back: the share of ``bound`` under which the learned policy gets the wheel back, in (0, 1].
    :param dwell: how long the error must stay under ``back * bound`` before it does, s, >= 0.
    :param metadata: the learned policy's metadata (how it was made), with the supervisor's settings added.
    """

    def __init__(
        self,
        learned: Any,
        fallback: Any,
        e_index: int,
        dt: float,
        bound: float,
        back: float = 0.5,
        dwell: float = 1.0,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        self.learned, self.fallback, self.e_index = learned, fallback, int(e_index)
        self.bound = check_positive("bound", bound)
        if not 0.0 < back <= 1.0:
            raise ValueError(f"back must be in (0, 1], got {back!r}")
        if dwell < 0.0:
            raise ValueError(f"dwell must be >= 0 s, got {dwell!r}")
        self.back, self.dwell_steps = float(back), int(round(dwell / dt))
        self.metadata = {**(metadata or {}), "supervisor": {"fallback": type(fallback).__name__, "bound": bound, "back": back, "dwell": dwell}}
        self._fallback_on: np.ndarray | None = None
        self._calm: np.ndarray | None = None
        #: What the fallback was built from: supervisors of one key may share one fallback over all
        #: their rows (:class:`agents.evaluation.policies.StackedPolicy`); ``None``: never.
        self.base_key: Any = None

    @property
    def base(self) -> Any:
        """The fallback: the base the supervisor runs on every step (:meth:`before_base`)."""
        return self.fallback

    def reset(self) -> None:
        """Reset both policies and give every row to the learned one."""
        for policy in (self.learned, self.fallback):
            if hasattr(policy, "reset"):
                policy.reset()
        self._fallback_on = self._calm = None

    @property
    def fallback_active(self) -> np.ndarray | None:
        """Per row of the current batch, whether the fallback drives."""
        return self._fallback_on

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action of whichever policy drives each row.

        :param observation: shape ``(obs_dim,)`` or ``(N, obs_dim)``.
        :param state: unused (both policies keep their own).
        :param episode_start: which rows start an episode (they start with the learned policy).
        :param deterministic: passed to the learned policy.
        """
        obs, starts, _ = self.before_base(observation, episode_start)
        fallback, _ = self.fallback.predict(obs, episode_start=starts)
        action = self.after_base((obs, starts), fallback, deterministic)
        return (action if np.ndim(observation) == 2 else action[0]), None

    def before_base(self, observation: Any, episode_start: Any = None) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The first half of :meth:`predict`: rows that start an episode go to the learned policy,
        and what the fallback is asked on.

        :param observation: shape ``(obs_dim,)`` or ``(N, obs_dim)``.
        :param episode_start: which rows start an episode.
        :return: the fallback's observations ``(N, obs_dim)``, its episode-start flags, and the context of :meth:`after_base`.
        """
        obs = np.atleast_2d(np.asarray(observation, dtype=np.float32))
        rows = obs.shape[0]
        starts = np.ones(rows, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool).reshape(rows)
        if self._fallback_on is None or self._fallback_on.shape != (rows,):
            self._fallback_on, self._calm, starts = np.zeros(rows, dtype=bool), np.zeros(rows, dtype=np.int64), np.ones(rows, dtype=bool)
        assert self._calm is not None
        self._fallback_on[starts], self._calm[starts] = False, 0
        return obs, starts, (obs, starts)

    def after_base(self, context: tuple[np.ndarray, np.ndarray], fallback: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The second half of :meth:`predict`: each row's action, ``(N, 1)``, from the fallback's.

        :param context: the observations and flags :meth:`before_base` returned.
        :param fallback: the fallback's actions on them.
        :param deterministic: passed to the learned policy.
        """
        obs, starts = context
        rows = obs.shape[0]
        assert self._fallback_on is not None and self._calm is not None
        learned, _ = self.learned.predict(obs, episode_start=starts, deterministic=deterministic)
        error = np.abs(obs[:, self.e_index])
        # Hand over outside the bound; hand back after dwell_steps within back * bound.
        self._calm = np.where(error <= self.back * self.bound, self._calm + 1, 0)
        self._fallback_on = np.where(self._fallback_on, self._calm <= self.dwell_steps, error > self.bound)
        return np.where(self._fallback_on[:, None], np.reshape(fallback, (rows, 1)), np.reshape(learned, (rows, 1))).astype(np.float32)
