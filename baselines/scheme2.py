"""Scheme II (Theorem 2): fuzzy backstepping with a Nussbaum gain; no slope ratio needed."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.constants import SchemeIIConstants
from baselines.fuzzy_backstepping import FuzzyBackstepping
from baselines.policy import State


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

    def guard_eta(self, eta: Any, new_eta: Any, xp: Any) -> Any:
        """``new_eta`` if it stays within ``[-eta_max, eta_max]``. Otherwise the gain is no longer
        representable: one observation raises, and in a batch only the rows concerned fail (their
        ``eta`` is frozen; see :meth:`~baselines.policy.BaselinePolicy.fail_rows`).

        :param eta: the current argument.
        :param new_eta: its update.
        :param xp: the array namespace.
        :raises NussbaumOverflowError: for one observation whose ``eta`` leaves the range.
        """
        bound = self.constants.eta_max
        message = f"Nussbaum argument eta left [-eta_max, eta_max] = [-{bound}, {bound}]"
        # NaN fails the comparison too: an overflow never passes silently.
        if xp is not np:
            if not -bound <= new_eta <= bound:
                raise NussbaumOverflowError(message)
            return new_eta
        outside = ~((new_eta >= -bound) & (new_eta <= bound))
        if outside.any():
            self.fail_rows(outside, f"NussbaumOverflowError: {message}")
        return np.where(outside, eta, new_eta)

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        alpha_n, terms, _ = self.backstep(obs, state, xp)
        q = -alpha_n
        eta = state["eta"][0]
        v = self.nussbaum(eta, xp) * q
        new_eta = eta + self.facts.dt * self.constants.gamma * terms[-1][0] * q
        new_eta = self.guard_eta(eta, new_eta, xp)
        state["eta"][0] = new_eta
        self.adapt(terms, state)
        return v
