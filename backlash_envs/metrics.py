"""The task's figures of merit, defined once: every table, plot and test uses this module.

All take an episode's time stamps ``t`` with the tracking error ``e`` or the input ``v``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

#: Where the steady state starts by default (the paper discusses the error "after 10 s").
T_SS = 10.0

#: The metric names :func:`episode_metrics` returns, in table order.
METRIC_NAMES = ("rmse", "rmse_ss", "max_abs_ss", "iae", "itae", "tv_rate", "peak_v", "diverged")


def rmse(t: Any, e: Any) -> float:
    """Root-mean-square tracking error over the samples.

    :param t: time stamps (unused; for a uniform signature).
    :param e: tracking errors.
    """
    e = np.asarray(e, dtype=np.float64)
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def rmse_ss(t: Any, e: Any, t_ss: float = T_SS) -> float:
    """RMS error over ``t >= t_ss`` (NaN if the episode ends before ``t_ss``).

    :param t: time stamps.
    :param e: tracking errors.
    :param t_ss: start of the steady state, s.
    """
    return rmse(None, _steady(t, e, t_ss))


def max_abs_ss(t: Any, e: Any, t_ss: float = T_SS) -> float:
    """Largest ``|e|`` over ``t >= t_ss`` (NaN if the episode ends before ``t_ss``).

    :param t: time stamps.
    :param e: tracking errors.
    :param t_ss: start of the steady state, s.
    """
    tail = _steady(t, e, t_ss)
    return float(np.max(np.abs(tail))) if tail.size else float("nan")


def iae(t: Any, e: Any) -> float:
    """Integral of ``|e|`` dt (trapezoidal).

    :param t: time stamps.
    :param e: tracking errors.
    """
    return float(np.trapezoid(np.abs(np.asarray(e, dtype=np.float64)), np.asarray(t, dtype=np.float64)))


def itae(t: Any, e: Any) -> float:
    """Integral of ``t |e|`` dt (trapezoidal).

    :param t: time stamps.
    :param e: tracking errors.
    """
    t = np.asarray(t, dtype=np.float64)
    return float(np.trapezoid(t * np.abs(np.asarray(e, dtype=np.float64)), t))


def tv_rate(t: Any, v: Any) -> float:
    """Total variation of ``v`` per second, ``sum |v_k - v_{k-1}| / T``: a chattering measure.

    :param t: time stamps.
    :param v: actuator inputs.
    """
    t, v = np.asarray(t, dtype=np.float64), np.asarray(v, dtype=np.float64)
    span = t[-1] - t[0] if t.size > 1 else 0.0
    return float(np.sum(np.abs(np.diff(v))) / span) if span > 0 else 0.0


def peak_v(t: Any, v: Any) -> float:
    """Largest ``|v|``.

    :param t: time stamps (unused; for a uniform signature).
    :param v: actuator inputs.
    """
    v = np.asarray(v, dtype=np.float64)
    return float(np.max(np.abs(v))) if v.size else 0.0


def episode_metrics(trajectory: Mapping[str, Any], t_ss: float = T_SS) -> dict[str, float]:
    """Every metric of :data:`METRIC_NAMES` for one episode.

    :param trajectory: arrays ``t, e, v`` (and ``diverged``, flags or one flag).
    :param t_ss: start of the steady state, s.
    """
    t, e, v = (np.asarray(trajectory[key], dtype=np.float64) for key in ("t", "e", "v"))
    return {
        "rmse": rmse(t, e),
        "rmse_ss": rmse_ss(t, e, t_ss),
        "max_abs_ss": max_abs_ss(t, e, t_ss),
        "iae": iae(t, e),
        "itae": itae(t, e),
        "tv_rate": tv_rate(t, v),
        "peak_v": peak_v(t, v),
        "diverged": float(np.any(trajectory.get("diverged", False))),
    }


def _steady(t: Any, e: Any, t_ss: float) -> np.ndarray:
    t, e = np.asarray(t, dtype=np.float64), np.asarray(e, dtype=np.float64)
    return e[t >= t_ss - 1e-9]
