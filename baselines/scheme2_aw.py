"""Saturation-aware Scheme II: the paper's Scheme II with command-filtered backstepping's limits."""

from __future__ import annotations

from typing import Any

from baselines.constants import SchemeIIAWConstants
from baselines.policy import State
from baselines.saturation import SaturationAware, compensated_terms, step_compensator
from baselines.scheme2 import SchemeII


class SchemeIIAW(SaturationAware, SchemeII):
    """Scheme II (fuzzy backstepping, ``v = N(eta) Q``, ``eta' = gamma z_n Q`` (42)-(47)) that lives
    with a bounded input:

    - **Limited virtual controls** (command filtering, Farrell et al., IEEE TAC 2009): each
      ``alpha_i``, ``i < n``, is clipped to ``[-alpha_max_i, alpha_max_i]``.
    - **Compensated tracking errors** (Farrell et al. 2009; Chen, Ge and Ren, Automatica 2011):
      the filters of :mod:`baselines.saturation`, driven by ``alpha^c - alpha`` and by the
      clipped-minus-demanded input ``v^c - N(eta) Q`` (in units of ``v``: Scheme II knows no
      slope), carry the errors the limits cause; ``What``, ``epshat`` (23)-(24) and the Nussbaum
      argument ``eta`` adapt on ``zbar_i = z_i - xi_i``, so ``eta`` is not carried past the
      gain's negative lobe while ``v`` sits at ``v_max``.

    :param facts: the env's facts.
    :param constants: the design constants.
    :raises NussbaumOverflowError: from ``predict`` if ``|eta|`` exceeds ``eta_max``.
    """

    constants: SchemeIIAWConstants

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        alpha_n, terms, excess = self.backstep(obs, state, xp, self.limits, self.constants.tau_alpha)
        q = -alpha_n
        eta = state["eta"][0]
        demanded = self.nussbaum(eta, xp) * q
        v = xp.minimum(xp.maximum(demanded, -self.facts.v_max), self.facts.v_max)
        compensated = compensated_terms(terms, state["xi"], self.inv_varsigma, xp)
        new_eta = eta + self.facts.dt * self.constants.gamma * compensated[-1][0] * q
        new_eta = self.guard_eta(eta, new_eta, xp)
        state["eta"][0] = new_eta
        self.adapt(compensated, state)
        state["xi"] = step_compensator(state["xi"], excess, v - demanded, self.filter_gains, self.facts.dt)
        return v
