"""A wearing gear: the backlash gap widens during the episode, its intercepts growing at a relative
rate ``r`` per second, ``B_l(t) = B_l (1 + r t)``, ``B_r(t) = B_r (1 + r t)`` (the slopes stay).
Controllers keep their nominal inverse and must adapt."""

from __future__ import annotations

from typing import Any

import numpy as np

from backlash_envs.variants.parameters import check_parameter, draw_parameters


class BacklashWear:
    """The drift of the intercepts; a rate (or a ``(low, high)`` range drawn at every reset).

    :param rate: relative growth per second, >= 0 (0: off).
    :raises ValueError: naming ``backlash_drift`` otherwise.
    """

    def __init__(self, rate: float | tuple[float, float]) -> None:
        self.spec = {"rate": check_parameter("backlash_drift", rate, 0.0)}
        #: Whether the gap grows at all (a switch: the rate itself may be a JAX program's data).
        self.active = self.spec["rate"] != 0.0

    def draw(self, rng: np.random.Generator) -> float:
        """A scenario's rate.

        :param rng: the env's generator.
        """
        return draw_parameters(self.spec, rng)["rate"]

    @staticmethod
    def growth(rate: Any, t: Any) -> Any:
        """``1 + r t``, the factor on the intercepts at time ``t``.

        :param rate: the scenario's rate.
        :param t: time.
        """
        return 1.0 + rate * t
