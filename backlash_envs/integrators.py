"""Fixed-step Runge-Kutta integration of a plant with the actuator output held over the period."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from backlash_envs.plants import State, StrictFeedbackPlant


def rk4_hold(plant: StrictFeedbackPlant, x: State, u: Any, dt: float, substeps: int, xp: Any) -> list[Any]:
    """Integrate ``x' = plant(x, u)`` over ``[t, t + dt]`` with ``u`` held, by ``substeps`` RK4 steps.

    The stages run over the ``n`` components one by one, unrolled for the plant's order
    (:func:`_rk4_unrolled`): on Python floats, the single env's hot path, a loop or comprehension
    over the components costs more than the stages' arithmetic.

    :param plant: the plant.
    :param x: the state at ``t``, ``n`` components (floats or arrays over envs).
    :param u: the held actuator output.
    :param dt: the control period, > 0.
    :param substeps: RK4 steps per period, >= 1.
    :param xp: the array namespace.
    :return: the state at ``t + dt``.
    """
    h = dt / substeps
    return _rk4_unrolled(plant.n)(plant.derivatives, x, u, h, 0.5 * h, h / 6.0, substeps, xp)


@functools.cache
def _rk4_unrolled(n: int) -> Callable[..., list[Any]]:
    # One RK4 for n components, the stages written out per component from this one template:
    #   k1 = f(x), k2 = f(x + h/2 k1), k3 = f(x + h/2 k2), k4 = f(x + h k3),
    #   x <- x + h/6 (k1 + 2 k2 + 2 k3 + k4), in that order of operations.
    def names(prefix: str) -> str:
        return ", ".join(f"{prefix}{i}" for i in range(n)) + ","

    def stage(scale: str, k: str) -> str:
        return ", ".join(f"x{i} + {scale} * {k}{i}" for i in range(n))

    final = ", ".join(f"x{i} + sixth * (a{i} + 2.0 * b{i} + 2.0 * c{i} + d{i})" for i in range(n))
    source = "\n".join(
        [
            "def rk4(derivatives, x, u, h, half, sixth, substeps, xp):",
            f"    {names('x')} = x",
            "    for _ in range(substeps):",
            f"        {names('a')} = derivatives([{names('x')}], u, xp)",
            f"        {names('b')} = derivatives([{stage('half', 'a')}], u, xp)",
            f"        {names('c')} = derivatives([{stage('half', 'b')}], u, xp)",
            f"        {names('d')} = derivatives([{stage('h', 'c')}], u, xp)",
            f"        {names('x')} = {final},",
            f"    return [{names('x')}]",
        ]
    )
    namespace: dict[str, Any] = {}
    exec(compile(source, f"<rk4 of order {n}>", "exec"), namespace)  # noqa: S102 - the source is the template above
    rk4: Callable[..., list[Any]] = namespace["rk4"]
    return rk4
