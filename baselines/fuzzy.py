"""Fuzzy logic systems (3)-(5): Gaussian memberships on a full grid of rules, product inference,
centre-average defuzzifier.

The controllers need only ``phi^T phi`` (minimal learning parameter). On a full grid it factorises,
``phi^T phi = prod_j (sum_p mu_jp^2) / (sum_p mu_jp)^2``, so its cost grows with the number of
inputs and memberships, not with the number of rules; the exponents are shifted by their maximum
per input, which leaves each ratio unchanged and keeps it from becoming 0/0 far from every centre.
The code runs on floats (``xp=SCALAR``) or on arrays over a batch (``xp=numpy``).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from functools import reduce
from typing import Any

import numpy as np

from backlash_envs.array_ops import SCALAR
from backlash_envs.validation import check_positive


class FuzzySystem:
    """Memberships ``mu_jp(z_j) = exp(-(z_j - centres[j][p])^2 / widths[j][p])``.

    :param centres: per input, the centres of its memberships.
    :param widths: per input, the widths ``b`` (> 0), one per centre or one for all.
    :raises ValueError: on empty inputs or non-positive widths.
    """

    def __init__(self, centres: Sequence[Sequence[float]], widths: Sequence[Sequence[float] | float]) -> None:
        if not centres or len(centres) != len(widths):
            raise ValueError("centres and widths must be non-empty and give one entry per input")
        self.centres: list[tuple[float, ...]] = []
        self.inverse_widths: list[tuple[float, ...]] = []
        for j, (row, width) in enumerate(zip(centres, widths)):
            row = tuple(float(a) for a in row)
            if not row:
                raise ValueError(f"input {j} has no membership")
            width_row = [width] * len(row) if np.ndim(width) == 0 else list(width)
            if len(width_row) != len(row):
                raise ValueError(f"input {j}: widths must be one number or one per centre")
            self.centres.append(row)
            self.inverse_widths.append(tuple(1.0 / check_positive(f"widths[{j}]", b) for b in width_row))

    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return len(self.centres)

    @property
    def n_rules(self) -> int:
        """Number of rules of the full grid: the product of the memberships per input."""
        return int(np.prod([len(row) for row in self.centres]))

    def phi_squared(self, z: Sequence[Any], xp: Any = SCALAR) -> Any:
        """``phi(Z)^T phi(Z)`` by the factorisation; in ``(0, 1]``.

        :param z: the inputs, one component each (floats, or arrays over a batch).
        :param xp: the array namespace.
        """
        total = 1.0
        for value, centres, inverse_widths in zip(z, self.centres, self.inverse_widths):
            exponents = [-(value - a) * (value - a) * c for a, c in zip(centres, inverse_widths)]
            top = reduce(xp.maximum, exponents)
            memberships = [xp.exp(s - top) for s in exponents]
            norm = sum(memberships)
            total = total * sum(mu * mu for mu in memberships) / (norm * norm)
        return total

    def basis(self, z: Sequence[float]) -> np.ndarray:
        """The full basis vector ``phi(Z)`` of (5), one entry per rule (for checks on small grids).

        :param z: one value per input.
        """
        rules = itertools.product(*[range(len(row)) for row in self.centres])
        exponents = np.array(
            [
                sum(-((z[j] - self.centres[j][p]) ** 2) * self.inverse_widths[j][p] for j, p in enumerate(rule))
                for rule in rules
            ]
        )
        weights = np.exp(exponents - exponents.max())
        return weights / weights.sum()


def membership_grid(low: float, high: float, count: int) -> tuple[float, ...]:
    """``count`` centres evenly spaced from ``high`` to ``low`` (the paper lists them high first).

    :param low: the lowest centre.
    :param high: the highest centre.
    :param count: how many, >= 1 (1 puts a single centre midway).
    """
    if count == 1:
        return (0.5 * (low + high),)
    return tuple(float(a) for a in np.linspace(high, low, count))
