"""The native batched env and the batched baselines (issue 5), same run:

- Example1-v0 batched at N = 1024: env-steps/s, against Pendulum-v1 in a SyncVectorEnv of 16
  (targets: >= 1M env-steps/s and >= 20x);
- the same task as a gymnax env (``backlash_envs.gymnax``), 1024 envs under ``jit`` and ``vmap``
  in a ``lax.scan``, against the NumPy batched env of the same run (target, issue 37: >= 5x), in
  JAX's default float32 and in float64 (the NumPy env's precision);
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


def gymnax_rate(num_envs: int, steps: int, x64: bool = False) -> float:
    """Env-steps per second of the gymnax env: ``steps`` jitted, vmapped steps of ``num_envs`` envs
    under fixed random actions (autoreset included), compiled before the timing.

    :param num_envs: the batch size.
    :param steps: steps per timed run (one ``lax.scan``).
    :param x64: float64 instead of JAX's default float32.
    """
    import jax

    from backlash_envs import gymnax

    with jax.enable_x64(x64):
        env, params = gymnax.make(ENV_ID)
        step = jax.vmap(env.step, in_axes=(0, 0, 0, None))
        _, state = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(jax.random.key(0), num_envs), params)
        actions = np.random.default_rng(0).uniform(-params.v_max, params.v_max, (steps, num_envs, 1))

        @jax.jit
        def run(state: object, key: object) -> object:
            def body(carry: tuple, action: object) -> tuple:
                state, key = carry
                key, sub = jax.random.split(key)
                _, state, reward, _, _ = step(jax.random.split(sub, num_envs), state, action, params)
                return (state, key), reward

            return jax.lax.scan(body, (state, key), actions)[1]

        jax.block_until_ready(run(state, jax.random.key(1)))  # compile
        return best_rate(lambda: jax.block_until_ready(run(state, jax.random.key(2))).size, repeats=5)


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
    for x64, label in ((False, "float32"), (True, "float64")):
        rate = gymnax_rate(args.num_envs, 200, x64)
        print(
            f"{ENV_ID}, gymnax N={args.num_envs} ({label}, jit + vmap): {rate:,.0f} env-steps/s = {rate / batched:.1f}x the NumPy batched env (target: >= 5x)"
        )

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
