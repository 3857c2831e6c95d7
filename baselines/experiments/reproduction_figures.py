"""Figures in the manner of the paper's Figs. 3, 4 and 6."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def _figure(rows: int, cols: int, title: str) -> tuple[Any, Any]:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(5.0 * cols, 3.0 * rows), dpi=100)
    axes = figure.subplots(rows, cols, squeeze=False)
    figure.suptitle(title)
    return figure, axes.ravel()


def _tracking(axis: Any, run: dict[str, Any], label: str = "y") -> None:
    trajectory = run["trajectory"]
    axis.plot(trajectory["t"], trajectory["x"][:, 0], label=label)
    axis.plot(trajectory["t"], trajectory["yr"], "k--", label="y_r")
    axis.set_title("(a) output y and reference y_r")
    axis.legend(loc="upper right")


def _error(axis: Any, run: dict[str, Any], band: float | None, label: str | None = None) -> None:
    trajectory = run["trajectory"]
    axis.plot(trajectory["t"], trajectory["e"], label=label)
    if band is not None:
        axis.axhline(band, color="r", lw=0.8, ls=":")
        axis.axhline(-band, color="r", lw=0.8, ls=":")
        tail = trajectory["t"] >= 10.0
        span = max(np.max(np.abs(trajectory["e"][tail]), initial=band), band) * 3
        axis.set_ylim(-span, span)
    axis.set_title("(b) tracking error z_1 = y - y_r")


def _input_output(axis: Any, run: dict[str, Any]) -> None:
    trajectory = run["trajectory"]
    axis.plot(trajectory["t"], trajectory["v"], label="v (actuator input)")
    axis.plot(trajectory["t"], trajectory["u"], label="u (actuator output)")
    axis.set_title("(c) control signal v and backlash output u")
    axis.legend(loc="upper right")


def _loop(axis: Any, run: dict[str, Any]) -> None:
    trajectory, backlash = run["trajectory"], run["backlash"]
    v = trajectory["v"]
    grid = np.linspace(min(v.min(), backlash.b_l) - 1, max(v.max(), backlash.b_r) + 1, 2)
    axis.plot(grid, backlash.update(np.inf, grid), ":", color="grey")  # falling: the left line
    axis.plot(grid, backlash.update(-np.inf, grid), ":", color="grey")  # rising: the right line
    axis.plot(v, trajectory["u"])
    axis.set_xlabel("v")
    axis.set_ylabel("u")
    axis.set_title("(d) asymmetric backlash u = B(v)")


def _adaptive(axis: Any, run: dict[str, Any], key: str, title: str) -> None:
    trajectory = run["trajectory"]
    values = trajectory["adaptive"][key]
    for j in range(values.shape[1]):
        axis.plot(trajectory["t"][1:], values[:, j], label=f"{key}_{j + 1}")
    axis.set_title(title)
    axis.legend(loc="upper right")


def scheme_figure(run: dict[str, Any], title: str, band: float, path: Path, nussbaum: Any = None) -> Path:
    """Six panels as Figs. 3 and 4: tracking, error, v and u, the u-v loop, and adaptive parameters.

    :param run: a :func:`baselines.experiments.simulation.simulate` result.
    :param title: the figure's title.
    :param band: the error band to draw.
    :param path: where to write the PNG.
    :param nussbaum: for Scheme II, the function ``N(eta)`` to plot in panel (e).
    """
    figure, axes = _figure(3, 2, title)
    _tracking(axes[0], run)
    _error(axes[1], run, band)
    _input_output(axes[2], run)
    _loop(axes[3], run)
    trajectory = run["trajectory"]
    if nussbaum is None:
        _adaptive(axes[4], run, "W", "(e) fuzzy weights What_i")
        _adaptive(axes[5], run, "eps", "(f) robust bounds epshat_i")
        axis = axes[5].twinx()
        theta = trajectory["adaptive"]["theta"]
        axis.plot(trajectory["t"][1:], theta[:, 0], "k", lw=0.8, label="thhat_1")
        axis.set_ylabel("thhat_1")
    else:
        eta = trajectory["adaptive"]["eta"][:, 0]
        axes[4].plot(trajectory["t"][1:], nussbaum(eta), label="N(eta)")
        axes[4].plot(trajectory["t"][1:], eta, label="eta")
        axes[4].set_title("(e) Nussbaum gain N(eta) and eta")
        axes[4].legend(loc="upper right")
        _adaptive(axes[5], run, "eps", "(f) robust bounds epshat_i")
    for axis in axes[[0, 1, 2, 4, 5]]:
        axis.set_xlabel("t [s]")
    figure.tight_layout()
    figure.savefig(path)
    return path


def comparison_figure(runs: dict[str, dict[str, Any]], title: str, band: float, path: Path) -> Path:
    """Three panels as Fig. 6: tracking, errors and control signals of several schemes.

    :param runs: scheme label -> :func:`baselines.experiments.simulation.simulate` result.
    :param title: the figure's title.
    :param band: the error band to draw.
    :param path: where to write the PNG.
    """
    figure, axes = _figure(3, 1, title)
    first = next(iter(runs.values()))["trajectory"]
    axes[0].plot(first["t"], first["yr"], "k--", label="y_r")
    for label, run in runs.items():
        trajectory = run["trajectory"]
        axes[0].plot(trajectory["t"], trajectory["x"][:, 0], label=label)
        _error(axes[1], run, band, label)
        axes[2].plot(trajectory["t"], trajectory["v"], label=f"v, {label}")
    axes[0].set_title("(a) position q and reference y_r")
    axes[2].set_title("(c) control signals v")
    for axis in axes:
        axis.legend(loc="upper right")
        axis.set_xlabel("t [s]")
    figure.tight_layout()
    figure.savefig(path)
    return path


__all__ = ["comparison_figure", "scheme_figure"]
