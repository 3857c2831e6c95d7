"""A digital control loop's transport delay: the command reaches the actuator ``periods`` control
periods after the policy gave it (computation and communication time of a sampled loop)."""

from __future__ import annotations

from typing import Any

import numpy as np

from backlash_envs.checks import check_int_at_least


class InputDelay:
    """A delay line of ``periods`` commands, filled with 0 (the actuator at rest) at reset.

    :param periods: the delay in control periods, an integer >= 0 (0: off).
    :raises ValueError: naming ``input_delay`` otherwise.
    """

    def __init__(self, periods: int) -> None:
        if isinstance(periods, bool):
            raise ValueError(f"input_delay must be an integer >= 0 (control periods), got {periods!r}")
        self.periods = check_int_at_least("input_delay", periods, 0)

    def start(self, zero: Any = 0.0) -> list[Any]:
        """An empty line: ``periods`` commands at rest.

        :param zero: a zero of the commands' shape (``0.0``, or zeros over a batch's envs); the line
            holds it ``periods`` times (the core never changes a command in place).
        """
        return [zero] * self.periods

    def push(self, line: list[Any], v: Any) -> tuple[Any, list[Any]]:
        """Put the new command ``v`` in and take the one due now out.

        :param line: the line, oldest command first.
        :param v: the command just given (a float, or an array over envs, copied).
        :return: the command that reaches the actuator, and the new line.
        """
        if not self.periods:
            return v, line
        return line[0], [*line[1:], v if np.ndim(v) == 0 else np.array(v)]  # a copy: the caller may reuse its array
