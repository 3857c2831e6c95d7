"""Step rate of each env through ``gym.make`` at default settings, as a ratio to Pendulum-v1.

Run: ``python benchmarks/env_step_rate.py``. Target (issue 53): every env >= 1.15x Pendulum-v1 (the
single env, the path of a user's own loop and of SB3's DummyVecEnv). The envs are timed in
interleaved rounds, each env's best round kept, so that a machine whose load changes during the run
slows every env alike rather than the one timed at that moment.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from _timing import best_rate

import backlash_envs

#: The reference env, timed in the same rounds.
REFERENCE = "Pendulum-v1"


def stepper(env_id: str, steps: int) -> Callable[[], int]:
    """A run of ``steps`` steps of ``env_id`` under a fixed random action sequence, resets included,
    for :func:`best_rate` (each call returns its steps).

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

    return run


def step_rate(env_id: str, steps: int, repeats: int = 5) -> float:
    """One env's best rate over ``repeats`` runs of ``steps`` steps (the other scripts' reference rate).

    :param env_id: the env to time.
    :param steps: steps per run.
    :param repeats: runs.
    """
    return best_rate(stepper(env_id, steps), repeats)


def step_rates(env_ids: list[str], steps: int, rounds: int) -> dict[str, float]:
    """Each env's best rate over ``rounds`` interleaved rounds of ``steps`` steps.

    :param env_ids: the envs to time.
    :param steps: steps per round.
    :param rounds: rounds per env.
    """
    runs = {env_id: stepper(env_id, steps) for env_id in env_ids}
    best = dict.fromkeys(env_ids, 0.0)
    for _ in range(rounds):
        for env_id, run in runs.items():
            best[env_id] = max(best[env_id], best_rate(run, repeats=1))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=4000, help="steps per round")
    parser.add_argument("--rounds", type=int, default=25, help="interleaved rounds per env")
    args = parser.parse_args()
    rates = step_rates([REFERENCE, *backlash_envs.ENV_IDS], args.steps, args.rounds)
    reference = rates.pop(REFERENCE)
    print(f"{REFERENCE}: {reference:,.0f} steps/s")
    for env_id, rate in rates.items():
        print(f"{env_id}: {rate:,.0f} steps/s = {rate / reference:.2f}x {REFERENCE}")


if __name__ == "__main__":
    main()
