"""The comparison's figures: the paper scenario's trajectories, performance profiles with their
confidence bands, and the distributions of rmse_ss and tv_rate over the test split."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.benchmark.summary import profiles, scores

#: Thresholds of the performance profiles: rmse_ss from 1e-4 to 1.
THRESHOLDS = np.logspace(-4, 0, 81)


def plot_paper_scenario(paper: dict[tuple[str, str, int], Any], env_id: str, path: Path) -> Path:
    """Output, error and input of every policy on the paper's scenario of ``env_id`` (first seed of each).

    :param paper: trajectories by ``(env, policy, seed)`` from :func:`agents.benchmark.jobs.evaluate_suite`.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11, 8), dpi=100)
    axes = figure.subplots(3, 1, sharex=True)
    drawn, first = set(), None
    for (env, name, _), trajectory in paper.items():
        if env != env_id or name in drawn:
            continue
        drawn.add(name)
        first = first or trajectory
        axes[0].plot(trajectory["t"], trajectory["e"] + trajectory["yr"], lw=1, label=name)
        axes[1].plot(trajectory["t"], trajectory["e"], lw=1, label=name)
        axes[2].plot(trajectory["t"], trajectory["v"], lw=0.8, label=name)
    if first is not None:
        axes[0].plot(first["t"], first["yr"], "k--", lw=1, label="y_r")
    axes[0].set_ylabel("y")
    axes[1].set_ylabel("e = y - y_r")
    axes[1].set_ylim(-0.3, 0.3)
    axes[2].set_ylabel("v")
    axes[2].set_xlabel("t [s]")
    axes[0].legend(loc="upper right", ncol=4, fontsize=7)
    axes[0].set_title(f"{env_id}: every policy on the paper's scenario")
    figure.tight_layout()
    figure.savefig(path)
    return path


def plot_profiles(rows: list[dict[str, Any]], env_id: str, path: Path) -> Path:
    """Share of test episodes with rmse_ss <= tau, per policy, with 95 % stratified-bootstrap bands.

    :param rows: from :func:`agents.benchmark.jobs.evaluate_suite`.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9, 5.5), dpi=100)
    axis = figure.subplots()
    for name, profile in profiles(rows, env_id, THRESHOLDS).items():
        line = axis.semilogx(profile["tau"], profile["share"], lw=1.3, label=name)[0]
        axis.fill_between(profile["tau"], profile["low"], profile["high"], color=line.get_color(), alpha=0.2, lw=0)
    axis.set_xlabel("tau (rmse_ss, t >= 10 s)")
    axis.set_ylabel("share of test episodes with rmse_ss <= tau")
    axis.set_ylim(0.0, 1.02)
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=7, loc="upper left", ncol=2)
    axis.set_title(f"{env_id}: performance profiles (diverged episodes never reach any tau)")
    figure.tight_layout()
    figure.savefig(path)
    return path


def plot_distributions(rows: list[dict[str, Any]], env_id: str, path: Path) -> Path:
    """Per policy, the distribution of rmse_ss and of tv_rate over the test episodes (diverged: drawn at the top).

    :param rows: from :func:`agents.benchmark.jobs.evaluate_suite`.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    test = [row for row in rows if row["env"] == env_id and row["split"] == "test"]
    names = list(dict.fromkeys(row["policy"] for row in test))
    figure = Figure(figsize=(11, 7), dpi=100)
    axes = figure.subplots(2, 1, sharex=True)
    for axis, metric, ceiling in ((axes[0], "rmse_ss", 10.0), (axes[1], "tv_rate", 1e5)):
        data = [np.minimum(np.concatenate(scores([row for row in test if row["policy"] == name], metric)), ceiling) for name in names]
        axis.boxplot([np.maximum(values, 1e-8) for values in data], whis=(5, 95), showfliers=True)
        axis.set_yscale("log")
        axis.set_ylabel(f"{metric} (diverged at {ceiling:g})")
        axis.grid(True, which="both", axis="y", alpha=0.3)
    axes[1].set_xticks(range(1, len(names) + 1), names, rotation=30, ha="right")
    axes[0].set_title(f"{env_id}: test episodes per policy (whiskers 5th-95th percentile)")
    figure.tight_layout()
    figure.savefig(path)
    return path
