"""A controller told the loop's delay: a model predictor in front of any baseline (``delay=k``).

With an input delay of ``k`` periods, the command given now reaches the actuator ``k`` periods
later, and the ``k`` commands given before it are still on their way. The predictor runs the
nominal model (the plant, and the nominal backlash from an estimate of the actuator's output) over
those ``k`` commands from the measured state, and hands the controller the state, the reference
(by Taylor's expansion of its observed derivatives) and the error predicted for the moment its
command lands: the controller acts as if there were no delay (a Smith predictor for a nonlinear
plant). The delay is what an engineer knows of the loop, not read from the env.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from backlash_envs.actuator import AsymmetricBacklash, backlash_update
from backlash_envs.integrators import rk4_hold
from backlash_envs.plants import StrictFeedbackPlant
from baselines.policy import BaselinePolicy, State

#: The predictor's own state keys (the inner controller's keep their names).
LINE, ACTUATOR = "predictor_line", "predictor_u"


class DelayPredictor(BaselinePolicy):
    """``inner`` told that its commands reach the actuator ``delay`` periods late.

    :param inner: the controller, built for the env.
    :param delay: the delay in control periods, an integer >= 1.
    :param plant: the nominal plant model.
    :param backlash: the nominal backlash.
    :param substeps: the env's RK4 steps per period.
    :raises ValueError: on a delay that is not an integer >= 1, or an inner controller that keeps
        a state key of the predictor's.
    """

    def __init__(self, inner: BaselinePolicy, delay: int, plant: StrictFeedbackPlant, backlash: AsymmetricBacklash, substeps: int = 1) -> None:
        if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 1:
            raise ValueError(f"delay must be an integer >= 1 (control periods), got {delay!r}")
        self.inner, self.delay, self.plant, self.backlash, self.substeps = inner, int(delay), plant, backlash, substeps
        if {LINE, ACTUATOR} & set(inner.initial_state()):
            raise ValueError(f"{type(inner).__name__} keeps a state named {LINE!r} or {ACTUATOR!r}, which the predictor needs")
        super().__init__(inner.facts)
        self._action_gain = inner._action_gain

    def required_entries(self) -> list[str]:
        n = self.facts.n
        own = [f"x{i + 1}" for i in range(n)] + ["yr"] + [f"yr_d{k}" for k in range(1, n + 1)] + ["e", "v_prev"]
        return own + [name for name in self.inner.required_entries() if name not in own]

    def initial_state(self) -> dict[str, list[float]]:
        return {**self.inner.initial_state(), LINE: [0.0] * self.delay, ACTUATOR: [0.0]}

    def landing(self, obs: dict[str, Any], state: State, xp: Any) -> list[Any]:
        """The state the nominal model predicts for the moment the command given now lands: the
        model over the commands still on their way, from the measured state.

        :param obs: the observation's entries by name.
        :param state: the controller's state (not changed).
        :param xp: the array namespace.
        """
        b, x, ahead = self.backlash, [obs[f"x{i + 1}"] for i in range(self.facts.n)], state[ACTUATOR][0]
        for command in state[LINE]:
            ahead = backlash_update(ahead, command, b.m_l, b.m_r, b.b_l, b.b_r, xp)
            x = rk4_hold(self.plant, x, ahead, self.facts.dt, self.substeps, xp)
        return x

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        n, dt, b, k = self.facts.n, self.facts.dt, self.backlash, self.delay
        line, u = list(state[LINE]), state[ACTUATOR][0]
        x = self.landing(obs, state, xp)
        tau = k * dt
        derivatives = [obs["yr"]] + [obs[f"yr_d{j}"] for j in range(1, n + 1)]
        shifted = [sum(derivatives[i + j] * tau**j / math.factorial(j) for j in range(n + 1 - i)) for i in range(n + 1)]
        predicted = dict(obs)
        predicted.update({f"x{i + 1}": x[i] for i in range(n)})
        predicted.update({"yr": shifted[0], **{f"yr_d{j}": shifted[j] for j in range(1, n + 1)}, "e": x[0] - shifted[0]})
        v = self.inner.control({name: predicted[name] for name in self.inner.required_entries()}, state, xp)
        bound = self.facts.v_max
        v = xp.minimum(xp.maximum(v, -bound), bound)
        # The oldest command reaches the actuator in the next period; the new one joins the line.
        state[ACTUATOR][0] = backlash_update(u, line[0], b.m_l, b.m_r, b.b_l, b.b_r, xp)
        state[LINE][:] = [*line[1:], v]
        return v
