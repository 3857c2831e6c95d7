"""A nonlinear model-predictive controller (``nmpc``): the plant's nominal model, the backlash's
nominal inverse, an estimate of the actuator's output from its own commands, and CasADi for the
derivatives.

Each period it plans the actuator's output ``u`` over ``horizon`` periods on the nominal plant
(RK4 over the period, as the env integrates), then inverts the nominal backlash to find the ``v``
that moves its estimate of ``u`` to the plan's first value.

- **Model.** ``x' = f(x) + g (u + d)``: the env's plant class with its nominal parameters (which no
  split moves), ``d`` the estimated input disturbance, held over the horizon.
- **Reference.** ``y_r`` over the horizon from the observed ``y_r, y_r', ..., y_r^(n)`` by Taylor's
  expansion (nothing of the future is observed).
- **Cost.** ``sum_k q_e (x1_k - yr_k)^2 + q_v (x2_k - yr'_k)^2 + r_du (u_k - u_{k-1})^2``, ``k = 1..N``.
- **Constraints.** Every state within 0.7 of the env's bound ``x_limit`` (a stiff penalty beyond);
  ``u`` within what the nominal backlash gives at ``v = +-v_max``:
  ``[m_l (-v_max - b_l), m_r (v_max - b_r)]``.
- **Solver.** Gauss-Newton on the residuals, warm-started from the last plan shifted by one
  period: one iteration per period by default, a real-time iteration. The Jacobian comes from
  CasADi's algorithmic differentiation of one period (compiled to C), chained over the horizon;
  each iteration solves the box-constrained least-squares step by an active-set pass, for every
  row of a batch at once (one CasADi call per period of the horizon, through its buffers, and one
  batched linear solve).
- **Actuator estimate.** ``u_hat`` follows the nominal backlash through the commands given; the
  mismatch between the measured last state and its one-period prediction updates ``d`` (the
  offset-free MPC's input-disturbance estimate), which absorbs a wrong backlash, a load or a
  model error.
- **Inverse.** To raise ``u_hat`` to ``u_d``: ``v = u_d / m_r + b_r``; to lower it:
  ``v = u_d / m_l + b_l``; within ``deadband`` of ``u_hat``: ``v`` held in the gap.

CasADi rather than do-mpc: do-mpc wraps CasADi in a model, an estimator and an NLP solved by IPOPT
per call (tens of ms a solve on this machine's core), one env at a time; CasADi alone gives the
exact derivatives of the model, compiled, as one function that maps over a batch of envs, and the
real-time iteration costs about a millisecond a period (``benchmarks/policy_cost.py``).
"""

from __future__ import annotations

import contextlib
import math
from typing import Any

import numpy as np

from backlash_envs.actuator import AsymmetricBacklash, backlash_update, inverse_command
from backlash_envs.array_ops import SCALAR
from backlash_envs.integrators import rk4_hold
from backlash_envs.plants import StrictFeedbackPlant
from baselines.constants import NMPCConstants
from baselines.policy import BaselinePolicy, EnvFacts, State


def casadi_module() -> Any:
    """CasADi, or an ``ImportError`` in one line that says how to install it."""
    try:
        import casadi
    except ImportError:
        raise ImportError("the nmpc baseline needs CasADi: pip install 'backlash-envs[mpc]'") from None
    return casadi


