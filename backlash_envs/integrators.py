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


#: The switches of a piecewise plant's branch that one RK4 step locates at most (then it finishes
#: the step on the branch it reached), and the bisections of the interpolant that place each.
EVENTS_PER_STEP = 3
BISECTIONS = 24


def integrate(plant: StrictFeedbackPlant, x: State, u: Any, dt: float, substeps: int, xp: Any) -> list[Any]:
    """The plant over ``[t, t + dt]`` with ``u`` held: :func:`rk4_hold`, or for a piecewise plant
    (:attr:`~backlash_envs.plants.StrictFeedbackPlant.piecewise`) :func:`rk4_events`.

    :param plant: the plant.
    :param x: the state at ``t``.
    :param u: the held input.
    :param dt: the period, > 0.
    :param substeps: RK4 steps per period, >= 1.
    :param xp: the array namespace.
    """
    if plant.piecewise:
        return rk4_events(plant, x, u, dt, substeps, xp)
    h = dt / substeps  # rk4_hold's body, written out: its frame is a per cent of the single env's step
    return _rk4_unrolled(plant.n)(plant.derivatives, x, u, h, 0.5 * h, h / 6.0, substeps, xp)


def rk4_events(plant: Any, x: State, u: Any, dt: float, substeps: int, xp: Any) -> list[Any]:
    """RK4 on a plant whose right-hand side switches between smooth branches, each switch located
    inside the step: RK4 never differentiates across a kink.

    Each of the ``substeps`` steps of ``h`` runs on the branch where it starts (``plant.mode``,
    ``plant.branch``, ``plant.modal_derivatives``: the branch's formula continued past its edges). Where the step ends
    on another branch, the switch is placed by bisection of the step's cubic Hermite interpolant
    (:data:`BISECTIONS` halvings: to ``h 2^-24``), the state integrated anew to just past it on the
    old branch, and the rest of the step taken on the new one, up to :data:`EVENTS_PER_STEP`
    switches a step. Rows of a batch that meet no switch keep their one step, and the search runs
    only while some row needs it (``xp.loop``: under JAX a ``lax.while_loop``, which ``vmap`` ends
    when no row of the batch has a switch left).

    :param plant: a piecewise plant (:class:`~backlash_envs.plants.TwoMassDrive`).
    :param x: the state at ``t``.
    :param u: the held input.
    :param dt: the period, > 0.
    :param substeps: steps per period, >= 1.
    :param xp: the array namespace.
    :return: the state at ``t + dt``.
    """
    step = dt / substeps
    return xp.repeat(substeps, lambda state: _event_step(plant, state, u, step, xp), list(x))


def _event_step(plant: Any, x: list[Any], u: Any, step: float, xp: Any) -> list[Any]:
    # One RK4 step of ``step`` with its switches located (rk4_events): the step is taken on the
    # branch where it starts; while a row's step ends on another branch (at most EVENTS_PER_STEP
    # times), the switch is placed, the state taken to it and the rest of the step taken anew on the
    # branch reached. A row that met no switch keeps its step's end as it is.
    rk4 = _rk4_unrolled(plant.n)
    mode = plant.mode(x, xp)
    left = step + 0.0 * mode  # the step's time still to go, per row
    end = rk4(_on(plant, mode, xp), x, u, left, 0.5 * left, left / 6.0, 1, xp)

    def locate(carry: tuple[Any, ...]) -> tuple[Any, ...]:
        x, left, mode, end, crossed, count = carry
        active = _searching(carry)
        branch = _on(plant, mode, xp)
        fraction, reached = _switch(plant, x, end, branch(x, u, xp), branch(end, u, xp), left, mode, xp)
        taken = fraction * left
        past = rk4(branch, x, u, taken, 0.5 * taken, taken / 6.0, 1, xp)
        rest = left - taken
        after = rk4(_on(plant, reached, xp), past, u, rest, 0.5 * rest, rest / 6.0, 1, xp)
        return (
            [xp.where(active, a, b) for a, b in zip(past, x)],
            xp.where(active, rest, left),
            xp.where(active, reached, mode),
            [xp.where(active, a, b) for a, b in zip(after, end)],
            xp.where(active, plant.mode(after, xp) != reached, crossed),
            xp.where(active, count + 1.0, count),
        )

    start = (x, left, mode, end, plant.mode(end, xp) != mode, 0.0 * mode)
    return xp.loop(_searching, locate, start)[3]


def _searching(carry: tuple[Any, ...]) -> Any:
    # Per row of _event_step's carry (x, left, mode, end, crossed, count): a switch met and not yet
    # placed, within the step's limit.
    *_, crossed, count = carry
    return crossed & (count < EVENTS_PER_STEP)


def _on(plant: Any, mode: Any, xp: Any) -> Callable[..., list[Any]]:
    # The plant's derivatives held on one branch (its law read once), in rk4_hold's signature.
    law = plant.branch(mode, xp)

    def derivatives(x: list[Any], u: Any, xp: Any) -> list[Any]:
        return plant.modal_derivatives(x, u, law, xp)

    return derivatives


def _switch(plant: Any, start: list[Any], end: list[Any], rate0: list[Any], rate1: list[Any], span: Any, mode: Any, xp: Any) -> tuple[Any, Any]:
    # The fraction of the step just past its first switch off ``mode`` on the cubic Hermite through
    # (start, rate0) and (end, rate1), by bisection, and the branch found there.
    def halve(bounds: tuple[Any, Any]) -> tuple[Any, Any]:
        low, high = bounds
        middle = 0.5 * (low + high)
        off = plant.mode(_hermite(start, end, rate0, rate1, span, middle), xp) != mode
        return xp.where(off, low, middle), xp.where(off, middle, high)

    _, high = xp.repeat(BISECTIONS, halve, (0.0 * span, 1.0 + 0.0 * span))
    return high, plant.mode(_hermite(start, end, rate0, rate1, span, high), xp)


def _hermite(start: list[Any], end: list[Any], rate0: list[Any], rate1: list[Any], span: Any, s: Any) -> list[Any]:
    # The cubic Hermite interpolant of one step at the fraction s of it.
    s2 = s * s
    s3 = s2 * s
    h00, h10, h01, h11 = 2.0 * s3 - 3.0 * s2 + 1.0, (s3 - 2.0 * s2 + s) * span, 3.0 * s2 - 2.0 * s3, (s3 - s2) * span
    return [h00 * a + h10 * da + h01 * b + h11 * db for a, b, da, db in zip(start, end, rate0, rate1)]
