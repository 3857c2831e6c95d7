"""What the saturation-aware schemes add to the paper's laws: limited virtual controls and the
compensating signals of command-filtered backstepping.

Farrell, Polycarpou, Sharma and Dong, "Command filtered backstepping", IEEE TAC 54(6), 2009:
each virtual control ``alpha_i`` (``i < n``) is passed through a magnitude limit, and the input
through the actuator's bound. The parts of the tracking errors that only these limits cause are
carried by the stable filters

    xi_i' = -k_i xi_i + xi_{i+1} + (alpha_i^c - alpha_i),   i < n,
    xi_n' = -k_n xi_n + (u^c - u_d),

driven by the limited-minus-demanded signals (the auxiliary anti-windup system of Chen, Ge and
Ren, Automatica 47(3), 2011, has the same shape). The adaptive laws then learn from the
compensated errors ``zbar_i = z_i - xi_i``: while a limit is active, the error it causes is not
taken for an approximation error, so ``What_i``, ``epshat_i`` and the scheme's own estimate
(``thhat`` or the Nussbaum argument ``eta``) do not wind up. Without an active limit ``xi``
decays to 0 and the laws are the paper's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any


def step_compensator(xi: list[Any], excess: Sequence[Any], input_excess: Any, k: Sequence[float], dt: float) -> list[Any]:
    """Advance ``xi`` by one control period, its inputs held (exact for the linear filter).

    :param xi: ``xi_1..xi_n``.
    :param excess: ``alpha_i^c - alpha_i`` for ``i < n``.
    :param input_excess: ``u^c - u_d``, the limited minus the demanded actuator output.
    :param k: the gains ``k_1..k_n``.
    :param dt: the control period.
    :return: the new ``xi``.
    """
    n = len(xi)
    drives = [xi[i + 1] + excess[i] for i in range(n - 1)] + [input_excess]
    new = []
    for i in range(n):
        decay = math.exp(-k[i] * dt)
        new.append(decay * xi[i] + (1.0 - decay) / k[i] * drives[i])
    return new


def compensated_terms(terms: list[tuple[Any, Any, Any]], xi: list[Any], inv_varsigma: Sequence[float], xp: Any) -> list[tuple[Any, Any, Any]]:
    """The per-step terms of the adaptive laws with ``zbar_i = z_i - xi_i`` in place of ``z_i``.

    :param terms: per step ``(z_i, phi_i^T phi_i, tanh(z_i / varsigma_i))``.
    :param xi: the compensating signals.
    :param inv_varsigma: ``1 / varsigma_i``.
    :param xp: the array namespace.
    """
    out = []
    for (z, phi_sq, _), xi_i, inv in zip(terms, xi, inv_varsigma):
        zbar = z - xi_i
        out.append((zbar, phi_sq, xp.tanh(zbar * inv)))
    return out


class SaturationAware:
    """What both saturation-aware schemes add to their paper scheme's setup: the limits, the gains
    of the compensating filters and their state ``xi`` (a cooperative mixin, listed first).

    :param facts: the env's facts.
    :param constants: the design constants (with :class:`~baselines.constants.CommandLimits`).
    """

    def __init__(self, facts: Any, constants: Any) -> None:
        super().__init__(facts, constants)  # type: ignore[call-arg]  # the paper scheme's __init__
        n = facts.n
        self.limits = constants.command_limits(n)
        self.filter_gains = constants.step("k", n)
        self.inv_varsigma = [1.0 / value for value in constants.step("varsigma", n)]

    def initial_state(self) -> dict[str, list[float]]:
        state = super().initial_state()  # type: ignore[misc]
        n = self.facts.n  # type: ignore[attr-defined]
        state["xi"] = [0.0] * n
        if self.constants.tau_alpha > 0.0:  # type: ignore[attr-defined]
            state.update(alpha_filter=[0.0] * (n - 1), alpha_fresh=[1.0])
        return state
