"""One row per env and policy from an evaluation's episodes: the statistics that carry a claim
(:mod:`backlash_envs.statistics`), with failed episodes (diverged, or lost tracking:
:mod:`backlash_envs.metrics`) as +inf in every statistic of an error; the reward is the one each
episode earned (a failed one earns little: the reward is bounded, and a diverged step pays 0)."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from backlash_envs.statistics import bootstrap_interval, iqm, performance_profile, wilson_interval
from baselines import PRIVILEGED

#: The columns of ``results.csv``, in order.
RESULT_COLUMNS = (
    "env",
    "policy",
    "split",
    "privileged",
    "seeds",
    "episodes",
    "trained_on",
    "failed_rate",
    "failed_lo",
    "failed_hi",
    "lost_rate",
    "diverged_rate",
    "diverged_lo",
    "diverged_hi",
    "rmse_ss_iqm",
    "rmse_ss_lo",
    "rmse_ss_hi",
    "rmse_ss_mean",
    "max_abs_ss_iqm",
    "max_abs_ss_lo",
    "max_abs_ss_hi",
    "tv_rate_median",
    "peak_v",
    "reward_mean",
    "reward_iqm",
    "reward_lo",
    "reward_hi",
    "paper_rmse_ss",
    "paper_max_abs_ss",
    "paper_tv_rate",
    "paper_diverged",
    "paper_reward",
)
#: The columns that are text.
TEXT_COLUMNS = ("env", "policy", "split", "trained_on")


def failed(row: dict[str, Any]) -> bool:
    """Whether an episode failed: it diverged or lost tracking (a row of an earlier version, without
    ``failed``, by its divergence alone).

    :param row: an episode's row.
    """
    return bool(row.get("failed", row["diverged"]))


def scores(rows: list[dict[str, Any]], metric: str) -> list[np.ndarray]:
    """Per seed, the episodes' ``metric`` with failed episodes as +inf (the reward as earned).

    :param rows: the episodes of one env and policy.
    :param metric: a metric name.
    """
    seeds = sorted({row["seed"] for row in rows})
    worst = (lambda row: False) if metric == "reward" else failed
    return [np.array([np.inf if worst(row) else row[metric] for row in rows if row["seed"] == seed], dtype=np.float64) for seed in seeds]


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per env, policy and held-out split with the columns of :data:`RESULT_COLUMNS` (the
    paper scenario's figures repeated on each), in the order the episodes came.

    :param rows: episodes, as :func:`agents.evaluation.jobs.evaluate_suite` gives them.
    """
    summary = []
    groups = dict.fromkeys((row["env"], row["policy"]) for row in rows)
    for key in groups:
        group = [row for row in rows if (row["env"], row["policy"]) == key]
        paper = [row for row in group if row["split"] == "paper"]
        splits = list(dict.fromkeys(row["split"] for row in group if row["split"] != "paper")) or ["test"]
        for split in splits:
            summary.append(_summary_row(key, split, group, [row for row in group if row["split"] == split], paper))
    return summary


def _summary_row(
    key: tuple[str, str], split: str, group: list[dict[str, Any]], held_out: list[dict[str, Any]], paper: list[dict[str, Any]]
) -> dict[str, Any]:
    entry: dict[str, Any] = {
        "env": key[0],
        "policy": key[1],
        "split": split,
        "privileged": key[1] in PRIVILEGED,
        "seeds": len({row["seed"] for row in group}),
        "episodes": len(held_out),
        "trained_on": next((row["trained_on"] for row in group if row.get("trained_on")), ""),
    }
    if held_out:
        for name, flag in (("failed", failed), ("diverged", lambda row: bool(row["diverged"]))):
            count = sum(flag(row) for row in held_out)
            entry[f"{name}_rate"] = count / len(held_out)
            entry[f"{name}_lo"], entry[f"{name}_hi"] = wilson_interval(count, len(held_out))
        entry["lost_rate"] = entry["failed_rate"] - entry["diverged_rate"]
        for metric in ("rmse_ss", "max_abs_ss", "reward"):
            per_seed = scores(held_out, metric)
            entry[f"{metric}_iqm"] = float(iqm(np.concatenate(per_seed)))
            entry[f"{metric}_lo"], entry[f"{metric}_hi"] = bootstrap_interval(per_seed)
        entry["rmse_ss_mean"] = float(np.mean(np.concatenate(scores(held_out, "rmse_ss"))))
        entry["tv_rate_median"] = float(np.median(np.concatenate(scores(held_out, "tv_rate"))))
        entry["peak_v"] = max(row["peak_v"] for row in held_out)
        entry["reward_mean"] = float(np.mean(np.concatenate(scores(held_out, "reward"))))
    else:
        entry |= {column: math.nan for column in RESULT_COLUMNS if column not in entry and not column.startswith("paper_")}
    for metric in ("rmse_ss", "max_abs_ss", "tv_rate", "reward"):
        entry[f"paper_{metric}"] = float(np.mean(np.concatenate(scores(paper, metric))))
    entry["paper_diverged"] = float(np.mean([row["diverged"] for row in paper]))
    return {column: entry[column] for column in RESULT_COLUMNS}


def profiles(rows: list[dict[str, Any]], env_id: str, thresholds: Any) -> dict[str, dict[str, np.ndarray]]:
    """Per policy, the performance profile of rmse_ss on the test split of ``env_id``.

    :param rows: episodes.
    :param env_id: the task.
    :param thresholds: the thresholds ``tau``.
    """
    test = [row for row in rows if row["env"] == env_id and row["split"] == "test"]
    return {
        name: performance_profile(scores([row for row in test if row["policy"] == name], "rmse_ss"), thresholds)
        for name in dict.fromkeys(row["policy"] for row in test)
    }


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """Write ``rows`` as a CSV file with a header: every key any row has, in order of first use (a
    row without one leaves its cell empty).

    :param path: the file.
    :param rows: at least one row.
    """
    columns = list(dict.fromkeys(key for row in rows for key in row))
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, restval="")
        writer.writeheader()
        writer.writerows(rows)


def read_summary(path: Path) -> list[dict[str, Any]]:
    """The rows of a ``results.csv`` written by :func:`write_csv`, with numbers as floats.

    :param path: the file.
    """
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    return [
        {key: (value if key in TEXT_COLUMNS else value == "True" if key == "privileged" else float(value)) for key, value in row.items()}
        for row in rows
    ]


def write_settings(folder: Path, splits: tuple[str, ...], scenarios: int, env_kwargs: dict[str, Any] | None) -> None:
    """``settings.json``: what a comparison or a score card ran with (each env keyword as JSON, or its repr).

    :param folder: the output folder.
    :param splits: the held-out splits.
    :param scenarios: scenarios per split.
    :param env_kwargs: the user's env keywords.
    """
    import json
    import sys

    settings = {
        "command": "backlash " + " ".join(sys.argv[1:]) if Path(sys.argv[0]).name == "backlash" else None,
        "splits": list(splits),
        "scenarios": scenarios,
        "env_kwargs": {key: _as_json(value) for key, value in sorted((env_kwargs or {}).items())},
    }
    (folder / "settings.json").write_text(json.dumps(settings, indent=2) + "\n")


def _as_json(value: Any) -> Any:
    # A keyword's value as JSON holds it, else its repr.
    import json

    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return repr(value)
    return value
