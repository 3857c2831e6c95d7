"""The env ids and the paper scenarios they reproduce by default."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from backlash_envs.validation import check_choice

ENTRY_POINT = "backlash_envs.tracking_env:BacklashTrackingEnv"
VECTOR_ENTRY_POINT = "backlash_envs.vector_env:BacklashTrackingVectorEnv"

#: Each id's keywords: the paper's plant, backlash, initial state and reference ``sin t``.
PAPER_SCENARIOS: dict[str, dict[str, Any]] = {
    "backlash_envs/Example1-v0": {
        "plant": "example1",
        "backlash": {"m_l": 1.0, "m_r": 1.05, "b_l": -3.0, "b_r": 4.0},
        "x0": (0.5, 0.4),
    },
    "backlash_envs/RobotArm-v0": {
        "plant": "robot_arm",
        "backlash": {"m_l": 1.0, "m_r": 1.1, "b_l": -3.0, "b_r": 4.0},
        "x0": (0.3, 0.1),
    },
}

ENV_IDS = tuple(PAPER_SCENARIOS)


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` with Gymnasium (idempotent)."""
    for env_id, kwargs in PAPER_SCENARIOS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT, kwargs=dict(kwargs))


def check_env_id(env_id: str) -> str:
    """Return ``env_id`` if it is one of :data:`ENV_IDS`.

    :param env_id: the id to check.
    :raises ValueError: listing the valid ids otherwise.
    """
    return check_choice("env id", env_id, ENV_IDS)
