"""Reference trajectories ``y_r`` with their exact derivatives ``y_r', ..., y_r^(n)``."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from backlash_envs.array_ops import SCALAR
from backlash_envs.validation import check_finite, check_int_at_least, check_positive


class Reference(ABC):
    """A reference signal; :meth:`derivatives` returns ``[y_r, y_r', ..., y_r^(order)]``."""

    @abstractmethod
    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        """The reference and its derivatives up to ``order`` at time ``t``.

        :param t: time (a float, or an array over envs with ``xp=numpy``).
        :param order: the highest derivative, >= 0.
        :param xp: the array namespace.
        """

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

    def __init__(self, amplitude: float = 1.0, frequency: float = 1.0, phase: float = 0.0, offset: float = 0.0) -> None:
        self.amplitude = check_finite("amplitude", amplitude)
        self.frequency = check_positive("frequency", frequency)
        self.phase = check_finite("phase", phase)
        self.offset = check_finite("offset", offset)

    @classmethod
    def from_arrays(cls, amplitude: Any, frequency: Any, phase: Any, offset: Any) -> Sine:
        """One sine per env, parameters as arrays over envs (drawn from checked ranges, so unchecked here).

        :param amplitude: per env.
        :param frequency: per env, rad/s.
        :param phase: per env, rad.
        :param offset: per env.
        """
        sine = cls.__new__(cls)
        sine.amplitude, sine.frequency, sine.phase, sine.offset = amplitude, frequency, phase, offset
        return sine

    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        angle = self.frequency * t + self.phase
        sin, cos = xp.sin(angle), xp.cos(angle)
        # d^k/dt^k sin(w t + p) = w^k sin(w t + p + k pi/2): the cycle sin, cos, -sin, -cos.
        cycle = (sin, cos, -sin, -cos)
        values = [self.amplitude * self.frequency**k * cycle[k % 4] for k in range(order + 1)]
        values[0] = values[0] + self.offset
        return values

    def __repr__(self) -> str:
        return f"Sine(amplitude={self.amplitude}, frequency={self.frequency}, phase={self.phase}, offset={self.offset})"


class SumOfSines(Reference):
    """``y_r = offset + sum_k amplitudes[k] sin(frequencies[k] t + phases[k])``.

    :param amplitudes: one per component.
    :param frequencies: rad/s, each > 0.
    :param phases: rad (zeros if not given).
    :param offset: finite.
    """

    def __init__(
        self,
        amplitudes: Sequence[float] = (1.0, 0.5),
        frequencies: Sequence[float] = (1.0, 2.3),
        phases: Sequence[float] | None = None,
        offset: float = 0.0,
    ) -> None:
        phases = [0.0] * len(amplitudes) if phases is None else list(phases)
        if not len(amplitudes) == len(frequencies) == len(phases) or not amplitudes:
            raise ValueError("amplitudes, frequencies and phases must be non-empty and of the same length")
        self.components = [Sine(a, w, p) for a, w, p in zip(amplitudes, frequencies, phases)]
        self.offset = check_finite("offset", offset)

    def derivatives(self, t: Any, order: int, xp: Any = np) -> list[Any]:
        total = self.components[0].derivatives(t, order, xp)
        for component in self.components[1:]:
            total = [a + b for a, b in zip(total, component.derivatives(t, order, xp))]
        total[0] = total[0] + self.offset
        return total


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


REFERENCES: dict[str, type[Reference]] = {"sine": Sine, "sum_of_sines": SumOfSines}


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
