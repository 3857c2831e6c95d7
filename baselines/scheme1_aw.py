"""Saturation-aware Scheme I: the paper's Scheme I with command-filtered backstepping's limits."""

from __future__ import annotations

from typing import Any

from baselines.constants import SchemeIAWConstants
from baselines.policy import State
from baselines.saturation import SaturationAware, compensated_terms, step_compensator
from baselines.scheme1 import SchemeI


class SchemeIAW(SaturationAware, SchemeI):
    """Scheme I (fuzzy backstepping, adaptive smooth inverse (16)-(17), laws (23)-(25)) that lives
    with a bounded input:

    - **Limited virtual controls** (command filtering, Farrell et al., IEEE TAC 2009): each
      ``alpha_i``, ``i < n``, is clipped to ``[-alpha_max_i, alpha_max_i]``, so that a large initial
      error never asks the inner states for more than the bounded input can deliver (with
      ``alpha_1 = -k_1 z_1`` unlimited, ``e(0) = 1.2`` asks ``x_2`` for -70 on Example 1).
    - **Compensated tracking errors** (Farrell et al. 2009; the auxiliary anti-windup system of
      Chen, Ge and Ren, Automatica 2011): the filters of :mod:`baselines.saturation`, driven by
      ``alpha^c - alpha`` and by the clipped-minus-demanded output ``thhat_1 (v^c - v) / (X_r + r X_l)``
      of the estimated smooth model, carry the errors those limits cause, and the laws (23)-(25)
      adapt on ``zbar_i = z_i - xi_i``: ``What``, ``epshat`` and ``thhat`` stop winding up while
      ``v`` sits at ``v_max``.

    Without an active limit the control is the paper's, and ``xi`` decays to 0.

    :param facts: the env's facts.
    :param constants: the design constants.
    """

    constants: SchemeIAWConstants

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        u_d, terms, excess = self.backstep(obs, state, xp, self.limits, self.constants.tau_alpha)
        demanded, x_r, x_l, scale = self.smooth_inverse(u_d, state, xp)
        v = xp.minimum(xp.maximum(demanded, -self.facts.v_max), self.facts.v_max)
        # The smooth model's output for the clipped input, less u_d (what the bound withholds).
        input_excess = state["theta"][0] * (v - demanded) / scale
        compensated = compensated_terms(terms, state["xi"], self.inv_varsigma, xp)
        self.adapt_theta(compensated[-1][0], v, x_r, x_l, scale, state, xp)
        self.adapt(compensated, state)
        state["xi"] = step_compensator(state["xi"], excess, input_excess, self.filter_gains, self.facts.dt)
        return v
