"""``backlash score SPEC``: one policy of one's own on the benchmark, placed among the shipped rows.

The policy runs on the paper's scenario and the held-out test list of every task, exactly as
``backlash compare`` runs each of its policies (:mod:`agents.evaluation.jobs`), and with ``--splits``
on the out-of-distribution splits too. The shipped rows are
not rerun: they are read from :data:`SHIPPED_RESULTS`, the ``results.csv`` of the last full
``backlash compare``, which ``python -m agents.experiments.readme_results`` copies there with the
tables it pastes. Against each shipped row the card says ``better`` or ``worse`` where the two rmse_ss
IQM intervals (95 % stratified bootstrap) are disjoint, and ``not distinguishable`` where they overlap.
"""

from __future__ import annotations

import math
from collections import Counter
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from agents.evaluation.jobs import DEFAULT_SCENARIOS, check_splits, evaluate_suite, plan_jobs
from agents.evaluation.policies import PolicySpec, spec_name
from agents.evaluation.summary import read_summary, summarize, write_csv, write_settings
from agents.evaluation.tables import failed_cell, format_cell, interval, number, policy_label, reward_cell
from agents.executors import check_workers
from backlash_envs.registration import ENV_IDS
from baselines.experiments.output_dir import staged_output

#: The shipped policies' rows: the ``results.csv`` of the last full ``backlash compare``.
SHIPPED_RESULTS = Path(__file__).resolve().parent / "data" / "results.csv"


def verdict(yours: dict[str, Any], other: dict[str, Any]) -> str:
    """``better``, ``worse`` or ``not distinguishable``: ``yours`` against ``other`` on rmse_ss, by
    whether their IQM intervals are disjoint (a diverged-heavy row's interval reaches +inf).

    :param yours: a summary row.
    :param other: a summary row of the same task.
    """
    if any(math.isnan(row[key]) for row in (yours, other) for key in ("rmse_ss_lo", "rmse_ss_hi")):
        return "not distinguishable"
    if yours["rmse_ss_hi"] < other["rmse_ss_lo"]:
        return "better"
    if yours["rmse_ss_lo"] > other["rmse_ss_hi"]:
        return "worse"
    return "not distinguishable"


