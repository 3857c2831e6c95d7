"""The native batched env and the batched baselines (issue 5), same run:

- Example1-v0 batched at N = 1024: env-steps/s, against Pendulum-v1 in a SyncVectorEnv of 16
  (targets: >= 1M env-steps/s and >= 20x);
- Scheme I's batched ``predict`` on 1024 observations (target <= 1 ms);
- PPO through the adapter against PPO on a DummyVecEnv of the same size (ratio printed).

Run: ``python benchmarks/vector_env_rate.py``.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import torch
from _timing import best_rate
from training_throughput import ppo_rate

import backlash_envs  # noqa: F401
from baselines import make_policy

ENV_ID = "backlash_envs/Example1-v0"


def vector_rate(env: gym.vector.VectorEnv, steps: int) -> float:
    """Env-steps per second of ``env`` under fixed random actions.

    :param env: the vector env.
    :param steps: vector steps per timed run.
    """
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (steps,) + env.action_space.shape).astype(np.float32)
    actions *= env.single_action_space.high[0]

    def run() -> int:
        for action in actions:
            env.step(action)
        return steps * env.num_envs

    return best_rate(run, repeats=3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--ppo-envs", type=int, default=16)
    args = parser.parse_args()
    torch.set_num_threads(1)

    pendulum = vector_rate(gym.make_vec("Pendulum-v1", num_envs=16, vectorization_mode="sync"), 500)
    batched = vector_rate(gym.make_vec(ENV_ID, num_envs=args.num_envs, vectorization_mode="vector_entry_point"), 100)
    print(f"Pendulum-v1, SyncVectorEnv of 16: {pendulum:,.0f} env-steps/s")
    print(f"{ENV_ID}, batched N={args.num_envs}: {batched:,.0f} env-steps/s = {batched / pendulum:.1f}x Pendulum (targets: >= 1,000,000 and >= 20x)")

    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    policy = make_policy("scheme1", env)
    batch = np.tile(obs, (1024, 1))
    rate = best_rate(lambda: [policy.predict(batch) for _ in range(100)] and 100)
    print(f"scheme1 predict on 1024 observations: {1e3 / rate:.3f} ms (target <= 1 ms)")

    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecMonitor

    from agents.rl.vec_env_adapter import NativeVecEnv

    timesteps = 64 * args.ppo_envs * 8
    settings = {"n_steps": 64, "batch_size": 1024, "n_epochs": 2}
    dummy = ppo_rate(make_vec_env(ENV_ID, n_envs=args.ppo_envs, seed=0), timesteps, **settings)
    native = ppo_rate(VecMonitor(NativeVecEnv(ENV_ID, args.ppo_envs)), timesteps, **settings)
    print(f"PPO, {args.ppo_envs} envs: DummyVecEnv {dummy:,.0f} env-steps/s, adapter {native:,.0f} env-steps/s = {native / dummy:.2f}x")


if __name__ == "__main__":
    main()
