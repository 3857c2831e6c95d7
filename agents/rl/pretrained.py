"""The agents shipped with the package: per algorithm and task, one model folder per training seed.

Layout: ``agents/pretrained/<algo>-<task>/seed<k>/`` (``<task>`` is the base id's name, e.g.
``Example1-v0``), each written by ``backlash train`` on the task's ``Randomized`` training id.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from agents.rl.config import AGENT_NAMES, HYPERPARAMS_DIR, SUPERVISED_AGENTS, check_agent_name
from agents.rl.loading import load_agent
from agents.rl.model_files import MODEL_FILE
from backlash_envs.registration import ENV_IDS, base_env_id

PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"


def pretrained_folder(algo: str, env_id: str, seed: int = 0) -> Path:
    """Where the shipped agent ``algo`` for ``env_id``'s task, training seed ``seed``, lives.

    :param algo: one of :data:`agents.rl.config.AGENT_NAMES` (an algorithm or a residual agent).
    :param env_id: a base or randomised env id.
    :param seed: the training seed.
    """
    return PRETRAINED_DIR / f"{check_agent_name(algo)}-{base_env_id(env_id).split('/')[-1]}" / f"seed{int(seed)}"


def shipped_seeds(algo: str, env_id: str) -> list[int]:
    """The training seeds shipped for ``algo`` on ``env_id``'s task, ascending (a supervised agent's
    are those of the agents it supervises).

    :param algo: one of :data:`agents.rl.config.AGENT_NAMES` or :data:`agents.rl.config.SUPERVISED_AGENTS`.
    :param env_id: a base or randomised env id.
    """
    if algo in SUPERVISED_AGENTS:
        return shipped_seeds(SUPERVISED_AGENTS[algo], env_id) if supervised_settings(algo, env_id) is not None else []
    return trained_seeds(pretrained_folder(algo, env_id).parent)


def supervised_settings(name: str, env_id: str) -> dict[str, Any] | None:
    """A supervised agent's settings for ``env_id``'s task from ``agents/hyperparams/<name>.yml``, or
    ``None`` if it is not set up for that task.

    :param name: one of :data:`agents.rl.config.SUPERVISED_AGENTS`.
    :param env_id: a base or randomised env id.
    """
    import yaml

    settings = yaml.safe_load((HYPERPARAMS_DIR / f"{name}.yml").read_text())
    return settings.get(base_env_id(env_id))


def trained_seeds(parent: Path) -> list[int]:
    """The seeds ``k`` whose ``parent/seed<k>`` holds a finished model, ascending.

    :param parent: a grid's folder (``backlash train --seeds ... --out parent``).
    """
    if not parent.is_dir():
        return []
    found = (re.fullmatch(r"seed(\d+)", path.name) for path in parent.iterdir() if (path / MODEL_FILE).is_file())
    return sorted(int(match.group(1)) for match in found if match)


def available_pretrained() -> list[tuple[str, str, int, Path]]:
    """Every shipped agent as ``(algo, task id, seed, folder)``."""
    return [
        (algo, env_id, seed, pretrained_folder(algo, env_id, seed))
        for algo in AGENT_NAMES
        for env_id in ENV_IDS
        for seed in shipped_seeds(algo, env_id)
    ]


def load_pretrained(algo: str, env_id: str, seed: int = 0) -> Any:
    """The shipped agent ``algo`` for ``env_id``'s task: takes raw env observations, answers SB3's ``predict``
    (a residual agent runs its base inside and returns the total ``v``).

    :param algo: one of :data:`agents.rl.config.AGENT_NAMES` (an algorithm or a residual agent).
    :param env_id: a base or randomised env id.
    :param seed: the training seed (default 0).
    :raises ValueError: on an unknown algo or env id.
    :raises FileNotFoundError: if that agent is not shipped, naming the seeds that are.
    """
    if algo in SUPERVISED_AGENTS:
        return load_supervised(algo, env_id, seed)
    folder = pretrained_folder(algo, env_id, seed)
    if not (folder / MODEL_FILE).is_file():
        raise FileNotFoundError(
            f"no shipped {algo} agent for {base_env_id(env_id)} with seed {seed} ({folder}); shipped seeds: {shipped_seeds(algo, env_id) or 'none'}"
        )
    return load_agent(folder)


def load_supervised(name: str, env_id: str, seed: int = 0) -> Any:
    """A supervised agent (:mod:`agents.rl.simplex`): the shipped agent of seed ``seed`` under its
    fallback controller, with the settings of ``agents/hyperparams/<name>.yml`` for the task.

    :param name: one of :data:`agents.rl.config.SUPERVISED_AGENTS`.
    :param env_id: a base or randomised env id.
    :param seed: the supervised agent's training seed.
    """
    import gymnasium as gym

    from agents.rl.residual import check_base
    from agents.rl.simplex import SimplexPolicy
    from backlash_envs.tracking_env import unwrap_tracking_env
    from baselines import make_policy

    task = base_env_id(env_id)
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
