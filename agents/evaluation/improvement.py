"""Every policy against a reference (``nmpc`` by default), per split, as rliable has it (Agarwal et
al., NeurIPS 2021): the probability of improvement (an episode of the policy more accurate than an
episode of the reference, the mean over the tasks where both were scored) with its 95 %
stratified-bootstrap interval, and the performance profile of rmse_ss normalised by the reference's
IQM on each task and split (the share of episodes within ``tau`` times it), pooled over the tasks.

``backlash compare`` writes them as ``improvement.md``, ``improvement.csv`` and
``profiles_vs_nmpc.png`` whenever the reference was scored.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.summary import scores
from backlash_envs.statistics import average_probability_of_improvement, iqm, normalized, performance_profile, probability_of_improvement

#: The policy every other is measured against.
REFERENCE = "nmpc"
#: The multiples of the reference's IQM at which the tables read the normalised profiles.
TABLE_RATIOS = (1.0, 1.5, 2.0, 10.0)
#: The normalised profiles' thresholds in the figure.
FIGURE_RATIOS = np.logspace(-2, 3, 121)


def _groups(rows: list[dict[str, Any]]) -> dict[tuple[str, str, str], list[dict[str, Any]]]:
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for row in rows:
        if row["split"] != "paper":
            groups.setdefault((row["env"], row["policy"], row["split"]), []).append(row)
    return groups


def _pairs(groups: dict[tuple[str, str, str], list[dict[str, Any]]], policy: str, split: str, reference: str) -> tuple[list[str], list[Any]]:
    # The tasks where both ``policy`` and ``reference`` were scored on ``split``, and per task both per-seed rmse_ss.
    tasks = [env for env, name, where in groups if name == policy and where == split and (env, reference, split) in groups]
    return tasks, [(scores(groups[env, policy, split], "rmse_ss"), scores(groups[env, reference, split], "rmse_ss")) for env in tasks]


def _normalized(pairs: list[Any]) -> list[np.ndarray]:
    # Each task's episodes over the reference's IQM there, pooled; a task where the reference failed
    # on more than a quarter of its episodes (IQM inf) has no scale and is left out of the profile.
    return [sample for mine, theirs in pairs if math.isfinite(float(iqm(np.concatenate(theirs)))) for sample in normalized(mine, theirs)]


def improvement(rows: list[dict[str, Any]], reference: str = REFERENCE) -> list[dict[str, Any]]:
    """Per split and policy (the reference aside), over the tasks where both were scored: the
    probability of improvement on the reference ``poi`` [``poi_lo``, ``poi_hi``], per task ``poi_<task>``,
    and the normalised profile's share at each of :data:`TABLE_RATIOS` (``within_<tau>``; over the
    tasks where the reference's IQM is finite, NaN where it is finite on none).

    :param rows: episodes, as :func:`agents.evaluation.jobs.evaluate_suite` gives them.
    :param reference: the reference policy.
    :return: one entry per split and policy, in the order the episodes came; none without the reference.
    """
    groups = _groups(rows)
    entries = []
    for split in dict.fromkeys(key[2] for key in groups):
        for policy in dict.fromkeys(key[1] for key in groups if key[2] == split and key[1] != reference):
            tasks, pairs = _pairs(groups, policy, split, reference)
            if not tasks:
                continue
            poi, low, high = average_probability_of_improvement(pairs)
            entry: dict[str, Any] = {
                "split": split,
                "policy": policy,
                "reference": reference,
                "tasks": len(tasks),
                "poi": poi,
                "poi_lo": low,
                "poi_hi": high,
            }
            for env, (mine, theirs) in zip(tasks, pairs):
                entry[f"poi_{env.split('/')[-1]}"] = probability_of_improvement(mine, theirs, resamples=1)[0]
            pooled = _normalized(pairs)
            profile = performance_profile(pooled, TABLE_RATIOS, resamples=1) if pooled else {"share": [math.nan] * len(TABLE_RATIOS)}
            entry |= {f"within_{tau:g}": float(share) for tau, share in zip(TABLE_RATIOS, profile["share"])}
            entries.append(entry)
    return entries


def improvement_table(entries: list[dict[str, Any]], reference: str = REFERENCE) -> str:
    """The probability of improvement on the reference, policy x split, and the share of episodes
    within 1.5 times the reference's IQM.

    :param entries: from :func:`improvement`.
    :param reference: the reference policy.
    """
    splits = list(dict.fromkeys(entry["split"] for entry in entries))
    cell = {(entry["policy"], entry["split"]): entry for entry in entries}
    header = "| policy | " + " | ".join(f"`{split}`" for split in splits) + " |"
    rule = "|---|" + "---|" * len(splits)
    lines = [
        f"Against `{reference}`, per split, the mean over the tasks where both were scored (rliable's definitions): the probability "
        f"that an episode of the policy has a lower rmse_ss than an episode of `{reference}` (ties 1/2; a failed episode, diverged or "
        "lost, worse than any other) [95 % stratified-bootstrap interval]; above 0.5, the policy is the more accurate.",
        "",
        header,
        rule,
    ]
    policies = list(dict.fromkeys(entry["policy"] for entry in entries))
    for policy in policies:
        cells = [cell.get((policy, split)) for split in splits]
        lines.append(
            f"| {policy} | " + " | ".join("n/a" if c is None else f"{c['poi']:.2f} [{c['poi_lo']:.2f}, {c['poi_hi']:.2f}]" for c in cells) + " |"
        )
    lines += [
        "",
        f"The normalised performance profile at 1.5: the share of episodes with rmse_ss at most 1.5 times `{reference}`'s IQM on the same task and split:",
        "",
        header,
        rule,
    ]
    for policy in policies:
        cells = [cell.get((policy, split)) for split in splits]
        lines.append(
            f"| {policy} | " + " | ".join("n/a" if c is None or math.isnan(c["within_1.5"]) else f"{c['within_1.5']:.2f}" for c in cells) + " |"
        )
    return "\n".join(lines) + "\n"


def plot_improvement_profiles(rows: list[dict[str, Any]], path: Path, reference: str = REFERENCE) -> Path:
    """The normalised performance profiles, one panel per split: per policy, the share of episodes
    (pooled over the tasks) with rmse_ss at most ``tau`` times the reference's IQM on their task and split.

    :param rows: episodes.
    :param path: where to write the PNG.
    :param reference: the reference policy.
    """
    from matplotlib.figure import Figure

    from agents.evaluation.plots import line_style

    groups = _groups(rows)
    splits = list(dict.fromkeys(key[2] for key in groups))
    columns = min(4, len(splits))
    lines = (len(splits) + columns - 1) // columns
    figure = Figure(figsize=(4.2 * columns, 3.2 * lines + 0.8), dpi=90)
    axes = np.atleast_1d(figure.subplots(lines, columns, squeeze=False)).ravel()
    for axis, split in zip(axes, splits):
        policies = list(dict.fromkeys(key[1] for key in groups if key[2] == split))
        for index, policy in enumerate(policies):
            tasks, pairs = _pairs(groups, policy, split, reference)
            if not tasks:
                continue
            pooled = _normalized(pairs)
            if not pooled:
                continue
            profile = performance_profile(pooled, FIGURE_RATIOS, resamples=1)
            axis.semilogx(profile["tau"], profile["share"], lw=1.1, label=policy, **line_style(policy, index))
        axis.axvline(1.0, color="k", lw=0.6, alpha=0.5)
        axis.set_title(f"`{split}`", fontsize=9)
        axis.set_ylim(0.0, 1.02)
        axis.grid(True, which="both", alpha=0.3)
        axis.set_xlabel(f"tau (rmse_ss / {reference}'s IQM)", fontsize=8)
    for axis in axes[len(splits) :]:
        axis.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=min(8, max(1, len(labels))), fontsize=7)
    figure.suptitle(f"Performance profiles normalised by {reference}: share of episodes with rmse_ss <= tau x {reference}'s IQM (pooled over tasks)")
    figure.tight_layout(rect=(0, 0.08, 1, 0.96))
    figure.savefig(path)
    return path
