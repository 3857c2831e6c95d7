"""Run one episode of any policy that answers ``predict`` and return its trajectory and metrics."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from backlash_envs.metrics import T_SS, episode_metrics
from backlash_envs.wrappers import TrajectoryRecorder


def run_episode(env: gym.Env, policy: Any, seed: int | None = None, t_ss: float = T_SS) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """Roll ``policy`` out on ``env`` from ``reset(seed=seed)`` until the episode ends.

    :param env: a backlash env.
    :param policy: anything with SB3's ``predict(obs, state, episode_start, deterministic)``.
    :param seed: the reset seed.
    :param t_ss: start of the steady state for the metrics, s.
    :return: the trajectory (``t, x, obs, yr, e, u, v, diverged, reward``) and its metrics.
    """
    recorder = TrajectoryRecorder(env)
    obs, _ = recorder.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    state, start, done = None, np.array([True]), False
    while not done:
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        obs, _, terminated, truncated, _ = recorder.step(action)
        start, done = np.array([False]), terminated or truncated
    trajectory = recorder.trajectory()
    return trajectory, episode_metrics(trajectory, t_ss)
