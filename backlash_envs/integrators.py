"""Fixed-step Runge-Kutta integration of a plant with the actuator output held over the period."""

from __future__ import annotations

from typing import Any

from backlash_envs.plants import State, StrictFeedbackPlant


def rk4_hold(plant: StrictFeedbackPlant, x: State, u: Any, dt: float, substeps: int, xp: Any) -> list[Any]:
    """Integrate ``x' = plant(x, u)`` over ``[t, t + dt]`` with ``u`` held, by ``substeps`` RK4 steps.

    :param plant: the plant.
    :param x: the state at ``t``, ``n`` components (floats or arrays over envs).
    :param u: the held actuator output.
    :param dt: the control period, > 0.
    :param substeps: RK4 steps per period, >= 1.
    :param xp: the array namespace.
    :return: the state at ``t + dt``.
    """
    h = dt / substeps
    half, sixth = 0.5 * h, h / 6.0
    derivatives = plant.derivatives
    x = list(x)
    for _ in range(substeps):
        k1 = derivatives(x, u, xp)
        k2 = derivatives([a + half * b for a, b in zip(x, k1)], u, xp)
        k3 = derivatives([a + half * b for a, b in zip(x, k2)], u, xp)
        k4 = derivatives([a + h * b for a, b in zip(x, k3)], u, xp)
        x = [a + sixth * (p + 2.0 * q + 2.0 * r + s) for a, p, q, r, s in zip(x, k1, k2, k3, k4)]
    return x