def card(summary: list[dict[str, Any]], shipped: list[dict[str, Any]], scenarios: int, env_kwargs: dict[str, Any] | None = None) -> str:
    """The score card: per task, the policy's row among the shipped rows, best rmse_ss IQM first.

    :param summary: the scored policy's rows (:func:`agents.evaluation.summary.summarize`).
    :param shipped: the shipped rows (:func:`agents.evaluation.summary.read_summary`).
    :param scenarios: test scenarios per seed behind the scored rows.
    :param env_kwargs: the user's env keywords, if any.
    """
    settings = (
        "env settings "
        + ", ".join(f"`{key}={value!r}`" for key, value in sorted(env_kwargs.items()))
        + " (yours; the shipped rows ran with the registered ones)"
        if env_kwargs
        else "default env settings"
    )
    lines = [
        f"Score card: the paper's scenario and {scenarios} held-out test scenarios per task (`backlash_envs.suites`), {settings}. IQM: interquartile mean of rmse_ss over seeds x scenarios [95 % stratified-bootstrap interval], a failed "
        "episode (diverged, or lost tracking) counting as +inf; reward: the mean reward per step, IQM [95 % interval] and mean. Shipped rows: the last full `backlash compare` (not rerun). Verdict: your rmse_ss interval "
        "against the row's: better or worse where they are disjoint, otherwise not distinguishable.",
    ]
    for yours in summary:
        others = [row for row in shipped if (row["env"], row["split"]) == (yours["env"], yours["split"])]
        episodes = {int(row["episodes"] / row["seeds"]) for row in others if row["seeds"]}
        lines += ["", f"### {yours['env'].split('/')[-1]}, split `{yours['split']}`", ""]
        if episodes and episodes != {scenarios}:
            lines += [f"The shipped rows stand on {', '.join(map(str, sorted(episodes)))} test scenarios per seed, yours on {scenarios}.", ""]
        lines += [
            "| policy | seeds | episodes | failed | rmse_ss IQM | tv_rate median (1/s) | reward per step | rmse_ss (paper) | yours against it |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        rows = sorted([yours, *others], key=lambda row: (row["rmse_ss_iqm"], row["rmse_ss_hi"]))
        for row in rows:
            mine = row is yours
            lines.append(
                f"| {'**' + row['policy'] + '** (yours)' if mine else policy_label(row)} | {row['seeds']:.0f} | {row['episodes']:.0f} | "
                f"{failed_cell(row)} | {interval(row, 'rmse_ss')} | {format_cell(row['tv_rate_median'], '.0f')} | {reward_cell(row)} | "
                f"{number(row['paper_rmse_ss'])} | {'' if mine else verdict(yours, row)} |"
            )
        if not others:
            lines += ["", f"No shipped rows for {yours['env']} on {yours['split']} in {SHIPPED_RESULTS.name}."]
    return "\n".join(lines) + "\n"


def failures(rows: list[dict[str, Any]]) -> str:
    """The episodes that ended early, counted by reason (empty if none did).

    :param rows: episodes.
    """
    reasons = Counter((row["env"].split("/")[-1], row["reason"]) for row in rows if row["reason"])
    if not reasons:
        return ""
    return "\nEpisodes that ended early:\n\n" + "\n".join(f"- {env}: {count} x {reason}" for (env, reason), count in reasons.items()) + "\n"


def score(
    policy: PolicySpec,
    env_ids: list[str] | None = None,
    scenarios: int = DEFAULT_SCENARIOS,
    out: Path | None = None,
    force: bool = False,
    shipped: Path = SHIPPED_RESULTS,
    progress: bool = True,
    splits: tuple[str, ...] = ("test",),
    workers: int = 1,
    env_kwargs: dict[str, Any] | None = None,
) -> str:
    """Score ``policy`` on every task and return its card.

    :param policy: a policy name or a factory (:mod:`agents.evaluation.policies`).
    :param env_ids: the tasks (default: every task).
    :param scenarios: test scenarios per seed.
    :param out: a folder for ``results.csv`` (the columns of ``backlash compare``'s), ``episodes.csv``
        and ``card.md`` (new or empty unless ``force``), or ``None``.
    :param force: write into a non-empty ``out``.
    :param shipped: the shipped rows' ``results.csv``.
    :param progress: show a progress bar.
    :param splits: the held-out splits (``test``, the out-of-distribution ones, or ``("all",)``).
    :param workers: the worker processes that run its jobs (1: in this process).
    :param env_kwargs: env keywords of the user's (``--env-kwargs``): the card names them, and that the
        shipped rows ran with the registered settings.
    :raises FileNotFoundError: if ``shipped`` does not exist.
    """
    env_ids = list(ENV_IDS) if env_ids is None else env_ids
    if not shipped.is_file():
        raise FileNotFoundError(f"no shipped results at {shipped}; write them with backlash compare --out DIR and pass DIR/results.csv")
    reference = [row for row in read_summary(shipped) if row["policy"] != spec_name(policy)]
    splits = check_splits(splits)
    check_workers(workers)
    plan_jobs(env_ids, [policy], scenarios, splits, env_kwargs=env_kwargs)  # every argument is checked before the folder is made
    with staged_output(out, force) if out is not None else nullcontext(None) as staging:
        rows, _ = evaluate_suite(
            env_ids, [policy], scenarios, progress=progress, splits=splits, workers=workers, env_kwargs=env_kwargs, description="score"
        )
        summary = summarize(rows)
        text = card(summary, reference, scenarios, env_kwargs) + failures(rows)
        if staging is not None:
            write_settings(staging, splits, scenarios, env_kwargs)
            write_csv(staging / "results.csv", summary)
            write_csv(staging / "episodes.csv", rows)
            (staging / "card.md").write_text(text)
    return text
