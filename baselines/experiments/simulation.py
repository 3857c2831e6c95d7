"""Closed-loop runs of a baseline that also record its adaptive state, for figures and tables."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

import backlash_envs  # noqa: F401  (registers the env ids)
from backlash_envs.metrics import episode_metrics
from backlash_envs.tracking_env import unwrap_tracking_env
from backlash_envs.wrappers import TrajectoryRecorder
from baselines.experiments.arguments import add_run_arguments as add_run_arguments  # re-exported
from baselines.factory import make_policy


def simulate(env_id: str, policy_name: str, seed: int = 0, env_kwargs: dict[str, Any] | None = None, **overrides: Any) -> dict[str, Any]:
    """Run baseline ``policy_name`` for one episode of ``env_id`` (the paper's scenario by default).

    :param env_id: a registered env id.
    :param policy_name: a baseline name.
    :param seed: the reset seed.
    :param env_kwargs: keywords for ``gym.make`` (``dt``, ``duration``, ``backlash``, ...).
    :param overrides: design constants to override.
    :return: ``trajectory`` (arrays, with ``adaptive`` per key of the adaptive state), ``metrics``,
        and ``backlash`` (the episode's actuator).
    """
    env = TrajectoryRecorder(gym.make(env_id, **(env_kwargs or {})))
    policy = make_policy(policy_name, env, **overrides)
    obs, _ = env.reset(seed=seed)
    adaptive: dict[str, list[np.ndarray]] = {}
    done = False
    while not done:
        action, _ = policy.predict(obs)
        for key, value in policy.adaptive_state().items():
            adaptive.setdefault(key, []).append(value)
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    trajectory = env.trajectory()
    adaptive_arrays = {key: np.array(values) for key, values in adaptive.items()}
    return {
        "trajectory": {**trajectory, "adaptive": adaptive_arrays},
        "metrics": episode_metrics(trajectory),
        "backlash": unwrap_tracking_env(env).backlash,
    }
