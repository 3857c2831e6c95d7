"""The agents shipped with the package: PPO, SAC and TD3 for both envs."""

from __future__ import annotations

from pathlib import Path

from agents.agent_policy import MODEL_FILE, AgentPolicy
from agents.config import ALGOS, check_algo
from backlash_envs.registration import ENV_IDS, check_env_id

PRETRAINED_DIR = Path(__file__).parent / "pretrained"


def pretrained_folder(algo: str, env_id: str) -> Path:
    """Where the shipped agent ``algo`` for ``env_id`` lives: ``agents/pretrained/<algo>-<env name>``.

    :param algo: ``ppo``, ``sac`` or ``td3``.
    :param env_id: a registered env id.
    """
    return PRETRAINED_DIR / f"{check_algo(algo)}-{check_env_id(env_id).split('/')[-1]}"


def available_pretrained() -> list[tuple[str, str, Path]]:
    """Every shipped agent as ``(algo, env_id, folder)``."""
    return [(algo, env_id, pretrained_folder(algo, env_id)) for algo in ALGOS for env_id in ENV_IDS if (pretrained_folder(algo, env_id) / MODEL_FILE).is_file()]


def load_pretrained(algo: str, env_id: str) -> AgentPolicy:
    """The shipped agent ``algo`` for ``env_id``: takes raw env observations, answers SB3's ``predict``.

    :param algo: ``ppo``, ``sac`` or ``td3``.
    :param env_id: a registered env id.
    :raises ValueError: on an unknown algo or env id.
    :raises FileNotFoundError: if that agent is not shipped.
    """
    return AgentPolicy.load(pretrained_folder(algo, env_id))
