"""The benchmark's jobs: one env x policy x training seed over the paper's scenario and the held-out
splits asked for (the test list, the out-of-distribution splits; :mod:`backlash_envs.suites`), each run on the native batched env (every scenario at
once; the policy predicts on the whole batch), in-process or on Ray (:mod:`agents.executors`).

Baselines and factories have one seed (they are deterministic); a shipped agent has one per
training seed. A job's result is its episodes, one row each, and the paper scenario's trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.benchmark.policies import PolicySpec, build_policy, check_policy, spec_kind, spec_name
from agents.benchmark.reuse import read_episodes, reusable_rows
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

#: Held-out test scenarios per job by default.
DEFAULT_SCENARIOS = 100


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


def evaluate_job(job: EvaluationJob) -> dict[str, Any]:
    """Run one job: the paper's scenario, then the test scenarios, each as one batch, on one torch thread.

    :param job: the job.
    :return: ``rows`` (one per episode) and ``paper`` (the paper scenario's trajectory).
    """
    with one_torch_thread():
        return _evaluate_job(job)


def _evaluate_job(job: EvaluationJob) -> dict[str, Any]:
    rows, paper = [], None
    held_out = job.scenarios and not job.reused
    suites = [make_suite("paper")] + ([make_suite(split, job.scenarios) for split in job.splits] if held_out else [])
    agent = load_agent(job.policy, job.env_id, job.seed)
    for suite in suites:
        trajectory, metrics = run_suite(job.env_id, job.policy, job.seed, suite, agent)
        if suite.name == "paper":
            length = int(trajectory["length"][0])
            paper = {key: trajectory[key][:length, 0] for key in ("e", "v", "yr")} | {"t": trajectory["t"][:length]}
        for label, reset_seed, figures, reason in zip(suite.labels(), suite.seeds, metrics, trajectory["reason"]):
            rows.append(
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
    return {"rows": rows + [dict(row) for row in job.reused], "paper": paper}


def load_agent(spec: PolicySpec, env_id: str, seed: int | None) -> Any:
    """The agent ``spec`` names, loaded once for every suite it is run on; ``None`` for a baseline or
    a factory, which are built for each suite's env (:func:`run_suite`).

    :param spec: a policy name or a factory.
    :param env_id: the task.
    :param seed: the agent's training seed.
    """
    return None if spec_kind(spec) in ("baseline", "factory") else build_policy(spec, None, env_id, seed)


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
    shape = observation_kwargs(agent.metadata.get("env_kwargs")) if agent is not None else {}
    envs = gym.make_vec(env_id, num_envs=len(suite), vectorization_mode="vector_entry_point", **suite.env_kwargs, **shape)
    policy = agent if agent is not None else build_policy(spec, envs, env_id, seed)
    return run_batch(envs, policy, list(suite.seeds))


def evaluate_suite(
    env_ids: list[str],
    policies: list[PolicySpec] | None,
    scenarios: int = DEFAULT_SCENARIOS,
    progress: bool = True,
    ray: bool = False,
    address: str | None = None,
    splits: tuple[str, ...] = ("test",),
    reuse: str | Path | None = None,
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
    """
    jobs = plan_jobs(env_ids, policies, scenarios, splits, reuse)
    results = run_jobs(evaluate_job, jobs, ray=ray, address=address, progress=progress, description="compare")
    rows = [row for result in results for row in result["rows"]]
    paper = {(job.env_id, spec_name(job.policy), -1 if job.seed is None else job.seed): result["paper"] for job, result in zip(jobs, results)}
    return rows, paper
