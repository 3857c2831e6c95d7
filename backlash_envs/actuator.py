"""The asymmetric backlash actuator of eq. (2) and its exact zero-order-hold update."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from backlash_envs.checks import check_finite, check_positive


def backlash_update(u_prev: Any, v: Any, m_l: Any, m_r: Any, b_l: Any, b_r: Any, xp: Any = np) -> Any:
    """Advance the backlash by one held input: ``u_k = min(max(u_{k-1}, m_r (v_k - b_r)), m_l (v_k - b_l))``.

    Works elementwise on floats (``xp=SCALAR``) or arrays (``xp=numpy``, the default); every
    argument may be a per-env array.

    :param u_prev: the actuator output before the update, ``u_{k-1}``.
    :param v: the held actuator input ``v_k``.
    :param m_l: left slope, > 0.
    :param m_r: right slope, > 0.
    :param b_l: left intercept, < 0.
    :param b_r: right intercept, > 0.
    :param xp: the array namespace (:data:`backlash_envs.array_ops.SCALAR` or numpy).
    :return: the new output ``u_k``.
    """
    # (2): pushed up by the right line, pushed down by the left one, held in between.
    return xp.minimum(xp.maximum(u_prev, m_r * (v - b_r)), m_l * (v - b_l))


def inverse_command(u_target: Any, u: Any, v_prev: Any, m_l: Any, m_r: Any, b_l: Any, b_r: Any, band: Any, xp: Any = np) -> Any:
    """The input that moves the backlash's output from ``u`` to ``u_target`` in one update (the exact
    inverse of :func:`backlash_update`): ``u_target / m_r + b_r`` to rise (``u_target > u + band``),
    ``u_target / m_l + b_l`` to fall (``u_target < u - band``), and otherwise, to hold ``u``, the point of
    the gap ``[u / m_l + b_l, u / m_r + b_r]`` nearest the last input ``v_prev`` (no needless jump).

    The three cases are blended by their indicators, so that the one function serves floats, NumPy
    and JAX arrays alike, and a non-finite ``u_target`` gives a non-finite input (never a silent hold).
    Every argument may be a per-env array.

    :param u_target: the output wanted after the update.
    :param u: the output now.
    :param v_prev: the last input.
    :param m_l: left slope, > 0.
    :param m_r: right slope, > 0.
    :param b_l: left intercept, < 0.
    :param b_r: right intercept, > 0.
    :param band: the change of output, >= 0, within which the input holds rather than crossing the gap.
    :param xp: the array namespace (:data:`backlash_envs.array_ops.SCALAR`, numpy or ``jax.numpy``).
    """
    hold = xp.minimum(xp.maximum(v_prev, u / m_l + b_l), u / m_r + b_r)
    rising, falling = 1.0 * (u_target > u + band), 1.0 * (u_target < u - band)
    return rising * (u_target / m_r + b_r) + falling * (u_target / m_l + b_l) + (1.0 - rising - falling) * hold


@dataclass(frozen=True)
class AsymmetricBacklash:
    """Parameters of the asymmetric backlash (2): ``u = m_l (v - b_l)`` on the left line,
    ``u = m_r (v - b_r)`` on the right line, ``u`` held in the gap.

    :param m_l: left slope, > 0.
    :param m_r: right slope, > 0.
    :param b_l: left intercept, < 0.
    :param b_r: right intercept, > 0.
    """

    m_l: float = 1.0
    m_r: float = 1.05
    b_l: float = -3.0
    b_r: float = 4.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "m_l", check_positive("m_l", self.m_l))
        object.__setattr__(self, "m_r", check_positive("m_r", self.m_r))
        b_l, b_r = check_finite("b_l", self.b_l), check_finite("b_r", self.b_r)
        if not b_l < 0.0:
            raise ValueError(f"b_l must be < 0, got {b_l!r}")
        if not b_r > 0.0:
            raise ValueError(f"b_r must be > 0, got {b_r!r}")
        object.__setattr__(self, "b_l", b_l)
        object.__setattr__(self, "b_r", b_r)

    @classmethod
    def from_spec(cls, spec: AsymmetricBacklash | Mapping[str, float]) -> AsymmetricBacklash:
        """Build from an instance (returned as is) or a mapping with all four keys ``m_l, m_r, b_l, b_r``.

        :param spec: an :class:`AsymmetricBacklash` or a mapping of its four parameters.
        :raises ValueError: on unknown or missing keys, or invalid values.
        """
        if isinstance(spec, cls):
            return spec
        if not isinstance(spec, Mapping):
            raise ValueError(f"backlash must be a mapping of m_l, m_r, b_l, b_r or an AsymmetricBacklash, got {spec!r}")
        unknown = set(spec) - {"m_l", "m_r", "b_l", "b_r"}
        if unknown:
            raise ValueError(f"backlash has unknown keys {sorted(unknown)}; accepted: m_l, m_r, b_l, b_r")
        missing = [key for key in ("m_l", "m_r", "b_l", "b_r") if key not in spec]
        if missing:
            raise ValueError(f"backlash lacks {missing}: a mapping gives all of m_l, m_r, b_l, b_r (or pass an AsymmetricBacklash)")
        return cls(**spec)

    @property
    def ratio(self) -> float:
        """The slope ratio ``r = m_r / m_l`` (Assumption 2 grants it to Scheme I)."""
        return self.m_r / self.m_l

    @property
    def intersection(self) -> float:
        """``v* = (m_r b_r - m_l b_l) / (m_r - m_l)``, where the two lines meet; ``inf`` if parallel."""
        if self.m_r == self.m_l:
            return math.inf
        return (self.m_r * self.b_r - self.m_l * self.b_l) / (self.m_r - self.m_l)

    @property
    def v_bound(self) -> float:
        """``M = |v*|``, the input bound of Assumption 1."""
        return abs(self.intersection)

    def update(self, u_prev: Any, v: Any, xp: Any = np) -> Any:
        """:func:`backlash_update` with these parameters.

        :param u_prev: the output before the update.
        :param v: the held input.
        :param xp: the array namespace.
        """
        return backlash_update(u_prev, v, self.m_l, self.m_r, self.b_l, self.b_r, xp)

    def as_dict(self) -> dict[str, float]:
        """The four parameters as a plain dict."""
        return {"m_l": self.m_l, "m_r": self.m_r, "b_l": self.b_l, "b_r": self.b_r}
