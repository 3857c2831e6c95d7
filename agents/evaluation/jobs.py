"""The benchmark's jobs: one env x policy x training seed over the paper's scenario and the held-out
splits asked for (the test list, the out-of-distribution splits; :mod:`backlash_envs.suites`), each run on the native batched env (every scenario at
once; the policy predicts on the whole batch), in-process, in worker processes or on Ray (:mod:`agents.executors`).

Baselines and factories have one seed (they are deterministic); a shipped agent has one per
training seed. A job's result is its episodes, one row each, and the paper scenario's trajectory.
The seeds of one agent on one task run side by side in one batched env (:func:`group_jobs`), each
seed's result as it is alone.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.common.agent_policy import one_torch_thread
from agents.common.config import AGENT_NAMES, SUPERVISED_AGENTS
from agents.common.pretrained import not_shipped, shipped_seeds, trained_version
from agents.evaluation.policies import PolicySpec, StackedPolicy, build_policy, check_policy, spec_kind, spec_name
from agents.evaluation.reuse import read_episodes, reusable_rows
from agents.evaluation.settings import DEFAULT_SCENARIOS as DEFAULT_SCENARIOS  # re-exported
from agents.executors import run_jobs
from agents.training.model_selection import observation_kwargs
from backlash_envs.checks import check_choice
from backlash_envs.plants import make_plant
from backlash_envs.registration import ALL_RANDOMIZED_IDS, BASE_IDS, ENV_IDS, SCENARIOS, VECTOR_ENTRY_POINT, version_of
from backlash_envs.rollout import run_batch, run_episode
from backlash_envs.suites import EVALUATION_SPLITS, ScenarioSuite, make_suite, task_splits
from backlash_envs.vector_env import BacklashTrackingVectorEnv, rule_keywords
from baselines import POLICY_NAMES
from baselines.factory import TOLD, applies


@dataclass(frozen=True)
class EvaluationJob:
    """One env x policy x seed over the paper's scenario and the test scenarios.

    :param env_id: the task's base id.
    :param policy: a policy name or a factory (:mod:`agents.evaluation.policies`).
    :param seed: the agent's training seed (``None`` for everything but the shipped agents).
    :param scenarios: scenarios of each split.
    :param splits: the held-out splits besides the paper's scenario (``test`` and the
        out-of-distribution ones of :data:`backlash_envs.suites.EVALUATION_SPLITS`).
    :param reused: held-out episodes taken over from an earlier comparison (:mod:`agents.evaluation.reuse`):
        the job then runs the paper's scenario only.
    :param env_kwargs: env keywords of the user's, on top of each suite's, as ``(key, value)`` pairs.
    """

    env_id: str
    policy: PolicySpec
    seed: int | None
    scenarios: int
    splits: tuple[str, ...] = ("test",)
    reused: tuple[dict[str, Any], ...] = field(default=(), compare=False, repr=False)
    env_kwargs: tuple[tuple[str, Any], ...] = ()


#: The entry point of a registered env the benchmark can run without a vector entry point of its own.
SINGLE_ENTRY_POINT = "backlash_envs.tracking_env:BacklashTrackingEnv"


def check_task_id(env_id: str) -> str:
    """The task ``env_id`` names: a task's base id (of either version), the base id of a ``Randomized``
    one (the suites randomise anyway), or any id registered with ``gym.register`` whose env is a backlash env
    (its entry point :data:`SINGLE_ENTRY_POINT`, or with a vector entry point).

    :param env_id: the id.
    :raises ValueError: in one line naming the id and what is accepted.
    """
    if env_id in BASE_IDS:
        return env_id
    if env_id in ALL_RANDOMIZED_IDS:
        return ALL_RANDOMIZED_IDS[env_id]
    spec = gym.registry.get(env_id)
    if spec is None:
        raise ValueError(f"unknown env id {env_id!r}; the tasks: {', '.join(ENV_IDS)}, or an id of yours registered with gym.register")
    made = gym.make(env_id)
    backlash_env = hasattr(made.unwrapped, "obs_names") and hasattr(made.unwrapped, "plant")
    made.close()
    if not backlash_env or (spec.vector_entry_point is None and spec.entry_point != SINGLE_ENTRY_POINT):
        raise ValueError(
            f"env id {env_id!r} is not a backlash env: register it with the entry point {SINGLE_ENTRY_POINT!r} (your plant as a keyword), "
            "or with a vector_entry_point, both making backlash envs"
        )
    return env_id


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any], splits: tuple[str, ...]) -> tuple[tuple[str, Any], ...]:
    """The user's env keywords as the jobs carry them, checked on one env of the task.

    :param env_id: a task (:func:`check_task_id`).
    :param env_kwargs: the keywords.
    :param splits: the held-out splits, whose own keywords may not be overridden.
    :raises ValueError: on a keyword a split sets, or one the env refuses (its one-line error).
    """
    for split in ("paper", *(split for split in splits if split in task_splits(env_id))):
        taken = sorted(set(env_kwargs) & set(make_suite(split, 1, env_id).env_kwargs))
        if taken:
            raise ValueError(f"--env-kwargs {', '.join(taken)}: set by the split {split!r} itself; leave it out or choose other splits")
    if env_kwargs:
        gym.make(env_id, **env_kwargs).close()
    return tuple(sorted(env_kwargs.items()))


def task_plant(env_id: str) -> Any:
    """The nominal plant of a task (:func:`check_task_id`'s id): what decides which baselines steer it.

    :param env_id: a task's base id, or a user's registered id.
    """
    if env_id in BASE_IDS:
        return make_plant(SCENARIOS[BASE_IDS[env_id]]["plant"])
    made: Any = gym.make(env_id).unwrapped
    return made.plant


def default_policies(env_ids: list[str]) -> list[str]:
    """Every baseline whose extra is installed (``nmpc`` needs ``[mpc]``; a note says when it is
    left out) and every algo with shipped agents for any of ``env_ids`` (each is then evaluated on
    the tasks it is shipped for: see ``shipped_only`` of :func:`make_jobs`).

    :param env_ids: the tasks.
    """
    from baselines.factory import OPTIONAL, is_available

    missing = [name for name in POLICY_NAMES if not is_available(name)]
    if missing:
        print(f"note: {', '.join(missing)} left out: {OPTIONAL[missing[0]]} is not installed (pip install 'backlash-envs[mpc]')", file=sys.stderr)
    agents = AGENT_NAMES + tuple(SUPERVISED_AGENTS)
    plants = [task_plant(check_task_id(env_id)) for env_id in env_ids]
    baselines = [name for name in POLICY_NAMES if name not in missing and any(applies(name, plant) for plant in plants)]
    return baselines + [name for name in agents if any(shipped_seeds(name, env_id) for env_id in env_ids)]


#: The notes said so far: a command plans its jobs more than once, and says each note once.
_SAID: set[str] = set()


def note(text: str) -> None:
    """Say ``text`` on stderr as a note, once per process.

    :param text: the note, without its ``note:`` prefix.
    """
    if text not in _SAID:
        _SAID.add(text)
        print(f"note: {text}", file=sys.stderr)


def delayed_splits(splits: tuple[str, ...], env_kwargs: Any = None) -> tuple[str, ...]:
    """The splits of ``splits`` whose loop has an input delay: where a told controller is scored.

    :param splits: held-out splits.
    :param env_kwargs: the user's keywords on top of each split's, a mapping or its items (an ``input_delay`` there delays every split).
    """
    return tuple(split for split in splits if {**make_suite(split, 1).env_kwargs, **dict(env_kwargs or {})}.get("input_delay", 0))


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
    env_ids: list[str],
    policies: list[PolicySpec],
    scenarios: int,
    shipped_only: bool = False,
    splits: tuple[str, ...] = ("test",),
    env_kwargs: dict[str, Any] | None = None,
) -> list[EvaluationJob]:
    """One job per env, policy and shipped seed.

    :param env_ids: the tasks (:func:`check_task_id`).
    :param policies: the policies, by name or as factories.
    :param scenarios: scenarios of each split per job, >= 0.
    :param shipped_only: leave out an algo on a task it has no shipped agent for (the default
        policies), instead of raising (policies asked for by name).
    :param splits: the held-out splits (:func:`check_splits`).
    :param env_kwargs: env keywords of the user's for every job (:func:`check_env_kwargs`).
    :raises ValueError: on an unknown env, policy, split or env keyword, an algo with no shipped agent, or ``scenarios < 0``.
    """
    if isinstance(scenarios, bool) or not isinstance(scenarios, int) or scenarios < 0:
        raise ValueError(f"scenarios must be an integer >= 0, got {scenarios!r}")
    splits = check_splits(splits)
    # Every task's env keywords checked before any note: a mistake is the one line the user reads.
    settings_of = {given: check_env_kwargs(check_task_id(given), dict(env_kwargs or {}), splits) for given in env_ids}
    delayed = delayed_splits(splits, env_kwargs)
    told_apply = any(applies(name, task_plant(check_task_id(given))) for name in TOLD for given in env_ids)
    if delayed and told_apply and not any(isinstance(spec, str) and spec in TOLD for spec in policies):
        note(
            f"the loop has an input delay on {', '.join(delayed)}: the told rows "
            f"({', '.join(TOLD)}: each controller told the delay, with a predictor) are scored there if added to --policies"
        )
    jobs = []
    for given in env_ids:
        env_id = check_task_id(given)
        if given in ALL_RANDOMIZED_IDS:
            note(
                f"{given} is scored as its task, {env_id}: the held-out splits draw their randomised scenarios themselves, "
                "and the rows carry the task's id"
            )
        settings = settings_of[given]
        own = tuple(split for split in splits if split in task_splits(env_id))
        if own != splits:
            note(f"{env_id} has no {', '.join(split for split in splits if split not in own)} split (not an axis of its plant): left out there")
        for spec in policies:
            check_policy(spec)
            if spec_kind(spec) == "shipped":
                name = str(spec)
                seeds = shipped_seeds(name, env_id)
                if not seeds and shipped_only:
                    continue
                if not seeds:
                    raise ValueError(f"{not_shipped(name, env_id)}; or leave {name} out")
                jobs += [EvaluationJob(env_id, name, seed, scenarios, own, env_kwargs=settings) for seed in seeds]
            elif isinstance(spec, str) and spec in POLICY_NAMES and not applies(spec, task_plant(env_id)):
                if shipped_only:
                    continue
                raise ValueError(f"{spec} does not steer {env_id}'s plant ({type(task_plant(env_id)).__name__}); leave {spec} out for it")
            elif spec in TOLD:
                # Told the delay: scored where there is one (elsewhere it is its untold row).
                told = delayed_splits(own, settings)
                if not told and not shipped_only:
                    raise ValueError(
                        f"{spec} is scored where the loop has an input delay: on the splits {', '.join(delayed_splits(EVALUATION_SPLITS))}, "
                        "or on every split with --env-kwargs input_delay=K; add one to --splits"
                    )
                if told:
                    jobs.append(EvaluationJob(env_id, spec, None, scenarios, told, env_kwargs=settings))
            else:
                jobs.append(EvaluationJob(env_id, spec, None, scenarios, own, env_kwargs=settings))
    return jobs


def plan_jobs(
    env_ids: list[str],
    policies: list[PolicySpec] | None,
    scenarios: int,
    splits: tuple[str, ...] = ("test",),
    reuse: str | Path | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> list[EvaluationJob]:
    """The jobs of a comparison: of ``policies`` as named, or of :func:`default_policies` (``None``),
    each on the tasks it is shipped for.

    :param env_ids: the tasks.
    :param policies: the policies, or ``None``.
    :param scenarios: scenarios of each split per job, >= 0.
    :param splits: the held-out splits.
    :param reuse: an earlier comparison's folder whose held-out episodes the jobs it covers take over.
    :param env_kwargs: env keywords of the user's for every job.
    :raises ValueError: on ``reuse`` with ``env_kwargs`` (the earlier episodes ran under other settings).
    """
    chosen: list[PolicySpec] = list(default_policies([check_task_id(env_id) for env_id in env_ids])) if policies is None else policies
    jobs = make_jobs(env_ids, chosen, scenarios, shipped_only=policies is None, splits=splits, env_kwargs=env_kwargs)
    if reuse is None:
        return jobs
    if env_kwargs:
        raise ValueError("--reuse takes over episodes run with the default env settings: not with --env-kwargs")
    episodes = read_episodes(reuse)
    keys = [(job.env_id, spec_name(job.policy), -1 if job.seed is None else job.seed) for job in jobs]
    return [replace(job, reused=reusable_rows(episodes, key, job.splits, job.scenarios, shipped_version(job))) for job, key in zip(jobs, keys)]


def shipped_version(job: EvaluationJob) -> str:
    """The version of the task a shipped agent's job loads it trained on (:func:`trained_on` of
    what it loads, known without loading it); empty for any other job.

    :param job: a job.
    """
    if spec_kind(job.policy) != "shipped":
        return ""
    name = spec_name(job.policy)
    return trained_version(SUPERVISED_AGENTS.get(name, name), job.env_id)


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
    return (job.env_id, job.policy, job.scenarios, job.splits, bool(job.reused), job.env_kwargs)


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
    agents = [load_job_agent(job.policy, job.env_id, job.seed) for job in jobs]  # torch is imported only by a policy that uses it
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
    suites = [make_suite("paper")] + ([make_suite(split, first.scenarios, first.env_id) for split in first.splits] if held_out else [])
    settings = dict(first.env_kwargs)
    runs: dict[str, tuple[dict[str, Any], list[dict[str, float]]]] = {}
    for batch in suite_batches(first.env_id, suites[1:], settings):
        runs.update(run_suites(first, batch, agents, settings))
    for suite in suites:
        alone = run_paper_alone(jobs, agents, settings) if suite.name == "paper" else None
        if alone is not None:
            trajectory, metrics = alone
        elif suite.name in runs:
            trajectory, metrics = runs[suite.name]
        elif len(jobs) == 1:
            trajectory, metrics = run_suite(first.env_id, first.policy, first.seed, suite, agents[0], settings)
        else:
            trajectory, metrics = run_side_by_side(first.env_id, suite, agents, settings)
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
                        "trained_on": trained_on(agents[k]),
                    }
                )
    return [{"rows": episodes + [dict(row) for row in job.reused], "paper": run} for episodes, job, run in zip(rows, jobs, paper)]


def suite_batches(env_id: str, suites: list[ScenarioSuite], env_kwargs: dict[str, Any] | None = None) -> list[tuple[ScenarioSuite, ...]]:
    """The held-out suites as they run: those whose env keywords differ in their ranges and in a
    variant some have off (the same env drawing from other ranges, or with a load, a wear or a
    friction of its own: ``test``, ``fast_reference``, ``far_start``, ``wide_backlash``,
    ``load_disturbance``, ``backlash_wear``, ``plant_mismatch``, ``friction``, ``nominal_plant``)
    share one batched env (:meth:`~backlash_envs.vector_env.BacklashTrackingVectorEnv.mixed`), so a
    policy's step is paid once for all of them; every other suite runs alone. Each episode is the
    one its suite gives alone: the same env, reset seed and policy on its row.

    :param env_id: the task (a user's id with its own vector entry point runs every suite alone).
    :param suites: the held-out suites, in their order.
    :param env_kwargs: the user's env keywords, on top of each suite's.
    """
    if gym.registry[env_id].vector_entry_point not in (None, VECTOR_ENTRY_POINT):
        return [(suite,) for suite in suites]
    batches: dict[str, list[ScenarioSuite]] = {}
    for suite in suites:
        keywords = {**suite.env_kwargs, **(env_kwargs or {})}
        shared = repr(sorted((key, repr(value)) for key, value in rule_keywords(keywords).items()))
        batches.setdefault(shared if keywords.get("randomize") else suite.name, []).append(suite)
    return [tuple(batch) for batch in batches.values()]


def run_suites(
    job: EvaluationJob, suites: tuple[ScenarioSuite, ...], agents: list[Any], env_kwargs: dict[str, Any] | None = None
) -> dict[str, tuple[dict[str, Any], list[dict[str, float]]]]:
    """Several suites of one batch of :func:`suite_batches` (for every agent of a group side by side)
    in one batched env, each suite's result as :func:`run_suite` or :func:`run_side_by_side` gives it
    (agent ``k``'s episodes at rows ``k * len(suite)`` on): its metrics and the reasons its episodes ended.
    A single suite is left to those (an empty result).

    :param job: the group's first job (its task, policy and seed).
    :param suites: the suites.
    :param agents: the group's loaded agents (``[None]`` for a baseline or factory).
    :param env_kwargs: env keywords of the user's, on top of each suite's.
    """
    if len(suites) < 2:
        return {}
    spec, layout = gym.registry[job.env_id], _layout(agents[0])
    parts = [({**spec.kwargs, **suite.env_kwargs, **(env_kwargs or {}), **layout}, len(suite)) for _ in agents for suite in suites]
    try:
        envs = BacklashTrackingVectorEnv.mixed(parts)
    except ValueError:  # the suites draw other quantities (the shape of a draw): each alone
        return {}
    if len(agents) == 1:
        policy = agents[0] if agents[0] is not None else build_policy(job.policy, envs, job.env_id, job.seed)
    else:
        policy = StackedPolicy(agents, sum(len(suite) for suite in suites))
    trajectory, metrics = run_batch(envs, policy, [seed for _ in agents for suite in suites for seed in suite.seeds])
    total, results, offset = sum(len(suite) for suite in suites), {}, 0
    for suite in suites:
        mine = [k * total + offset + i for k in range(len(agents)) for i in range(len(suite))]
        results[suite.name] = ({"reason": trajectory["reason"][mine]}, [metrics[i] for i in mine])
        offset += len(suite)
    return results


def trained_on(agent: Any) -> str:
    """The version of the task an agent trained on (``v0``, ``v1``); empty for a baseline or a factory.

    :param agent: what :func:`load_job_agent` loaded.
    """
    trained = None if agent is None else getattr(agent, "metadata", {}).get("env_id")
    return version_of(trained) if trained else ""


def load_job_agent(spec: PolicySpec, env_id: str, seed: int | None) -> Any:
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
    env_id: str, spec: PolicySpec, seed: int | None, suite: ScenarioSuite, agent: Any = None, env_kwargs: dict[str, Any] | None = None
) -> tuple[dict[str, Any], list[dict[str, float]]]:
    """Every scenario of ``suite`` at once on the native batched env: its trajectories and metrics
    (:func:`backlash_envs.rollout.run_batch`).

    An agent carries its observation layout (history, u) and is evaluated on envs that give it that
    layout; a baseline or factory is built for the suite's env.

    :param env_id: the task.
    :param spec: a policy name or a factory.
    :param seed: the agent's training seed.
    :param suite: the scenarios.
    :param agent: the agent :func:`load_job_agent` loaded (``None`` for a baseline or factory).
    :param env_kwargs: env keywords of the user's, on top of the suite's.
    """
    envs = _suite_envs(env_id, suite, agent, 1, env_kwargs)
    policy = agent if agent is not None else build_policy(spec, envs, env_id, seed)
    return run_batch(envs, policy, list(suite.seeds))


def run_paper_alone(
    jobs: tuple[EvaluationJob, ...], agents: list[Any], env_kwargs: dict[str, Any]
) -> tuple[dict[str, Any], list[dict[str, float]]] | None:
    """The paper's scenario of each job on a single env (``gym.make``), in :func:`run_batch`'s form
    (job ``k`` in column ``k``), or ``None`` where the batched env must run it instead.

    One episode on the batched env pays a batch's step for one row, about ten times the single
    env's step (``benchmarks/compare_jobs_time.py``). The built-in baselines and the agents answer
    one observation as they answer a row of a batch, so the rows are the same; a user's factory,
    whose policy may know batches only, and any episode whose policy raises (the batched run then
    ends it by the protocol of :func:`run_batch`) go to the batched env.

    :param jobs: a group of :func:`group_jobs`.
    :param agents: their loaded agents (``None`` for a baseline).
    :param env_kwargs: env keywords of the user's.
    """
    if spec_kind(jobs[0].policy) == "factory":
        return None
    runs = []
    for job, agent in zip(jobs, agents):
        env = gym.make(job.env_id, **{**env_kwargs, **_layout(agent)})
        policy = agent if agent is not None else build_policy(job.policy, env, job.env_id, job.seed)
        try:
            runs.append(run_episode(env, policy, seed=make_suite("paper").seeds[0]))
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            return None
        finally:
            env.close()
    steps = max(len(trajectory["t"]) for trajectory, _ in runs)
    columns = {key: np.zeros((steps, len(runs))) for key in ("e", "v", "yr")}
    for k, (trajectory, _) in enumerate(runs):
        for key, column in columns.items():
            column[: len(trajectory[key]), k] = trajectory[key]
    diverged = np.array([bool(np.any(trajectory["diverged"])) for trajectory, _ in runs])
    return {
        "t": max((trajectory["t"] for trajectory, _ in runs), key=len),
        **columns,
        "length": np.array([len(trajectory["t"]) for trajectory, _ in runs]),
        "diverged": diverged,
        "reason": np.array(["left the state bound" if flag else "" for flag in diverged]),
    }, [metrics for _, metrics in runs]


def run_side_by_side(
    env_id: str, suite: ScenarioSuite, agents: list[Any], env_kwargs: dict[str, Any] | None = None
) -> tuple[dict[str, Any], list[dict[str, float]]]:
    """:func:`run_suite` for several loaded agents of one observation layout at once: agent ``k`` on
    envs ``k * len(suite)`` to ``(k + 1) * len(suite) - 1``, which hold the suite's scenarios in its
    order (:class:`~agents.evaluation.policies.StackedPolicy`).

    :param env_id: the task.
    :param suite: the scenarios.
    :param agents: the agents.
    :param env_kwargs: env keywords of the user's, on top of the suite's.
    """
    envs = _suite_envs(env_id, suite, agents[0], len(agents), env_kwargs)
    return run_batch(envs, StackedPolicy(agents, len(suite)), list(suite.seeds) * len(agents))


def _suite_envs(env_id: str, suite: ScenarioSuite, agent: Any, copies: int, env_kwargs: dict[str, Any] | None = None) -> Any:
    # ``copies`` times the suite's scenarios, with the agent's observation layout; a user's id
    # registered without a vector entry point runs as the native batched env of its keywords.
    kwargs = {**suite.env_kwargs, **(env_kwargs or {}), **_layout(agent)}
    spec = gym.registry[env_id]
    if spec.vector_entry_point is None:
        return BacklashTrackingVectorEnv(len(suite) * copies, **{**spec.kwargs, **kwargs})
    return gym.make_vec(env_id, num_envs=len(suite) * copies, vectorization_mode="vector_entry_point", **kwargs)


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
    env_kwargs: dict[str, Any] | None = None,
    description: str = "compare",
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
    :param env_kwargs: env keywords of the user's for every job (``--env-kwargs``).
    :param description: the progress bar's label, the command's name.
    """
    jobs = plan_jobs(env_ids, policies, scenarios, splits, reuse, env_kwargs)
    groups = run_jobs(evaluate_jobs, group_jobs(jobs), ray=ray, address=address, progress=progress, description=description, workers=workers)
    results = [result for group in groups for result in group]
    rows = [row for result in results for row in result["rows"]]
    paper = {(job.env_id, spec_name(job.policy), -1 if job.seed is None else job.seed): result["paper"] for job, result in zip(jobs, results)}
    return rows, paper
