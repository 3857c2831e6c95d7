"""``nmpc`` and ``adaptive_nmpc`` on a plant with its play inside the drive train
(:class:`~backlash_envs.plants.TwoMassDrive`): the planner of :mod:`baselines.nmpc` on the drive's
model with the gap's kinks rounded, fed by an extended Kalman filter that infers the load across the
gap from the motor's measurements (:class:`DriveNMPC`), and with the drive's coefficients in that
filter too (:class:`DriveAdaptiveNMPC`).

- **Model.** The nominal drive (:class:`SmoothedDrive`): its inertias, shaft, gap and friction, with
  the coupling's torque a smooth function of the twist. ElastoBacklash's rule switches between
  branches with kinks, which a Gauss-Newton step's derivatives cannot see past; rounded over
  ``rounding`` radians (3e-4 by default, under 1 % of the gap) its derivative says where the contact is near.
  The rounded torque on each side is a smooth ``max(0, .)`` of spring plus damper, so the model, as
  the rule, never pulls the two sides together.
- **Input.** The motor's torque is the plant's input: no inverse, the plan's first value is the action.
- **Estimator.** An EKF on ``(theta_L, w_L, theta_M, w_M, d)``, ``d`` the offset-free MPC's input
  disturbance (a torque on the motor, random-walking): each period the last estimate is carried
  through the model's period with the torque applied (CasADi's Jacobians of the same compiled
  period as the planner's) and corrected by the measured states, the motor's angle and speed (the
  load's too with ``load_encoder=True``). Inside the gap the load is not seen, and its variance grows
  until the contact shows it again. At a row's first period the load is put at the gap's centre
  behind the motor (the drive's start), with the gap's half width as its spread.

The paper's schemes are not adapted: they are written for the backlash at the plant's input, a
smooth plant after it and every state measured, none of which holds here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from backlash_envs.plants import TwoMassDrive
from baselines.constants import DriveAdaptiveNMPCConstants, DriveNMPCConstants
from baselines.nmpc import NMPC, HorizonModel, MappedCall, state_reader, step_function, store_state
from baselines.policy import BaselinePolicy, EnvFacts, State


def smooth_ramp(z: Any, width: Any, xp: Any) -> Any:
    """``max(z, 0)`` rounded over ``width`` (>= 0; the ramp itself at 0): ``(z + sqrt(z^2 + width^2)) / 2``,
    within ``width / 2`` of the ramp, its slope :func:`smooth_step`. Its tail below 0 is algebraic,
    ``width^2 / (4 |z|)``, not exponential as a softplus's: from anywhere in the gap the model's
    derivatives see the contact ahead, which a Gauss-Newton step planned from the gap's middle needs
    (with a softplus the plan's sensitivity to the torque is 1e-11 there, and the plan stays at rest).

    :param z: the argument.
    :param width: the rounding.
    :param xp: the array namespace (NumPy's, or CasADi's module for its symbols).
    """
    return 0.5 * (z + xp.sqrt(z * z + width * width))


def smooth_step(z: Any, width: Any, xp: Any) -> Any:
    """The slope of :func:`smooth_ramp`, ``(1 + z / sqrt(z^2 + width^2)) / 2`` (``width > 0``).

    :param z: the argument.
    :param width: the rounding.
    :param xp: the array namespace.
    """
    return 0.5 + 0.5 * z / xp.sqrt(z * z + width * width)


#: A side's pushing-only rule rounded over this share of the spring's torque at the rounding's twist.
TORQUE_ROUNDING = 0.1


class SmoothedDrive(TwoMassDrive):
    """A :class:`~backlash_envs.plants.TwoMassDrive` whose coupling's torque is smooth in the state:
    past each edge the spring ``K_S`` on the rounded excess twist :func:`smooth_ramp` of ``phi - gap_r``
    (mirrored on the left) plus the damper ``C_S w`` weighed by the ramp's slope (0 in the gap, 1 in contact), and
    the side's torque rounded to ``max(0, .)`` (pushing only) over :data:`TORQUE_ROUNDING` ``rounding K_S``
    Nm times that slope.

    :param drive: the drive whose coefficients the model takes.
    :param rounding: the twist, rad (> 0), over which the gap's edges are rounded.
    """

    piecewise = False

    def __init__(self, drive: TwoMassDrive, rounding: float) -> None:
        vars(self).update(vars(drive))
        if not (isinstance(rounding, (int, float)) and 0.0 < rounding < math.inf):
            raise ValueError(f"rounding must be a twist in rad, > 0, got {rounding!r}")
        self.rounding = float(rounding)

    def derivatives(self, x: Any, u: Any, xp: Any) -> list[Any]:
        s = self.rounding
        phi, rate = x[2] - x[0], x[3] - x[1]
        torque_rounding = TORQUE_ROUNDING * s * self.K_S
        beyond_right, beyond_left = phi - self.gap_r, -self.gap_l - phi
        contact_right, contact_left = smooth_step(beyond_right, s, xp), smooth_step(beyond_left, s, xp)
        push = self.K_S * smooth_ramp(beyond_right, s, xp) + self.C_S * rate * contact_right
        pull = self.K_S * smooth_ramp(beyond_left, s, xp) - self.C_S * rate * contact_left
        # Each side's max(0, .) rounded where it is in contact (a width that vanishes in the gap,
        # floored so that its derivative stays finite at 0).
        floor = 1e-9 * torque_rounding
        tau = smooth_ramp(push, torque_rounding * contact_right + floor, xp) - smooth_ramp(pull, torque_rounding * contact_left + floor, xp)
        w_l = x[1]
        friction = self.F_c * xp.tanh(w_l * self._inv_width) + self.B_L * w_l
        return [w_l, (tau - friction) * self._inv_J_L, x[3], (u - tau) * self.input_gain]


#: The largest step, in units of the shaft's period over 2 pi, of the model's RK4 (its resonance in contact).
RESONANCE_STEP = 0.15


def model_substeps(plant: TwoMassDrive, dt: float) -> int:
    """The RK4 steps per period of the MPC's model: the fewest that keep ``omega h`` within
    :data:`RESONANCE_STEP`, ``omega = sqrt(K_S (1 / J_M + 1 / J_L))`` the shaft's resonance in contact
    (4 at the task's 1 ms; the env takes 40 to integrate the kinks to 1e-6, which the rounded model has not).

    :param plant: the nominal drive.
    :param dt: the control period.
    """
    omega = math.sqrt(plant.K_S * (1.0 / plant.J_M + 1.0 / plant.J_L))
    return max(1, math.ceil(omega * dt / RESONANCE_STEP))


def check_drive(name: str, plant: Any) -> None:
    """Refuse, in one line, a plant that is not a two-mass drive.

    :param name: the controller's class name, for the message.
    :param plant: the plant given.
    :raises ValueError: if ``plant`` is not a :class:`~backlash_envs.plants.TwoMassDrive`.
    """
    if not isinstance(plant, TwoMassDrive):
        raise ValueError(f"{name} steers a two-mass drive (TwoMassDrive), not a {type(plant).__name__}")


class DriveNMPC(NMPC):
    """``nmpc`` on a two-mass drive (module docstring): the planner on :class:`SmoothedDrive`, the
    state and an input disturbance from an EKF on the measured states.

    :param facts: the env's facts.
    :param constants: the MPC's constants, the model's rounding and the estimator's noise.
    :param plant: the nominal drive.
    :param substeps: the RK4 steps per period the model takes (default: :func:`model_substeps`).
    :param x_limit: the env's bound on every state.
    :raises ValueError: on a plant that is not a two-mass drive, or constants it does not read set.
    :raises ImportError: if CasADi is not installed.
    """

    constants: DriveNMPCConstants

    def __init__(self, facts: EnvFacts, constants: DriveNMPCConstants, plant: Any, substeps: int | None = None, x_limit: float = math.inf) -> None:
        check_drive(type(self).__name__, plant)
        substeps = model_substeps(plant, facts.dt) if substeps is None else substeps
        self.constants, self.substeps = constants, substeps
        self.plant = SmoothedDrive(plant, constants.rounding)
        self.measured = tuple(plant.measured)
        n, dt = plant.n, facts.dt
        extra_spread, extra_walk = self.extras()
        self.size = n + len(extra_spread)
        BaselinePolicy.__init__(self, facts)
        self.model = HorizonModel(self.plant, facts.dt, substeps, constants, x_limit, self.estimated)
        self.predictor = MappedCall(step_function(self.plant, facts.dt, substeps, self.estimated, sensitivities=bool(self.estimated)))
        self.u_low, self.u_high = -facts.v_max, facts.v_max
        # Random walks per period from their spreads per square-root second: the same at any period.
        walk = [constants.angle_walk, constants.speed_walk, constants.angle_walk, constants.speed_walk, *extra_walk]
        self.process_noise = np.diag(np.square(walk) * dt)
        stds = [(constants.angle_std, constants.speed_std)[index % 2] for index in self.measured]
        self.measurement_noise = np.diag(np.square(stds))
        self.selection = np.eye(self.size)[list(self.measured)]
        # A row's first estimate's spread: the load anywhere in the gap, the motor ten measurements' spread.
        half, angle, speed = 0.5 * (plant.gap_l + plant.gap_r), 10.0 * constants.angle_std, 10.0 * constants.speed_std
        self.prior = np.diag(np.square([half, speed, angle, speed, *extra_spread]))
        self.centre = 0.5 * (plant.gap_r - plant.gap_l)

    def extras(self) -> tuple[list[float], list[float]]:
        """What the EKF estimates beside the state, as its entries' spreads at a row's first period
        and their random walks per square-root second: the input disturbance ``d``."""
        return [self.constants.disturbance_prior], [self.constants.disturbance_walk]

    def required_entries(self) -> list[str]:
        return [f"x{i + 1}" for i in self.measured] + ["yr"] + [f"yr_d{k}" for k in range(1, self.facts.n + 1)]

    def initial_state(self) -> dict[str, list[float]]:
        size = self.size
        return {"u": [0.0], "primed": [0.0], "z": [0.0] * size, "covariance": [0.0] * (size * size), "plan": [0.0] * self.constants.horizon}

    def control(self, obs: dict[str, Any], state: State, xp: Any) -> Any:
        n, size = self.facts.n, self.size
        single = xp is not np
        y = np.array([np.atleast_1d(obs[f"x{i + 1}"]) for i in self.measured], dtype=np.float64)
        rows = y.shape[1]

        read = state_reader(state, rows, single)
        u, primed = read("u")[0], read("primed")[0] > 0.0
        z, covariance = read("z").T, read("covariance").T.reshape(rows, size, size)
        if primed.any():
            predicted, spread = self._predict(z, covariance, u)
            z, covariance = np.where(primed[:, None], predicted, z), np.where(primed[:, None, None], spread, covariance)
        if not primed.all():
            start, start_spread = self._start(y)
            z, covariance = np.where(primed[:, None], z, start), np.where(primed[:, None, None], covariance, start_spread)
        z, covariance = self._correct(z, covariance, y)
        z = self.bounded(z)
        d, model = self.model_inputs(z)
        plan = self.planned(obs, z[:, :n].T, u, d, read("plan"), primed, model)
        action = np.where(np.isfinite(plan).all(axis=0) & np.isfinite(z).all(axis=1), np.clip(plan[0], self.u_low, self.u_high), np.nan)
        updates = {
            "u": [action],
            "primed": [np.ones(rows)],
            "z": list(z.T),
            "covariance": list(covariance.reshape(rows, size * size).T),
            "plan": list(plan),
        }
        store_state(state, updates, single)
        return float(action[0]) if single else action

    def estimates(self) -> dict[str, np.ndarray]:
        """The estimator's current values per row: the four states (``theta_L, w_L, theta_M, w_M``)
        and the input disturbance ``d`` (zeros before the first step)."""
        return dict(zip(("theta_L", "w_L", "theta_M", "w_M", "d"), self._estimates()))

    def _estimates(self) -> np.ndarray:
        # The estimates ``z`` by entry, ``(size, rows)`` (zeros before the first step).
        z = self.adaptive_state().get("z")
        return np.zeros((self.size, 1)) if z is None else np.atleast_2d(np.asarray(z, dtype=np.float64).T).T

    def model_inputs(self, z: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """The input disturbance the plan adds to its torques, ``(rows,)``, and the model's other
        inputs (:class:`~baselines.nmpc.HorizonModel`'s ``model``) from the estimates ``z``, ``(rows, size)``."""
        return z[:, self.facts.n], ()

    def sensitivities(self, z: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One period of the model from the estimates ``z`` with the torques ``u``: the states after it,
        ``(rows, n)``, and their derivatives in the state, ``(rows, n, n)``, and in the extras, ``(rows, n, size - n)``.

        :param z: the estimates.
        :param u: the torques applied.
        """
        n, rows = self.facts.n, z.shape[0]
        after, a, b = self.predictor(z[:, :n].T, (u + z[:, n])[None, :])
        return after.reshape(n, rows).T, a.reshape(n, rows, n).transpose(1, 0, 2), b.reshape(n, rows).T[:, :, None]

    def bounded(self, z: np.ndarray) -> np.ndarray:
        """The estimates after a correction, kept where the model holds (all of them, here).

        :param z: the estimates, ``(rows, size)``.
        """
        return z

    def _start(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # A row's first estimate: the motor as measured, the load at rest at the gap's centre behind
        # it, the extras at zero (no disturbance; the nominal coefficients).
        rows = y.shape[1]
        motor = y[list(self.measured).index(2)], y[list(self.measured).index(3)]
        z = np.zeros((rows, self.size))
        z[:, : self.facts.n] = np.stack([motor[0] - self.centre, motor[1], motor[0], motor[1]], axis=1)
        return z, np.broadcast_to(self.prior, (rows, *self.prior.shape))

    def _predict(self, z: np.ndarray, covariance: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # The estimate carried over the last period with the torque applied (the extras random-walking), and its spread.
        n, rows = self.facts.n, z.shape[0]
        after, by_state, by_extra = self.sensitivities(z, u)
        transition = np.broadcast_to(np.eye(self.size), (rows, self.size, self.size)).copy()
        transition[:, :n, :n] = by_state
        transition[:, :n, n:] = by_extra
        predicted = np.concatenate([after, z[:, n:]], axis=1)
        return predicted, transition @ covariance @ transition.transpose(0, 2, 1) + self.process_noise

    def _correct(self, z: np.ndarray, covariance: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # The Kalman update with the measured states.
        h = self.selection
        innovation_covariance = h @ covariance @ h.T + self.measurement_noise
        gain = np.linalg.solve(innovation_covariance, h @ covariance).transpose(0, 2, 1)  # P H' S^-1 (S, P symmetric)
        innovation = y.T - z @ h.T
        z = z + (gain @ innovation[..., None])[..., 0]
        covariance = (np.eye(h.shape[1]) - gain @ h) @ covariance
        return z, 0.5 * (covariance + covariance.transpose(0, 2, 1))


class DriveAdaptiveNMPC(DriveNMPC):
    """``adaptive_nmpc`` on a two-mass drive: :class:`DriveNMPC` whose EKF estimates, beside the state,
    the drive's coefficients (relative to the nominal ones, random-walking slowly) and a disturbance on
    each equation but the first plus a Coulomb level on the load (:func:`~baselines.nmpc.step_function`'s
    estimator model, as :class:`~baselines.adaptive_nmpc.AdaptiveNMPC`'s), which the plan's model takes.
    With the state unmeasured, the coefficients are learned through the state's estimate: the gap's
    edges from where the motor meets the load's torque, the inertias from its accelerations.

    :param facts: the env's facts.
    :param constants: :class:`DriveNMPC`'s constants and the coefficients' prior and walk.
    :param plant: the nominal drive (its coefficients are the prior's mean).
    :param substeps: the RK4 steps per period the model takes (default: :func:`model_substeps`).
    :param x_limit: the env's bound on every state.
    :raises ValueError: on a plant that is not a two-mass drive.
    :raises ImportError: if CasADi is not installed.
    """

    constants: DriveAdaptiveNMPCConstants

    def __init__(
        self, facts: EnvFacts, constants: DriveAdaptiveNMPCConstants, plant: Any, substeps: int | None = None, x_limit: float = math.inf
    ) -> None:
        check_drive(type(self).__name__, plant)  # before its coefficients are read
        self.estimated = tuple(name for name in plant.COEFFICIENTS if name not in plant.KNOWN)
        self.nominal = np.array([plant.coefficients()[name] for name in self.estimated], dtype=np.float64)
        # A torque in Nm as each equation's rate: on the load's speed, the motor's angle (none), the motor's speed.
        self.per_torque = np.array([1.0 / plant.J_L, 0.0, 1.0 / plant.J_M])
        super().__init__(facts, constants, plant, substeps, x_limit)

    def extras(self) -> tuple[list[float], list[float]]:
        """The coefficients (relative), the disturbances on the equations but the first (units of
        their rates: a torque's ``disturbance_prior`` and ``disturbance_walk`` through each inertia; none
        on the motor's angle) and the load's Coulomb level (Nm)."""
        c, m = self.constants, len(self.estimated)
        tiny = 1e-9  # the motor angle's equation has no disturbance: a spread that keeps the filter regular
        torque_spread = [max(tiny, c.disturbance_prior * k) for k in self.per_torque]
        torque_walk = [max(tiny, c.disturbance_walk * k) for k in self.per_torque]
        return [c.prior_spread] * m + torque_spread + [c.disturbance_prior], [c.coefficient_walk] * m + torque_walk + [c.disturbance_walk]

    def model_inputs(self, z: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        n, m = self.facts.n, len(self.estimated)
        coefficients = self.nominal * (1.0 + z[:, n : n + m])
        return np.zeros(z.shape[0]), (coefficients.T, z[:, n + m :].T)

    def sensitivities(self, z: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n, m, rows = self.facts.n, len(self.estimated), z.shape[0]
        _, model = self.model_inputs(z)
        after, a, _, by_coefficient, by_disturbance = self.predictor(z[:, :n].T, u[None, :], *model)
        by_coefficient = by_coefficient.reshape(n, rows, m).transpose(1, 0, 2) * self.nominal  # z holds relative coefficients
        by_disturbance = by_disturbance.reshape(n, rows, n).transpose(1, 0, 2)
        return after.reshape(n, rows).T, a.reshape(n, rows, n).transpose(1, 0, 2), np.concatenate([by_coefficient, by_disturbance], axis=2)

    def bounded(self, z: np.ndarray) -> np.ndarray:
        """The coefficients within ``[1 / bound, bound]`` times their nominal values, the Coulomb level >= 0.

        :param z: the estimates, ``(rows, size)``.
        """
        n, m, bound = self.facts.n, len(self.estimated), self.constants.bound
        z = z.copy()
        z[:, n : n + m] = np.clip(z[:, n : n + m], 1.0 / bound - 1.0, bound - 1.0)
        z[:, -1] = np.maximum(z[:, -1], 0.0)
        return z

    def estimates(self) -> dict[str, np.ndarray]:
        """The estimator's current values per row: the four states, each coefficient (absolute), the
        disturbances ``d_2 .. d_4`` and the load's Coulomb level ``coulomb`` (nominal before the first step)."""
        z = self._estimates()
        n, m = self.facts.n, len(self.estimated)
        names = ["theta_L", "w_L", "theta_M", "w_M", *self.estimated, "d_2", "d_3", "d_4", "coulomb"]
        values = [*z[:n], *(self.nominal[:, None] * (1.0 + z[n : n + m])), *z[n + m :]]
        return dict(zip(names, values))
