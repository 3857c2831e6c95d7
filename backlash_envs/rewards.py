"""The tracking reward: bounded in [0, 1] every step, so that ending an episode never pays."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from backlash_envs.checks import check_finite, check_positive


@dataclass(frozen=True)
class TrackingReward:
    """``r = 1 / (1 + (e / error_scale)^2) * (1 - chatter_weight * min(|v_k - v_{k-1}| / (dt chatter_scale), 1))``.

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
        weight = check_finite("chatter_weight", self.chatter_weight)
        if not 0.0 <= weight <= 1.0:
            raise ValueError(f"chatter_weight must be in [0, 1], got {weight!r}")

    @classmethod
    def from_spec(cls, spec: TrackingReward | Mapping[str, float] | None) -> TrackingReward:
        """Build from ``None`` (defaults), a mapping of the weights or an instance.

        :param spec: the reward specification.
        :raises ValueError: on unknown keys or invalid weights.
        """
        if spec is None:
            return cls()
        if isinstance(spec, cls):
            return spec
        if not isinstance(spec, Mapping):
            raise ValueError(f"reward must be a mapping of error_scale, chatter_weight, chatter_scale, got {spec!r}")
        unknown = set(spec) - {"error_scale", "chatter_weight", "chatter_scale"}
        if unknown:
            raise ValueError(f"reward has unknown keys {sorted(unknown)}; accepted: error_scale, chatter_weight, chatter_scale")
        return cls(**spec)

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
