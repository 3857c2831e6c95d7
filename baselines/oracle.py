"""A privileged reference controller: it knows the plant, the backlash and the actuator's output.

It is not a controller one could build (``f(x)``, the episode's true plant with its drawn coefficients
and friction, the backlash parameters and ``u`` are unknown in practice); it tells how far every other policy is from what the task allows at its ``dt`` and
``v_max``. It reads the true state from the env it was made for at every ``predict``, so it acts
only on that env (single or native batched), stepped right after each ``predict``.
"""

from __future__ import annotations

import math
from typing import Any

from backlash_envs.actuator import inverse_command
from backlash_envs.integrators import rk4_hold
from baselines.constants import OracleConstants
from baselines.policy import BaselinePolicy, EnvFacts, State

#: The orders the oracle's surface is written for.
ORDERS = (2, 3)
#: Step of the central difference that gives ``y''`` from the model.
DIFFERENCE_STEP = 1e-5


class Oracle(BaselinePolicy):
    """Model-based discrete-time law with the exact backlash inverse, for plants of order 2 and 3.

    - **Law.** With the model's exact rate ``e' = f_1(x_1) + x_2 - y_r'``, the sliding variable
      ``s_1 = e' + rate_max tanh(lam e / rate_max)`` (a surface whose demanded ``|e'|`` is bounded by
      ``rate_max``, so a large initial error never asks ``x_2`` for more than the input can hold) is
      driven as ``s_{k+1} = exp(-c dt) s_k`` with ``s = s_1`` for order 2 and, for order 3,
      ``s = s_1' + lam s_1 = e'' + lam sech^2(lam e / rate_max) e' + lam s_1`` (``s_1`` then decays at
      ``lam`` once ``s`` is held near 0). ``y'' `` is the model's: the central difference of
      ``y' = f_1(x_1) + x_2`` along ``x'`` (``y'`` does not depend on ``x_3`` or ``u``). The actuator output ``u`` that achieves it is found on
      the model itself: the env's RK4 predicts ``x_{k+1}`` for two trial outputs, and two secant
      steps solve for ``u`` (``s_{k+1}`` is nearly affine in ``u``).
    - **Exact inverse.** Knowing ``u_{k-1}`` and the backlash, the input that makes the actuator
      output ``u`` is ``u / m_r + b_r`` to rise, ``u / m_l + b_l`` to fall, and to hold, the point of
      the gap ``[u / m_l + b_l, u / m_r + b_r]`` nearest the last input (no needless jump):
      :func:`backlash_envs.actuator.inverse_command`.

    :param facts: the env's facts.
    :param constants: the law's constants.
    :param source: the unwrapped env (``privileged_state()``), single or batched.
    :raises ValueError: if the plant's order is not 2 or 3, or the env offers no privileged state.
    """

    def __init__(self, facts: EnvFacts, constants: OracleConstants, source: Any) -> None:
        if facts.n not in ORDERS:
            raise ValueError(f"the oracle supports plants of order 2 or 3, got order {facts.n}")
        if not hasattr(source, "privileged_state"):
            raise ValueError(f"the oracle needs a backlash env with privileged_state(), got {source!r}")
        self.constants, self.source = constants, source
        super().__init__(facts)

    def required_entries(self) -> list[str]:
        return ["v_prev"]

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        c, dt = self.constants, self.facts.dt
        truth = self.source.privileged_state()
        x, u_prev, t = truth["x"], truth["u"], truth["t"]
        # The episode's true plant (its drawn coefficients and friction), not the nominal one.
        plant, substeps, order = self.source.episode_plant, self.source.substeps, self.facts.n - 1
        reference_now = truth["reference"].derivatives(t, order, xp)
        reference_next = truth["reference"].derivatives(t + dt, order, xp)
        target = math.exp(-c.c * dt) * self._surface(plant, x, reference_now, xp)

        def miss(u: Any) -> Any:
            x_next = rk4_hold(plant, x, u, dt, substeps, xp)
            return self._surface(plant, x_next, reference_next, xp) - target

        # Two secant steps from u_{k-1} and u_{k-1} + 1: s_{k+1}(u) is affine up to O(dt^2) terms.
        u_a, u_b = u_prev, u_prev + 1.0
        f_a, f_b = miss(u_a), miss(u_b)
        for _ in range(2):
            slope = (f_b - f_a) / (u_b - u_a)
            u_c = u_b - f_b / slope
            u_a, f_a, u_b, f_b = u_b, f_b, u_c, miss(u_c)
        return self._inverse(u_b, u_prev, obs["v_prev"], truth["backlash"], xp)

    def _surface(self, plant: Any, x: Any, reference: list[Any], xp: Any) -> Any:
        """``s`` at the state ``x`` and the reference's derivatives ``y_r .. y_r^(n-1)``."""
        c = self.constants
        x_rate = plant.derivatives(x, 0.0 * x[0], xp)
        e, e_rate = x[0] - reference[0], x_rate[0] - reference[1]
        bounded = xp.tanh(c.lam * e / c.rate_max)
        s_1 = e_rate + c.rate_max * bounded
        if self.facts.n == 2:
            return s_1
        # y'' = d/dt y'(x): central difference along x' (y' reads x_1, x_2 only, so u does not enter).
        h = DIFFERENCE_STEP
        ahead = plant.derivatives([xi + h * dxi for xi, dxi in zip(x, x_rate)], 0.0 * x[0], xp)[0]
        behind = plant.derivatives([xi - h * dxi for xi, dxi in zip(x, x_rate)], 0.0 * x[0], xp)[0]
        e_accel = (ahead - behind) / (2.0 * h) - reference[2]
        return e_accel + c.lam * (1.0 - bounded * bounded) * e_rate + c.lam * s_1

    def _inverse(self, u: Any, u_prev: Any, v_prev: Any, backlash: dict[str, Any], xp: Any) -> Any:
        b = backlash
        return inverse_command(u, u_prev, v_prev, b["m_l"], b["m_r"], b["b_l"], b["b_r"], self.constants.hold_tolerance, xp)
