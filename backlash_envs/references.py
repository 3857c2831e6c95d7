"""Reference trajectories ``y_r`` with their exact derivatives ``y_r', ..., y_r^(n)``."""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from backlash_envs.array_ops import SCALAR
from backlash_envs.checks import check_finite, check_int_at_least, check_positive


class Reference(ABC):
    """A reference signal; :meth:`derivatives` returns ``[y_r, y_r', ..., y_r^(order)]``.

    A reference family names its scalar parameters in :attr:`RANDOMIZABLE` (drawn per scenario by
    :mod:`backlash_envs.randomization`: floats in the single env, arrays over envs in the batched
    one) and the ranges ``randomize=True`` stands for in :attr:`DEFAULT_RANGES`.
    """

    #: The scalar parameters a scenario may draw, in drawing order.
    RANDOMIZABLE: tuple[str, ...] = ()
    #: ``randomize=True``'s ranges of those parameters.
    DEFAULT_RANGES: dict[str, tuple[float, float]] = {}

    @abstractmethod
    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        """The reference and its derivatives up to ``order`` at time ``t``.

        :param t: time (a float, or an array over envs with ``xp=numpy``).
        :param order: the highest derivative, >= 0.
        :param xp: the array namespace.
        """

    def params(self) -> dict[str, Any]:
        """The current values of :attr:`RANDOMIZABLE`."""
        return {key: getattr(self, key) for key in self.RANDOMIZABLE}

    def with_params(self, **values: Any) -> Reference:
        """A copy with some of :attr:`RANDOMIZABLE` replaced: floats (one scenario) or arrays over
        envs (drawn from checked ranges, so not checked again here).

        :param values: parameter values by name.
        :raises ValueError: naming a parameter the reference does not have.
        """
        unknown = sorted(set(values) - set(self.RANDOMIZABLE))
        if unknown:
            raise ValueError(f"{type(self).__name__} has no parameters {unknown}; it has {list(self.RANDOMIZABLE)}")
        clone = copy.copy(self)
        for key, value in values.items():
            setattr(clone, key, value)
        return clone

    def __call__(self, t: float, order: int = 2) -> np.ndarray:
        """``np.array([y_r, ..., y_r^(order)])`` at ``t``.

        :param t: time.
        :param order: the highest derivative.
        """
        return np.array(self.derivatives(float(t), order, SCALAR), dtype=np.float64)


class Sine(Reference):
    """``y_r = amplitude sin(frequency t + phase) + offset`` (paper default: ``sin t``).

    :param amplitude: finite.
    :param frequency: angular frequency in rad/s, > 0.
    :param phase: rad, finite.
    :param offset: finite.
    """

    RANDOMIZABLE = ("amplitude", "frequency", "phase", "offset")
    #: The training distribution's sines: amplitude 0.5 to 1.5, 0.5 to 1.5 rad/s, any phase.
    DEFAULT_RANGES = {"amplitude": (0.5, 1.5), "frequency": (0.5, 1.5), "phase": (0.0, 2.0 * np.pi)}

    def __init__(self, amplitude: float = 1.0, frequency: float = 1.0, phase: float = 0.0, offset: float = 0.0) -> None:
        self.amplitude = check_finite("amplitude", amplitude)
        self.frequency = check_positive("frequency", frequency)
        self.phase = check_finite("phase", phase)
        self.offset = check_finite("offset", offset)

    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        amplitude, frequency = self.amplitude, self.frequency
        angle = frequency * t + self.phase
        sin, cos = xp.sin(angle), xp.cos(angle)
        # d^k/dt^k sin(w t + p) = w^k sin(w t + p + k pi/2): the cycle sin, cos, -sin, -cos.
        cycle = (sin, cos, -sin, -cos)
        values = [amplitude * sin + self.offset]  # k = 0, where frequency**0 is an exact 1
        for k in range(1, order + 1):
            values.append(amplitude * frequency**k * cycle[k % 4])
        return values

    def __repr__(self) -> str:
        return f"Sine(amplitude={self.amplitude}, frequency={self.frequency}, phase={self.phase}, offset={self.offset})"


