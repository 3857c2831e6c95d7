"""``backlash compare``: every policy on both tasks over the benchmark's suites, with statistics that
carry a claim.

Suites (:mod:`backlash_envs.suites`): the paper's scenario and the first ``scenarios`` of the
held-out ``test`` list (default 100). Each job is one env x policy x training seed, run on the
native batched env (every scenario at once; the policy predicts on the whole batch). Baselines have
one seed (they are deterministic); a shipped agent has one per training seed. Statistics
(:mod:`backlash_envs.statistics`) pool seeds x test scenarios; a diverged episode counts as +inf.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.config import AGENT_NAMES
from agents.executors import run_jobs
from agents.loading import load_agent
from agents.pretrained import load_pretrained, shipped_seeds
from agents.validation import observation_kwargs
from backlash_envs.registration import check_env_id
from backlash_envs.rollout import run_batch
from backlash_envs.statistics import bootstrap_interval, iqm, performance_profile, wilson_interval
from backlash_envs.suites import make_suite
from baselines import POLICY_NAMES, PRIVILEGED, make_policy
from baselines.output_dir import prepare_output_dir

POLICIES = POLICY_NAMES + AGENT_NAMES
DEFAULT_SCENARIOS = 100
#: The columns of ``results.csv``, in order.
RESULT_COLUMNS = (
    "env",
    "policy",
    "privileged",
    "seeds",
    "episodes",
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
    "paper_rmse_ss",
    "paper_max_abs_ss",
    "paper_tv_rate",
    "paper_diverged",
)


@dataclass(frozen=True)
class EvaluationJob:
    """One env x policy x seed over the paper's scenario and the test scenarios.

    :param env_id: the task's base id.
    :param policy: a baseline, an algo of the shipped agents, or a model folder.
    :param seed: the agent's training seed (``None`` for baselines and model folders).
    :param scenarios: test scenarios.
    """

    env_id: str
    policy: str
    seed: int | None
    scenarios: int


def build_policy(name: str, envs: Any, env_id: str, seed: int | None) -> Any:
    """A baseline by name (built for ``envs``), a shipped agent, or a model folder.

    :param name: the policy.
    :param envs: the batched env it will act on.
    :param env_id: the task.
    :param seed: the agent's training seed.
    """
    if name in POLICY_NAMES:
        return make_policy(name, envs)
    if name in AGENT_NAMES:
        return load_pretrained(name, env_id, 0 if seed is None else seed)
    return load_agent(name)


def check_policy(name: str) -> str:
    """Return ``name`` if it is a baseline, an algo with shipped agents, or a model folder.

    :param name: the policy.
    :raises ValueError: listing the valid names otherwise.
    """
    if name not in POLICIES and not Path(name).is_dir():
        raise ValueError(f"unknown policy {name!r}; valid: {', '.join(POLICIES)}, or a model folder written by backlash train")
    return name


def default_policies(env_ids: list[str]) -> list[str]:
    """Every baseline and every algo with shipped agents for any of ``env_ids`` (each is then
    evaluated on the tasks it is shipped for: see ``shipped_only`` of :func:`make_jobs`).

    :param env_ids: the tasks.
    """
    return list(POLICY_NAMES) + [name for name in AGENT_NAMES if any(shipped_seeds(name, env_id) for env_id in env_ids)]


def make_jobs(env_ids: list[str], policies: list[str], scenarios: int, shipped_only: bool = False) -> list[EvaluationJob]:
    """One job per env, policy and shipped seed.

    :param env_ids: the tasks.
    :param policies: the policies.
    :param scenarios: test scenarios per job, >= 0.
    :param shipped_only: leave out an algo on a task it has no shipped agent for (the default
        policies), instead of raising (policies asked for by name).
    :raises ValueError: on an unknown env or policy, an algo with no shipped agent, or ``scenarios < 0``.
    """
    if isinstance(scenarios, bool) or not isinstance(scenarios, int) or scenarios < 0:
        raise ValueError(f"scenarios must be an integer >= 0, got {scenarios!r}")
    jobs = []
    for env_id in env_ids:
        check_env_id(env_id)
        for name in policies:
            check_policy(name)
            if name in AGENT_NAMES:
                seeds = shipped_seeds(name, env_id)
                if not seeds and shipped_only:
                    continue
                if not seeds:
                    raise ValueError(f"no shipped {name} agent for {env_id}; train one with backlash train or leave {name} out")
                jobs += [EvaluationJob(env_id, name, seed, scenarios) for seed in seeds]
            else:
                jobs.append(EvaluationJob(env_id, name, None, scenarios))
    return jobs


def plan_jobs(env_ids: list[str], policies: list[str] | None, scenarios: int) -> list[EvaluationJob]:
    """The jobs of a comparison: of ``policies`` as named, or of :func:`default_policies` (``None``),
    each on the tasks it is shipped for.

    :param env_ids: the tasks.
    :param policies: the policies, or ``None``.
    :param scenarios: test scenarios per job, >= 0.
    """
    return make_jobs(env_ids, default_policies(env_ids) if policies is None else policies, scenarios, shipped_only=policies is None)


def evaluate_job(job: EvaluationJob) -> dict[str, Any]:
    """Run one job: the paper's scenario, then the test scenarios, each as one batch.

    :param job: the job.
    :return: ``rows`` (one per episode) and ``paper`` (the paper scenario's trajectory).
    """
    rows, paper = [], None
    suites = [make_suite("paper")] + ([make_suite("test", job.scenarios)] if job.scenarios else [])
    # An agent trained with an observation history (or u) is evaluated on envs that give it one.
    agent = None if job.policy in POLICY_NAMES else build_policy(job.policy, None, job.env_id, job.seed)
    shape = observation_kwargs(agent.metadata.get("env_kwargs")) if agent is not None else {}
    for suite in suites:
        envs = gym.make_vec(job.env_id, num_envs=len(suite), vectorization_mode="vector_entry_point", **suite.env_kwargs, **shape)
        policy = agent if agent is not None else build_policy(job.policy, envs, job.env_id, job.seed)
        trajectory, metrics = run_batch(envs, policy, list(suite.seeds))
        if suite.name == "paper":
            length = int(trajectory["length"][0])
            paper = {key: trajectory[key][:length, 0] for key in ("e", "v", "yr")} | {"t": trajectory["t"][:length]}
        for label, reset_seed, figures, reason in zip(suite.labels(), suite.seeds, metrics, trajectory["reason"]):
            rows.append(
                {
                    "env": job.env_id,
                    "policy": job.policy,
                    "seed": -1 if job.seed is None else job.seed,
                    "split": suite.name,
                    "scenario": label,
                    "reset_seed": reset_seed,
                    **figures,
                    "reason": str(reason),
                }
            )
    return {"rows": rows, "paper": paper}


def evaluate_suite(
    env_ids: list[str],
    policies: list[str] | None,
    scenarios: int = DEFAULT_SCENARIOS,
    progress: bool = True,
    ray: bool = False,
    address: str | None = None,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str, int], Any]]:
    """Every job's episodes, and the paper-scenario trajectories by ``(env, policy, seed)``.

    :param env_ids: the tasks.
    :param policies: the policies (``None``: :func:`default_policies`, each on the tasks it is shipped for).
    :param scenarios: test scenarios per job.
    :param progress: show a progress bar.
    :param ray: run the jobs on a new local Ray instance.
    :param address: run the jobs on the Ray cluster at this address.
    """
    jobs = plan_jobs(env_ids, policies, scenarios)
    results = run_jobs(evaluate_job, jobs, ray=ray, address=address, progress=progress, description="compare")
    rows = [row for result in results for row in result["rows"]]
    paper = {(job.env_id, job.policy, -1 if job.seed is None else job.seed): result["paper"] for job, result in zip(jobs, results)}
    return rows, paper


def scores(rows: list[dict[str, Any]], metric: str) -> list[np.ndarray]:
    """Per seed, the test scenarios' ``metric`` with diverged episodes as +inf.

    :param rows: the episodes of one env and policy.
    :param metric: a metric name.
    """
    seeds = sorted({row["seed"] for row in rows})
    return [np.array([np.inf if row["diverged"] else row[metric] for row in rows if row["seed"] == seed], dtype=np.float64) for seed in seeds]


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per env and policy with the columns of :data:`RESULT_COLUMNS`.

    :param rows: from :func:`evaluate_suite`.
    """
    summary = []
    for key in dict.fromkeys((row["env"], row["policy"]) for row in rows):
        group = [row for row in rows if (row["env"], row["policy"]) == key]
        test = [row for row in group if row["split"] == "test"]
        paper = [row for row in group if row["split"] == "paper"]
        entry: dict[str, Any] = {
            "env": key[0],
            "policy": key[1],
            "privileged": key[1] in PRIVILEGED,
            "seeds": len({row["seed"] for row in group}),
            "episodes": len(test),
        }
        if test:
            diverged = sum(int(row["diverged"]) for row in test)
            entry["diverged_rate"] = diverged / len(test)
            entry["diverged_lo"], entry["diverged_hi"] = wilson_interval(diverged, len(test))
            for metric in ("rmse_ss", "max_abs_ss"):
                per_seed = scores(test, metric)
                entry[f"{metric}_iqm"] = float(iqm(np.concatenate(per_seed)))
                entry[f"{metric}_lo"], entry[f"{metric}_hi"] = bootstrap_interval(per_seed)
            entry["rmse_ss_mean"] = float(np.mean(np.concatenate(scores(test, "rmse_ss"))))
            entry["tv_rate_median"] = float(np.median(np.concatenate(scores(test, "tv_rate"))))
            entry["peak_v"] = max(row["peak_v"] for row in test)
        else:
            entry |= {column: math.nan for column in RESULT_COLUMNS if column not in entry and not column.startswith("paper_")}
        for metric in ("rmse_ss", "max_abs_ss", "tv_rate"):
            entry[f"paper_{metric}"] = float(np.mean(np.concatenate(scores(paper, metric))))
        entry["paper_diverged"] = float(np.mean([row["diverged"] for row in paper]))
        summary.append({column: entry[column] for column in RESULT_COLUMNS})
    return summary


def format_cell(value: float | None, digits: str = ".4f") -> str:
    """A table's number: ``n/a`` for a missing or undefined value, ``inf`` for a diverged one.

    :param value: the number.
    :param digits: its format (``".4f"``, ``".0f"``, ...).
    """
    if value is None or math.isnan(value):
        return "n/a"
    return "inf" if math.isinf(value) else format(value, digits)


def markdown_table(summary: list[dict[str, Any]], scenarios: int) -> str:
    """The summary as markdown.

    :param summary: from :func:`summarize`.
    :param scenarios: test scenarios per seed.
    """
    lines = [
        f"Test split: {scenarios} held-out randomised scenarios per seed (`backlash_envs.suites`, never used for training or "
        "tuning), default env settings (dt = 0.01 s, 20 s); steady state t >= 10 s. IQM: interquartile mean over seeds x "
        "scenarios, [95 % stratified-bootstrap interval]; a diverged episode counts as +inf (a row whose IQM is inf diverged on more "
        "than a quarter of its episodes). Diverged: share with its 95 % Wilson interval. Paper: the paper's scenario, mean over "
        "seeds. *privileged*: reads the hidden state (a reference, not a controller).",
        "",
        "| env | policy | seeds | episodes | diverged | rmse_ss IQM | max_abs_ss IQM | rmse_ss mean | tv_rate median (1/s) | peak v | rmse_ss (paper) | max_abs_ss (paper) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def number(value: float | None) -> str:
        return format_cell(value, ".2e" if value is not None and 0.0 < abs(value) < 1e-3 else ".4f")

    def rate(value: float) -> str:
        return format_cell(value, ".0f")

    for entry in summary:
        name = f"{entry['policy']} (*privileged*)" if entry["privileged"] else entry["policy"]
        diverged = (
            "n/a" if math.isnan(entry["diverged_rate"]) else f"{entry['diverged_rate']:.2f} [{entry['diverged_lo']:.2f}, {entry['diverged_hi']:.2f}]"
        )
        lines.append(
            f"| {entry['env'].split('/')[-1]} | {name} | {entry['seeds']} | {entry['episodes']} | {diverged} | "
            f"{number(entry['rmse_ss_iqm'])} [{number(entry['rmse_ss_lo'])}, {number(entry['rmse_ss_hi'])}] | "
            f"{number(entry['max_abs_ss_iqm'])} [{number(entry['max_abs_ss_lo'])}, {number(entry['max_abs_ss_hi'])}] | "
            f"{number(entry['rmse_ss_mean'])} | {rate(entry['tv_rate_median'])} | {rate(entry['peak_v'])} | "
            f"{number(entry['paper_rmse_ss'])} | {number(entry['paper_max_abs_ss'])} |"
        )
    return "\n".join(lines) + "\n"


def compare(
    env_ids: list[str],
    policies: list[str] | None,
    scenarios: int,
    out: Path,
    force: bool = False,
    progress: bool = True,
    ray: bool = False,
    address: str | None = None,
) -> str:
    """Run the comparison and write ``results.csv``, ``episodes.csv``, ``results.md``, the plots, and
    ``residual.md`` (each residual agent against its base, :mod:`agents.residual_table`) when it
    scored both.

    :param env_ids: the tasks.
    :param policies: the policies (``None``: :func:`default_policies`).
    :param scenarios: test scenarios per seed.
    :param out: the output folder (new or empty unless ``force``).
    :param force: write into a non-empty folder.
    :param progress: show a progress bar.
    :param ray: run the jobs on a new local Ray instance.
    :param address: run the jobs on the Ray cluster at this address.
    :return: the markdown table.
    """
    from agents import residual_table
    from agents.comparison_plots import plot_distributions, plot_paper_scenario, plot_profiles

    # Every argument is checked before the folder is made: a failed command leaves nothing behind.
    plan_jobs(env_ids, policies, scenarios)
    out = prepare_output_dir(out, force)
    rows, paper = evaluate_suite(env_ids, policies, scenarios, progress, ray, address)
    summary = summarize(rows)
    _write_csv(out / "results.csv", summary)
    _write_csv(out / "episodes.csv", rows)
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


def profiles(rows: list[dict[str, Any]], env_id: str, thresholds: Any) -> dict[str, dict[str, np.ndarray]]:
    """Per policy, the performance profile of rmse_ss on the test split of ``env_id``.

    :param rows: from :func:`evaluate_suite`.
    :param env_id: the task.
    :param thresholds: the thresholds ``tau``.
    """
    test = [row for row in rows if row["env"] == env_id and row["split"] == "test"]
    return {
        name: performance_profile(scores([row for row in test if row["policy"] == name], "rmse_ss"), thresholds)
        for name in dict.fromkeys(row["policy"] for row in test)
    }


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
