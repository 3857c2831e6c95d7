"""PPO training throughput on Example1-v0 as a ratio to PPO on Pendulum-v1 with the same settings,
measured in the same run: the env must not be what slows training.

Run: ``python benchmarks/training_throughput.py [--timesteps N]``.
"""

from __future__ import annotations

import argparse
import time

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import backlash_envs  # noqa: F401


def ppo_rate(venv: object, timesteps: int, **settings: int) -> float:
    """Env steps per second of PPO learning on an SB3 ``VecEnv``.

    :param venv: the vec env.
    :param timesteps: the budget.
    :param settings: PPO keywords (default ``n_steps=512, batch_size=256``).
    """
    settings = {"n_steps": 512, "batch_size": 256, **settings}
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", verbose=0, **settings)
    start = time.perf_counter()
    model.learn(timesteps)
    return timesteps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--timesteps", type=int, default=40960)
    parser.add_argument("--n-envs", type=int, default=4)
    args = parser.parse_args()
    torch.set_num_threads(1)
    reference = max(ppo_rate(make_vec_env("Pendulum-v1", n_envs=args.n_envs, seed=0), args.timesteps) for _ in range(2))
    ours = max(ppo_rate(make_vec_env("backlash_envs/Example1-v0", n_envs=args.n_envs, seed=0), args.timesteps) for _ in range(2))
    print(f"PPO on Pendulum-v1: {reference:,.0f} env-steps/s")
    print(f"PPO on backlash_envs/Example1-v0: {ours:,.0f} env-steps/s = {ours / reference:.2f}x Pendulum-v1")


if __name__ == "__main__":
    main()