class SumOfSines(Reference):
    """``y_r = offset + amplitude sum_k amplitudes[k] sin(frequency frequencies[k] t + phases[k] + phase)``:
    a multi-tone reference whose overall ``amplitude`` and ``frequency`` scale its components and whose
    ``phase`` shifts them all (the parameters a scenario draws, as the sine's).

    :param amplitudes: one per component, finite.
    :param frequencies: rad/s, each > 0.
    :param phases: rad (zeros if not given).
    :param offset: finite.
    :param amplitude: scale of every component's amplitude, finite.
    :param frequency: scale of every component's frequency, > 0.
    :param phase: added to every component's phase, rad.
    """

    RANDOMIZABLE = ("amplitude", "frequency", "phase", "offset")
    #: As the sine's: amplitude and frequency scaled by 0.5 to 1.5, any phase.
    DEFAULT_RANGES = {"amplitude": (0.5, 1.5), "frequency": (0.5, 1.5), "phase": (0.0, 2.0 * np.pi)}

    def __init__(
        self,
        amplitudes: Sequence[float] = (1.0, 0.5),
        frequencies: Sequence[float] = (1.0, 2.3),
        phases: Sequence[float] | None = None,
        offset: float = 0.0,
        amplitude: float = 1.0,
        frequency: float = 1.0,
        phase: float = 0.0,
    ) -> None:
        phases = [0.0] * len(amplitudes) if phases is None else list(phases)
        if not len(amplitudes) == len(frequencies) == len(phases) or not amplitudes:
            raise ValueError("amplitudes, frequencies and phases must be non-empty and of the same length")
        self.components = [Sine(a, w, p) for a, w, p in zip(amplitudes, frequencies, phases)]
        self.offset = check_finite("offset", offset)
        self.amplitude = check_finite("amplitude", amplitude)
        self.frequency = check_positive("frequency", frequency)
        self.phase = check_finite("phase", phase)

    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        total: list[Any] = [0.0] * (order + 1)
        for component in self.components:
            rate = self.frequency * component.frequency
            angle = rate * t + component.phase + self.phase
            sin, cos = xp.sin(angle), xp.cos(angle)
            cycle = (sin, cos, -sin, -cos)
            for k in range(order + 1):
                total[k] = total[k] + self.amplitude * component.amplitude * rate**k * cycle[k % 4]
        total[0] = total[0] + self.offset
        return total


#: The septic smoothstep ``s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7`` (highest power
#: first): rises from 0 to 1 on [0, 1] with zero first, second and third derivatives at both ends.
SMOOTHSTEP = np.poly1d([-20.0, 70.0, -84.0, 35.0, 0.0, 0.0, 0.0, 0.0])
#: The smoothstep's derivatives, the k-th at index k - 1 (computed once: a ``deriv`` per step would
#: cost more than the rest of the reference); from the 8th on they vanish.
SMOOTHSTEP_DERIVATIVES = tuple(SMOOTHSTEP.deriv(k) for k in range(1, 9))


