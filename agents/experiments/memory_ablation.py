"""The memory ablation: does an agent that sees the past (an observation history, a recurrent state)
or the hidden actuator output track better on the test suite than one that sees only the present?

The actuator's ``u`` is hidden (``observe_u=False``): where it sits in its gap is a function of the
history of ``v``, so a memoryless policy sees a partially observed problem. One algorithm, PPO,
with 0.1.0's PPO hyperparameters and budget in every variant (the recurrent one with the
rollouts its LSTM can afford, ``agents/hyperparams/ppo_lstm.yml``), trained on the ``Randomized``
id of a task with seeds 0-4; each variant is scored as ``backlash compare`` scores (rmse_ss IQM over seeds x test
scenarios, stratified-bootstrap interval) and as the ratio of its IQM to the memoryless PPO's, with
a stratified-bootstrap interval of the ratio.

Variants (:data:`VARIANTS`): ``ppo`` (the memoryless agent trained with the variants' settings,
8 envs of 1024-step rollouts: 0.1.0's shipped PPO, kept in ``agents/pretrained/memory/ppo-<task>``
since the shipped PPO moved to 32 envs of 256 steps), ``ppo_history8`` (the env's
``history=8``: ``e`` and ``v_prev`` of the last 8 observations), ``ppo_lstm`` (sb3-contrib's
RecurrentPPO, the shipped ``ppo_lstm`` agents) and ``ppo_observe_u`` (``observe_u=True``: the
full-state upper bound). The two env-option variants live in
``agents/pretrained/memory/<variant>-<task>/seed<k>/``, trained by
``backlash train --algo ppo --env backlash_envs/<Task>Randomized-v0 --hyperparams
agents/hyperparams/memory/<variant>.yml --seeds 0 1 2 3 4 --out agents/pretrained/memory/<variant>-<task>``.
Every variant trained on v0 (its reward, the exact plant), and the ablation is scored there (:data:`TASKS`).

Run: ``python -m agents.experiments.memory_ablation --out DIR`` (writes ``memory_ablation.md``, ``.csv``).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

from agents.common.config import HYPERPARAMS_DIR as CONFIG_DIR
from agents.common.model_files import trained_seeds
from agents.common.pretrained import PRETRAINED_DIR, pretrained_folder, shipped_seeds
from agents.evaluation.jobs import DEFAULT_SCENARIOS, EvaluationJob, evaluate_job
from agents.evaluation.summary import scores, summarize
from agents.evaluation.tables import format_cell
from agents.executors import run_jobs
from backlash_envs.registration import ENV_IDS, base_env_id, versioned
from backlash_envs.statistics import ratio_interval
from baselines.experiments.output_dir import prepare_output_dir

#: Where the env-option variants live.
MEMORY_DIR = PRETRAINED_DIR / "memory"
#: Their hyperparameter files.
HYPERPARAMS_DIR = CONFIG_DIR / "memory"

#: variant -> (where its agents are: a shipped algo or a folder under :data:`MEMORY_DIR`, what it sees).
VARIANTS: dict[str, tuple[str, str]] = {
    "ppo": ("memory", "the present observation only"),
    "ppo_history8": ("memory", "e and v_prev of the last 8 observations (history=8)"),
    "ppo_lstm": ("shipped", "an LSTM's state (RecurrentPPO)"),
    "ppo_observe_u": ("memory", "the actuator's output u (observe_u=True): the full-state upper bound"),
}
#: The memoryless reference of every ratio.
REFERENCE = "ppo"


#: The tasks the ablation's agents trained on: v0's ids.
TASKS = tuple(versioned(env_id, "v0") for env_id in ENV_IDS)


def variant_folders(variant: str, env_id: str) -> dict[int, Path]:
    """The model folders of ``variant`` on ``env_id``'s task, by training seed.

    :param variant: one of :data:`VARIANTS`.
    :param env_id: a base or randomised env id.
    :raises ValueError: on an unknown variant.
    """
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; valid: {', '.join(VARIANTS)}")
    if VARIANTS[variant][0] == "shipped":
        return {seed: pretrained_folder(variant, env_id, seed) for seed in shipped_seeds(variant, env_id)}
    parent = MEMORY_DIR / f"{variant}-{base_env_id(env_id).split('/')[-1]}"
    return {seed: parent / f"seed{seed}" for seed in trained_seeds(parent)}


def trained_variants(env_id: str) -> list[str]:
    """The variants with at least one trained seed on ``env_id``'s task.

    :param env_id: a base or randomised env id.
    """
    return [variant for variant in VARIANTS if variant_folders(variant, env_id)]


def ablation_tasks() -> list[str]:
    """The tasks with the memoryless reference and at least one other variant trained."""
    tasks = []
    for env_id in TASKS:
        trained = trained_variants(env_id)
        if REFERENCE in trained and len(trained) > 1:
            tasks.append(env_id)
    return tasks


def evaluate_variants(
    env_ids: list[str], scenarios: int, progress: bool = True, ray: bool = False, address: str | None = None
) -> list[dict[str, Any]]:
    """Every trained variant's episodes (the paper's scenario and the test suite), labelled by variant
    and training seed; a variant not trained on a task is left out of it.

    :param env_ids: the tasks.
    :param scenarios: test scenarios per seed.
    :param progress: show a progress bar.
    :param ray: run the jobs on a new local Ray instance.
    :param address: run the jobs on the Ray cluster at this address.
    :raises ValueError: if the memoryless reference has no trained agent on a task.
    """
    labelled = []
    for env_id in env_ids:
        if not variant_folders(REFERENCE, env_id):
            raise ValueError(f"no {REFERENCE} agent for {env_id}: the ablation's reference; train it as agents/experiments/memory_ablation.py says")
        for variant in VARIANTS:
            folders = variant_folders(variant, env_id)
            labelled += [(variant, seed, EvaluationJob(env_id, str(folder), None, scenarios)) for seed, folder in folders.items()]
    results = run_jobs(evaluate_job, [job for _, _, job in labelled], ray=ray, address=address, progress=progress, description="memory ablation")
    return [{**row, "policy": variant, "seed": seed} for (variant, seed, _), result in zip(labelled, results) for row in result["rows"]]


def ablation_summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per task and variant: the comparison's summary columns, what the agent sees, and the ratio of
    its rmse_ss IQM to the memoryless PPO's with its interval.

    :param rows: from :func:`evaluate_variants`.
    """
    summary = []
    for entry in summarize(rows):
        test = [row for row in rows if row["env"] == entry["env"] and row["split"] == "test"]
        group = [row for row in test if row["policy"] == entry["policy"]]
        reference = [row for row in test if row["policy"] == REFERENCE]
        # The reference against itself is 1 by definition (also where it failed on most episodes: inf / inf).
        same = entry["policy"] == REFERENCE
        ratio, low, high = (1.0, 1.0, 1.0) if same else ratio_interval(scores(group, "rmse_ss"), scores(reference, "rmse_ss"))
        summary.append({**entry, "sees": VARIANTS[entry["policy"]][1], "ratio": ratio, "ratio_lo": low, "ratio_hi": high})
    return summary