def reference_ahead(derivatives: list[Any], steps: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``y_r`` and ``y_r'`` at ``t + k dt``, ``k = 1..steps``, by Taylor's expansion of the observed
    derivatives ``y_r, y_r', ..., y_r^(n)`` at ``t``.

    :param derivatives: ``n + 1`` arrays over the rows (or floats).
    :param steps: the horizon.
    :param dt: the period.
    :return: two arrays of shape ``(steps, rows)``.
    """
    tau = dt * np.arange(1, steps + 1)[:, None]
    values = [np.atleast_1d(np.asarray(d, dtype=np.float64))[None, :] for d in derivatives]
    position = sum(value * tau**i / math.factorial(i) for i, value in enumerate(values))
    rate = sum(value * tau ** (i - 1) / math.factorial(i - 1) for i, value in enumerate(values) if i >= 1)
    return np.asarray(position), np.asarray(rate)


#: The share of the env's state bound the plan keeps every state within, and the penalty's weight beyond it.
STATE_MARGIN, STATE_WEIGHT = 0.7, 1.0e3

#: Compiled one-period models by (plant class, parameters, dt, substeps): one compilation per process.
_STEP_FUNCTIONS: dict[tuple[Any, ...], Any] = {}


#: The width of the smooth sign in an estimator's Coulomb friction (a load's velocity unit).
FRICTION_WIDTH = 0.05


class _Disturbed:
    # An estimator's model: the plant with a disturbance added to each equation but the first, and a
    # Coulomb friction of level ``coulomb`` opposing the load's velocity.
    def __init__(self, plant: StrictFeedbackPlant, disturbance: list[Any], coulomb: Any) -> None:
        self.plant, self.disturbance, self.coulomb, self.n = plant, disturbance, coulomb, plant.n
        self.index = plant.load_index % plant.n

    def derivatives(self, x: Any, u: Any, xp: Any) -> list[Any]:
        dx = self.plant.derivatives(x, u, xp)
        dx = [dx[0]] + [dx[i] + self.disturbance[i - 1] for i in range(1, self.n)]
        dx[self.index] = dx[self.index] - self.plant.load_gain * self.coulomb * xp.tanh(x[self.index] / FRICTION_WIDTH)
        return dx


def step_function(plant: StrictFeedbackPlant, dt: float, substeps: int, estimated: tuple[str, ...] = (), sensitivities: bool = False) -> Any:
    """CasADi's function ``(x, w) -> (x+, dx+/dx, dx+/dw)`` of one period of the plant (RK4 with the
    plant's input ``w`` held), compiled to C by CasADi's JIT when a C compiler is there (about 0.3 s,
    once per process), else evaluated by CasADi's virtual machine (slower, the same numbers).

    With ``estimated`` coefficients, the function of an estimator's model:
    ``(x, w, p, d) -> (x+, dx+/dx, dx+/dw)``, and ``dx+/dp, dx+/dd`` after them with ``sensitivities``
    (the estimator's; the planner needs none), the coefficients ``p`` (in the order of
    ``estimated``) and ``d`` as inputs: a disturbance on each equation but the first, then the level
    of a Coulomb friction opposing the load's velocity (of smooth sign ``tanh(w / FRICTION_WIDTH)``).

    :param plant: the nominal plant.
    :param dt: the control period.
    :param substeps: RK4 steps per period.
    :param estimated: the plant's coefficients that are inputs.
    :param sensitivities: also give the derivatives in the coefficients and the disturbances.
    """
    key = (type(plant), tuple(sorted(vars(plant).items())), float(dt), int(substeps), tuple(estimated), bool(sensitivities))
    if key in _STEP_FUNCTIONS:
        return _STEP_FUNCTIONS[key]
    import atexit
    import shutil
    import tempfile
    import warnings

    ca = casadi_module()
    x, w = ca.SX.sym("x", plant.n), ca.SX.sym("w")
    inputs = [x, w]
    model: Any = plant
    if estimated:
        p, d = ca.SX.sym("p", len(estimated)), ca.SX.sym("d", plant.n)
        inputs += [p, d]
        changed = plant.with_coefficients(**{name: p[i] for i, name in enumerate(estimated)})
        model = _Disturbed(changed, [d[i] for i in range(plant.n - 1)], d[plant.n - 1])
    after = ca.vertcat(*rk4_hold(model, [x[i] for i in range(plant.n)], w, dt, substeps, ca))
    outputs = [after, ca.jacobian(after, x), ca.jacobian(after, w)]
    if estimated and sensitivities:
        outputs += [ca.jacobian(after, p), ca.jacobian(after, d)]
    outputs = [ca.densify(output) for output in outputs]  # every entry stored, as :class:`MappedCall` reads them
    # CasADi's files live in a folder of ours, removed at exit (the loaded library needs them till then).
    folder = tempfile.mkdtemp(prefix="backlash-nmpc-")
    atexit.register(shutil.rmtree, folder, True)
    options = {"jit": True, "compiler": "shell", "jit_cleanup": False, "jit_options": {"flags": ["-O2"], "directory": folder, "cleanup": False}}
    try:
        function = ca.Function("period", inputs, outputs, options)
        function(*(np.zeros(item.shape[0]) for item in inputs))  # compiled and loaded now
    except Exception as error:  # no C compiler: CasADi's virtual machine
        warnings.warn(f"nmpc: CasADi could not compile its model ({str(error).splitlines()[0][:120]}); it runs interpreted, slower", stacklevel=2)
        function = ca.Function("period", inputs, outputs)
    _STEP_FUNCTIONS[key] = function
    return function


class MappedCall:
    """A CasADi function over a batch of rows at once (its ``map`` over the batch's size, read off
    the first input's columns), called through CasADi's buffers: NumPy arrays in, each of the mapped
    input's shape ``(size1, rows * size2)``, and NumPy arrays out, each the dense array ``np.asarray``
    of the mapped output would be. One mapped function and its buffers per batch size met.

    CasADi's own call converts every input and output to its matrix type and back, which cost a
    hundred times the compiled call itself on a small model over 3 rows (150 us against 1.5 us), and
    two thirds of ``nmpc``'s time on a batch: the values are the same, bit for bit.

    :param function: a CasADi function whose outputs are dense (:func:`step_function`'s), whose first
        input has one column.
    """

    def __init__(self, function: Any) -> None:
        self.function = function
        self._bound: dict[int, tuple[list[np.ndarray], list[np.ndarray], Any, Any]] = {}

    def __call__(self, *arguments: np.ndarray) -> list[np.ndarray]:
        """The outputs, each a new array (the buffers are the next call's).

        :param arguments: one array per input, of its mapped shape.
        """
        rows = np.shape(arguments[0])[1]
        if rows not in self._bound:
            self._bound[rows] = self._bind(rows)
        inputs, outputs, evaluate, _ = self._bound[rows]
        for target, value in zip(inputs, arguments, strict=True):
            target.T[...] = value
        evaluate()
        return [output.T.copy() for output in outputs]

    def _bind(self, rows: int) -> tuple[list[np.ndarray], list[np.ndarray], Any, Any]:
        # The mapped function's arrays, bound to its buffers; the function is kept with them.
        mapped = self.function if rows == 1 else self.function.map(rows)
        buffer, evaluate = mapped.buffer()
        # CasADi reads and writes column-major: each matrix is held as a C-ordered array of its transpose.
        inputs = [np.zeros(mapped.size_in(i)[::-1]) for i in range(mapped.n_in())]
        outputs = [np.zeros(mapped.size_out(i)[::-1]) for i in range(mapped.n_out())]
        for i, array in enumerate(inputs):
            buffer.set_arg(i, array.data)
        for i, array in enumerate(outputs):
            buffer.set_res(i, array.data)
        return inputs, outputs, evaluate, (mapped, buffer)


class HorizonModel:
    """The residuals of the horizon's cost and their Jacobian in the planned outputs, for a batch:
    the rollout one period at a time (one CasADi call over every row), its sensitivities to the
    plan carried along by the chain rule.

    :param plant: the nominal plant.
    :param dt: the control period.
    :param substeps: RK4 steps per period (the env's).
    :param constants: the horizon and weights.
    :param x_limit: the env's bound on every state.
    :param estimated: coefficients the model takes as inputs (:func:`step_function`), with the disturbances.
    """

    def __init__(
        self,
        plant: StrictFeedbackPlant,
        dt: float,
        substeps: int,
        constants: NMPCConstants,
        x_limit: float = math.inf,
        estimated: tuple[str, ...] = (),
    ) -> None:
        self.n, self.steps = plant.n, constants.horizon
        #: Every state kept within ``STATE_MARGIN x_limit`` by a stiff penalty beyond it (the env ends an episode at ``x_limit``).
        self.state_bound = STATE_MARGIN * x_limit
        self.step = MappedCall(step_function(plant, dt, substeps, estimated))
        self.weights = (math.sqrt(constants.q_e), math.sqrt(constants.q_v) if plant.n >= 2 else 0.0, math.sqrt(constants.r_du))
        # The output changes u_k - u_{k-1} as a matrix on the plan (u_{-1} is the estimate now).
        self.difference = np.eye(self.steps) - np.eye(self.steps, k=-1)

    def __call__(
        self, x0: np.ndarray, u_prev: np.ndarray, d: np.ndarray, reference: np.ndarray, plan: np.ndarray, model: tuple[np.ndarray, ...] = ()
    ) -> tuple[np.ndarray, np.ndarray]:
        """Residuals ``(rows, M)`` and Jacobian ``(rows, M, N)``.

        :param x0: the measured states, ``(n, rows)``.
        :param u_prev: the estimated output now, ``(rows,)``.
        :param d: the input disturbance, ``(rows,)``.
        :param reference: ``y_r`` then ``y_r'`` over the horizon, ``(2 N, rows)``.
        :param plan: the planned outputs, ``(N, rows)``.
        :param model: the estimated coefficients ``(m, rows)``, disturbances and friction ``(n, rows)``, held
            over the horizon (with ``estimated`` coefficients only).
        """
        n, steps, rows = self.n, self.steps, plan.shape[1]
        x, sensitivity = x0, np.zeros((rows, n, steps))
        positions, rates = np.empty((steps, rows)), np.empty((steps, rows))
        position_rows, rate_rows = np.empty((rows, steps, steps)), np.empty((rows, steps, steps))
        # The state bound's residuals, made at the first period where a row's plan leaves it: on every
        # other call they are zeros, which would double the Jacobian the Gauss-Newton step multiplies.
        excess: np.ndarray | None = None
        excess_rows = np.zeros(0)
        inputs = plan + d[None, :]
        for k in range(steps):
            after, a, b = self.step(x, inputs[k : k + 1], *model)
            a = a.reshape(n, rows, n).transpose(1, 0, 2)
            sensitivity = a @ sensitivity
            sensitivity[:, :, k] += b.reshape(n, rows).T
            x = after.reshape(n, rows)
            positions[k], position_rows[:, k] = x[0], sensitivity[:, 0]
            if n >= 2:
                rates[k], rate_rows[:, k] = x[1], sensitivity[:, 1]
            beyond = np.abs(x.T) - self.state_bound  # (rows, n)
            outside = beyond > 0.0
            if outside.any():
                if excess is None:
                    excess, excess_rows = np.zeros((rows, steps, n)), np.zeros((rows, steps, n, steps))
                excess[:, k] = np.where(outside, beyond, 0.0)
                excess_rows[:, k] = np.where(outside, np.sign(x.T), 0.0)[..., None] * sensitivity
        w_e, w_v, w_r = self.weights
        changes = self.difference @ plan
        changes[0] -= u_prev
        r = [w_e * (positions - reference[:steps]).T, w_r * changes.T]
        jacobian = [w_e * position_rows, np.broadcast_to(w_r * self.difference, (rows, steps, steps))]
        if w_v > 0.0:
            r.append(w_v * (rates - reference[steps:]).T)
            jacobian.append(w_v * rate_rows)
        if excess is not None:
            r.append(STATE_WEIGHT * excess.reshape(rows, steps * n))
            jacobian.append(STATE_WEIGHT * excess_rows.reshape(rows, steps * n, steps))
        return np.concatenate(r, axis=1), np.concatenate(jacobian, axis=1)


def solve_rows(matrices: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``np.linalg.solve`` of each row's system, ``(rows, N, N)`` and ``(rows, N)``, with NaN in the rows
    whose matrix is singular: one row's breakdown fails that row (its input turns non-finite, and
    the policy gives up on it: :meth:`~baselines.policy.BaselinePolicy.fail_rows`), not the batch.

    :param matrices: the rows' matrices.
    :param rhs: the rows' right-hand sides.
    """
    try:
        return np.linalg.solve(matrices, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full(rhs.shape, np.nan)
        for row in range(len(rhs)):
            with contextlib.suppress(np.linalg.LinAlgError):
                out[row] = np.linalg.solve(matrices[row], rhs[row])
        return out


def box_gauss_newton_step(r: np.ndarray, jacobian: np.ndarray, plan: np.ndarray, low: float, high: float) -> np.ndarray:
    """The plan after one Gauss-Newton step of ``min |r + J step|^2`` with ``low <= plan + step <= high``,
    per row: the unconstrained step, then, in the rows where it crosses a bound, one active-set pass
    with the clipped entries held at their bounds; NaN in a row whose system is singular (:func:`solve_rows`).

    :param r: residuals, ``(rows, M)``.
    :param jacobian: ``(rows, M, N)``.
    :param plan: the current plans, ``(rows, N)``.
    :param low: the lower bound.
    :param high: the upper bound.
    """
    transposed = jacobian.transpose(0, 2, 1)
    hessian = transposed @ jacobian
    gradient = (transposed @ r[..., None])[..., 0]
    new = plan + solve_rows(hessian, -gradient)
    outside = (new < low) | (new > high)
    crossing = np.flatnonzero(outside.any(axis=1))
    if not crossing.size:
        return new
    # In those rows, the clipped entries fixed at their bounds and the free ones solved for again
    # (each row's system is its own: a row within its bounds would solve its first system again).
    plan, hessian, gradient, active = plan[crossing], hessian[crossing], gradient[crossing], outside[crossing]
    fixed = np.clip(new[crossing], low, high) - plan
    free = ~active
    reduced = np.where(free[:, :, None] & free[:, None, :], hessian, 0.0) + np.where(active, 1.0, 0.0)[:, :, None] * np.eye(plan.shape[1])
    rhs = np.where(free, -gradient - (hessian @ np.where(active, fixed, 0.0)[..., None])[..., 0], fixed)
    new[crossing] = np.clip(plan + solve_rows(reduced, rhs), low, high)
    return new


def state_reader(state: State, rows: int, single: bool) -> Any:
    """``read(key)``: an MPC's adaptive state entry ``key`` as an array ``(components, rows)``.

    :param state: the policy's adaptive state (:meth:`~baselines.policy.BaselinePolicy.initial_state`'s keys).
    :param rows: the rows of the batch.
    :param single: whether the components are floats of one observation.
    """

    def read(key: str) -> np.ndarray:
        values = state[key]
        if single:  # floats: one array at once (an estimator's covariance has many)
            return np.array(values, dtype=np.float64).reshape(len(values), 1)
        array = np.empty((len(values), rows))
        for i, value in enumerate(values):  # an array per row, or a float before the first step
            array[i] = value
        return array

    return read


def store_state(state: State, updates: dict[str, list[Any]], single: bool) -> None:
    """Write an MPC's next adaptive state: each key's components, floats for one observation, else
    arrays over the rows.

    :param state: the policy's adaptive state.
    :param updates: the new components by key, each an array over the rows.
    :param single: whether the components are floats of one observation.
    """
    for key, components in updates.items():
        state[key][:] = [float(value[0]) for value in components] if single else [np.array(value, dtype=np.float64) for value in components]


class NMPC(BaselinePolicy):
    """Nonlinear MPC through the nominal backlash inverse (module docstring).

    :param facts: the env's facts.
    :param constants: horizon, weights, estimator gain and the inverse's deadband.
    :param plant: the nominal plant model.
    :param backlash: the nominal backlash.
    :param substeps: the env's RK4 steps per period.
    :param x_limit: the env's bound on every state (the plan keeps within :data:`STATE_MARGIN` of it).
    :raises ImportError: if CasADi is not installed.
    """

    #: The coefficients the model takes as inputs (none: the nominal plant's are fixed).
    estimated: tuple[str, ...] = ()

    def __init__(
        self,
        facts: EnvFacts,
        constants: NMPCConstants,
        plant: StrictFeedbackPlant,
        backlash: AsymmetricBacklash,
        substeps: int = 1,
        x_limit: float = math.inf,
    ) -> None:
        self.constants, self.plant, self.backlash, self.substeps = constants, plant, backlash, substeps
        super().__init__(facts)
        self.model = self.planner(x_limit)
        # The outputs the input bound reaches: the core's update from either end, at -v_max and v_max.
        self.u_low = backlash.update(math.inf, -facts.v_max, SCALAR)
        self.u_high = backlash.update(-math.inf, facts.v_max, SCALAR)

    def required_entries(self) -> list[str]:
        n = self.facts.n
        return [f"x{i + 1}" for i in range(n)] + ["yr"] + [f"yr_d{k}" for k in range(1, n + 1)]

    def initial_state(self) -> dict[str, list[float]]:
        n, steps = self.facts.n, self.constants.horizon
        return {"u": [0.0], "v": [0.0], "d": [0.0], "primed": [0.0], "x_pred": [0.0] * n, "plan": [0.0] * steps}

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        n = self.facts.n
        single = xp is not np
        x = np.array([np.atleast_1d(obs[f"x{i + 1}"]) for i in range(n)], dtype=np.float64)
        rows = x.shape[1]

        read = state_reader(state, rows, single)
        u, v_prev, primed = read("u")[0], read("v")[0], read("primed")[0] > 0.0
        d, model, estimate = self.estimate(x, read, primed)
        plan = self.planned(obs, x, u, d, read("plan"), primed, model)
        # A row whose plan broke down (a singular step: NaN) gets a non-finite input, which fails
        # that row alone (BaselinePolicy.fail_rows); the inverse would otherwise hold v there.
        v = np.where(np.isfinite(plan).all(axis=0), self.invert(plan[0], u, v_prev), np.nan)
        b = self.backlash
        u_next = backlash_update(u, v, b.m_l, b.m_r, b.b_l, b.b_r)
        updates = {"u": [u_next], "v": [v], "primed": [np.ones(rows)], "plan": list(plan), **self.estimator_state(x, u_next, d, estimate)}
        store_state(state, updates, single)
        return float(v[0]) if single else v

    def planner(self, x_limit: float) -> Any:
        """What :meth:`planned` plans with: the horizon's residuals and Jacobian (:class:`HorizonModel`).

        :param x_limit: the env's bound on every state.
        """
        return HorizonModel(self.plant, self.facts.dt, self.substeps, self.constants, x_limit, self.estimated)

    def planned(
        self,
        obs: dict[str, Any],
        x: np.ndarray,
        u: np.ndarray,
        d: np.ndarray,
        plan: np.ndarray,
        primed: np.ndarray,
        model: tuple[np.ndarray, ...],
    ) -> np.ndarray:
        """The plan of the actuator's output over the horizon, ``(N, rows)``: ``iterations``
        Gauss-Newton steps from the last plan shifted by one period (from ``u`` held, at a row's first period).

        :param obs: the observation's entries by name.
        :param x: the measured states, ``(n, rows)``.
        :param u: the estimated output now, ``(rows,)``.
        :param d: the input disturbance, ``(rows,)``.
        :param plan: the last plan, ``(N, rows)``.
        :param primed: the rows past their first period.
        :param model: the estimated coefficients and disturbances (:class:`HorizonModel`).
        """
        c, n, rows = self.constants, self.facts.n, x.shape[1]
        plan = np.where(primed, np.concatenate([plan[1:], plan[-1:]]), np.broadcast_to(u, plan.shape))
        position, rate = reference_ahead([obs["yr"]] + [obs[f"yr_d{k}"] for k in range(1, n + 1)], c.horizon, self.facts.dt)
        reference = np.concatenate([np.broadcast_to(position, (c.horizon, rows)), np.broadcast_to(rate, (c.horizon, rows))])
        for _ in range(c.iterations):
            r, jacobian = self.model(x, u, d, reference, plan, model)
            plan = box_gauss_newton_step(r, jacobian, plan.T, self.u_low, self.u_high).T
        return plan

    def estimate(self, x: Any, read: Any, primed: Any, xp: Any = np) -> tuple[Any, tuple[np.ndarray, ...], Any]:
        """The estimator's step: the input disturbance ``d`` the plan adds to its outputs, the model's
        other inputs (:class:`HorizonModel`'s ``model``) and what :meth:`estimator_state` keeps.

        :param x: the measured states, ``(n, rows)`` (or ``n`` floats with ``xp=SCALAR``).
        :param read: a state key's components as an array ``(components, rows)`` (or floats).
        :param primed: the rows past their first period.
        :param xp: the array namespace: numpy, or :data:`~backlash_envs.array_ops.SCALAR` for one row of floats.
        """
        # Offset-free: the last period's unexplained change of the last state is an input error.
        d = read("d")[0]
        innovation = x[-1] - read("x_pred")[-1]
        d = xp.where(primed, d + self.constants.d_gain * innovation / (self.plant.input_gain * self.facts.dt), d)
        return d, (), None

    def estimator_state(self, x: Any, u_next: Any, d: Any, estimate: Any, xp: Any = np) -> dict[str, list[Any]]:
        """The estimator's state for the next period, by key.

        :param x: the measured states.
        :param u_next: the estimated actuator output after this period's command.
        :param d: the input disturbance.
        :param estimate: what :meth:`estimate` returned last.
        :param xp: the array namespace (:meth:`estimate`'s).
        """
        x_pred = rk4_hold(self.plant, list(x), u_next + d, self.facts.dt, self.substeps, xp)
        return {"d": [d], "x_pred": list(np.array(x_pred) if xp is np else x_pred)}

    def invert(self, u_d: Any, u: Any, v_prev: Any, xp: Any = np) -> Any:
        """The command that moves the estimated output ``u`` to ``u_d`` through the nominal backlash.

        :param u_d: the planned output.
        :param u: the estimated output now.
        :param v_prev: the last command.
        :param xp: the array namespace (:meth:`estimate`'s).
        """
        b, bound = self.backlash, self.facts.v_max
        return xp.clip(inverse_command(u_d, u, v_prev, b.m_l, b.m_r, b.b_l, b.b_r, self.constants.deadband, xp), -bound, bound)
