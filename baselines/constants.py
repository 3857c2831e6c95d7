"""Design constants of the fuzzy backstepping controllers, one dataclass per scheme.

The paper's Tables I and II are lost; each preset in :mod:`baselines.presets` says why it holds
the values it holds. Per-step constants are tuples with one entry per backstepping step
``i = 1..n``; a single number stands for all steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np


def _per_step(name: str, value: Any) -> tuple[float, ...]:
    values = (value,) if np.ndim(value) == 0 else tuple(value)
    if not values or not all(isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) for v in values):
        raise ValueError(f"{name} must be a finite number or a tuple of them, got {value!r}")
    return tuple(float(v) for v in values)


def _positive(name: str, value: Any) -> tuple[float, ...]:
    values = _per_step(name, value)
    if not all(v > 0 for v in values):
        raise ValueError(f"{name} must be > 0 (every entry), got {value!r}")
    return values


def _above_one(name: str, value: Any) -> float:
    (number,) = _per_step(name, value)
    if number <= 1.0:
        raise ValueError(f"{name} must be > 1, got {value!r}")
    return number


@dataclass(frozen=True)
class BacksteppingConstants:
    """Constants of the virtual controls (15)/(43) and the laws (23)-(24), shared by both schemes.

    :param k: ``k_i > 0``, the linear feedback gains.
    :param a: ``a_i > 0``; smaller weighs the fuzzy term ``z_i W_i phi^T phi / (2 a_i^2)`` more.
    :param r: ``r_i > 0``, adaptation gains of ``What_i`` (23).
    :param Gamma: ``Gamma_i > 0``, adaptation gains of ``epshat_i`` (24).
    :param varsigma: ``varsigma_i > 0``, widths of the robust ``tanh(z_i / varsigma_i)`` terms.
    :param sigma_0: ``sigma_0i > 0``, leakage of ``What_i``.
    :param k_0: ``k_0i > 0``, leakage of ``epshat_i``.
    :param W0: initial ``What_i``.
    :param eps0: initial ``epshat_i``.
    :param memberships: memberships per fuzzy input (the paper: 3).
    """

    k: Any = 30.0
    a: Any = 1.0
    r: Any = 1.0
    Gamma: Any = 1.0
    varsigma: Any = 0.5
    sigma_0: Any = 0.1
    k_0: Any = 0.1
    W0: Any = 0.5
    eps0: Any = 0.5
    memberships: int = 3

    def __post_init__(self) -> None:
        for name in ("k", "a", "r", "Gamma", "varsigma", "sigma_0", "k_0"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        for name in ("W0", "eps0"):
            object.__setattr__(self, name, _per_step(name, getattr(self, name)))
        if isinstance(self.memberships, bool) or not isinstance(self.memberships, (int, np.integer)) or self.memberships < 1:
            raise ValueError(f"memberships must be an integer >= 1, got {self.memberships!r}")

    def step(self, name: str, n: int) -> tuple[float, ...]:
        """The constant ``name`` for steps ``1..n`` (a single entry is repeated).

        :param name: a per-step field.
        :param n: the plant's order.
        :raises ValueError: if the field has neither 1 nor ``n`` entries.
        """
        values = getattr(self, name)
        if len(values) == 1:
            return values * n
        if len(values) != n:
            raise ValueError(f"{name} has {len(values)} entries; a plant of order {n} needs one entry per step ({n}) or a single one")
        return values

    @classmethod
    def field_names(cls) -> list[str]:
        """Every constant's name (the keywords ``make_policy`` accepts)."""
        return [item.name for item in fields(cls)]


