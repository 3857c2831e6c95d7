"""A variant's numeric parameters: fixed numbers, or ``(low, high)`` ranges drawn at every reset."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from backlash_envs.checks import check_range


def check_parameter(name: str, value: Any, low: float = -math.inf, strict: bool = False) -> float | tuple[float, float]:
    """Return ``value`` as a float or a ``(low, high)`` range, every number at least ``low``
    (above it if ``strict``).

    :param name: the parameter's name, quoted in the error.
    :param value: a number or a pair.
    :param low: the smallest value accepted.
    :param strict: exclude ``low`` itself.
    :raises ValueError: naming the parameter and the accepted range otherwise.
    """
    numbers: tuple[float, ...]
    if isinstance(value, (tuple, list)):
        numbers = check_range(name, value)
    else:
        try:
            numbers = (float(value),)
        except (TypeError, ValueError) as error:
            raise ValueError(f"{name} must be a number or a (low, high) range, got {value!r}") from error
        if not math.isfinite(numbers[0]) or isinstance(value, bool):
            raise ValueError(f"{name} must be a finite number or a (low, high) range, got {value!r}")
    bad = [number for number in numbers if number < low or (strict and number == low)]
    if bad:
        raise ValueError(f"{name} must be {'>' if strict else '>='} {low:g} (a number or a (low, high) range), got {value!r}")
    return (numbers[0], numbers[1]) if len(numbers) == 2 else numbers[0]


def draw_parameters(spec: Mapping[str, float | tuple[float, float]], rng: np.random.Generator) -> dict[str, float]:
    """One scenario's values: a range is drawn, in the mapping's order, from ``rng``; a number is kept.

    :param spec: parameter name -> number or ``(low, high)``.
    :param rng: the env's generator (each env of the batched env draws from its own).
    """
    # NumPy's uniform of two floats is a float; a JAX key's sampler gives an array.
    return {key: rng.uniform(*value) if isinstance(value, tuple) else value for key, value in spec.items()}
