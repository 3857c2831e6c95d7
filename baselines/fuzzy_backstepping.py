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

from typing import Any

from baselines.constants import BacksteppingConstants
from baselines.fuzzy import FuzzySystem, membership_grid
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


def make_fuzzy_system(i: int, memberships: int) -> FuzzySystem:
    """The fuzzy system of step ``i`` with ``memberships`` per input over the ranges of (57).

    :param i: the backstepping step, from 1.
    :param memberships: memberships per input.
    """
    kinds = input_kinds(i)
    centres = [membership_grid(*MEMBERSHIP_RANGES[kind][:2], memberships) for kind in kinds]
    return FuzzySystem(centres, [MEMBERSHIP_RANGES[kind][2] for kind in kinds])


class FuzzyBackstepping(BaselinePolicy):
    """Base of the fuzzy backstepping controllers: the steps ``1..n`` and the laws (23)-(24).

    :param facts: the env's facts.
    :param constants: the design constants.
    """

    def __init__(self, facts: EnvFacts, constants: BacksteppingConstants) -> None:
        self.constants = constants
        n = facts.n
        self._k, self._a, self._r = (constants.step(name, n) for name in ("k", "a", "r"))
        self._Gamma, self._varsigma = constants.step("Gamma", n), constants.step("varsigma", n)
        self._sigma_0, self._k_0 = constants.step("sigma_0", n), constants.step("k_0", n)
        self.fuzzy = [make_fuzzy_system(i, constants.memberships) for i in range(1, n + 1)]
        super().__init__(facts)

    def initial_state(self) -> dict[str, list[float]]:
        n = self.facts.n
        return {"W": list(self.constants.step("W0", n)), "eps": list(self.constants.step("eps0", n))}

    def backstep(self, obs: dict[str, Any], state: State, xp: Any) -> tuple[Any, list[Any], list[Any]]:
        """The steps ``i = 1..n``.

        :param obs: the observation entries by name.
        :param state: holds ``W`` and ``eps``.
        :param xp: the array namespace.
        :return: ``alpha_n``, the errors ``z_i`` and the ``phi_i^T phi_i``.
        """
        x = [obs[f"x{i + 1}"] for i in range(self.facts.n)]
        yr, yr_d1 = obs["yr"], obs["yr_d1"]
        W, eps = state["W"], state["eps"]
        alpha, errors, phis = yr, [], []
        for i in range(self.facts.n):
            z = x[i] - alpha
            inputs = [x[0], yr, yr_d1] if i == 0 else [*x[: i + 1], *eps[:i], *W[:i], yr, yr_d1]
            phi_sq = self.fuzzy[i].phi_squared(inputs, xp)
            # (15)/(43): the virtual control of step i.
            alpha = -self._k[i] * z - z * W[i] * phi_sq / (2.0 * self._a[i] ** 2) - eps[i] * xp.tanh(z / self._varsigma[i])
            errors.append(z)
            phis.append(phi_sq)
        return alpha, errors, phis

    def adapt(self, errors: list[Any], phis: list[Any], state: State, xp: Any) -> None:
        """One forward-Euler step of (23)-(24) over the control period.

        :param errors: the ``z_i``.
        :param phis: the ``phi_i^T phi_i``.
        :param state: holds ``W`` and ``eps``, updated in place.
        :param xp: the array namespace.
        """
        dt, W, eps = self.facts.dt, state["W"], state["eps"]
        for i, (z, phi_sq) in enumerate(zip(errors, phis)):
            # (23): What_i' = r_i z_i^2 phi^T phi / (2 a_i^2) - sigma_0i What_i
            W[i] = W[i] + dt * (self._r[i] * z * z * phi_sq / (2.0 * self._a[i] ** 2) - self._sigma_0[i] * W[i])
            # (24): epshat_i' = Gamma_i z_i tanh(z_i / varsigma_i) - k_0i epshat_i
            eps[i] = eps[i] + dt * (self._Gamma[i] * z * xp.tanh(z / self._varsigma[i]) - self._k_0[i] * eps[i])


class Uncompensated(FuzzyBackstepping):
    """Scheme I's backstepping with ``v = u_d``: no backlash inverse. What the inverse buys.

    :param facts: the env's facts.
    :param constants: the design constants (Scheme I's, whose inverse part is unused).
    """

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        u_d, errors, phis = self.backstep(obs, state, xp)
        self.adapt(errors, phis, state, xp)
        return u_d
