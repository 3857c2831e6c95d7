"""The env ids: the paper's scenarios, and their randomised training distributions.

- ``backlash_envs/Example1-v0``, ``backlash_envs/RobotArm-v0``: the paper's plant, backlash,
  initial state and reference ``sin t`` (the ``paper`` split).
- ``backlash_envs/MotorArm-v0``: the arm with its motor's armature (order 3,
  :class:`~backlash_envs.plants.MotorArm`), behind the arm's backlash, reference ``sin t``.
- ``backlash_envs/<Name>Randomized-v0``: each with ``randomize=True`` (the ``train`` split), so
  that ``gym.make``, RL Zoo and SB3 train on the distribution with no keywords. The held-out lists are :mod:`backlash_envs.suites`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from backlash_envs.checks import check_choice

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
    # The arm of (58) with its motor's armature (order 3), behind the arm's backlash. The current
    # state reaches about 30 at the training distribution's fastest sines: the bound is 50.
    "backlash_envs/MotorArm-v0": {
        "plant": "motor_arm",
        "backlash": {"m_l": 1.0, "m_r": 1.1, "b_l": -3.0, "b_r": 4.0},
        "x0": (0.3, 0.1, 0.0),
        "x_limit": 50.0,
    },
}

#: The tasks: one base id per plant.
ENV_IDS = tuple(PAPER_SCENARIOS)

#: The paper's own two plants (its reproduction and robustness studies run on these only).
PAPER_ENV_IDS = ("backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0")

#: The training ids: randomised id -> its base id.
RANDOMIZED_IDS: dict[str, str] = {env_id.replace("-v0", "Randomized-v0"): env_id for env_id in ENV_IDS}

#: Every registered id.
ALL_ENV_IDS = ENV_IDS + tuple(RANDOMIZED_IDS)


def registered_kwargs(env_id: str) -> dict[str, Any]:
    """The keywords an id stands for.

    :param env_id: one of :data:`ALL_ENV_IDS`.
    :raises ValueError: listing the valid ids otherwise.
    """
    check_choice("env id", env_id, ALL_ENV_IDS)
    if env_id in RANDOMIZED_IDS:
        return {**PAPER_SCENARIOS[RANDOMIZED_IDS[env_id]], "randomize": True}
    return dict(PAPER_SCENARIOS[env_id])


def register_envs() -> None:
    """Register every id of :data:`ALL_ENV_IDS` with Gymnasium (idempotent)."""
    for env_id in ALL_ENV_IDS:
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT, kwargs=registered_kwargs(env_id))


def check_env_id(env_id: str) -> str:
    """Return ``env_id`` if it is one of :data:`ENV_IDS` (a task's base id).

    :param env_id: the id to check.
    :raises ValueError: listing the valid ids otherwise.
    """
    return check_choice("env id", env_id, ENV_IDS)


def base_env_id(env_id: str) -> str:
    """The task's base id of a base or randomised id.

    :param env_id: one of :data:`ALL_ENV_IDS`.
    :raises ValueError: listing the valid ids otherwise.
    """
    check_choice("env id", env_id, ALL_ENV_IDS)
    return RANDOMIZED_IDS.get(env_id, env_id)
