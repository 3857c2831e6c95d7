"""An adaptive nonlinear MPC (``adaptive_nmpc``): ``nmpc``'s planner on a model whose coefficients an
extended Kalman filter estimates while it runs, for a plant known only to its nominal values.

- **Model.** The nominal plant's class with its physical coefficients (all but those constants of
  nature fix: :attr:`~backlash_envs.plants.StrictFeedbackPlant.KNOWN`) as estimates ``p``, plus a
  disturbance ``d_i`` on each equation but the first (a load, a friction, what no coefficient
  explains); ``d`` on the last equation is ``nmpc``'s offset-free input disturbance.
- **Estimator.** An EKF on ``theta = (p / p_nominal - 1, d)`` with a random-walk model: each period
  the measured state is compared with the one-period prediction from the last state and the
  estimated actuator output, and the innovation updates ``theta`` through the prediction's
  Jacobians (CasADi's, of the same compiled period as the planner's). The prior is the nominal
  plant with a relative spread; the coefficients drift slowly, the disturbances fast, so a slowly
  varying error goes into the coefficients (which follow the state, as a gravity or an inertia
  error does) and a sudden one into ``d``.
- **Planner and inverse.** ``nmpc``'s (:class:`~baselines.nmpc.NMPC`): Gauss-Newton real-time
  iterations over the horizon on the estimated model, and the nominal backlash's inverse.

Why this and not the others the literature offers: the errors of the model-error splits are in the
plant's physical coefficients, which enter the one-period map smoothly and, for the arms, linearly,
so an EKF identifies them from the tracking motion itself (a sine is persistently exciting) at the
cost of one more CasADi call per period; a robust (tube) MPC would give up accuracy on every plant to
bound the worst one, and moving-horizon estimation costs a small NLP per period for what an EKF gets
from one linearisation. The fuzzy schemes adapt too, but a general approximator, not the plant's
structure, so they learn slower and less.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.plants import StrictFeedbackPlant
from baselines.constants import AdaptiveNMPCConstants
from baselines.nmpc import NMPC, MappedCall, step_function
from baselines.policy import EnvFacts


class AdaptiveNMPC(NMPC):
    """``nmpc`` on a model whose coefficients and disturbances an EKF estimates (module docstring).

    :param facts: the env's facts.
    :param constants: the MPC's and the estimator's constants.
    :param plant: the nominal plant model (its coefficients are the prior's mean).
    :param backlash: the nominal backlash.
    :param substeps: the env's RK4 steps per period.
    :param x_limit: the env's bound on every state.
    :raises ImportError: if CasADi is not installed.
    :raises ValueError: if the plant has no coefficients to estimate.
    """

    constants: AdaptiveNMPCConstants

    def __init__(
        self,
        facts: EnvFacts,
        constants: AdaptiveNMPCConstants,
        plant: StrictFeedbackPlant,
        backlash: AsymmetricBacklash,
        substeps: int = 1,
        x_limit: float = math.inf,
    ) -> None:
        self.estimated = tuple(name for name in plant.COEFFICIENTS if name not in plant.KNOWN)
        if not self.estimated or plant.n < 2:
            raise ValueError(f"adaptive_nmpc estimates a plant's coefficients and needs n >= 2: {type(plant).__name__} has {list(self.estimated)}")
        m, n = len(self.estimated), plant.n
        self.size = m + n
        self.nominal = np.array([plant.coefficients()[name] for name in self.estimated], dtype=np.float64)
        # The friction's level in units of the plant's typical input, as the coefficients are relative.
        self.scale = np.concatenate([self.nominal, np.ones(n - 1), [plant.TYPICAL_INPUT]])
        relative = [constants.coefficient_drift**2] * m
        self.process_noise = np.diag(relative + [constants.disturbance_drift**2] * (n - 1) + [constants.coefficient_drift**2])
        super().__init__(facts, constants, plant, backlash, substeps, x_limit)  # its model takes the estimates
        self.predictor = MappedCall(step_function(plant, facts.dt, substeps, self.estimated, sensitivities=True))

    def initial_state(self) -> dict[str, list[float]]:
        c, n, size = self.constants, self.facts.n, self.size
        m = size - n
        # The prior: the nominal coefficients, spread relatively; no disturbance, spread as its drift over
        # a second; no friction, spread as the coefficients are (relative to the typical input).
        prior = np.diag([c.prior_spread**2] * m + [c.disturbance_drift**2 / self.facts.dt] * (n - 1) + [c.prior_spread**2])
        return {
            "u": [0.0],
            "v": [0.0],
            "primed": [0.0],
            "x_prev": [0.0] * n,
            "w_prev": [0.0],
            "theta": [0.0] * size,
            "covariance": list(prior.reshape(-1)),
            "plan": [0.0] * c.horizon,
        }

    def estimate(self, x: Any, read: Any, primed: Any, xp: Any = np) -> tuple[Any, tuple[np.ndarray, ...], Any]:
        # The EKF's step; its disturbances enter the model, not the plan's outputs.
        size, rows = self.size, x.shape[1]
        theta, covariance = read("theta").T, read("covariance").T.reshape(rows, size, size)
        if primed.any():
            theta, covariance = self._update(x, read("x_prev"), read("w_prev")[0], theta, covariance, primed)
        coefficients, disturbance = self._model(theta)
        return np.zeros(rows), (coefficients.T, disturbance.T), (theta, covariance)

    def estimator_state(self, x: Any, u_next: Any, d: Any, estimate: Any, xp: Any = np) -> dict[str, list[Any]]:
        theta, covariance = estimate
        rows = x.shape[1]
        return {"x_prev": list(x), "w_prev": [u_next], "theta": list(theta.T), "covariance": list(covariance.reshape(rows, self.size * self.size).T)}

    def estimates(self) -> dict[str, np.ndarray]:
        """The estimator's current values per row: each coefficient, the disturbances ``d_2 .. d_n``
        and the Coulomb level ``coulomb`` (nominal coefficients and zeros before the first step)."""
        theta = self.adaptive_state().get("theta")
        theta = np.zeros((self.size, 1)) if theta is None else np.atleast_2d(theta.T).T
        coefficients, rest = self._model(theta.T)
        names = [*self.estimated, *(f"d_{i}" for i in range(2, self.facts.n + 1)), "coulomb"]
        return dict(zip(names, np.concatenate([coefficients, rest], axis=1).T))

    def _model(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # The estimated coefficients ``(rows, m)``, and disturbances and friction ``(rows, n)``, of theta.
        m = self.size - self.facts.n
        values = theta * self.scale
        values[:, :m] += self.nominal
        return values[:, :m], values[:, m:]

    def _update(
        self, x: np.ndarray, x_prev: np.ndarray, w_prev: np.ndarray, theta: np.ndarray, covariance: np.ndarray, primed: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        # The EKF's step: the one-period prediction from the last state, its innovation, the gain.
        c, n, size = self.constants, self.facts.n, self.size
        m, rows = size - n, x.shape[1]
        coefficients, disturbance = self._model(theta)
        after, _, _, by_coefficient, by_disturbance = self.predictor(x_prev, w_prev[None, :], coefficients.T, disturbance.T)
        predicted = after.reshape(n, rows)
        by_coefficient = by_coefficient.reshape(n, rows, m).transpose(1, 0, 2)
        by_disturbance = by_disturbance.reshape(n, rows, n).transpose(1, 0, 2)
        # (rows, n, size): the prediction's derivative in theta (its entries scaled as theta is).
        sensitivity = np.concatenate([by_coefficient, by_disturbance], axis=2) * self.scale
        prior = covariance + self.process_noise
        transposed = sensitivity.transpose(0, 2, 1)
        innovation_covariance = sensitivity @ prior @ transposed + c.measurement_std**2 * np.eye(n)
        gain = np.linalg.solve(innovation_covariance, (prior @ transposed).transpose(0, 2, 1)).transpose(0, 2, 1)
        innovation = (x - predicted).T
        updated = theta + (gain @ innovation[..., None])[..., 0]
        updated[:, :m] = np.clip(updated[:, :m], 1.0 / c.bound - 1.0, c.bound - 1.0)
        updated[:, -1] = np.clip(updated[:, -1], 0.0, c.bound)  # a friction's level is >= 0
        posterior = (np.eye(size) - gain @ sensitivity) @ prior
        posterior = 0.5 * (posterior + posterior.transpose(0, 2, 1))
        keep = primed[:, None]
        return np.where(keep, updated, theta), np.where(keep[..., None], posterior, covariance)
