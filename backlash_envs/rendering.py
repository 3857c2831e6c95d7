"""``rgb_array`` frames of an episode: tracking, error, input and output, and the u-v loop."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from gymnasium.error import DependencyNotInstalled

from backlash_envs.actuator import AsymmetricBacklash

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def render_episode(history: Mapping[str, Sequence[float]], backlash: AsymmetricBacklash, v_max: float) -> np.ndarray:
    """Draw the episode so far as an RGB image (:func:`episode_figure`, rasterised).

    :param history: lists ``t, y, yr, v, u`` of the steps so far.
    :param backlash: the actuator, whose two lines frame the u-v loop.
    :param v_max: the action bound (the loop's horizontal extent).
    :return: ``uint8`` array of shape ``(height, width, 3)``.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
    except ImportError as error:
        raise DependencyNotInstalled('matplotlib is needed to render: pip install "backlash-envs[render]"') from error

    figure = episode_figure(history, backlash, v_max)
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def episode_figure(history: Mapping[str, Sequence[float]], backlash: AsymmetricBacklash, v_max: float) -> Figure:
    """The frame's figure: tracking (``y``, ``y_r``), error, actuator input and output over time, and
    the u-v loop between the backlash's two lines, drawn for ``|v| <= min(v_max, max(1.2 max(1, max|v|),
    |b_l| + 1, b_r + 1))``.

    :param history: lists ``t, y, yr, v, u`` of the steps so far.
    :param backlash: the actuator.
    :param v_max: the action bound.
    """
    from matplotlib.figure import Figure

    t, y, yr, v, u = (np.asarray(history[key], dtype=np.float64) for key in ("t", "y", "yr", "v", "u"))
    figure = Figure(figsize=(8, 6), dpi=80)
    axes = figure.subplots(2, 2)
    axes[0, 0].plot(t, y, label="y")
    axes[0, 0].plot(t, yr, "--", label="y_r")
    axes[0, 0].set_title("tracking")
    axes[0, 0].legend(loc="upper right")
    axes[0, 1].plot(t, y - yr)
    axes[0, 1].set_title("error e = y - y_r")
    axes[1, 0].plot(t, v, label="v")
    axes[1, 0].plot(t, u, label="u")
    axes[1, 0].set_title("actuator input v and output u")
    axes[1, 0].legend(loc="upper right")
    span = max(float(np.max(np.abs(v), initial=1.0)) * 1.2, abs(backlash.b_l) + 1.0, backlash.b_r + 1.0)
    span = min(span, v_max)
    grid = np.linspace(-span, span, 2)
    axes[1, 1].plot(grid, backlash.m_l * (grid - backlash.b_l), ":", color="grey")
    axes[1, 1].plot(grid, backlash.m_r * (grid - backlash.b_r), ":", color="grey")
    axes[1, 1].plot(v, u)
    axes[1, 1].set_title("backlash loop u(v)")
    for axis in axes[:, 0].tolist() + [axes[0, 1]]:
        axis.set_xlabel("t [s]")
    axes[1, 1].set_xlabel("v")
    figure.tight_layout()
    return figure
