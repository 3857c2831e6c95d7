"""The paper's smooth backlash inverse (8)-(10) and its linear parameterisation (11)-(13)."""

from __future__ import annotations

from typing import Any

import numpy as np

from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.checks import check_positive


def switch_right(rate: Any, kappa: float) -> Any:
    """(9): ``X_r(s) = (1 + tanh(kappa s)) / 2``, near 1 while the input rises.

    :param rate: ``s``, the time derivative of the desired output.
    :param kappa: sharpness, > 0 (larger is closer to the exact inverse).
    """
    return 0.5 * (1.0 + np.tanh(kappa * np.asarray(rate)))


def switch_left(rate: Any, kappa: float) -> Any:
    """(10): ``X_l(s) = (1 - tanh(kappa s)) / 2``, near 1 while the input falls.

    :param rate: ``s``, the time derivative of the desired output.
    :param kappa: sharpness, > 0.
    """
    return 0.5 * (1.0 - np.tanh(kappa * np.asarray(rate)))


def smooth_inverse(u_s: Any, rate: Any, backlash: AsymmetricBacklash, kappa: float) -> Any:
    """(8): ``v = (u_s/m_r + b_r) X_r(u_s') + (u_s/m_l + b_l) X_l(u_s')``.

    :param u_s: desired actuator output.
    :param rate: its time derivative ``u_s'``.
    :param backlash: the backlash to invert.
    :param kappa: sharpness of the switch, > 0.
    :return: the input ``v`` that the smooth model maps to ``u_s``.
    """
    kappa = check_positive("kappa", kappa)
    x_r, x_l = switch_right(rate, kappa), switch_left(rate, kappa)
    return (u_s / backlash.m_r + backlash.b_r) * x_r + (u_s / backlash.m_l + backlash.b_l) * x_l


def exact_inverse(u: Any, rate: Any, backlash: AsymmetricBacklash) -> Any:
    """The hard inverse: the right line's preimage while ``u`` rises, the left one's while it falls.

    :param u: desired actuator output.
    :param rate: its time derivative (its sign picks the line; 0 averages the two).
    :param backlash: the backlash to invert.
    """
    sign = np.sign(rate)
    right, left = u / backlash.m_r + backlash.b_r, u / backlash.m_l + backlash.b_l
    return np.where(sign > 0, right, np.where(sign < 0, left, 0.5 * (right + left)))


def theta(backlash: AsymmetricBacklash) -> np.ndarray:
    """(12): the parameter vector ``theta = (m, -m b_r, -m b_l)`` with ``m = m_r``.

    :param backlash: the backlash whose parameters to stack.
    """
    m = backlash.m_r
    return np.array([m, -m * backlash.b_r, -m * backlash.b_l])


def regressor(v: Any, rate: Any, ratio: Any, kappa: float) -> np.ndarray:
    """(13)/(16): ``w = (v, X_r, X_l) / (X_r + r X_l)``, so that ``u_s = theta^T w``.

    :param v: the inverse's output.
    :param rate: the time derivative of the desired output.
    :param ratio: the slope ratio ``r = m_r / m_l``.
    :param kappa: sharpness of the switch, > 0.
    :return: shape ``(3,) + shape(v)``.
    """
    x_r, x_l = switch_right(rate, kappa), switch_left(rate, kappa)
    scale = 1.0 / (x_r + ratio * x_l)
    return np.stack(np.broadcast_arrays(v * scale, x_r * scale, x_l * scale))
