"""The benchmark's jobs: one env x policy x training seed over the paper's scenario and the held-out
splits asked for (the test list, the out-of-distribution splits; :mod:`backlash_envs.suites`), each run on the native batched env (every scenario at
once; the policy predicts on the whole batch), in-process, in worker processes or on Ray (:mod:`agents.executors`).

Baselines and factories have one seed (they are deterministic); a shipped agent has one per
training seed. A job's result is its episodes, one row each, and the paper scenario's trajectory.
The seeds of one agent on one task run side by side in one batched env (:func:`group_jobs`), each
seed's result as it is alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.benchmark.policies import PolicySpec, StackedPolicy, build_policy, check_policy, spec_kind, spec_name
from agents.benchmark.reuse import read_episodes, reusable_rows
from agents.benchmark.settings import DEFAULT_SCENARIOS as DEFAULT_SCENARIOS  # re-exported
from agents.executors import run_jobs
from agents.rl.agent_policy import one_torch_thread
from agents.rl.config import AGENT_NAMES, SUPERVISED_AGENTS
from agents.rl.pretrained import shipped_seeds
from agents.rl.validation import observation_kwargs
from backlash_envs.registration import check_env_id
from backlash_envs.rollout import run_batch
from backlash_envs.suites import EVALUATION_SPLITS, ScenarioSuite, make_suite
from backlash_envs.validation import check_choice
from baselines import POLICY_NAMES


@dataclass(frozen=True)
class EvaluationJob:
    """One env x policy x seed over the paper's scenario and the test scenarios.

    :param env_id: the task's base id.
    :param policy: a policy name or a factory (:mod:`agents.benchmark.policies`).
    :param seed: the agent's training seed (``None`` for everything but the shipped agents).
    :param scenarios: scenarios of each split.
    :param splits: the held-out splits besides the paper's scenario (``test`` and the
        out-of-distribution ones of :data:`backlash_envs.suites.EVALUATION_SPLITS`).
    :param reused: held-out episodes taken over from an earlier comparison (:mod:`agents.benchmark.reuse`):
        the job then runs the paper's scenario only.
    """

    env_id: str
    policy: PolicySpec
    seed: int | None
    scenarios: int
    splits: tuple[str, ...] = ("test",)
    reused: tuple[dict[str, Any], ...] = field(default=(), compare=False, repr=False)


def default_policies(env_ids: list[str]) -> list[str]:
    """Every baseline and every algo with shipped agents for any of ``env_ids`` (each is then
    evaluated on the tasks it is shipped for: see ``shipped_only`` of :func:`make_jobs`).

    :param env_ids: the tasks.
    """
    agents = AGENT_NAMES + tuple(SUPERVISED_AGENTS)
    return list(POLICY_NAMES) + [name for name in agents if any(shipped_seeds(name, env_id) for env_id in env_ids)]


def check_splits(splits: list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """``splits`` as a tuple, ``all`` standing for every one of :data:`~backlash_envs.suites.EVALUATION_SPLITS`.

    :param splits: split names.
    :raises ValueError: naming an unknown split and listing the valid ones.
    """
    names = EVALUATION_SPLITS if list(splits) == ["all"] else tuple(dict.fromkeys(splits))
    for name in names:
        check_choice("split", name, (*EVALUATION_SPLITS, "all"))
    if not names:
        raise ValueError(f"splits must name at least one of {', '.join(EVALUATION_SPLITS)} (or all)")
    return names


def make_jobs(
    env_ids: list[str], policies: list[PolicySpec], scenarios: int, shipped_only: bool = False, splits: tuple[str, ...] = ("test",)
) -> list[EvaluationJob]:
    """One job per env, policy and shipped seed.

    :param env_ids: the tasks.
    :param policies: the policies, by name or as factories.
    :param scenarios: scenarios of each split per job, >= 0.
    :param shipped_only: leave out an algo on a task it has no shipped agent for (the default
        policies), instead of raising (policies asked for by name).
    :param splits: the held-out splits (:func:`check_splits`).
    :raises ValueError: on an unknown env, policy or split, an algo with no shipped agent, or ``scenarios < 0``.
    """
    if isinstance(scenarios, bool) or not isinstance(scenarios, int) or scenarios < 0:
        raise ValueError(f"scenarios must be an integer >= 0, got {scenarios!r}")
    splits = check_splits(splits)
    jobs = []
    for env_id in env_ids:
        check_env_id(env_id)
        for spec in policies:
            check_policy(spec)
            if spec_kind(spec) == "shipped":
                name = str(spec)
                seeds = shipped_seeds(name, env_id)
                if not seeds and shipped_only:
                    continue
                if not seeds:
                    raise ValueError(f"no shipped {name} agent for {env_id}; train one with backlash train or leave {name} out")
                jobs += [EvaluationJob(env_id, name, seed, scenarios, splits) for seed in seeds]
            else:
                jobs.append(EvaluationJob(env_id, spec, None, scenarios, splits))
    return jobs


def plan_jobs(
    env_ids: list[str],
    policies: list[PolicySpec] | None,
    scenarios: int,
    splits: tuple[str, ...] = ("test",),
    reuse: str | Path | None = None,
) -> list[EvaluationJob]:
    """The jobs of a comparison: of ``policies`` as named, or of :func:`default_policies` (``None``),
    each on the tasks it is shipped for.

    :param env_ids: the tasks.
    :param policies: the policies, or ``None``.
    :param scenarios: scenarios of each split per job, >= 0.
    :param splits: the held-out splits.
    :param reuse: an earlier comparison's folder whose held-out episodes the jobs it covers take over.
    """
    chosen: list[PolicySpec] = list(default_policies(env_ids)) if policies is None else policies
    jobs = make_jobs(env_ids, chosen, scenarios, shipped_only=policies is None, splits=splits)
    if reuse is None:
        return jobs
    episodes = read_episodes(reuse)
    keys = [(job.env_id, spec_name(job.policy), -1 if job.seed is None else job.seed) for job in jobs]
    return [replace(job, reused=reusable_rows(episodes, key, job.splits, job.scenarios)) for job, key in zip(jobs, keys)]


def group_jobs(jobs: list[EvaluationJob]) -> list[tuple[EvaluationJob, ...]]:
    """The jobs as they run: the consecutive training seeds of one shipped agent on one task
    together (:func:`evaluate_jobs` steps them in one batched env), every other job alone.

    :param jobs: the jobs, in their order; the groups keep it.
    """
    groups: list[list[EvaluationJob]] = []
    for job in jobs:
        previous = groups[-1][0] if groups else None
        if previous is not None and spec_kind(job.policy) == "shipped" and _batch_key(previous) == _batch_key(job):
            groups[-1].append(job)
        else:
            groups.append([job])
    return [tuple(group) for group in groups]


def _batch_key(job: EvaluationJob) -> tuple[Any, ...]:
    return (job.env_id, job.policy, job.scenarios, job.splits, bool(job.reused))


def evaluate_job(job: EvaluationJob) -> dict[str, Any]:
    """Run one job: the paper's scenario, then the held-out scenarios, each as one batch, on one torch thread.

    :param job: the job.
    :return: ``rows`` (one per episode) and ``paper`` (the paper scenario's trajectory).
    """
    return evaluate_jobs((job,))[0]


def evaluate_jobs(jobs: tuple[EvaluationJob, ...]) -> list[dict[str, Any]]:
    """Run jobs of one policy on one task that differ only in the agent's training seed (a group of
    :func:`group_jobs`) side by side: each suite's scenarios of every seed in one batched env, each
    seed's agent on its own rows, so the env's step is paid once for all seeds. Each job's result
    equals :func:`evaluate_job`'s of it alone (tests/test_comparison.py).

    :param jobs: the jobs.
    :return: one result per job, as :func:`evaluate_job` returns it.
    """
    agents = [load_agent(job.policy, job.env_id, job.seed) for job in jobs]  # torch is imported only by a policy that uses it
    with one_torch_thread(if_imported=True):
        layouts = {repr(_layout(agent)) for agent in agents}
        if len(jobs) > 1 and len(layouts) > 1:  # seeds trained on different observations: one at a time
            return [_evaluate_jobs((job,), [agent])[0] for job, agent in zip(jobs, agents)]
        return _evaluate_jobs(jobs, agents)


def _evaluate_jobs(jobs: tuple[EvaluationJob, ...], agents: list[Any]) -> list[dict[str, Any]]:
    first = jobs[0]
    rows: list[list[dict[str, Any]]] = [[] for _ in jobs]
    paper: list[Any] = [None] * len(jobs)
    held_out = first.scenarios and not first.reused
    suites = [make_suite("paper")] + ([make_suite(split, first.scenarios) for split in first.splits] if held_out else [])
    for suite in suites:
        if len(jobs) == 1:
            trajectory, metrics = run_suite(first.env_id, first.policy, first.seed, suite, agents[0])
        else:
            trajectory, metrics = run_side_by_side(first.env_id, suite, agents)
        size = len(suite)
        for k, job in enumerate(jobs):
            if suite.name == "paper":
                length = int(trajectory["length"][k])
                paper[k] = {key: trajectory[key][:length, k] for key in ("e", "v", "yr")} | {"t": trajectory["t"][:length]}
            mine = slice(k * size, (k + 1) * size)
            for label, reset_seed, figures, reason in zip(suite.labels(), suite.seeds, metrics[mine], trajectory["reason"][mine]):
                rows[k].append(
                    {
                        "env": job.env_id,
                        "policy": spec_name(job.policy),
                        "seed": -1 if job.seed is None else job.seed,
                        "split": suite.name,
                        "scenario": label,
                        "reset_seed": reset_seed,
                        **figures,
                        "reason": str(reason),
                    }
                )
    return [{"rows": episodes + [dict(row) for row in job.reused], "paper": run} for episodes, job, run in zip(rows, jobs, paper)]


def load_agent(spec: PolicySpec, env_id: str, seed: int | None) -> Any:
    """The agent ``spec`` names, loaded once for every suite it is run on; ``None`` for a baseline or
    a factory, which are built for each suite's env (:func:`run_suite`).

    :param spec: a policy name or a factory.
    :param env_id: the task.
    :param seed: the agent's training seed.
    """
    return None if spec_kind(spec) in ("baseline", "factory") else build_policy(spec, None, env_id, seed)


def _layout(agent: Any) -> dict[str, Any]:
    # The observation keywords an agent was trained with (history, u); none for a baseline or factory.
    return observation_kwargs(agent.metadata.get("env_kwargs")) if agent is not None else {}


def run_suite(
    env_id: str, spec: PolicySpec, seed: int | None, suite: ScenarioSuite, agent: Any = None
) -> tuple[dict[str, Any], list[dict[str, float]]]:
    """Every scenario of ``suite`` at once on the native batched env: its trajectories and metrics
    (:func:`backlash_envs.rollout.run_batch`).

    An agent carries its observation layout (history, u) and is evaluated on envs that give it that
    layout; a baseline or factory is built for the suite's env.

    :param env_id: the task.
    :param spec: a policy name or a factory.
    :param seed: the agent's training seed.
    :param suite: the scenarios.
    :param agent: the agent :func:`load_agent` loaded (``None`` for a baseline or factory).
    """
    envs = _suite_envs(env_id, suite, agent, 1)
    policy = agent if agent is not None else build_policy(spec, envs, env_id, seed)
    return run_batch(envs, policy, list(suite.seeds))


def run_side_by_side(env_id: str, suite: ScenarioSuite, agents: list[Any]) -> tuple[dict[str, Any], list[dict[str, float]]]:
    """:func:`run_suite` for several loaded agents of one observation layout at once: agent ``k`` on
    envs ``k * len(suite)`` to ``(k + 1) * len(suite) - 1``, which hold the suite's scenarios in its
    order (:class:`~agents.benchmark.policies.StackedPolicy`).

    :param env_id: the task.
    :param suite: the scenarios.
    :param agents: the agents.
    """
    envs = _suite_envs(env_id, suite, agents[0], len(agents))
    return run_batch(envs, StackedPolicy(agents, len(suite)), list(suite.seeds) * len(agents))


def _suite_envs(env_id: str, suite: ScenarioSuite, agent: Any, copies: int) -> Any:
    # ``copies`` times the suite's scenarios, with the agent's observation layout.
    return gym.make_vec(env_id, num_envs=len(suite) * copies, vectorization_mode="vector_entry_point", **suite.env_kwargs, **_layout(agent))


def evaluate_suite(
    env_ids: list[str],
    policies: list[PolicySpec] | None,
    scenarios: int = DEFAULT_SCENARIOS,
    progress: bool = True,
    ray: bool = False,
    address: str | None = None,
    splits: tuple[str, ...] = ("test",),
    reuse: str | Path | None = None,
    workers: int = 1,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str, int], Any]]:
    """Every job's episodes, and the paper-scenario trajectories by ``(env, policy, seed)``.

    :param env_ids: the tasks.
    :param policies: the policies (``None``: :func:`default_policies`, each on the tasks it is shipped for).
    :param scenarios: scenarios of each split per job.
    :param progress: show a progress bar.
    :param ray: run the jobs on a new local Ray instance.
    :param address: run the jobs on the Ray cluster at this address.
    :param splits: the held-out splits.
    :param reuse: an earlier comparison's folder whose held-out episodes the jobs it covers take over.
    :param workers: without Ray, the worker processes that run the jobs (1: in this process; :func:`agents.executors.run_jobs`).
    """
    jobs = plan_jobs(env_ids, policies, scenarios, splits, reuse)
    groups = run_jobs(evaluate_jobs, group_jobs(jobs), ray=ray, address=address, progress=progress, description="compare", workers=workers)
    results = [result for group in groups for result in group]
    rows = [row for result in results for row in result["rows"]]
    paper = {(job.env_id, spec_name(job.policy), -1 if job.seed is None else job.seed): result["paper"] for job, result in zip(jobs, results)}
    return rows, paper