@dataclass(frozen=True)
class SchemeIConstants(BacksteppingConstants):
    """Scheme I (Theorem 1): adds the adaptive smooth inverse (16)-(17) and its law (25).

    :param gamma: ``gamma > 0`` in (25).
    :param sigma: ``sigma > 0``, leakage of ``thhat`` in (25).
    :param Gamma_theta: ``Gamma_theta``, 3 positive diagonal entries or a symmetric positive-definite 3x3.
    :param kappa: ``kappa > 0`` of the switches (9)-(10).
    :param tau_d: time constant (s) of the filtered derivative that gives ``u_d'`` (not in the paper).
    :param theta_floor: the floor kept under the slope estimate ``thhat_1`` (> 0; (17) divides by it).
    :param theta0: initial ``thhat = (m, -m b_r, -m b_l)`` estimate.
    """

    gamma: float = 1.0
    sigma: float = 0.01
    Gamma_theta: Any = (1e-4, 1e-4, 1e-4)
    kappa: float = 5.0
    tau_d: float = 0.05
    theta_floor: float = 0.2
    theta0: Any = (1.0, -4.0, 3.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("gamma", "sigma", "kappa", "tau_d", "theta_floor"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        matrix = np.asarray(self.Gamma_theta, dtype=np.float64)
        matrix = np.diag(matrix) if matrix.shape == (3,) else matrix
        if matrix.shape != (3, 3) or not np.allclose(matrix, matrix.T) or np.any(np.linalg.eigvalsh(matrix) <= 0):
            raise ValueError(f"Gamma_theta must be 3 positive numbers or a symmetric positive-definite 3x3, got {self.Gamma_theta!r}")
        object.__setattr__(self, "Gamma_theta", tuple(map(tuple, matrix.tolist())))
        theta0 = _per_step("theta0", self.theta0)
        if len(theta0) != 3 or theta0[0] < self.theta_floor:
            raise ValueError(f"theta0 must be 3 numbers with theta0[0] >= theta_floor, got {self.theta0!r}")
        object.__setattr__(self, "theta0", theta0)


#: The Nussbaum functions of Theorem 2 by name.
NUSSBAUM = ("eta_squared_cos", "exp_eta_squared_cos")


@dataclass(frozen=True)
class SchemeIIConstants(BacksteppingConstants):
    """Scheme II (Theorem 2): ``v = N(eta) Q`` with ``eta' = gamma z_n Q`` (42), (45).

    :param gamma: ``gamma > 0``, adaptation gain of ``eta``.
    :param eta0: initial ``eta``.
    :param nussbaum: ``"eta_squared_cos"`` (``eta^2 cos eta``) or ``"exp_eta_squared_cos"``.
    :param eta_max: ``|eta|`` beyond which the gain is deemed overflowed (an error is raised).
    """

    gamma: float = 0.01
    eta0: float = 0.1
    nussbaum: str = "eta_squared_cos"
    eta_max: float = field(default=1e6)

    def __post_init__(self) -> None:
        super().__post_init__()
        (gamma,) = _positive("gamma", self.gamma)
        (eta_max,) = _positive("eta_max", self.eta_max)
        (eta0,) = _per_step("eta0", self.eta0)
        object.__setattr__(self, "gamma", gamma)
        object.__setattr__(self, "eta0", eta0)
        if self.nussbaum not in NUSSBAUM:
            raise ValueError(f"nussbaum must be one of {NUSSBAUM}, got {self.nussbaum!r}")
        if self.nussbaum == "exp_eta_squared_cos":
            # exp(eta^2) overflows float64 for |eta| > 26.6.
            eta_max = min(eta_max, 26.0)
        object.__setattr__(self, "eta_max", eta_max)
        if abs(eta0) > eta_max:
            raise ValueError(f"eta0 must be within [-eta_max, eta_max] = [-{eta_max}, {eta_max}], got {eta0!r}")


@dataclass(frozen=True)
class CommandLimits:
    """The limits command-filtered backstepping adds (:mod:`baselines.saturation`).

    :param alpha_max: magnitude limits of the virtual controls ``alpha_1..alpha_{n-1}``, > 0 (one,
        or one per virtual control).
    :param tau_alpha: time constant, >= 0, of the command filter whose rate ``alpha_i^c'`` is fed
        forward into ``alpha_{i+1}`` (Farrell et al. 2009); 0 (the default) feeds nothing forward,
        as the paper's steps, whose fuzzy terms absorb ``alpha_i'``.
    """

    alpha_max: Any = 5.0
    tau_alpha: float = 0.0

    def check_limits(self) -> None:
        """Validate ``alpha_max`` and ``tau_alpha`` (called by the schemes' ``__post_init__``)."""
        object.__setattr__(self, "alpha_max", _positive("alpha_max", self.alpha_max))
        if isinstance(self.tau_alpha, bool) or not isinstance(self.tau_alpha, (int, float)) or not 0.0 <= self.tau_alpha < np.inf:
            raise ValueError(f"tau_alpha must be a finite number >= 0, got {self.tau_alpha!r}")
        object.__setattr__(self, "tau_alpha", float(self.tau_alpha))

    def command_limits(self, n: int) -> tuple[float, ...]:
        """The limits of ``alpha_1..alpha_{n-1}``.

        :param n: the plant's order.
        :raises ValueError: if ``alpha_max`` has neither 1 nor ``n - 1`` entries.
        """
        values = self.alpha_max
        if len(values) == 1:
            return values * (n - 1)
        if len(values) != n - 1:
            raise ValueError(f"alpha_max has {len(values)} entries; a plant of order {n} needs one per virtual control ({n - 1}) or a single one")
        return values


@dataclass(frozen=True)
class SchemeIAWConstants(SchemeIConstants, CommandLimits):
    """Saturation-aware Scheme I: Scheme I's constants and the limits of command-filtered backstepping."""

    def __post_init__(self) -> None:
        super().__post_init__()
        self.check_limits()


@dataclass(frozen=True)
class SchemeIIAWConstants(SchemeIIConstants, CommandLimits):
    """Saturation-aware Scheme II: Scheme II's constants and the limits of command-filtered backstepping."""

    def __post_init__(self) -> None:
        super().__post_init__()
        self.check_limits()


@dataclass(frozen=True)
class OracleConstants:
    """The privileged oracle's law (:class:`baselines.oracle.Oracle`).

    :param lam: ``lambda > 0``, the rate of the sliding surface ``e' = -lambda e`` near the reference, 1/s.
    :param rate_max: ``> 0``, the largest ``|e'|`` the surface asks for far from the reference.
    :param c: ``> 0``, the decay rate of the sliding variable, 1/s.
    :param hold_tolerance: ``>= 0``, the output change below which the actuator is held in its gap.
    """

    lam: float = 20.0
    rate_max: float = 5.0
    c: float = 30.0
    hold_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("lam", "rate_max", "c"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        (tolerance,) = _per_step("hold_tolerance", self.hold_tolerance)
        if tolerance < 0.0:
            raise ValueError(f"hold_tolerance must be >= 0, got {self.hold_tolerance!r}")
        object.__setattr__(self, "hold_tolerance", tolerance)


@dataclass(frozen=True)
class PIDConstants:
    """PID on the tracking error with conditional-integration anti-windup.

    ``v = -(kp e + ki I + kd e')`` with ``e' = x2 - yr'`` (``x1' = f1 + x2`` in strict-feedback form,
    the measurable part of the error's rate); ``I`` stops integrating while ``v`` is saturated and
    the error would push it further.

    For a plant of order 3 or more, ``kdd`` adds ``- kdd (x3 - yr'')``, the measurable part of
    ``e''`` (a PID with acceleration feedback: the current of a motor drive); 0 leaves the PID.

    :param kp: proportional gain, > 0.
    :param ki: integral gain, > 0.
    :param kd: derivative gain, > 0.
    :param kdd: acceleration gain, >= 0 (read only for plants of order >= 3).
    """

    kp: float = 60.0
    ki: float = 40.0
    kd: float = 15.0
    kdd: float = 0.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        (kdd,) = _per_step("kdd", self.kdd)
        if kdd < 0.0:
            raise ValueError(f"kdd must be >= 0, got {self.kdd!r}")
        object.__setattr__(self, "kdd", kdd)


@dataclass(frozen=True)
class NMPCConstants:
    """The nonlinear MPC (:class:`baselines.nmpc.NMPC`): horizon, weights, estimator and inverse.

    The cost over the horizon is ``sum_k q_e (x1_k - yr_k)^2 + q_v (x2_k - yr'_k)^2 + r_du (u_k - u_{k-1})^2``.

    :param horizon: prediction steps of the control period, an integer >= 2.
    :param q_e: weight of the tracking error, > 0.
    :param q_v: weight of the velocity error ``x2 - yr'`` (read for plants of order >= 2), >= 0.
    :param r_du: weight of the actuator output's change per period, > 0.
    :param iterations: Gauss-Newton iterations per period (1: the real-time iteration), an integer >= 1.
    :param d_gain: the input-disturbance estimator's gain per period, in (0, 1]: the share of the
        last period's unexplained input that enters the estimate (offset-free MPC).
    :param deadband: the change of the actuator output below which the inverse holds ``v`` in the gap, >= 0.
    """

    horizon: int = 15
    q_e: float = 1.0e4
    q_v: float = 10.0
    r_du: float = 1.0e-2
    iterations: int = 1
    d_gain: float = 0.5
    deadband: float = 0.0

    def __post_init__(self) -> None:
        for name, low in (("horizon", 2), ("iterations", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
            object.__setattr__(self, name, int(value))
        for name in ("q_e", "r_du"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        for name in ("q_v", "deadband"):
            (value,) = _per_step(name, getattr(self, name))
            if value < 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        (gain,) = _per_step("d_gain", self.d_gain)
        if not 0.0 < gain <= 1.0:
            raise ValueError(f"d_gain must be in (0, 1], got {self.d_gain!r}")
        object.__setattr__(self, "d_gain", gain)


@dataclass(frozen=True)
class DriveNMPCConstants(NMPCConstants):
    """``nmpc`` on a two-mass drive (:class:`baselines.drive_mpc.DriveNMPC`): the MPC's constants, the
    model's rounding of the gap and its estimator's noise, in physical units (the same at any period).

    :param rounding: the twist over which the model rounds the gap's edges, rad, > 0.
    :param angle_std: the standard deviation of a measured angle, rad, > 0 (a 16-bit encoder's step is 1e-4).
    :param speed_std: the standard deviation of a measured speed, rad/s, > 0.
    :param angle_walk: the angles' random walk, rad per square-root second, > 0.
    :param speed_walk: the speeds' random walk (what the model's torques miss), rad/s per square-root second, > 0:
        5 is a torque error of about 1 Nm on the bench's 0.005 kg m² over a 1 ms period (0.16 rad/s).
    :param disturbance_walk: the input disturbance's random walk, Nm per square-root second, > 0.
    :param disturbance_prior: the input disturbance's spread at a row's first period, Nm, > 0.

    ``d_gain`` and ``deadband`` stay at their defaults: the EKF estimates the disturbance
    (``disturbance_walk``), and the torque goes to the motor with no inverse.
    """

    rounding: float = 3.0e-4
    angle_std: float = 1.0e-4
    speed_std: float = 1.0e-2
    angle_walk: float = 1.0e-4
    speed_walk: float = 5.0
    disturbance_walk: float = 1.0
    disturbance_prior: float = 0.3

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("rounding", "angle_std", "speed_std", "angle_walk", "speed_walk", "disturbance_walk", "disturbance_prior"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        for name, meaning in (("d_gain", "its EKF estimates the disturbance: set disturbance_walk"), ("deadband", "it has no inverse")):
            if getattr(self, name) != getattr(NMPCConstants, name):
                raise ValueError(f"{name}: the drive's nmpc does not read it ({meaning}), got {getattr(self, name)!r}")


@dataclass(frozen=True)
class DriveAdaptiveNMPCConstants(DriveNMPCConstants):
    """``adaptive_nmpc`` on a two-mass drive (:class:`baselines.drive_mpc.DriveAdaptiveNMPC`): the drive's
    ``nmpc`` constants (its disturbances, a torque's spread and walk, enter each speed's equation through
    its inertia) and its coefficients' prior and walk.

    :param prior_spread: the prior's standard deviation of every coefficient, relative to its nominal
        value, > 0 (0.15: a uniform draw within +-25 %, the model-error split's, has 0.14).
    :param coefficient_walk: the coefficients' random walk, relative, per square-root second, > 0.
    :param bound: the estimates stay within ``[1 / bound, bound]`` times the nominal values, > 1.
    """

    prior_spread: float = 0.15
    coefficient_walk: float = 0.01
    bound: float = 3.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("prior_spread", "coefficient_walk"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        object.__setattr__(self, "bound", _above_one("bound", self.bound))


@dataclass(frozen=True)
class AdaptiveNMPCConstants(NMPCConstants):
    """The adaptive nonlinear MPC (:class:`baselines.adaptive_nmpc.AdaptiveNMPC`): the MPC's constants
    and those of its estimator, an extended Kalman filter on the plant's coefficients and a
    disturbance on each equation but the first.

    :param prior_spread: the prior's standard deviation of every coefficient, relative to its nominal value, > 0.
    :param coefficient_drift: the coefficients' random walk per period, relative, >= 0.
    :param disturbance_drift: the disturbances' random walk per period (units of each state's rate), > 0.
    :param measurement_std: the standard deviation of a measured state's unexplained change per period, > 0.
    :param bound: the estimates stay within ``[1 / bound, bound]`` times the nominal values, > 1.
    """

    prior_spread: float = 0.3
    coefficient_drift: float = 1.0e-4
    disturbance_drift: float = 0.5
    measurement_std: float = 1.0e-3
    bound: float = 3.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("prior_spread", "disturbance_drift", "measurement_std"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        (drift,) = _per_step("coefficient_drift", self.coefficient_drift)
        if drift < 0.0:
            raise ValueError(f"coefficient_drift must be >= 0, got {self.coefficient_drift!r}")
        object.__setattr__(self, "coefficient_drift", drift)
        object.__setattr__(self, "bound", _above_one("bound", self.bound))


@dataclass(frozen=True)
class CascadeConstants:
    """The servo drive's cascade (:class:`~baselines.cascade.Cascade`), tuned by a stated rule from
    the nominal two-mass plant: the speed loop's crossover ``omega_s`` a ``speed_ratio``-th of the
    shaft's antiresonance ``sqrt(K_S / J_L)`` (the rigid inertia ``J_M + J_L`` below it), the PI's
    integral time ``integral_ratio / omega_s`` and the position loop's gain ``omega_s / position_ratio``:
    each loop a few times slower than the one inside it (a symmetric optimum's spacing of 2, squared).

    :param speed_ratio: the antiresonance over the speed loop's crossover, > 0.
    :param integral_ratio: the speed PI's integral time times ``omega_s``, > 0.
    :param position_ratio: ``omega_s`` over the position loop's gain, > 0.
    :param gap_inverse: whether the position loop aims the motor past the gap, at ``y_r`` plus the
        nominal edge on the side the load's torque needs and the shaft's twist under it (the gap's
        inverse; the load's angle is not measured).
    :param torque_width: the load torque, Nm (> 0), over which that aim moves from one edge to the other.
    """

    speed_ratio: float = 3.0
    integral_ratio: float = 4.0
    position_ratio: float = 4.0
    gap_inverse: bool = False
    torque_width: float = 0.05

    def __post_init__(self) -> None:
        for name in ("speed_ratio", "integral_ratio", "position_ratio", "torque_width"):
            (value,) = _positive(name, getattr(self, name))
            object.__setattr__(self, name, value)
        if not isinstance(self.gap_inverse, (bool, np.bool_)):
            raise ValueError(f"gap_inverse must be True or False, got {self.gap_inverse!r}")
