"""The tracking rewards, each bounded in [0, 1] every step, so that ending an episode never pays:
:class:`LogTrackingReward` (the v1 ids' and the env's default) and :class:`TrackingReward` (v0's)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backlash_envs.checks import check_finite, check_positive


@dataclass(frozen=True)
class TrackingReward:
    """The v0 ids' reward. ``r = 1 / (1 + (e / error_scale)^2) * (1 - chatter_weight * min(|v_k - v_{k-1}| / (dt chatter_scale), 1))``.

    Both factors lie in [0, 1], so every step of an episode pays ``r >= 0`` and a diverged step pays
    0: ending early never beats staying alive. The defaults are the benchmark's reward, chosen so
    that smooth, accurate control pays:

    - ``error_scale = 0.02``: the tracking factor is 0.8 at ``|e| = 0.01`` and 0.5 at 0.02, so the
      reward still has a slope in the 0.01 to 0.02 band where the paper's controllers sit (with 0.1
      it is 0.96 at 0.02, and the last centimetres hardly pay).
    - ``chatter_weight = 0.5``, ``chatter_scale = 1000`` /s: the rate of ``v`` costs up to half the
      reward. Bang-bang control at ``+-v_max`` (``|v'|`` about 1e4 /s) loses half of every step; a
      smooth tracker of the sine (``|v'|`` of 20 to 50 /s) loses 1 to 2.5 %; one jump across the
      7-wide gap in a step (700 /s) costs 35 % of that step. Measured on 30 validation scenarios
      (mean reward per step): the oracle 0.98, ``scheme1_aw`` 0.70, PID 0.64 to 0.72, and the first
      shipped PPO, which tracks the arm well by chattering, 0.60 (0.89 under the old 0.1 / 0.1 / 50).

    :param error_scale: the error at which the tracking factor is 1/2, > 0.
    :param chatter_weight: the largest share of the reward lost to chattering, in [0, 1].
    :param chatter_scale: the input rate (units of ``v`` per second) that costs the full share, > 0.
    """

    error_scale: float = 0.02
    chatter_weight: float = 0.5
    chatter_scale: float = 1000.0

    def __post_init__(self) -> None:
        check_positive("error_scale", self.error_scale)
        check_positive("chatter_scale", self.chatter_scale)
        _check_weight(self.chatter_weight)

    def __call__(self, e: Any, dv: Any, dt: float, xp: Any) -> Any:
        """The reward for tracking error ``e`` and input change ``dv`` over one period ``dt``.

        :param e: tracking error ``x_1 - y_r``.
        :param dv: ``v_k - v_{k-1}``.
        :param dt: the control period.
        :param xp: the array namespace.
        """
        ratio = e / self.error_scale
        chatter = xp.minimum(xp.abs(dv) / (dt * self.chatter_scale), 1.0)
        return (1.0 - self.chatter_weight * chatter) / (1.0 + ratio * ratio)


#: The keys of a v1 reward's mapping.
LOG_KEYS = ("error_floor", "error_ceiling", "chatter_weight", "chatter_scale")
#: The keys of a v0 reward's mapping.
RATIONAL_KEYS = ("error_scale", "chatter_weight", "chatter_scale")


@dataclass(frozen=True)
class LogTrackingReward:
    """The v1 ids' reward: ``r = a(e) * (1 - chatter_weight * min(|v_k - v_{k-1}| / (dt chatter_scale), 1))``
    with the accuracy ``a(e) = log(1 + error_ceiling / (|e| + error_floor)) / log(1 + error_ceiling / error_floor)``.

    ``a`` falls from 1 at ``e = 0`` to 0 as ``|e|`` grows, by about the same step per decade of ``|e|``
    between the floor and the ceiling (1/6 with the defaults): halving the error pays as much at
    1e-4 as at 1e-2, so an accurate policy earns more than a merely good one, where v0's reward
    (:class:`TrackingReward`) was flat below ``|e|`` of about 0.005. The chatter factor is v0's, in
    tv_rate's units (``|v_k - v_{k-1}| / dt`` per step, whose mean over an episode is its tv_rate).
    Both factors lie in [0, 1] and a diverged step pays 0: ending early never pays.

    The defaults were chosen on the validation list only (``python benchmarks/reward_ranking.py
    --version v0 --reward v1``: every baseline and shipped agent on v0's trajectories, a grid of the
    four weights, the largest smallest margin kept), so that of two policies where one has at most
    half the other's rmse_ss IQM (failures counted) and at most 1.5x its median tv_rate, the more
    accurate one earns the higher mean reward per step; v0's reward ordered two such pairs the other
    way there (``nmpc`` and ``adaptive_nmpc`` behind SAC on Example 1). ``backlash compare`` checks the
    rule on every test table it writes (``reward_ranking.md``).

    - ``error_floor = 1e-6``, ``error_ceiling = 1``: a slope at every decade of ``|e|`` from 1e-5
      (``a = 0.83``) to 0.1 (``a = 0.17``); ``a = 0.5`` at 1e-3.
    - ``chatter_weight = 0.5``, ``chatter_scale = 1000`` /s: v0's chatter factor, unchanged (bang-bang
      control at ``+-v_max`` loses half of every step, a smooth tracker of the sine 1 to 2.5 %).

    :param error_floor: the error below which accuracy stops paying, > 0.
    :param error_ceiling: the error above which accuracy pays little, > ``error_floor``.
    :param chatter_weight: the largest share of the reward lost to chattering, in [0, 1].
    :param chatter_scale: the input rate (units of ``v`` per second) that costs the full share, > 0.
    """

    error_floor: float = 1e-6
    error_ceiling: float = 1.0
    chatter_weight: float = 0.5
    chatter_scale: float = 1000.0
    #: ``log(1 + error_ceiling / error_floor)``, once (NumPy's bits, as each step computed it before):
    #: a leaf of the JAX env's params like the weights it is made of.
    normaliser: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_positive("error_floor", self.error_floor)
        check_positive("error_ceiling", self.error_ceiling)
        if self.error_ceiling <= self.error_floor:
            raise ValueError(f"error_ceiling must be > error_floor = {self.error_floor!r}, got {self.error_ceiling!r}")
        check_positive("chatter_scale", self.chatter_scale)
        _check_weight(self.chatter_weight)
        object.__setattr__(self, "normaliser", float(np.log1p(self.error_ceiling / self.error_floor)))

    def __call__(self, e: Any, dv: Any, dt: float, xp: Any) -> Any:
        """The reward for tracking error ``e`` and input change ``dv`` over one period ``dt``.

        :param e: tracking error ``x_1 - y_r``.
        :param dv: ``v_k - v_{k-1}``.
        :param dt: the control period.
        :param xp: the array namespace.
        """
        accuracy = xp.log1p(self.error_ceiling / (xp.abs(e) + self.error_floor)) / self.normaliser
        chatter = xp.minimum(xp.abs(dv) / (dt * self.chatter_scale), 1.0)
        return accuracy * (1.0 - self.chatter_weight * chatter)


#: A reward: v1's, v0's, or a user's with the same call.
Reward = LogTrackingReward | TrackingReward


def make_reward(spec: Reward | Mapping[str, float] | None) -> Reward:
    """The reward of the env's ``reward`` keyword.

    :param spec: ``None`` (v1's :class:`LogTrackingReward` with its defaults), an instance, or a
        mapping of one form's weights: of :data:`LOG_KEYS` (v1's form) or of :data:`RATIONAL_KEYS`
        (v0's, :class:`TrackingReward`); a mapping of the chatter weights alone is v1's.
    :raises ValueError: on unknown or mixed keys, or invalid weights, naming them.
    """
    if spec is None:
        return LogTrackingReward()
    if isinstance(spec, (LogTrackingReward, TrackingReward)):
        return spec
    if not isinstance(spec, Mapping):
        raise ValueError(f"reward must be a mapping of {', '.join(LOG_KEYS)} (or v0's {', '.join(RATIONAL_KEYS)}), got {spec!r}")
    if set(spec) <= set(LOG_KEYS):
        return LogTrackingReward(**spec)
    if set(spec) <= set(RATIONAL_KEYS):
        return TrackingReward(**spec)
    unknown = sorted(set(spec) - set(LOG_KEYS) - set(RATIONAL_KEYS))
    if unknown:
        raise ValueError(f"reward has unknown keys {unknown}; accepted: {', '.join(LOG_KEYS)} (v1) or {', '.join(RATIONAL_KEYS)} (v0)")
    raise ValueError(f"reward mixes v1's keys ({', '.join(LOG_KEYS)}) with v0's error_scale: give one form's")


def _check_weight(weight: float) -> None:
    if not 0.0 <= check_finite("chatter_weight", weight) <= 1.0:
        raise ValueError(f"chatter_weight must be in [0, 1], got {weight!r}")
