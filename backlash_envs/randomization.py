"""Domain randomisation: ranges for the backlash, the initial state and a sine reference,
drawn at reset from the env's own generator."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.references import Reference, Sine
from backlash_envs.validation import check_range

BACKLASH_KEYS = ("m_l", "m_r", "b_l", "b_r")
REFERENCE_KEYS = ("amplitude", "frequency", "phase", "offset")

#: The ranges that ``randomize=True`` stands for: ``m_l`` nominal, ``m_r`` from 0.95 to 1.10 times
#: ``m_l`` (both orders of the slopes, yet ``|v*| >= 50`` for the paper's intercepts), intercepts
#: x0.75 to x1.5, initial state +-0.5 around the nominal one, sine amplitude 0.5 to 1.5, frequency
#: 0.5 to 1.5 rad/s, any phase.
DEFAULT_RANGES: dict[str, Any] = {
    "m_r": ("ratio", 0.95, 1.10),
    "b_l": ("scale", 0.75, 1.5),
    "b_r": ("scale", 0.75, 1.5),
    "x0": ("shift", -0.5, 0.5),
    "amplitude": (0.5, 1.5),
    "frequency": (0.5, 1.5),
    "phase": (0.0, 2.0 * np.pi),
}


class DomainRandomization:
    """Uniform ranges over scenario parameters; keys not given keep the env's nominal value.

    :param ranges: ``True`` for :data:`DEFAULT_RANGES`, or a mapping from ``m_l, m_r, b_l, b_r``,
        ``amplitude, frequency, phase, offset`` to ``(low, high)``, and from ``x0`` to one
        ``(low, high)`` for every state or a list of ``n`` of them.
    :param backlash: the nominal backlash (for the relative ranges of ``True``).
    :param x0: the nominal initial state.
    :param reference: the nominal reference; reference ranges need a :class:`Sine`.
    :raises ValueError: on unknown keys, malformed ranges, or ranges that allow an invalid backlash.
    """

    def __init__(self, ranges: bool | Mapping[str, Any], backlash: AsymmetricBacklash, x0: np.ndarray, reference: Reference) -> None:
        if ranges is True:
            ranges = _resolve_defaults(backlash, x0, reference)
        if not isinstance(ranges, Mapping):
            raise ValueError(f"randomize must be True or a mapping of parameter ranges, got {ranges!r}")
        unknown = set(ranges) - set(BACKLASH_KEYS) - set(REFERENCE_KEYS) - {"x0"}
        if unknown:
            raise ValueError(f"randomize has unknown keys {sorted(unknown)}; accepted: {list(BACKLASH_KEYS) + ['x0'] + list(REFERENCE_KEYS)}")
        self.backlash = {key: check_range(f"randomize[{key!r}]", ranges[key]) for key in BACKLASH_KEYS if key in ranges}
        self.reference = {key: check_range(f"randomize[{key!r}]", ranges[key]) for key in REFERENCE_KEYS if key in ranges}
        if self.reference and not isinstance(reference, Sine):
            raise ValueError("randomize: reference ranges need a sine reference")
        self.x0 = _x0_ranges(ranges.get("x0"), x0)
        self.nominal_backlash, self.nominal_reference = backlash, reference
        # The corner nearest to invalid (smallest slopes and intercept magnitudes) must be a valid backlash.
        bounds = self.backlash_bounds()
        AsymmetricBacklash(m_l=bounds["m_l"][0], m_r=bounds["m_r"][0], b_l=bounds["b_l"][1], b_r=bounds["b_r"][0])

    def backlash_bounds(self) -> dict[str, tuple[float, float]]:
        """Every backlash parameter's ``(low, high)``, nominal where not randomised."""
        nominal = self.nominal_backlash.as_dict()
        return {key: self.backlash.get(key, (nominal[key], nominal[key])) for key in BACKLASH_KEYS}

    def v_bound(self) -> float:
        """A lower bound of ``|v*|`` over every backlash the ranges allow (Assumption 1 for all)."""
        bounds = self.backlash_bounds()
        (ml_lo, ml_hi), (mr_lo, mr_hi) = bounds["m_l"], bounds["m_r"]
        numerator = mr_lo * bounds["b_r"][0] - ml_lo * bounds["b_l"][1]
        denominator = max(abs(mr_hi - ml_lo), abs(ml_hi - mr_lo))
        return np.inf if denominator == 0.0 else numerator / denominator

    def draw(self, rng: np.random.Generator, size: int | None = None) -> tuple[dict[str, Any], np.ndarray, dict[str, Any]]:
        """Draw one scenario (``size=None``) or ``size`` of them.

        :param rng: the env's generator.
        :param size: number of scenarios for the batched env.
        :return: backlash parameters, initial states (``(n,)`` or ``(n, size)``), sine parameters.
        """
        backlash = {key: rng.uniform(*bounds, size) for key, bounds in self.backlash_bounds().items()}
        x0 = rng.uniform(self.x0[:, 0], self.x0[:, 1], None if size is None else (size, len(self.x0))).T
        nominal = self.nominal_reference
        reference = {key: getattr(nominal, key) for key in REFERENCE_KEYS} if isinstance(nominal, Sine) else {}
        reference.update({key: rng.uniform(*bounds, size) for key, bounds in self.reference.items()})
        return backlash, x0, reference


def _resolve_defaults(backlash: AsymmetricBacklash, x0: np.ndarray, reference: Reference) -> dict[str, Any]:
    nominal = backlash.as_dict()
    ranges: dict[str, Any] = {}
    for key, spec in DEFAULT_RANGES.items():
        if spec[0] == "ratio":
            ranges[key] = (nominal["m_l"] * spec[1], nominal["m_l"] * spec[2])
        elif spec[0] == "scale":
            ranges[key] = tuple(sorted((nominal[key] * spec[1], nominal[key] * spec[2])))
        elif spec[0] == "shift":
            ranges[key] = [(value + spec[1], value + spec[2]) for value in x0]
        elif isinstance(reference, Sine):
            ranges[key] = spec
    return ranges


def _x0_ranges(spec: Any, x0: np.ndarray) -> np.ndarray:
    if spec is None:
        return np.stack([x0, x0], axis=1)
    rows = np.asarray(spec, dtype=np.float64)
    if rows.shape == (2,):
        rows = np.tile(rows, (len(x0), 1))
    if rows.shape != (len(x0), 2) or not np.all(np.isfinite(rows)) or np.any(rows[:, 0] > rows[:, 1]):
        raise ValueError(f"randomize['x0'] must be one (low, high) or {len(x0)} of them with low <= high, got {spec!r}")
    return rows
