"""Checks of user-given values that raise a ``ValueError`` naming the parameter and its range."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def check_positive(name: str, value: Any) -> float:
    """Return ``value`` as a float if it is finite and > 0.

    :param name: the parameter's name, quoted in the error.
    :param value: the value to check.
    :raises ValueError: if ``value`` is not a finite number > 0.
    """
    number = _as_float(name, value)
    if not number > 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return number


def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as a float if it is finite.

    :param name: the parameter's name, quoted in the error.
    :param value: the value to check.
    :raises ValueError: if ``value`` is not a finite number.
    """
    return _as_float(name, value)


def check_int_at_least(name: str, value: Any, low: int) -> int:
    """Return ``value`` as an int if it is an integer >= ``low``.

    :param name: the parameter's name, quoted in the error.
    :param value: the value to check.
    :param low: the smallest accepted value.
    :raises ValueError: if ``value`` is not an integer >= ``low``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def check_vector(name: str, value: Any, size: int) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of length ``size``.

    :param name: the parameter's name, quoted in the error.
    :param value: the value to check.
    :param size: the required length.
    :raises ValueError: if the shape is not ``(size,)`` or an entry is not finite.
    """
    try:
        array = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}") from error
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return array


def check_range(name: str, value: Any) -> tuple[float, float]:
    """Return ``value`` as a ``(low, high)`` pair of finite floats with ``low <= high``.

    :param name: the parameter's name, quoted in the error.
    :param value: the value to check.
    :raises ValueError: if ``value`` is not such a pair.
    """
    try:
        low, high = (float(item) for item in value)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a (low, high) pair of numbers, got {value!r}") from error
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise ValueError(f"{name} must be a finite (low, high) pair with low <= high, got {value!r}")
    return low, high


def check_choice(kind: str, value: Any, valid: Any) -> Any:
    """Return ``value`` if it is one of ``valid``.

    :param kind: what the value names ("algo", "env id", ...), quoted in the error.
    :param value: the value to check.
    :param valid: the accepted values.
    :raises ValueError: listing the accepted values otherwise.
    """
    if value not in valid:
        raise ValueError(f"unknown {kind} {value!r}; valid: {', '.join(map(str, valid))}")
    return value


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, (str, bytes)):  # float("0.01") would take it: a number is asked for
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a finite number, got {value!r}") from error
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return number
