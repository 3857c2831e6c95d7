"""Array namespaces, so that the physics and the env's step are written once and run on floats,
NumPy arrays or JAX arrays.

Every physics function takes ``xp``: :data:`SCALAR` (Python floats, ``math``) for the single env,
where a NumPy call on a one-element array would cost more than the arithmetic itself, or
:mod:`numpy` (or :data:`NUMPY`) for the batched env and the controllers; the JAX env builds its
own from ``jax.numpy`` (:mod:`backlash_envs.gymnax`). Each namespace offers the physics names
(``exp, log1p, sin, cos, tanh, sqrt, abs, minimum, maximum, floor``) and the few that the env's core
(:mod:`backlash_envs.core`) adds:

- ``where, logical_not, any, clip, nan_to_num``: as NumPy's (on floats: Python's conditional, ``not``,
  ``min``/``max``; on the observation array, NumPy's);
- ``eager``: whether values are concrete (so that a rule can skip work a flag says is not needed);
  false under JAX's tracing, where the work is always done;
- ``full(like, value, dtype)``: ``value`` in the shape of ``like`` (a float, int or bool on floats);
- ``component(value)``: one state component as the namespace holds it (a Python float on floats);
- ``stack(entries, dtype=float64)``: an array whose last axis runs over ``entries`` (broadcast to one shape);
- ``floats``: whether the values are Python floats (the single env's), which a caller cannot change:
  the step's ``info`` then hands them out as they are, and only the array namespaces have
- ``copy(value)``: a copy that a caller may change, and
- ``spread(value, like)``: ``value`` in the shape of ``like``, a copy;
- ``settle(values, count)``, JAX's only (the core calls it where ``eager`` is false): the step's new
  state, unchanged, computed once by XLA rather than inside each of its uses (``count``, the step
  count, gives it a 1 that XLA cannot fold);
- ``repeat(count, body, carry)``, ``loop(condition, body, carry)``: a loop of fixed count and one that runs
  while a row's condition holds (JAX's: ``lax.fori_loop`` and ``lax.while_loop``);
- ``quietly(function)``: ``function`` to be called where float errors give ``inf`` or ``nan`` where the
  namespace can (NumPy's under ``errstate(all="ignore")``); on floats, which raise (the core catches
  them), ``function`` itself, so that the single env's step pays no call for it.

The single env and each row of the batched env give the same bits. NumPy's transcendental ufuncs
are not always the C library's: on a CPU with AVX-512, NumPy's SIMD ``exp``, ``log1p`` and ``tanh``
differ from ``math``'s in the last bit on a few per cent of arguments. At import, each of
:data:`TRANSCENDENTALS` is compared with its ufunc on a fixed probe of 4,001 arguments; where one
differs, :data:`SCALAR` calls the ufunc on the float, at about three times the cost of a call; near
an argument where ``math``'s raises, it calls ``math``'s first, which keeps its float errors.
"""

from __future__ import annotations

import functools
import math
import operator
from types import SimpleNamespace
from typing import Any

import numpy as np

#: The float functions that NumPy also offers as ufuncs: SCALAR takes ``math``'s where it gives NumPy's bits.
TRANSCENDENTALS = ("exp", "log1p", "sin", "cos", "tanh")


def _probe() -> np.ndarray:
    """The 4,001 arguments the import compares on: 0, and 2,000 magnitudes a ratio of 1.0126 apart from
    1e-8 to 700 (``exp``'s range short of overflow) on each sign."""
    magnitudes = np.geomspace(1e-8, 700.0, 2000)
    return np.concatenate([-magnitudes, [0.0], magnitudes])


#: For each of :data:`TRANSCENDENTALS`, an open interval of arguments where ``math``'s raises no float
#: error (``exp`` overflows past 709.78, ``log1p`` has no value at -1 and below, ``sin`` and ``cos``
#: none at +-inf): inside it, one comparison stands for ``math``'s call, at a fifth of its cost.
_SAFE = {
    "exp": (-math.inf, 709.0),
    "log1p": (-0.5, math.inf),
    "sin": (-math.inf, math.inf),
    "cos": (-math.inf, math.inf),
    "tanh": (-math.inf, math.inf),
}


def _numpy_bits(name: str) -> Any:
    """``math.<name>`` with NumPy's bits: ``math`` raises on a float error, and NumPy's ufunc gives the value.

    NumPy's SIMD loops (AVX-512 among them) differ from the C library in the last bit on a few
    per cent of arguments; the batched env computes with them, so the single env must too.
    """
    scalar, ufunc = getattr(math, name), getattr(np, name)
    low, high = _SAFE[name]

    @functools.wraps(scalar)
    def function(x: float) -> float:
        if not low < x < high:  # near or past an error (NaN too): math's OverflowError or ValueError
            scalar(x)  # where NumPy would give inf or nan
        return float(ufunc(x))

    return function


def _same_bits(name: str) -> Any:
    """``math.<name>`` where it gives NumPy's bits on every probed argument (``log1p``'s above -1), else
    :func:`_numpy_bits`."""
    probe = _probe()
    probe = probe[probe > -1.0] if name == "log1p" else probe
    scalar = getattr(math, name)
    return scalar if np.array_equal([scalar(x) for x in probe.tolist()], getattr(np, name)(probe)) else _numpy_bits(name)


def _full_scalar(like: Any, value: Any, dtype: type = float) -> Any:
    return dtype(value)


