"""A load disturbance: a torque (or force) added to the last state equation,
``x_n' = f_n(x) + g u + d(t)``, held over each control period like ``u`` (sampled at its start).

Kinds: ``step`` (``d = amplitude`` from ``onset`` on: a load picked up mid-move) and ``sine``
(``d = amplitude sin(frequency t + phase)``: an unbalanced or periodic load). Each parameter is a
number or a ``(low, high)`` range drawn at every reset.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from backlash_envs.variants.parameters import check_parameter, draw_parameters

#: Each kind's parameters with their defaults, in drawing order.
KINDS: dict[str, dict[str, float]] = {
    "step": {"amplitude": 1.0, "onset": 5.0},
    "sine": {"amplitude": 1.0, "frequency": 1.0, "phase": 0.0},
}
#: The smallest value of each parameter (``frequency`` must exceed it).
LOWER_BOUNDS = {"amplitude": -math.inf, "onset": 0.0, "frequency": 0.0, "phase": -math.inf}


class LoadDisturbance:
    """``d(t)`` of one kind; :meth:`draw` gives a scenario's parameters, :meth:`value` the load.

    :param spec: a kind's name, or a mapping ``{"kind": name, **parameters}`` (numbers or ranges).
    :raises ValueError: naming ``disturbance`` and what it accepts otherwise.
    """

    def __init__(self, spec: str | Mapping[str, Any]) -> None:
        params = {"kind": spec} if isinstance(spec, str) else dict(spec) if isinstance(spec, Mapping) else None
        if params is None:
            raise ValueError(f"disturbance must be None, a kind ({', '.join(KINDS)}) or a mapping {{'kind': ..., **parameters}}, got {spec!r}")
        kind = params.pop("kind", None)
        if kind not in KINDS:
            raise ValueError(f"disturbance['kind'] must be one of {list(KINDS)}, got {kind!r}")
        unknown = sorted(set(params) - set(KINDS[kind]))
        if unknown:
            raise ValueError(f"disturbance of kind {kind!r} has no parameters {unknown}; accepted: {list(KINDS[kind])}")
        self.kind = kind
        self.spec = {
            key: check_parameter(f"disturbance[{key!r}]", params.get(key, default), LOWER_BOUNDS[key], strict=key == "frequency")
            for key, default in KINDS[kind].items()
        }

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        """A scenario's parameters.

        :param rng: the env's generator.
        """
        return draw_parameters(self.spec, rng)

    def value(self, t: Any, params: Mapping[str, Any], xp: Any) -> Any:
        """``d(t)`` for a scenario's parameters.

        :param t: time (float, or array over envs).
        :param params: from :meth:`draw`.
        :param xp: the array namespace.
        """
        if self.kind == "step":
            return params["amplitude"] * (t >= params["onset"])
        return params["amplitude"] * xp.sin(params["frequency"] * t + params["phase"])
