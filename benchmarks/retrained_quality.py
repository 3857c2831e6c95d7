"""A retrained grid against the shipped agents, task by task: each seed's selected validation IQM,
the seeds' median against the shipped seeds' median, and the test split's rmse_ss IQM over every
seed and scenario with its bootstrap interval (the comparison's statistics,
:func:`agents.evaluation.summary.summarize`), and whether the retrained row may replace the shipped
one: its test IQM no worse than the shipped interval's upper end.

Usage: ``python benchmarks/retrained_quality.py --grids DIR [--algos ppo sac] [--tasks Example1 RobotArm MotorArm]``,
where ``DIR/<algo>-<Task>`` is the folder of ``backlash train --seeds ... --out DIR/<algo>-<Task>``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from agents.common.model_files import trained_seeds
from agents.evaluation.jobs import evaluate_suite
from agents.evaluation.summary import summarize

SHIPPED = Path(__file__).resolve().parents[1] / "agents" / "pretrained"


def selected(folders: list[Path]) -> list[float]:
    """Each model folder's selected validation IQM.

    :param folders: model folders.
    """
    return [json.loads((folder / "metadata.json").read_text())["selected"]["rmse_ss_iqm"] or np.inf for folder in folders]


def test_row(env_id: str, policies: list[str], scenarios: int) -> dict:
    """The test split's summary of the policies' episodes pooled as one row (their seeds apart).

    :param env_id: the task's base id.
    :param policies: a shipped agent's name, or model folders (one per seed).
    :param scenarios: test scenarios per seed.
    """
    rows, _ = evaluate_suite([env_id], policies, scenarios, progress=False, description="retrained_quality")
    for row in rows:
        if row["policy"] in policies and len(policies) > 1:
            row["seed"], row["policy"] = policies.index(row["policy"]), "retrained"
    (summary,) = [entry for entry in summarize(rows) if entry["split"] == "test"]
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grids", required=True, help="the folder holding <algo>-<Task> grids")
    parser.add_argument("--algos", nargs="+", default=["ppo", "sac"])
    parser.add_argument("--tasks", nargs="+", default=["Example1", "RobotArm", "MotorArm"])
    parser.add_argument("--scenarios", type=int, default=100, help="test scenarios per seed (default: the benchmark's 100)")
    args = parser.parse_args()
    for algo in args.algos:
        for task in args.tasks:
            grid, env_id = Path(args.grids) / f"{algo}-{task}", f"backlash_envs/{task}-v0"
            seeds = trained_seeds(grid)
            if not seeds:
                print(f"{algo} {task}: no trained seed in {grid}")
                continue
            folders = [grid / f"seed{seed}" for seed in seeds]
            shipped_folder = SHIPPED / f"{algo}-{task}-v0"
            shipped = [shipped_folder / f"seed{seed}" for seed in trained_seeds(shipped_folder)]
            walls = [json.loads((folder / "metadata.json").read_text())["wall_time_s"] for folder in folders]
            new, old = selected(folders), selected(shipped)
            print(f"{algo} {task}, seeds {seeds}: wall time of the grid's program {max(walls):.0f} s ({max(walls) / len(seeds):.0f} s a seed)")
            print(
                f"  validation IQM per seed: {', '.join(f'{value:.4f}' for value in new)}; median {np.median(new):.4f} (shipped {np.median(old):.4f}: {np.median(new) / np.median(old):.2f}x)"
            )
            ours = test_row(env_id, [str(folder) for folder in folders], args.scenarios)
            theirs = test_row(env_id, [algo], args.scenarios) if shipped else None
            line = f"  test rmse_ss IQM {ours['rmse_ss_iqm']:.4f} [{ours['rmse_ss_lo']:.4f}, {ours['rmse_ss_hi']:.4f}], diverged {ours['diverged_rate']:.3f}"
            if theirs is not None:
                replace = ours["rmse_ss_iqm"] <= theirs["rmse_ss_hi"] and ours["diverged_rate"] <= theirs["diverged_hi"]
                line += (
                    f"; shipped {theirs['rmse_ss_iqm']:.4f} [{theirs['rmse_ss_lo']:.4f}, {theirs['rmse_ss_hi']:.4f}], diverged {theirs['diverged_rate']:.3f}"
                    f"; {'replaces it' if replace else 'does NOT replace it'}"
                )
            print(line, flush=True)


if __name__ == "__main__":
    main()
