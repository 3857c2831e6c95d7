"""Fuzzy logic systems (3)-(5): Gaussian memberships on a full grid of rules, product inference,
centre-average defuzzifier.

The controllers need only ``phi^T phi`` (minimal learning parameter). On a full grid it factorises,
``phi^T phi = prod_j (sum_p mu_jp^2) / (sum_p mu_jp)^2``, so its cost grows with the number of
inputs and memberships, not with the number of rules; the exponents are shifted by their maximum
per input, which leaves each ratio unchanged and keeps it from becoming 0/0 far from every centre.
The controllers share the factors between steps (``Z_i`` is contained in ``Z_{i+1}``); the code
runs on floats (``xp=SCALAR``) or on arrays over a batch (``xp=numpy``).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from functools import reduce
from math import exp
from typing import Any

import numpy as np

from backlash_envs.array_ops import SCALAR
from backlash_envs.checks import check_positive


class Memberships:
    """The memberships of one input, ``mu_p(z) = exp(-(z - centres[p])^2 / widths[p])``.

    :param centres: the centres.
    :param widths: the widths ``b`` (> 0), one per centre or one for all.
    :param name: how errors name this input.
    :raises ValueError: on no centre or a non-positive width.
    """

    def __init__(self, centres: Sequence[float], widths: Sequence[float] | float, name: str = "input") -> None:
        self.centres = tuple(float(a) for a in centres)
        if not self.centres:
            raise ValueError(f"{name} has no membership")
        width_row = np.ravel(widths).tolist()
        if np.ndim(widths) == 0:
            width_row *= len(self.centres)
        if len(width_row) != len(self.centres):
            raise ValueError(f"{name}: widths must be one number or one per centre")
        self.inverse_widths = tuple(1.0 / check_positive(f"widths of {name}", b) for b in width_row)
        self._pairs = tuple(zip(self.centres, self.inverse_widths))

    def __len__(self) -> int:
        return len(self.centres)

    def factor(self, value: Any, xp: Any = SCALAR) -> Any:
        """This input's factor of ``phi^T phi``: ``sum_p mu_p^2 / (sum_p mu_p)^2``, in ``(0, 1]``.

        :param value: the input (a float, or an array over a batch with ``xp=numpy``).
        :param xp: the array namespace.
        """
        if xp is SCALAR:
            norm = square = 0.0
            for a, c in self._pairs:
                d = value - a
                mu = exp(-d * d * c)
                norm += mu
                square += mu * mu
            # Unshifted is exact while norm^2 stays a normal float; beyond, shift as below.
            if norm > 1e-150:
                return square / (norm * norm)
            exponents = [-(value - a) * (value - a) * c for a, c in self._pairs]
            top = max(exponents)
            shifted = [exp(s - top) for s in exponents]
            return sum(mu * mu for mu in shifted) / sum(shifted) ** 2
        # Shift by the largest exponent: the ratio is unchanged and never 0/0.
        exponents = [-(value - a) * (value - a) * c for a, c in self._pairs]
        top = reduce(xp.maximum, exponents)
        memberships = [xp.exp(s - top) for s in exponents]
        norm = sum(memberships)
        return sum([mu * mu for mu in memberships]) / (norm * norm)

    def exponents(self, value: float) -> np.ndarray:
        """The log membership degrees ``-(value - centres[p])^2 / widths[p]``.

        :param value: the input.
        """
        return np.array([-(value - a) * (value - a) * c for a, c in self._pairs])


class FuzzySystem:
    """A full grid of rules over per-input :class:`Memberships`.

    :param centres: per input, the centres of its memberships.
    :param widths: per input, the widths ``b`` (> 0), one per centre or one for all.
    :raises ValueError: on empty inputs or non-positive widths.
    """

    def __init__(self, centres: Sequence[Sequence[float]], widths: Sequence[Sequence[float] | float]) -> None:
        if not centres or len(centres) != len(widths):
            raise ValueError("centres and widths must be non-empty and give one entry per input")
        self.inputs = [Memberships(row, width, f"input {j}") for j, (row, width) in enumerate(zip(centres, widths))]

    @classmethod
    def of(cls, inputs: Sequence[Memberships]) -> FuzzySystem:
        """The grid over the given per-input memberships.

        :param inputs: one :class:`Memberships` per input.
        """
        system = cls.__new__(cls)
        system.inputs = list(inputs)
        return system

    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return len(self.inputs)

    @property
    def n_rules(self) -> int:
        """Number of rules of the full grid: the product of the memberships per input."""
        return int(np.prod([len(memberships) for memberships in self.inputs]))

    def phi_squared(self, z: Sequence[Any], xp: Any = SCALAR) -> Any:
        """``phi(Z)^T phi(Z)`` as the product of the per-input factors; in ``(0, 1]``.

        :param z: the inputs, one component each (floats, or arrays over a batch).
        :param xp: the array namespace.
        """
        total = 1.0
        for value, memberships in zip(z, self.inputs):
            total = total * memberships.factor(value, xp)
        return total

    def basis(self, z: Sequence[float]) -> np.ndarray:
        """The full basis vector ``phi(Z)`` of (5), one entry per rule, by brute force over the grid
        (for checks on small grids).

        :param z: one value per input.
        """
        logs = [memberships.exponents(value) for value, memberships in zip(z, self.inputs)]
        exponents = np.array([sum(rule) for rule in itertools.product(*logs)])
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