class PointToPoint(Reference):
    """Positioning moves: the reference dwells at a level, then moves to the next in ``move_time``
    along the septic smoothstep (:data:`SMOOTHSTEP`, three times continuously differentiable, so that
    the first three derivatives are continuous for plants of order up to 3 and the fourth bounded),
    dwells again, and so on through ``offset + amplitude * levels``, cyclically. It starts at rest at
    ``offset``: standstill (where the backlash gap opens) and reversals (where it is crossed) are the
    task's hard parts.

    :param amplitude: scale of the levels, finite.
    :param move_time: duration of each move, s, > 0.
    :param dwell: duration of each standstill, s, >= 0.
    :param offset: the starting level and the levels' centre, finite.
    :param levels: the unit levels visited in turn, non-empty and finite.
    """

    RANDOMIZABLE = ("amplitude", "move_time", "dwell", "offset")
    #: Moves of 0.5 to 1.5 times the levels in 1.5 to 3 s, with 0.5 to 2 s of standstill.
    DEFAULT_RANGES = {"amplitude": (0.5, 1.5), "move_time": (1.5, 3.0), "dwell": (0.5, 2.0)}

    def __init__(
        self,
        amplitude: float = 1.0,
        move_time: float = 2.0,
        dwell: float = 1.0,
        offset: float = 0.0,
        levels: Sequence[float] = (1.0, -1.0, 0.5, -0.5),
    ) -> None:
        self.amplitude = check_finite("amplitude", amplitude)
        self.move_time = check_positive("move_time", move_time)
        self.dwell = check_finite("dwell", dwell)
        if self.dwell < 0.0:
            raise ValueError(f"dwell must be >= 0, got {dwell!r}")
        self.offset = check_finite("offset", offset)
        self.levels = np.asarray(levels, dtype=np.float64).reshape(-1)
        if not self.levels.size or not np.all(np.isfinite(self.levels)):
            raise ValueError(f"levels must be a non-empty sequence of finite numbers, got {levels!r}")

    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        time = np.asarray(t, dtype=np.float64)
        period = np.asarray(self.dwell + self.move_time, dtype=np.float64)
        segment = np.floor(time / period).astype(np.int64)
        # Segment k: dwell at level k - 1 (the start, 0, for k = 0), then move to level k.
        ends = np.take(self.levels, segment % self.levels.size)
        starts = np.where(segment > 0, np.take(self.levels, (segment - 1) % self.levels.size), 0.0)
        raw = (time - segment * period - self.dwell) / self.move_time
        tau = np.clip(raw, 0.0, 1.0)
        moving = (raw > 0.0) & (raw < 1.0)
        step = self.amplitude * (ends - starts)
        values = [self.offset + self.amplitude * starts + step * SMOOTHSTEP(tau)]
        for k in range(1, order + 1):
            derivative = SMOOTHSTEP_DERIVATIVES[min(k, len(SMOOTHSTEP_DERIVATIVES)) - 1]
            values.append(np.where(moving, step * derivative(tau) / np.asarray(self.move_time) ** k, 0.0))
        return [float(value) for value in values] if np.ndim(t) == 0 else values

    def __repr__(self) -> str:
        return (
            f"PointToPoint(amplitude={self.amplitude}, move_time={self.move_time}, dwell={self.dwell}, offset={self.offset}, "
            f"levels={tuple(self.levels.tolist())})"
        )


class CallableReference(Reference):
    """A user's function ``t -> array (y_r, y_r', ..., y_r^(k))`` with ``k >= order``.

    :param function: the function; its derivatives must be exact (they are not differenced here).
    :param order: the highest derivative it returns, >= 0.
    :raises ValueError: if ``function(0)`` does not return ``order + 1`` finite values.
    """

    def __init__(self, function: Callable[[float], Any], order: int) -> None:
        if not callable(function):
            raise ValueError(f"reference must be callable t -> array, got {function!r}")
        self.function, self.order = function, check_int_at_least("order", order, 0)
        probe = np.asarray(function(0.0), dtype=np.float64).reshape(-1)
        if probe.size < self.order + 1 or not np.all(np.isfinite(probe)):
            raise ValueError(
                f"reference(t) must return y_r and its derivatives up to order {self.order} ({self.order + 1} finite values), got {probe!r}"
            )

    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        if np.ndim(t) == 0:
            values = np.asarray(self.function(float(t)), dtype=np.float64).reshape(-1)
            return [float(value) for value in values[: order + 1]]
        rows = np.stack([np.asarray(self.function(float(s)), dtype=np.float64).reshape(-1) for s in np.ravel(t)])
        return list(rows[:, : order + 1].T)


REFERENCES: dict[str, type[Reference]] = {"sine": Sine, "sum_of_sines": SumOfSines, "point_to_point": PointToPoint}


def make_reference(spec: Any, order: int) -> Reference:
    """Build a reference from ``None`` (``sin t``), a name, a mapping ``{"kind": name, **params}``,
    a :class:`Reference` or a callable ``t -> array``.

    :param spec: the reference specification.
    :param order: the derivatives the env needs (its plant's ``n``).
    :raises ValueError: on an unknown name or invalid parameters.
    """
    if spec is None:
        return Sine()
    if isinstance(spec, Reference):
        return spec
    if isinstance(spec, str):
        spec = {"kind": spec}
    if isinstance(spec, Mapping):
        params = dict(spec)
        kind = params.pop("kind", "sine")
        if kind not in REFERENCES:
            raise ValueError(f"unknown reference {kind!r}; accepted: {sorted(REFERENCES)}, a Reference or a callable")
        try:
            return REFERENCES[kind](**params)
        except TypeError as error:
            raise ValueError(f"invalid parameters {sorted(params)} for reference {kind!r}: {error}") from error
    if callable(spec):
        return CallableReference(spec, order)
    raise ValueError(f"unknown reference {spec!r}; accepted: {sorted(REFERENCES)}, a Reference or a callable")
