"""Each residual agent against its own base on the test split: the ratio of their rmse_ss IQMs with
a stratified-bootstrap interval (over both groups' seeds, :func:`backlash_envs.statistics.ratio_interval`),
divergence, and the two median tv_rates. ``backlash compare`` writes it as ``residual.md`` beside
``results.md`` whenever it scored a residual agent and its base; from a comparison already made:
``python -m agents.evaluation.residual_table --results DIR`` (reads ``DIR/episodes.csv``, writes ``DIR/residual.md``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.config import RESIDUAL_AGENTS
from agents.common.model_files import METADATA_FILE
from agents.common.pretrained import pretrained_folder, shipped_seeds
from agents.evaluation.summary import failed, scores
from agents.evaluation.tables import format_cell
from backlash_envs.statistics import ratio_interval


def base_of(agent: str, env_id: str) -> str:
    """The base policy a shipped residual agent names in its metadata (every seed names the same).

    :param agent: a residual agent's name.
    :param env_id: the task.
    :raises ValueError: if its seeds disagree.
    """
    bases = {json.loads((pretrained_folder(agent, env_id, seed) / METADATA_FILE).read_text())["base"] for seed in shipped_seeds(agent, env_id)}
    if len(bases) != 1:
        raise ValueError(f"the seeds of {agent} on {env_id} name different bases: {sorted(bases)}")
    return bases.pop()


def residual_summary(rows: list[dict[str, Any]], bases: dict[tuple[str, str], str]) -> list[dict[str, Any]]:
    """Per task and residual agent whose base was scored too: the IQM ratio and its interval, the
    divergence share and both median tv_rates, on the test split.

    :param rows: the comparison's episodes.
    :param bases: ``(env id, agent) -> base`` for the residual agents to report.
    """
    summary = []
    for (env_id, agent), base in bases.items():
        test = [row for row in rows if row["env"] == env_id and row["split"] == "test"]
        group, reference = [row for row in test if row["policy"] == agent], [row for row in test if row["policy"] == base]
        if not group or not reference:
            continue
        ratio, low, high = ratio_interval(scores(group, "rmse_ss"), scores(reference, "rmse_ss"))
        summary.append(
            {
                "env": env_id,
                "policy": agent,
                "base": base,
                "seeds": len({row["seed"] for row in group}),
                "episodes": len(group),
                "failed": sum(failed(row) for row in group),
                "ratio": ratio,
                "ratio_lo": low,
                "ratio_hi": high,
                "tv_rate_median": float(np.median(np.concatenate(scores(group, "tv_rate")))),
                "base_tv_rate_median": float(np.median(np.concatenate(scores(reference, "tv_rate")))),
            }
        )
    return summary


def residual_bases(rows: list[dict[str, Any]]) -> dict[tuple[str, str], str]:
    """``(env id, agent) -> base`` for every shipped residual agent among the comparison's episodes.

    :param rows: the comparison's episodes.
    """
    present = sorted({(row["env"], row["policy"]) for row in rows if row["policy"] in RESIDUAL_AGENTS})
    return {(env_id, agent): base_of(agent, env_id) for env_id, agent in present}


def residual_summary_table(summary: list[dict[str, Any]], scenarios: int) -> str:
    """The summary as markdown.

    :param summary: from :func:`residual_summary`.
    :param scenarios: test scenarios per seed.
    """
    lines = [
        f"Residual agents against their base on the test split ({scenarios} held-out scenarios per seed): the ratio of the agent's "
        "rmse_ss IQM (over seeds x scenarios) to its base's, [95 % stratified-bootstrap interval over both groups' seeds; below "
        "0.5: the error at least halved]; failed episodes of the agent (diverged or lost tracking); median tv_rate of the agent and of its base.",
        "",
        "| env | agent | base | seeds | episodes | failed | rmse_ss IQM / base's | tv_rate median (1/s) | base's tv_rate median (1/s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def number(value: float) -> str:
        return format_cell(value, ".3f")

    for entry in summary:
        lines.append(
            f"| {entry['env'].split('/')[-1]} | {entry['policy']} | {entry['base']} | {entry['seeds']} | {entry['episodes']} | "
            f"{entry['failed']}/{entry['episodes']} | {number(entry['ratio'])} [{number(entry['ratio_lo'])}, {number(entry['ratio_hi'])}] | "
            f"{entry['tv_rate_median']:.0f} | {entry['base_tv_rate_median']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def episode_rows(path: Path) -> list[dict[str, Any]]:
    """The episodes of a comparison's ``episodes.csv``, with numbers as numbers.

    :param path: the file.
    """
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    numeric = tuple(key for key in ("rmse_ss", "tv_rate", "diverged", "lost", "failed", "seed") if rows and key in rows[0])
    return [{**row, **{key: float(row[key]) if row[key] != "" else math.nan for key in numeric}} for row in rows]


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.evaluation.residual_table", description=__doc__.split("\n\n")[0])
    parser.add_argument("--results", required=True, help="a folder written by backlash compare (its episodes.csv)")
    args = parser.parse_args(argv)
    folder = Path(args.results)
    rows = episode_rows(folder / "episodes.csv")
    scenarios = len({row["scenario"] for row in rows if row["split"] == "test"})
    summary = residual_summary(rows, residual_bases(rows))
    if not summary:
        raise SystemExit(f"{folder / 'episodes.csv'} holds no residual agent beside its base")
    table = residual_summary_table(summary, scenarios)
    (folder / "residual.md").write_text(table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
