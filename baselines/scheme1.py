"""Scheme I (Theorem 1): fuzzy backstepping with the adaptive smooth backlash inverse."""

from __future__ import annotations

from typing import Any

from baselines.constants import SchemeIConstants
from baselines.fuzzy_backstepping import FuzzyBackstepping
from baselines.policy import EnvFacts, State


class SchemeI(FuzzyBackstepping):
    """Compensation-based controller: ``u_d`` (18) through the adaptive smooth inverse (17).

    ``v = [(X_r + r X_l) u_d - thhat_2 X_r - thhat_3 X_l] / thhat_1`` with ``X_r, X_l`` of (9)-(10)
    evaluated at ``u_d'``; ``thhat' = Gamma_theta (gamma z_n w_d - sigma thhat)`` (25) with ``w_d`` of
    (16). Only the slope ratio ``r`` is known (Assumption 2): it is read from the env.

    ``u_d'`` comes from a first-order filtered ("dirty") derivative with time constant ``tau_d``:
    ``u_d`` depends on the unknown ``f_i`` through ``x'``, so no analytic derivative exists, and
    plain differencing turns sample-to-sample noise into jumps of ``v`` across the gap
    ``b_r - b_l`` between the two lines. ``thhat_1`` is kept at or above ``theta_floor``, because (17)
    divides by it.

    :param facts: the env's facts.
    :param constants: the design constants.
    """

    constants: SchemeIConstants

    def __init__(self, facts: EnvFacts, constants: SchemeIConstants) -> None:
        super().__init__(facts, constants)
        self._ratio = facts.ratio
        self._Gamma_theta = constants.Gamma_theta

    def initial_state(self) -> dict[str, list[float]]:
        state = super().initial_state()
        # ud_fresh is 1 until the first sample sets the derivative filter's state to u_d itself.
        state.update(theta=list(self.constants.theta0), ud_filter=[0.0], ud_fresh=[1.0])
        return state

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        u_d, terms, _ = self.backstep(obs, state, xp)
        v, x_r, x_l, scale = self.smooth_inverse(u_d, state, xp)
        v = xp.minimum(xp.maximum(v, -self.facts.v_max), self.facts.v_max)
        self.adapt_theta(terms[-1][0], v, x_r, x_l, scale, state, xp)
        self.adapt(terms, state)
        return v

    def smooth_inverse(self, u_d: Any, state: State, xp: Any) -> tuple[Any, Any, Any, Any]:
        """(16)-(17): the input ``v`` that the estimated smooth model maps to ``u_d``, before clipping.

        Updates the filtered derivative of ``u_d`` in ``state``.

        :param u_d: the desired actuator output (18).
        :param state: holds ``theta`` and the derivative filter.
        :param xp: the array namespace.
        :return: ``v``, ``X_r``, ``X_l`` and ``X_r + r X_l``.
        """
        c = self.constants
        fresh = state["ud_fresh"][0]
        previous = fresh * u_d + (1.0 - fresh) * state["ud_filter"][0]
        rate = (u_d - previous) / (c.tau_d + self.facts.dt)
        state["ud_filter"][0] = previous + rate * self.facts.dt
        state["ud_fresh"][0] = 0.0 * fresh
        # (9)-(10) at u_d', then (17): invert the smooth model with the estimates.
        x_r = 0.5 * (1.0 + xp.tanh(c.kappa * rate))
        x_l = 1.0 - x_r
        scale = x_r + self._ratio * x_l
        theta = state["theta"]
        return (scale * u_d - theta[1] * x_r - theta[2] * x_l) / theta[0], x_r, x_l, scale

    def adapt_theta(self, z_n: Any, v: Any, x_r: Any, x_l: Any, scale: Any, state: State, xp: Any) -> None:
        """One forward-Euler step of (25) with ``w_d`` of (16), ``thhat_1`` kept above its floor.

        :param z_n: the last step's error.
        :param v: the applied input.
        :param x_r: ``X_r(u_d')``.
        :param x_l: ``X_l(u_d')``.
        :param scale: ``X_r + r X_l``.
        :param state: holds ``theta``, updated in place.
        :param xp: the array namespace.
        """
        c, theta = self.constants, state["theta"]
        drive = c.gamma * z_n / scale
        descent = (drive * v - c.sigma * theta[0], drive * x_r - c.sigma * theta[1], drive * x_l - c.sigma * theta[2])
        dt = self.facts.dt
        new_theta = [theta[j] + dt * (g[0] * descent[0] + g[1] * descent[1] + g[2] * descent[2]) for j, g in enumerate(self._Gamma_theta)]
        new_theta[0] = xp.maximum(new_theta[0], c.theta_floor)
        state["theta"] = new_theta
