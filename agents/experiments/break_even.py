"""The break-even figure: how each policy's accuracy falls with the width of the plant's error, and
from which width a learned policy passes the MPC that is told the nominal model.

The test list's scenarios with every plant coefficient drawn within ``+-width`` of the nominal one
that the policies are told (the env's ``plant_uncertainty``: 0 is ``nominal_plant``, 0.1 is v1's
``test`` itself, 0.5 the keyword's widest), for :data:`BASELINES` and per task the best shipped
agent trained without a teacher and the best imitation policy, each chosen on the ``validation``
list (never on the scenarios it is then reported on). Each cell is the rmse_ss IQM over seeds x
scenarios with its 95 % stratified-bootstrap interval, a failed episode (diverged or lost
tracking) counting as +inf.

A learned policy *passes* ``nmpc`` from the smallest width at which its IQM is below ``nmpc``'s
there and at every wider one; "never" if no width is.

Run: ``python -m agents.experiments.break_even --out DIR`` (writes ``break_even.md``, ``.csv``,
``break_even_<task>.png`` and the README's sentence, ``break_even_summary.md``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from agents.common.names import IMITATION_AGENTS
from agents.common.pretrained import shipped_seeds
from agents.evaluation.jobs import DEFAULT_SCENARIOS, EvaluationJob, evaluate_job, evaluate_suite
from agents.evaluation.policies import PolicySpec
from agents.evaluation.summary import summarize, write_csv
from agents.evaluation.tables import UNTAUGHT_AGENTS, number
from agents.executors import run_jobs
from backlash_envs.registration import ENV_IDS
from baselines.experiments.output_dir import prepare_output_dir

#: The widths of the plant's error, each coefficient within +-width of the nominal one.
WIDTHS = (0.0, 0.05, 0.10, 0.25, 0.50)
#: The controllers on every task.
BASELINES = ("nmpc", "adaptive_nmpc", "scheme1_aw", "pid")
#: What the learned policies are measured against.
REFERENCE = "nmpc"
#: Validation scenarios per seed when the learned policies are chosen.
SELECTION_SCENARIOS = 30


def best_learned(env_id: str, scenarios: int = SELECTION_SCENARIOS, workers: int = 1, progress: bool = False) -> dict[str, str]:
    """Per kind (``best agent``: trained without a teacher; ``best imitation``), the shipped policy
    with the lowest rmse_ss IQM on ``env_id``'s validation list, as ``{policy: kind}``; a kind with
    no shipped agent is left out.

    :param env_id: the task.
    :param scenarios: validation scenarios per seed.
    :param workers: worker processes.
    :param progress: show a progress bar.
    """
    kinds = {"best agent": UNTAUGHT_AGENTS, "best imitation": tuple(IMITATION_AGENTS)}
    jobs = [
        EvaluationJob(env_id, name, seed, scenarios, ("validation",))
        for names in kinds.values()
        for name in names
        for seed in shipped_seeds(name, env_id)
    ]
    if not jobs:
        return {}
    results = run_jobs(evaluate_job, jobs, workers=workers, progress=progress, description="break-even: choosing on validation")
    rows = [row for result in results for row in result["rows"]]  # the paper's scenario too, as summarize takes them
    iqms = {entry["policy"]: entry["rmse_ss_iqm"] for entry in summarize(rows) if entry["split"] == "validation"}
    return {min(mine, key=lambda name: iqms[name]): kind for kind, names in kinds.items() if (mine := [name for name in names if name in iqms])}


def measure(
    env_ids: list[str],
    policies: dict[str, list[str]],
    scenarios: int,
    widths: tuple[float, ...] = WIDTHS,
    workers: int = 1,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """The summary rows (:func:`agents.evaluation.summary.summarize`'s) of every policy on every
    task's test list at every width, each with its ``width``.

    :param env_ids: the tasks.
    :param policies: per task, its policies.
    :param scenarios: test scenarios per width.
    :param widths: the plant's error widths, in [0, 0.5].
    :param workers: worker processes.
    :param progress: show a progress bar.
    """
    summary = []
    for width in widths:
        for env_id in env_ids:
            rows, _ = evaluate_suite(
                [env_id], list[PolicySpec](policies[env_id]), scenarios, progress, splits=("test",), workers=workers,
                env_kwargs={"plant_uncertainty": width}, description=f"break-even: +-{width:.0%}",
            )  # fmt: skip
            summary += [{**entry, "width": width} for entry in summarize(rows)]
    return summary


def passes_from(summary: list[dict[str, Any]], env_id: str, policy: str) -> float | None:
    """The smallest width from which ``policy``'s IQM is below :data:`REFERENCE`'s at that width and
    at every wider one (``None``: at no width).

    :param summary: :func:`measure`'s rows.
    :param env_id: the task.
    :param policy: the policy.
    """
    cells = {(entry["policy"], entry["width"]): entry["rmse_ss_iqm"] for entry in summary if entry["env"] == env_id}
    widths = sorted({width for name, width in cells if name == policy})
    ahead = [(policy, width) in cells and (REFERENCE, width) in cells and cells[(policy, width)] < cells[(REFERENCE, width)] for width in widths]
    for index, width in enumerate(widths):
        if all(ahead[index:]):
            return width
    return None


def break_even_table(summary: list[dict[str, Any]], learned: dict[str, dict[str, str]], scenarios: int) -> str:
    """The figure's numbers as markdown: one row per task and policy, one column per width, and for
    each learned policy the width from which it passes :data:`REFERENCE`.

    :param summary: :func:`measure`'s rows.
    :param learned: per task, the learned policies and their kinds (:func:`best_learned`).
    :param scenarios: test scenarios per width.
    """
    widths = sorted({entry["width"] for entry in summary})
    lines = [
        f"Break-even: rmse_ss IQM [95 % CI] on {scenarios} test scenarios per width, every plant coefficient within +-width of the "
        f"nominal one the policies are told (0: `nominal_plant`; 10 %: v1's `test`); a failed episode counts as +inf. The learned "
        f'policies are each task\'s best on the validation list; "passes {REFERENCE}": from the smallest width at which its IQM is '
        f"below {REFERENCE}'s there and at every wider one.",
        "",
        "| task | policy | " + " | ".join(f"+-{width:.0%}" for width in widths) + f" | passes {REFERENCE} |",
        "|---|---|" + "---|" * len(widths) + "---|",
    ]
    for env_id in dict.fromkeys(entry["env"] for entry in summary):
        kinds = learned.get(env_id, {})
        for policy in dict.fromkeys(entry["policy"] for entry in summary if entry["env"] == env_id):
            cells = {entry["width"]: entry for entry in summary if entry["env"] == env_id and entry["policy"] == policy}
            shown = [
                f"{number(cells[w]['rmse_ss_iqm'])} [{number(cells[w]['rmse_ss_lo'])}, {number(cells[w]['rmse_ss_hi'])}]"
                + (f", {cells[w]['failed_rate']:.2f} failed" if cells[w]["failed_rate"] else "")
                if w in cells
                else "n/a"
                for w in widths
            ]
            if policy in kinds:
                width = passes_from(summary, env_id, policy)
                verdict = "never" if width is None else f"+-{width:.0%}"
                label = f"{policy} ({kinds[policy]})"
            else:
                verdict, label = "", policy
            lines.append(f"| {env_id.split('/')[-1]} | {label} | " + " | ".join(shown) + f" | {verdict} |")
    return "\n".join(lines) + "\n"


def break_even_sentence(summary: list[dict[str, Any]], learned: dict[str, dict[str, str]]) -> str:
    """The README's reading of the figure: per task, the width from which each learned policy
    passes :data:`REFERENCE`, or "never" (:func:`passes_from`).

    :param summary: :func:`measure`'s rows.
    :param learned: per task, ``{policy: kind}`` (:func:`best_learned`).
    """
    verdicts = []
    for env_id, kinds in learned.items():
        shown = []
        for policy in kinds:
            width = passes_from(summary, env_id, policy)
            shown.append(f"`{policy}` {'never' if width is None else f'from +-{width:.0%}'}")
        if shown:
            verdicts.append(f"{env_id.split('/')[-1]}: {', '.join(shown)}")
    widths = sorted({entry["width"] for entry in summary})
    span = f"+-{widths[0]:.0%} to +-{widths[-1]:.0%}" if widths else "no width"
    return f"Where each task's best learned policies pass `{REFERENCE}` as the plant's error widens ({span}): " + "; ".join(verdicts) + ".\n"


def plot(summary: list[dict[str, Any]], env_id: str, path: Path) -> Path:
    """rmse_ss IQM against the width for every policy of ``env_id``, a failed IQM (inf) drawn as an
    ``x`` on the axis' top.

    :param summary: :func:`measure`'s rows.
    :param env_id: the task.
    :param path: where to write the PNG.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from agents.evaluation.plots import line_style

    mine = [entry for entry in summary if entry["env"] == env_id]
    finite = [entry["rmse_ss_iqm"] for entry in mine if math.isfinite(entry["rmse_ss_iqm"])]
    top = 2.0 * max(finite, default=1.0)
    figure, axis = plt.subplots(figsize=(6.4, 4.2))
    for index, policy in enumerate(dict.fromkeys(entry["policy"] for entry in mine)):
        cells = sorted((entry["width"], entry["rmse_ss_iqm"]) for entry in mine if entry["policy"] == policy)
        widths = [100 * width for width, _ in cells]
        values = [value if math.isfinite(value) else top for _, value in cells]
        style = line_style(policy, index)
        axis.plot(widths, values, marker="o", label=policy, **style)
        failed = [(w, top) for w, (_, value) in zip(widths, cells) if not math.isfinite(value)]
        if failed:
            axis.plot(*zip(*failed), "x", color=style["color"], markersize=10)
    axis.set_yscale("log")
    axis.set_xlabel("plant error width (+-%, every coefficient)")
    axis.set_ylabel("rmse_ss IQM (x: failed on a quarter or more)")
    axis.set_title(f"{env_id.split('/')[-1]}: accuracy against model error")
    axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.experiments.break_even", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="a new folder for break_even.md, .csv and the figures")
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS), help="the tasks (default: every one)")
    parser.add_argument("--scenarios", type=int, default=DEFAULT_SCENARIOS, help=f"test scenarios per width (default {DEFAULT_SCENARIOS})")
    parser.add_argument("--widths", type=float, nargs="+", default=list(WIDTHS), help="plant error widths in [0, 0.5] (default 0 0.05 0.1 0.25 0.5)")
    parser.add_argument("--learned", nargs="+", help="the learned policies in place of each task's best on validation")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    out = prepare_output_dir(args.out)
    learned = {env_id: dict.fromkeys(args.learned, "given") if args.learned else best_learned(env_id, workers=args.workers) for env_id in args.envs}
    policies = {env_id: [*BASELINES, *learned[env_id]] for env_id in args.envs}
    summary = measure(args.envs, policies, args.scenarios, tuple(args.widths), args.workers, not args.no_progress)
    table = break_even_table(summary, learned, args.scenarios)
    (out / "break_even.md").write_text(table)
    (out / "break_even_summary.md").write_text(break_even_sentence(summary, learned))
    # The summary's columns with the width first after the policy.
    write_csv(out / "break_even.csv", [{"env": e["env"], "policy": e["policy"], "width": e["width"], **e} for e in summary])
    for env_id in args.envs:
        plot(summary, env_id, out / f"break_even_{env_id.split('/')[-1]}.png")
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
