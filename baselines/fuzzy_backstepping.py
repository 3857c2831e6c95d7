"""The fuzzy backstepping both schemes share: errors ``z_i``, virtual controls (15)/(43), the fuzzy
inputs ``Z_i``, and the laws (23)-(24) of ``What_i`` and ``epshat_i``.

``z_1 = y - y_r``, ``z_i = x_i - alpha_{i-1}``,
``alpha_i = -k_i z_i - z_i What_i phi_i^T phi_i / (2 a_i^2) - epshat_i tanh(z_i / varsigma_i)``;
the last one, ``alpha_n``, is Scheme I's ``u_d`` (18) and minus Scheme II's ``Q``.

Fuzzy inputs, as the paper's example: ``Z_1 = (y, y_r, y_r')``; for ``i >= 2``
``Z_i = (x_1..x_i, epshat_1..epshat_{i-1}, What_1..What_{i-1}, y_r, y_r')``: the example gives
memberships for no derivative of ``y_r`` beyond the first, so none is used. Memberships (57),
centres from high to low, ``K = memberships`` per input over the same ranges:
``x_1, y_r``: 2..-2, width 2; ``x_i`` (i >= 2): 2..-2, width 4; ``y_r'``: 1..-1, width 4;
``What``: 0..-3, width 2; ``epshat``: 0..-3, width 1.5.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from baselines.constants import BacksteppingConstants
from baselines.fuzzy import FuzzySystem, Memberships, membership_grid
from baselines.policy import BaselinePolicy, EnvFacts, State

#: (low centre, high centre, width) per kind of fuzzy input, from (57).
MEMBERSHIP_RANGES = {
    "x1": (-2.0, 2.0, 2.0),
    "x": (-2.0, 2.0, 4.0),
    "yr": (-2.0, 2.0, 2.0),
    "yr_d1": (-1.0, 1.0, 4.0),
    "W": (-3.0, 0.0, 2.0),
    "eps": (-3.0, 0.0, 1.5),
}


def input_kinds(i: int) -> list[str]:
    """The kinds of the inputs of ``Z_i`` (``i`` from 1), in the order :func:`fuzzy_inputs` stacks them.

    :param i: the backstepping step.
    """
    if i == 1:
        return ["x1", "yr", "yr_d1"]
    return ["x1"] + ["x"] * (i - 1) + ["eps"] * (i - 1) + ["W"] * (i - 1) + ["yr", "yr_d1"]


def memberships_by_kind(count: int) -> dict[str, Memberships]:
    """``count`` memberships per kind of input over the ranges of (57).

    :param count: memberships per input.
    """
    return {kind: Memberships(membership_grid(low, high, count), width, kind) for kind, (low, high, width) in MEMBERSHIP_RANGES.items()}


def make_fuzzy_system(i: int, memberships: int) -> FuzzySystem:
    """The fuzzy system of step ``i`` with ``memberships`` per input over the ranges of (57).

    :param i: the backstepping step, from 1.
    :param memberships: memberships per input.
    """
    by_kind = memberships_by_kind(memberships)
    return FuzzySystem.of([by_kind[kind] for kind in input_kinds(i)])


class FuzzyBackstepping(BaselinePolicy):
    """Base of the fuzzy backstepping controllers: the steps ``1..n`` and the laws (23)-(24).

    :param facts: the env's facts.
    :param constants: the design constants.
    """

    def __init__(self, facts: EnvFacts, constants: BacksteppingConstants) -> None:
        self.constants = constants
        n = facts.n
        k, a, r, Gamma, varsigma, sigma_0, k_0 = (constants.step(name, n) for name in ("k", "a", "r", "Gamma", "varsigma", "sigma_0", "k_0"))
        # Per step: k_i, 1/(2 a_i^2), 1/varsigma_i, r_i, Gamma_i, sigma_0i, k_0i.
        self._steps = [(k[i], 0.5 / a[i] ** 2, 1.0 / varsigma[i], r[i], Gamma[i], sigma_0[i], k_0[i]) for i in range(n)]
        by_kind = memberships_by_kind(constants.memberships)
        self._mu_x1, self._mu_x, self._mu_yr = by_kind["x1"], by_kind["x"], by_kind["yr"]
        self._mu_yr_d1, self._mu_W, self._mu_eps = by_kind["yr_d1"], by_kind["W"], by_kind["eps"]
        super().__init__(facts)
        self._x_names = [f"x{i + 1}" for i in range(n)]

    def initial_state(self) -> dict[str, list[float]]:
        n = self.facts.n
        return {"W": list(self.constants.step("W0", n)), "eps": list(self.constants.step("eps0", n))}

    def backstep(
        self, obs: dict[str, Any], state: State, xp: Any, limits: Sequence[float] | None = None, tau_alpha: float = 0.0
    ) -> tuple[Any, list[tuple[Any, Any, Any]], list[Any]]:
        """The steps ``i = 1..n``.

        :param obs: the observation entries by name.
        :param state: holds ``W`` and ``eps``.
        :param xp: the array namespace.
        :param limits: magnitude limits of the virtual controls ``alpha_1..alpha_{n-1}`` (the
            saturation-aware schemes' command limits), or ``None`` for the paper's laws.
        :param tau_alpha: with limits, the command filter's time constant: ``tau_alpha > 0`` adds the
            filtered rate of the limited ``alpha_i`` (a dirty derivative; its state is
            ``state["alpha_filter"]`` and ``state["alpha_fresh"]``, 1 until the first sample) to
            ``alpha_{i+1}``, and ``y_r'`` to ``alpha_1``; 0 adds nothing.
        :return: ``alpha_n``; per step, ``(z_i, phi_i^T phi_i, tanh(z_i / varsigma_i))``; per step
            ``i < n``, the excess ``alpha_i^c - alpha_i`` of the limited virtual control (0 without limits).
        """
        x = [obs[name] for name in self._x_names]
        yr, yr_d1 = obs["yr"], obs["yr_d1"]
        W, eps = state["W"], state["eps"]
        # With the command filter, alpha_0 = y_r's rate is y_r', known: fed forward into alpha_1.
        alpha, terms, excess, rate = yr, [], [], (yr_d1 if tau_alpha > 0.0 else 0.0)
        last = len(self._steps) - 1
        # phi_i^T phi_i is the product of per-input factors and Z_i is contained in Z_{i+1}, so each
        # step multiplies in only its new inputs x_i, epshat_{i-1}, What_{i-1}.
        phi_sq = self._mu_x1.factor(x[0], xp) * self._mu_yr.factor(yr, xp) * self._mu_yr_d1.factor(yr_d1, xp)
        for i, (k, half_inv_a2, inv_varsigma, _, _, _, _) in enumerate(self._steps):
            z = x[i] - alpha
            if i > 0:
                phi_sq = phi_sq * self._mu_x.factor(x[i], xp) * self._mu_eps.factor(eps[i - 1], xp) * self._mu_W.factor(W[i - 1], xp)
            smooth_sign = xp.tanh(z * inv_varsigma)
            # (15)/(43): the virtual control of step i, plus the command filter's rate of alpha_{i-1}.
            alpha = -k * z - z * W[i] * phi_sq * half_inv_a2 - eps[i] * smooth_sign + rate
            terms.append((z, phi_sq, smooth_sign))
            if i < last:
                limited = alpha if limits is None else xp.minimum(xp.maximum(alpha, -limits[i]), limits[i])
                excess.append(limited - alpha)
                alpha = limited
                if tau_alpha > 0.0:
                    rate = self._filter_rate(state, i, alpha, tau_alpha)
        if tau_alpha > 0.0:
            state["alpha_fresh"][0] = 0.0 * state["alpha_fresh"][0]
        return alpha, terms, excess

    def _filter_rate(self, state: State, i: int, alpha: Any, tau: float) -> Any:
        """The dirty derivative ``(alpha_i - a_i) / (tau + dt)``; advances the filter's state ``a_i``
        (which the first sample sets to ``alpha_i`` itself: rate 0)."""
        fresh, memory = state["alpha_fresh"][0], state["alpha_filter"]
        previous = fresh * alpha + (1.0 - fresh) * memory[i]
        rate = (alpha - previous) / (tau + self.facts.dt)
        memory[i] = previous + rate * self.facts.dt
        return rate

    def adapt(self, terms: list[tuple[Any, Any, Any]], state: State) -> None:
        """One forward-Euler step of (23)-(24) over the control period.

        :param terms: per step, ``(z_i, phi_i^T phi_i, tanh(z_i / varsigma_i))`` from :meth:`backstep`.
        :param state: holds ``W`` and ``eps``, updated in place.
        """
        dt, W, eps = self.facts.dt, state["W"], state["eps"]
        for i, ((z, phi_sq, smooth_sign), (_, half_inv_a2, _, r, Gamma, sigma_0, k_0)) in enumerate(zip(terms, self._steps)):
            # (23): What_i' = r_i z_i^2 phi^T phi / (2 a_i^2) - sigma_0i What_i
            W[i] = W[i] + dt * (r * z * z * phi_sq * half_inv_a2 - sigma_0 * W[i])
            # (24): epshat_i' = Gamma_i z_i tanh(z_i / varsigma_i) - k_0i epshat_i
            eps[i] = eps[i] + dt * (Gamma * z * smooth_sign - k_0 * eps[i])


class Uncompensated(FuzzyBackstepping):
    """Scheme I's backstepping with ``v = u_d``: no backlash inverse. What the inverse buys.

    :param facts: the env's facts.
    :param constants: the design constants (Scheme I's, whose inverse part is unused).
    """

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        u_d, terms, _ = self.backstep(obs, state, xp)
        self.adapt(terms, state)
        return u_d
