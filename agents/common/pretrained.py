"""The agents shipped with the package: per algorithm and task, one model folder per training seed.

Layout: ``agents/pretrained/<algo>-<task>/seed<k>/`` (``<task>`` is the base id's name, e.g.
``Example1-v1``), each written by ``backlash train`` on the task's ``Randomized`` training id. Where
a version of a task has no agent of an algorithm yet, the newest earlier version's stands for it
(:func:`trained_version` says which: the tables mark such rows).
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

from agents.common.config import AGENT_NAMES, HYPERPARAMS_DIR, SUPERVISED_AGENTS, check_agent_name
from agents.common.loading import load_agent
from agents.common.model_files import holds_model, trained_seeds
from agents.common.names import full_env_id
from backlash_envs.registration import SCENARIOS, VERSION_KWARGS, base_env_id, version_of, versioned

PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"


def _task(env_id: str) -> str:
    # The task's base id of an id as the command line takes it (its namespace may be left out).
    return base_env_id(full_env_id(env_id))


def trained_version(algo: str, env_id: str) -> str:
    """The version of ``env_id``'s task whose agents ``algo`` ships for it: ``env_id``'s own if it has
    any, else the newest earlier version that has (``env_id``'s own if none has).

    :param algo: one of :data:`agents.common.config.AGENT_NAMES`.
    :param env_id: a base or randomised env id.
    """
    task, versions = _task(env_id), list(VERSION_KWARGS)
    own = version_of(task)
    for version in reversed(versions[: versions.index(own) + 1]):
        if trained_seeds(_folder(algo, versioned(task, version))):
            return version
    return own


def shipped_note(algo: str, env_id: str) -> str | None:
    """The line shipped beside ``algo``'s agents for ``env_id``'s task (its folder's ``note.txt``):
    what a user should know before using them, such as a task they do not learn; ``None`` if none.

    :param algo: one of :data:`agents.common.config.AGENT_NAMES`.
    :param env_id: a base or randomised env id.
    """
    note = _folder(algo, versioned(_task(env_id), trained_version(algo, env_id))) / "note.txt"
    return note.read_text().strip() if note.is_file() else None


def pretrained_folder(algo: str, env_id: str, seed: int = 0) -> Path:
    """Where the shipped agent ``algo`` for ``env_id``'s task, training seed ``seed``, lives (of the
    version :func:`trained_version` names).

    :param algo: one of :data:`agents.common.config.AGENT_NAMES` (an algorithm or a residual agent).
    :param env_id: a base or randomised env id.
    :param seed: the training seed.
    """
    return _folder(algo, versioned(_task(env_id), trained_version(algo, env_id))) / f"seed{int(seed)}"


def _folder(algo: str, task: str) -> Path:
    return PRETRAINED_DIR / f"{check_agent_name(algo)}-{task.split('/')[-1]}"


def shipped_seeds(algo: str, env_id: str) -> list[int]:
    """The training seeds shipped for ``algo`` on ``env_id``'s task, ascending (a supervised agent's
    are those of the agents it supervises).

    :param algo: one of :data:`agents.common.config.AGENT_NAMES` or :data:`agents.common.config.SUPERVISED_AGENTS`.
    :param env_id: a base or randomised env id.
    """
    if algo in SUPERVISED_AGENTS:
        return shipped_seeds(SUPERVISED_AGENTS[algo], env_id) if supervised_settings(algo, env_id) is not None else []
    return trained_seeds(pretrained_folder(algo, env_id).parent)


def supervised_settings(name: str, env_id: str) -> dict[str, Any] | None:
    """A supervised agent's settings for ``env_id``'s task from ``agents/hyperparams/<name>.yml``, or
    ``None`` if it is not set up for that task.

    :param name: one of :data:`agents.common.config.SUPERVISED_AGENTS`.
    :param env_id: a base or randomised env id.
    """
    import yaml

    settings = yaml.safe_load((HYPERPARAMS_DIR / f"{name}.yml").read_text())
    return settings.get(_task(env_id))


def available_pretrained() -> list[tuple[str, str, int, Path]]:
    """Every shipped agent as ``(algo, task id, seed, folder)``."""
    return [
        (algo, env_id, seed, pretrained_folder(algo, env_id, seed))
        for algo in AGENT_NAMES
        for env_id in SCENARIOS
        for seed in shipped_seeds(algo, env_id)
    ]


def shipped_agents() -> tuple[str, ...]:
    """The names with a shipped agent for at least one task (:data:`~agents.common.config.AGENT_NAMES`
    and :data:`~agents.common.config.SUPERVISED_AGENTS` also hold names one can only train)."""
    return tuple(name for name in (*AGENT_NAMES, *SUPERVISED_AGENTS) if any(shipped_seeds(name, env_id) for env_id in SCENARIOS))


def not_shipped(name: str, env_id: str) -> str:
    """Why there is no shipped ``name`` for ``env_id``'s task, and what to do, in one line.

    :param name: one of :data:`~agents.common.config.AGENT_NAMES` or :data:`~agents.common.config.SUPERVISED_AGENTS`.
    :param env_id: a base or randomised env id.
    """
    tasks = [task for task in SCENARIOS if shipped_seeds(name, task)]
    where = f"shipped for {', '.join(tasks)} only" if tasks else "not shipped for any task"
    return f"no shipped {name} agent for {_task(env_id)} ({name} is {where}; train one with backlash train); shipped agents: {', '.join(shipped_agents())}"


def load_pretrained(algo: str, env_id: str, seed: int = 0) -> Any:
    """The shipped agent ``algo`` for ``env_id``'s task: takes raw env observations, answers SB3's ``predict``
    (a residual agent runs its base inside and returns the total ``v``).

    :param algo: one of :data:`agents.common.config.AGENT_NAMES` (an algorithm or a residual agent).
    :param env_id: a base or randomised env id.
    :param seed: the training seed (default 0).
    :raises ValueError: on an unknown algo or env id (a model folder: use :func:`agents.load_agent`).
    :raises FileNotFoundError: if that agent is not shipped, naming the seeds or tasks that are.
    """
    if algo not in AGENT_NAMES and algo not in SUPERVISED_AGENTS:
        if "/" in str(algo) or Path(algo).is_dir():
            raise ValueError(
                f"load_pretrained loads a shipped agent by name; {str(algo)!r} is a folder: load it with agents.load_agent({str(algo)!r})"
            )
        near = difflib.get_close_matches(str(algo), (*AGENT_NAMES, *SUPERVISED_AGENTS), n=1)
        raise ValueError(
            f"unknown agent {algo!r}"
            + (f"; did you mean {near[0]!r}?" if near else "")
            + f" (shipped: {', '.join(shipped_agents())}; a model folder of yours: agents.load_agent(folder))"
        )
    seeds = shipped_seeds(algo, env_id)
    if not seeds:
        raise FileNotFoundError(not_shipped(algo, env_id))
    if algo in SUPERVISED_AGENTS:
        return load_supervised(algo, env_id, seed)
    folder = pretrained_folder(algo, env_id, seed)
    if not holds_model(folder):
        raise FileNotFoundError(f"no shipped {algo} agent for {_task(env_id)} with seed {seed} ({folder}); shipped seeds: {seeds}")
    return load_agent(folder)


def load_supervised(name: str, env_id: str, seed: int = 0) -> Any:
    """A supervised agent (:mod:`agents.methods.simplex`): the shipped agent of seed ``seed`` under its
    fallback controller, with the settings of ``agents/hyperparams/<name>.yml`` for the task.

    :param name: one of :data:`agents.common.config.SUPERVISED_AGENTS`.
    :param env_id: a base or randomised env id.
    :param seed: the supervised agent's training seed.
    """
    import gymnasium as gym

    from agents.methods.residual import check_base
    from agents.methods.simplex import SimplexPolicy
    from backlash_envs.tracking_env import unwrap_tracking_env
    from baselines import make_policy

    task = _task(env_id)
    settings = supervised_settings(name, task)
    if settings is None:
        raise FileNotFoundError(f"no shipped {name} agent for {task}: agents/hyperparams/{name}.yml does not set it up for that task")
    learned = load_pretrained(settings["learned"], task, seed)
    env = gym.make(task)
    inner = unwrap_tracking_env(env)
    fallback = make_policy(settings["fallback"], env)
    if "fallback_digest" in settings:
        recorded = {"name": settings["fallback"], "digest": settings["fallback_digest"]}
        check_base(recorded, settings["fallback"], fallback, f"{name}'s supervisor for {task} (agents/hyperparams/{name}.yml)")
    policy = SimplexPolicy(
        learned,
        fallback,
        inner.obs_names.index("e"),
        inner.dt,
        settings["bound"],
        settings["back"],
        settings["dwell"],
        metadata=getattr(learned, "metadata", None),
    )
    policy.base_key = (settings["fallback"], task)
    return policy
