"""An encoder's resolution: the measured states rounded to the nearest multiple of ``q``."""

from __future__ import annotations

from typing import Any

from backlash_envs.checks import check_finite


def check_quantization(q: Any) -> float:
    """Return ``q`` if it is a finite resolution >= 0 (0: off).

    :param q: the resolution, in the states' units.
    :raises ValueError: naming ``quantization`` otherwise.
    """
    q = check_finite("quantization", q)
    if q < 0.0:
        raise ValueError(f"quantization must be a resolution >= 0 (0: off), got {q!r}")
    return q


def quantize(value: Any, q: float, xp: Any) -> Any:
    """``q * floor(value / q + 1/2)``: the nearest multiple of ``q`` (halves rounded up), the same on
    floats (``xp=SCALAR``) and arrays (``xp=numpy``).

    :param value: a measured state (float or array).
    :param q: the resolution, > 0.
    :param xp: the array namespace.
    """
    return q * xp.floor(value / q + 0.5)