def _minimum_scalar(a: Any, b: Any) -> Any:
    return b if b < a else a  # Python's min(a, b), NaN and signed zeros alike, without its argument loop


def _maximum_scalar(a: Any, b: Any) -> Any:
    return b if b > a else a  # Python's max(a, b)


def _clip_scalar(value: Any, low: Any, high: Any) -> Any:
    if isinstance(value, np.ndarray):
        return np.clip(value, low, high)
    return _minimum_scalar(_maximum_scalar(value, low), high)


def _nan_to_num_scalar(value: Any, nan: float = 0.0) -> Any:
    if isinstance(value, np.ndarray):
        return np.nan_to_num(value, nan=nan)
    return nan if math.isnan(value) else value  # +-inf stay: the clip that follows bounds them


def _as_it_is(function: Any) -> Any:
    return function  # floats raise on float errors, and JAX gives inf or nan: nothing to set


def _quietly_numpy(function: Any) -> Any:
    def quiet(*args: Any) -> Any:
        with np.errstate(all="ignore"):
            return function(*args)

    return quiet


def _full_numpy(like: Any, value: Any, dtype: type = float) -> np.ndarray:
    return np.full(np.shape(like), value, dtype=dtype)


def _stack_numpy(entries: list[Any], dtype: type = np.float64) -> np.ndarray:
    rows = np.broadcast_shapes(*(np.shape(entry) for entry in entries))
    out: np.ndarray = np.empty((*rows, len(entries)), dtype=dtype)
    for j, entry in enumerate(entries):
        out[..., j] = entry
    return out


def smooth_sign(z: Any, xp: Any) -> Any:
    """``tanh(z)``, from ``exp(-2 |z|)`` (no overflow): the single env's ``exp`` is ``math``'s on most
    CPUs, where NumPy's ``tanh`` still differs from ``math.tanh`` in the last bit
    (this module's docstring).

    :param z: the argument (float, or array over envs).
    :param xp: the array namespace.
    """
    decay = xp.exp(-2.0 * xp.abs(z))
    magnitude = (1.0 - decay) / (1.0 + decay)
    return xp.where(z >= 0.0, magnitude, -magnitude)


def repeat(count: int, body: Any, carry: Any) -> Any:
    """``carry = body(carry)``, ``count`` times: a Python loop (JAX's namespace runs ``lax.fori_loop``,
    which compiles the body once).

    :param count: how many times, >= 0.
    :param body: carry -> carry.
    :param carry: the start.
    """
    for _ in range(count):
        carry = body(carry)
    return carry


def loop(condition: Any, body: Any, carry: Any, any_rows: Any = np.any) -> Any:
    """``carry = body(carry)`` while ``condition(carry)`` holds for any row (``any_rows`` reduces it:
    :func:`numpy.any`, or ``bool`` on floats): a Python loop (JAX's namespace runs
    ``lax.while_loop``, which ``vmap`` stops when no row's condition holds). ``body`` must leave the
    rows whose condition fails as they are.

    :param condition: carry -> a bool per row.
    :param body: carry -> carry.
    :param carry: the start.
    :param any_rows: a bool per row -> one bool.
    """
    while any_rows(condition(carry)):
        carry = body(carry)
    return carry


#: Float namespace with NumPy's names: the physics on Python floats, the core's array steps on NumPy.
SCALAR = SimpleNamespace(
    **{name: _same_bits(name) for name in TRANSCENDENTALS},
    sqrt=math.sqrt,
    abs=abs,
    minimum=_minimum_scalar,
    maximum=_maximum_scalar,
    floor=math.floor,
    where=lambda condition, a, b: a if condition else b,
    logical_not=operator.not_,
    any=bool,
    clip=_clip_scalar,
    nan_to_num=_nan_to_num_scalar,
    eager=True,
    full=_full_scalar,
    component=float,
    floats=True,
    stack=lambda entries, dtype=np.float64: np.fromiter(entries, dtype, len(entries)),  # np.array's values, faster on a list
    quietly=_as_it_is,
    repeat=repeat,
    loop=functools.partial(loop, any_rows=bool),
)

#: The names an array module offers as they are (NumPy's and ``jax.numpy``'s alike), taken from it by name.
ARRAY_NAMES = (
    "exp",
    "log1p",
    "sin",
    "cos",
    "tanh",
    "sqrt",
    "abs",
    "minimum",
    "maximum",
    "floor",
    "where",
    "logical_not",
    "any",
    "clip",
    "nan_to_num",
)


#: NumPy with the core's names (:data:`SCALAR`'s list): the batched env's namespace.
NUMPY = SimpleNamespace(
    **{name: getattr(np, name) for name in ARRAY_NAMES},
    eager=True,
    floats=False,
    full=_full_numpy,
    component=np.asarray,
    stack=_stack_numpy,
    copy=np.copy,
    spread=lambda value, like: np.broadcast_to(value, np.shape(like)).copy(),
    quietly=_quietly_numpy,
    repeat=repeat,
    loop=loop,
)

#: Errors that float arithmetic raises where NumPy would return ``inf`` or ``nan``.
FLOAT_ERRORS = (OverflowError, ValueError, ZeroDivisionError)

__all__ = ["SCALAR", "NUMPY", "smooth_sign", "ARRAY_NAMES", "TRANSCENDENTALS", "FLOAT_ERRORS", "np"]
