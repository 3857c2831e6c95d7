"""Scheme II (Theorem 2): fuzzy backstepping with a Nussbaum gain; no slope ratio needed."""

from __future__ import annotations

from typing import Any

from baselines.constants import SchemeIIConstants
from baselines.fuzzy_backstepping import FuzzyBackstepping
from baselines.policy import State


def all_within(value: Any, bound: float) -> bool:
    """Whether every entry of ``value`` (a float or an array) lies in ``[-bound, bound]``.

    :param value: the value.
    :param bound: the bound.
    """
    if isinstance(value, float):
        return -bound <= value <= bound
    return bool(((value >= -bound) & (value <= bound)).all())


class NussbaumOverflowError(OverflowError):
    """The Nussbaum argument ``eta`` left ``[-eta_max, eta_max]``: the gain is no longer representable."""


class SchemeII(FuzzyBackstepping):
    """Nonlinear-decomposition controller: ``v = N(eta) Q``, ``eta' = gamma z_n Q`` (42), (45), with
    ``Q = k_n z_n + z_n What_n phi_n^T phi_n / (2 a_n^2) + epshat_n tanh(z_n / varsigma_n) = -alpha_n``
    and ``N(eta) = eta^2 cos(eta)`` (or ``exp(eta^2) cos(eta)``).

    :param facts: the env's facts.
    :param constants: the design constants.
    :raises NussbaumOverflowError: from ``predict`` if ``|eta|`` exceeds ``eta_max``.
    """

    constants: SchemeIIConstants

    def initial_state(self) -> dict[str, list[float]]:
        state = super().initial_state()
        state["eta"] = [self.constants.eta0]
        return state

    def nussbaum(self, eta: Any, xp: Any) -> Any:
        """``N(eta)``.

        :param eta: the Nussbaum argument.
        :param xp: the array namespace.
        """
        if self.constants.nussbaum == "eta_squared_cos":
            return eta * eta * xp.cos(eta)
        return xp.exp(eta * eta) * xp.cos(eta)

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        alpha_n, terms = self.backstep(obs, state, xp)
        q = -alpha_n
        eta = state["eta"][0]
        v = self.nussbaum(eta, xp) * q
        new_eta = eta + self.facts.dt * self.constants.gamma * terms[-1][0] * q
        bound = self.constants.eta_max
        # NaN fails the comparison too: an overflow never passes silently.
        if not all_within(new_eta, bound):
            raise NussbaumOverflowError(f"Nussbaum argument eta left [-eta_max, eta_max] = [-{bound}, {bound}]")
        state["eta"][0] = new_eta
        self.adapt(terms, state)
        return v
