"""The comparison's figures: the paper scenario's trajectories, performance profiles with their
confidence bands, and the distributions of rmse_ss and tv_rate over the test split."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.summary import profiles, scores
from baselines import POLICY_NAMES, PRIVILEGED

#: Thresholds of the performance profiles: rmse_ss from 1e-4 to 1.
THRESHOLDS = np.logspace(-4, 0, 81)
#: Where a log axis of each metric stops: a smaller value (``zero``'s tv_rate of 0) is drawn on the
#: floor, marked, instead of stretching the axis over decades.
FLOORS = {"rmse_ss": 1e-7, "tv_rate": 1.0}


def line_style(name: str, index: int) -> dict[str, Any]:
    """One policy's look, so that every policy of a figure is told apart: its own colour (20 of
    them), solid for a controller, dashed for a learned policy, dotted for a privileged one.

    :param name: the policy.
    :param index: its position among the figure's policies.
    """
    from matplotlib import colormaps

    dashes = ":" if name in PRIVILEGED else "-" if name in POLICY_NAMES else "--"
    return {"color": colormaps["tab20"](index % 20), "linestyle": dashes}


def plot_paper_scenario(paper: dict[tuple[str, str, int], Any], env_id: str, path: Path) -> Path:
    """Output, error and input of every policy on the paper's scenario of ``env_id`` (first seed of each).

    :param paper: trajectories by ``(env, policy, seed)`` from :func:`agents.evaluation.jobs.evaluate_suite`.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11, 8), dpi=100)
    axes = figure.subplots(3, 1, sharex=True)
    drawn: list[str] = []
    first = None
    for (env, name, _), trajectory in paper.items():
        if env != env_id or name in drawn:
            continue
        style = line_style(name, len(drawn))
        drawn.append(name)
        first = first or trajectory
        axes[0].plot(trajectory["t"], trajectory["e"] + trajectory["yr"], lw=1, label=name, **style)
        axes[1].plot(trajectory["t"], trajectory["e"], lw=1, label=name, **style)
        axes[2].plot(trajectory["t"], trajectory["v"], lw=0.8, label=name, **style)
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

    :param rows: from :func:`agents.evaluation.jobs.evaluate_suite`.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9, 5.5), dpi=100)
    axis = figure.subplots()
    for index, (name, profile) in enumerate(profiles(rows, env_id, THRESHOLDS).items()):
        line = axis.semilogx(profile["tau"], profile["share"], lw=1.3, label=name, **line_style(name, index))[0]
        axis.fill_between(profile["tau"], profile["low"], profile["high"], color=line.get_color(), alpha=0.15, lw=0)
    axis.set_xlabel("tau (rmse_ss, t >= 10 s)")
    axis.set_ylabel("share of test episodes with rmse_ss <= tau")
    axis.set_ylim(0.0, 1.02)
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=7, loc="upper left", ncol=2)
    axis.set_title(f"{env_id}: performance profiles (failed episodes never reach any tau)\nsolid: controllers, dashed: learned, dotted: privileged")
    figure.tight_layout()
    figure.savefig(path)
    return path


