"""Classical baselines on the same interface: a tuned PID and the zero input."""

from __future__ import annotations

from typing import Any

from baselines.constants import PIDConstants
from baselines.policy import BaselinePolicy, EnvFacts, State


class PID(BaselinePolicy):
    """``v = -(kp e + ki I + kd e')``, ``e' = x2 - yr'`` (``x1' - yr'`` less the unknown ``f_1``; for a
    first-order plant ``e' = 0``), and ``I`` integrated only while it does not push a saturated ``v``
    further (conditional-integration anti-windup). For order >= 3, ``- kdd (x3 - yr'')`` is added
    (``e''`` less the unknown ``f_1' + f_2``).

    :param facts: the env's facts.
    :param constants: the gains.
    """

    def __init__(self, facts: EnvFacts, constants: PIDConstants) -> None:
        self.constants = constants
        super().__init__(facts)

    def required_entries(self) -> list[str]:
        return ["e", "yr_d1"] + (["x2"] if self.facts.n >= 2 else []) + (["x3", "yr_d2"] if self.facts.n >= 3 else [])

    def initial_state(self) -> dict[str, list[float]]:
        return {"integral": [0.0]}

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        c, e = self.constants, obs["e"]
        e_rate = obs["x2"] - obs["yr_d1"] if self.facts.n >= 2 else 0.0 * e
        integral = state["integral"][0]
        v = -(c.kp * e + c.ki * integral + c.kd * e_rate)
        if self.facts.n >= 3:
            v = v - c.kdd * (obs["x3"] - obs["yr_d2"])
        bound = self.facts.v_max
        clipped = xp.minimum(xp.maximum(v, -bound), bound)
        # Integrate unless saturated with the error pushing further into saturation.
        winding = (v - clipped) * e < 0.0
        state["integral"][0] = integral + (1.0 - winding) * self.facts.dt * e
        return clipped


class Zero(BaselinePolicy):
    """``v = 0``: the plant with its actuator at rest.

    :param facts: the env's facts.
    """

    def required_entries(self) -> list[str]:
        return ["e"]

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        return 0.0 * obs["e"]
