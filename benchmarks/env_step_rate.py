"""Step rate of each env through ``gym.make`` at default settings, as a ratio to Pendulum-v1.

Run: ``python benchmarks/env_step_rate.py``. Target (issue 2): Example1-v1 >= 1.0x Pendulum-v1.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from _timing import best_rate

import backlash_envs


def step_rate(env_id: str, steps: int) -> float:
    """Env steps per second under a fixed random action sequence, resets included.

    :param env_id: the env to time.
    :param steps: steps per timed run.
    """
    env = gym.make(env_id)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(env.action_space.low, env.action_space.high, (steps, 1)).astype(np.float32)

    def run() -> int:
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return steps

    return best_rate(run)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    reference = step_rate("Pendulum-v1", args.steps)
    print(f"Pendulum-v1: {reference:,.0f} steps/s")
    for env_id in backlash_envs.ENV_IDS:
        rate = step_rate(env_id, args.steps)
        print(f"{env_id}: {rate:,.0f} steps/s = {rate / reference:.2f}x Pendulum-v1")


if __name__ == "__main__":
    main()
