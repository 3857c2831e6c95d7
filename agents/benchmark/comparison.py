"""``backlash compare``: every policy on every task over the benchmark's suites, written as one
result folder: ``results.csv`` (:data:`agents.benchmark.summary.RESULT_COLUMNS`), ``episodes.csv``,
``results.md``, the figures, and ``residual.md`` when a residual agent and its base were both scored.
"""

from __future__ import annotations

from pathlib import Path

from agents.benchmark import residual_table
from agents.benchmark.jobs import evaluate_suite, plan_jobs
from agents.benchmark.plots import plot_distributions, plot_paper_scenario, plot_profiles
from agents.benchmark.policies import PolicySpec
from agents.benchmark.summary import summarize, write_csv
from agents.benchmark.tables import markdown_table
from baselines.experiments.output_dir import prepare_output_dir


def compare(
    env_ids: list[str],
    policies: list[PolicySpec] | None,
    scenarios: int,
    out: Path,
    force: bool = False,
    progress: bool = True,
    ray: bool = False,
    address: str | None = None,
) -> str:
    """Run the comparison and write its folder.

    :param env_ids: the tasks.
    :param policies: the policies, by name or as factories (``None``: :func:`agents.benchmark.jobs.default_policies`).
    :param scenarios: test scenarios per seed.
    :param out: the output folder (new or empty unless ``force``).
    :param force: write into a non-empty folder.
    :param progress: show a progress bar.
    :param ray: run the jobs on a new local Ray instance.
    :param address: run the jobs on the Ray cluster at this address.
    :return: the markdown table.
    """
    # Every argument is checked before the folder is made: a failed command leaves nothing behind.
    plan_jobs(env_ids, policies, scenarios)
    out = prepare_output_dir(out, force)
    rows, paper = evaluate_suite(env_ids, policies, scenarios, progress, ray, address)
    summary = summarize(rows)
    write_csv(out / "results.csv", summary)
    write_csv(out / "episodes.csv", rows)
    table = markdown_table(summary, scenarios)
    (out / "results.md").write_text(table)
    residual = residual_table.residual_summary(rows, residual_table.residual_bases(rows))
    if residual:
        (out / "residual.md").write_text(residual_table.markdown_table(residual, scenarios))
    for env_id in env_ids:
        name = env_id.split("/")[-1]
        plot_paper_scenario(paper, env_id, out / f"paper_scenario_{name}.png")
        if scenarios:
            plot_profiles(rows, env_id, out / f"profiles_{name}.png")
            plot_distributions(rows, env_id, out / f"distributions_{name}.png")
    return table