def memory_ablation_table(summary: list[dict[str, Any]], scenarios: int) -> str:
    """The ablation as markdown.

    :param summary: from :func:`ablation_summary`.
    :param scenarios: test scenarios per seed.
    """

    number = format_cell
    lines = [
        "Memory ablation: PPO with the shipped PPO's hyperparameters and budget (ppo_lstm: 256-step rollouts of 16 envs), "
        f"trained on the Randomized id, scored on {scenarios} held-out test scenarios per seed. rmse_ss IQM over seeds x scenarios [95 % stratified-bootstrap interval]; ratio: the variant's IQM "
        f"over the memoryless `{REFERENCE}`'s, [95 % stratified-bootstrap interval] (below 1: memory helps).",
        "",
        "| env | variant | sees | seeds | episodes | diverged | rmse_ss IQM | ratio to ppo | tv_rate median (1/s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for entry in summary:
        ratio = (
            "1 (the reference)"
            if entry["policy"] == REFERENCE
            else f"{number(entry['ratio'], '.2f')} [{number(entry['ratio_lo'], '.2f')}, {number(entry['ratio_hi'], '.2f')}]"
        )
        lines.append(
            f"| {entry['env'].split('/')[-1]} | {entry['policy']} | {entry['sees']} | {entry['seeds']} | {entry['episodes']} | "
            f"{entry['diverged_rate']:.2f} [{entry['diverged_lo']:.2f}, {entry['diverged_hi']:.2f}] | "
            f"{number(entry['rmse_ss_iqm'])} [{number(entry['rmse_ss_lo'])}, {number(entry['rmse_ss_hi'])}] | "
            f"{ratio} | {number(entry['tv_rate_median'], '.0f')} |"
        )
    for env_id in dict.fromkeys(entry["env"] for entry in summary):
        missing = [variant for variant in VARIANTS if variant not in {entry["policy"] for entry in summary if entry["env"] == env_id}]
        if missing:
            lines.append(f"\nNot trained on {env_id.split('/')[-1]} yet: {', '.join(missing)}.")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.experiments.memory_ablation", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="folder for memory_ablation.md and .csv (new or empty)")
    parser.add_argument("--envs", nargs="+", default=None, help="tasks (default: every task with the memoryless ppo and another variant trained)")
    parser.add_argument("--scenarios", type=int, default=DEFAULT_SCENARIOS, help=f"test scenarios per seed (default {DEFAULT_SCENARIOS})")
    parser.add_argument("--force", action="store_true", help="write into a non-empty --out")
    args = parser.parse_args(argv)
    env_ids = args.envs or ablation_tasks()
    if not env_ids:
        parser.error("no task has the memoryless ppo and another variant trained; see the module docstring of agents.experiments.memory_ablation")
    out = prepare_output_dir(args.out, args.force)
    summary = ablation_summary(evaluate_variants(env_ids, args.scenarios))
    with open(out / "memory_ablation.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    table = memory_ablation_table(summary, args.scenarios)
    (out / "memory_ablation.md").write_text(table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