def plot_distributions(rows: list[dict[str, Any]], env_id: str, path: Path) -> Path:
    """Per policy, the distribution of rmse_ss and of tv_rate over the test episodes (failed: drawn at the top).

    :param rows: from :func:`agents.evaluation.jobs.evaluate_suite`.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    test = [row for row in rows if row["env"] == env_id and row["split"] == "test"]
    names = list(dict.fromkeys(row["policy"] for row in test))
    figure = Figure(figsize=(11, 7), dpi=100)
    axes = figure.subplots(2, 1, sharex=True)
    for axis, metric, ceiling in ((axes[0], "rmse_ss", 10.0), (axes[1], "tv_rate", 1e5)):
        floor = FLOORS[metric]
        data = [np.minimum(np.concatenate(scores([row for row in test if row["policy"] == name], metric)), ceiling) for name in names]
        axis.boxplot([np.maximum(values, floor) for values in data], whis=(5, 95), showfliers=True)
        for position, values in enumerate(data, start=1):
            below = int(np.sum(values < floor))
            if below:
                axis.annotate(f"{below} below", (position, floor), textcoords="offset points", xytext=(0, 4), ha="center", fontsize=7)
        axis.axhline(floor, color="0.5", lw=0.8, ls=":")
        axis.set_yscale("log")
        axis.set_ylabel(f"{metric} (failed at {ceiling:g}; floor {floor:g})")
        axis.grid(True, which="both", axis="y", alpha=0.3)
    axes[1].set_xticks(range(1, len(names) + 1), names, rotation=30, ha="right")
    axes[0].set_title(f"{env_id}: test episodes per policy (whiskers 5th-95th percentile)")
    figure.tight_layout()
    figure.savefig(path)
    return path


def matrix_label(entry: dict[str, Any] | None) -> str:
    """A heat map cell's text: the rmse_ss IQM (``inf`` past a quarter failed) and the failed share
    (diverged or lost tracking) where any failed; ``not scored`` for a cell with no row.

    :param entry: a summary row, or ``None``.
    """
    if entry is None:
        return "not\nscored"
    label = "inf" if not np.isfinite(entry["rmse_ss_iqm"]) else f"{entry['rmse_ss_iqm']:.2g}"
    share = 100 * entry["failed_rate"]
    if share > 0:  # one decimal below 1 %, so that a failure never reads as 0 %
        label += f"\n{share:.1f}% failed" if share < 1 else f"\n{share:.0f}% failed"
    return label


def plot_matrix(summary: list[dict[str, Any]], env_id: str, path: Path) -> Path:
    """The robustness matrix of ``env_id`` as a heat map: policy x split, coloured by the rmse_ss IQM
    (log scale), each cell labelled with its IQM and, where any episode failed, its share (:func:`matrix_label`);
    a cell whose IQM is inf (more than a quarter failed) is black, and one that was not scored (a told
    row off the delayed splits) is light grey and says so.

    :param summary: rows of :func:`agents.evaluation.summary.summarize` over several splits.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    matrix_figure(summary, env_id).savefig(path)
    return path


def matrix_figure(summary: list[dict[str, Any]], env_id: str) -> Any:
    """The figure of :func:`plot_matrix` (a matplotlib ``Figure``), its title wrapped to its width.

    :param summary: rows of :func:`agents.evaluation.summary.summarize`.
    :param env_id: the task.
    """
    import textwrap

    from matplotlib import colormaps
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    rows = [entry for entry in summary if entry["env"] == env_id]
    policies = list(dict.fromkeys(entry["policy"] for entry in rows))
    splits = list(dict.fromkeys(entry["split"] for entry in rows))
    cell = {(entry["policy"], entry["split"]): entry for entry in rows}
    values = np.full((len(policies), len(splits)), np.nan)
    for (i, name), (j, split) in ((a, b) for a in enumerate(policies) for b in enumerate(splits)):
        if (name, split) in cell:
            values[i, j] = cell[name, split]["rmse_ss_iqm"]
    finite = values[np.isfinite(values) & (values > 0)]
    colours = colormaps["viridis"].with_extremes(bad="black")
    figure = Figure(figsize=(1.3 * len(splits) + 3, 0.45 * len(policies) + 2), dpi=100)
    axis = figure.subplots()
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size else None
    image = axis.imshow(np.ma.masked_invalid(np.where(values > 0, values, np.nan)), cmap=colours, norm=norm, aspect="auto")
    for (i, name), (j, split) in ((a, b) for a in enumerate(policies) for b in enumerate(splits)):
        entry = cell.get((name, split))
        if entry is None:  # not scored: neither a result nor a divergence
            axis.add_patch(Rectangle((j - 0.5, i - 0.5), 1.0, 1.0, facecolor="0.88", edgecolor="none"))
            axis.text(j, i, matrix_label(None), ha="center", va="center", fontsize=6.5, color="0.35")
            continue
        dark = not np.isfinite(values[i, j]) or norm is None or values[i, j] <= 0 or norm(values[i, j]) < 0.5
        axis.text(j, i, matrix_label(entry), ha="center", va="center", fontsize=6.5, color="white" if dark else "black")
    axis.set_xticks(range(len(splits)), splits, rotation=35, ha="right", fontsize=8)
    axis.set_yticks(range(len(policies)), policies, fontsize=8)
    figure.colorbar(image, ax=axis, label="rmse_ss IQM (log)")
    title = f"{env_id}: rmse_ss IQM per policy and split (black: more than a quarter failed; grey: not scored)"
    # About 11 characters of 9 pt text per inch of the figure's width (a narrow matrix wraps its title).
    axis.set_title("\n".join(textwrap.wrap(title, int(11 * figure.get_figwidth()))), fontsize=9)
    figure.tight_layout()
    return figure
