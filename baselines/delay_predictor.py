"""A controller told the loop's delay: a model predictor in front of any baseline (``delay=k``).

With an input delay of ``k`` periods, the command given now reaches the actuator ``k`` periods
later, and the ``k`` commands given before it are still on their way. The predictor runs the
nominal model (the plant, and the nominal backlash from an estimate of the actuator's output) over
those ``k`` commands from the measured state, and hands the controller the state, the reference
(by Taylor's expansion of its observed derivatives) and the error predicted for the moment its
command lands: the controller acts as if there were no delay (a Smith predictor for a nonlinear
plant). The delay is what an engineer knows of the loop, not read from the env.

The nominal model is not the plant: over ``k`` periods its prediction is off by a scatter and by
a bias that lasts an episode (on the arm, over 8 validation episodes of ``nmpc``'s loop, 2.5e-4 rms
in ``x1`` and 7.6e-5 mean), and ``nmpc``, whose disturbance estimate reads the state it is handed,
tracks such a prediction at 14 times its delay-free error. As the classical Smith predictor adds the
measured output minus the model's, the prediction is corrected by the model's own last error (the
state measured now minus what the model predicted ``k`` periods ago for now) and by that error's
change over the last period: the error extrapolated one period. The bias goes (1.1e-7), the scatter
shrinks a little (2.3e-4), and ``nmpc_told`` tracks the arm at 1.6x its delay-free error, Example 1
and the motor-driven arm at 0.9x and 1.0x (``python benchmarks/delay_told.py``); extrapolated over
all ``k`` periods instead, the error's scatter grows ``k`` times and the loop is lost from ``k = 3``.
Until ``k`` predictions have landed there is nothing to correct by, and the change needs one more.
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
#: The predictions not yet landed (oldest first, ``n`` components each), the model's last error, and
#: the calls so far (up to ``k + 1``).
PAST, ERROR, CALLS = "predictor_past", "predictor_error", "predictor_calls"
OWN = (LINE, ACTUATOR, PAST, ERROR, CALLS)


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
        if set(OWN) & set(inner.initial_state()):
            raise ValueError(f"{type(inner).__name__} keeps a state named {' or '.join(map(repr, OWN))}, which the predictor needs")
        super().__init__(inner.facts)
        self._action_gain = inner._action_gain

    def required_entries(self) -> list[str]:
        n = self.facts.n
        own = [f"x{i + 1}" for i in range(n)] + ["yr"] + [f"yr_d{k}" for k in range(1, n + 1)] + ["e", "v_prev"]
        return own + [name for name in self.inner.required_entries() if name not in own]

    def initial_state(self) -> dict[str, list[float]]:
        n, k = self.facts.n, self.delay
        return {**self.inner.initial_state(), LINE: [0.0] * k, ACTUATOR: [0.0], PAST: [0.0] * (k * n), ERROR: [0.0] * n, CALLS: [0.0]}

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

    def corrected(self, x: list[Any], obs: dict[str, Any], state: State, xp: Any) -> list[Any]:
        """The model's prediction ``x`` (:meth:`landing`) corrected by the model's last error and its
        change over the last period (the module's docstring); keeps ``x`` for the moment it lands.

        :param x: the prediction made now.
        :param obs: the observation's entries by name.
        :param state: the controller's state (updated).
        :param xp: the array namespace.
        """
        n, k, calls = self.facts.n, self.delay, state[CALLS][0]
        past, before = list(state[PAST]), list(state[ERROR])
        error = [xp.where(calls >= k, obs[f"x{i + 1}"] - past[i], 0.0) for i in range(n)]
        change = [xp.where(calls >= k + 1, error[i] - before[i], 0.0) for i in range(n)]
        state[PAST][:], state[ERROR][:] = [*past[n:], *x], error
        state[CALLS][0] = xp.minimum(calls + 1.0, k + 1.0)
        return [x[i] + error[i] + change[i] for i in range(n)]

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        n, dt, b, k = self.facts.n, self.facts.dt, self.backlash, self.delay
        line, u = list(state[LINE]), state[ACTUATOR][0]
        x = self.corrected(self.landing(obs, state, xp), obs, state, xp)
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
