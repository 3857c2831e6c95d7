"""The native batched env and the batched baselines (issue 5), same run:

- Example1-v1 batched at N = 1024: env-steps/s, against Pendulum-v1 in a SyncVectorEnv of 16
  (targets: >= 1M env-steps/s and >= 20x);
- the same task and a randomised one (RobotArmRandomized-v1, the training task) as gymnax envs
  (``backlash_envs.gymnax``), 1024 envs under ``jit`` and ``vmap`` in a ``lax.scan``, against the
  NumPy batched env of the same task and run, in JAX's default float32 and in float64 (the NumPy
  env's precision): the kernel (``step_env``), the autoreset ``step`` and the compiled training
  loop's env step (targets, issue 48: the two steps with resets >= 3x in float32); and the two-mass drive
  (TwoMassDriveRandomized-v1), whose switch search runs only while some env of the batch has a switch;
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

ENV_ID = "backlash_envs/Example1-v1"
RANDOMIZED_ID = "backlash_envs/RobotArmRandomized-v1"
#: The task whose plant switches inside a period (its gap's contacts located in each RK4 step).
DRIVE_ID = "backlash_envs/TwoMassDriveRandomized-v1"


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


def gymnax_rates(env_id: str, num_envs: int, steps: int, x64: bool = False) -> dict[str, float]:
    """Env-steps per second of the gymnax env of ``env_id``: ``steps`` vmapped steps of ``num_envs``
    envs under fixed random actions in one jitted ``lax.scan``, compiled before the timing, for each
    of the three steps a loop takes: the kernel (``step_env``, no reset), gymnax's autoreset ``step``,
    and the compiled training loop's (``agents.compiled.common.EnvSteps.step``).

    :param env_id: the task.
    :param num_envs: the batch size.
    :param steps: steps per timed run (one ``lax.scan``).
    :param x64: float64 instead of JAX's default float32.
    """
    import jax

    from agents.compiled.common import EnvSteps
    from backlash_envs import gymnax

    with jax.enable_x64(x64):
        env, params = gymnax.make(env_id)
        _, start = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(jax.random.key(0), num_envs), params)
        unit = np.random.default_rng(0).uniform(-1.0, 1.0, (steps, num_envs, 1))
        loop = EnvSteps(env, params, num_envs)
        kernel = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
        autoreset = jax.vmap(env.step, in_axes=(0, 0, 0, None))
        steppers = {
            "step_env (kernel, no reset)": lambda key, state, action: kernel(jax.random.split(key, num_envs), state, action * params.v_max, params)[
                :3
            ],
            "step (autoreset)": lambda key, state, action: autoreset(jax.random.split(key, num_envs), state, action * params.v_max, params)[:3],
            "EnvSteps.step (compiled loop's)": lambda key, state, action: loop.step(key, state, action)[:3],
        }
        rates = {}
        for label, stepper in steppers.items():

            @jax.jit
            def run(state: object, key: object, stepper: object = stepper) -> object:
                # What a loop reads of a step, the observation and the reward, summed so that none is dropped.
                def body(carry: tuple, action: object) -> tuple:
                    state, key, total = carry
                    key, sub = jax.random.split(key)
                    obs, state, reward = stepper(sub, state, action)
                    return (state, key, total + reward + obs.sum(axis=-1)), None

                return jax.lax.scan(body, (state, key, jax.numpy.zeros(num_envs)), unit)[0][2]

            jax.block_until_ready(run(start, jax.random.key(1)))  # compile
            rates[label] = best_rate(lambda run=run: jax.block_until_ready(run(start, jax.random.key(2))).size * steps, repeats=5)
        return rates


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
    for env_id in (ENV_ID, RANDOMIZED_ID, DRIVE_ID):
        numpy_rate = (
            batched if env_id == ENV_ID else vector_rate(gym.make_vec(env_id, num_envs=args.num_envs, vectorization_mode="vector_entry_point"), 100)
        )
        if env_id != ENV_ID:
            print(f"{env_id}, batched N={args.num_envs}: {numpy_rate:,.0f} env-steps/s")
        for x64, label in ((False, "float32"), (True, "float64")):
            for step, rate in gymnax_rates(env_id, args.num_envs, 200, x64).items():
                target = " (target: >= 3x)" if not x64 and not step.startswith("step_env") else ""
                print(
                    f"{env_id}, gymnax N={args.num_envs} ({label}), {step}: {rate:,.0f} env-steps/s = {rate / numpy_rate:.1f}x the NumPy batched env{target}"
                )

    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    policy = make_policy("scheme1", env)
    batch = np.tile(obs, (1024, 1))
    rate = best_rate(lambda: [policy.predict(batch) for _ in range(100)] and 100)
    print(f"scheme1 predict on 1024 observations: {1e3 / rate:.3f} ms (target <= 1 ms)")

    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecMonitor

    from agents.common.vec_env_adapter import NativeVecEnv

    timesteps = 64 * args.ppo_envs * 8
    settings = {"n_steps": 64, "batch_size": 1024, "n_epochs": 2}
    dummy = ppo_rate(make_vec_env(ENV_ID, n_envs=args.ppo_envs, seed=0), timesteps, **settings)
    native = ppo_rate(VecMonitor(NativeVecEnv(ENV_ID, args.ppo_envs)), timesteps, **settings)
    print(f"PPO, {args.ppo_envs} envs: DummyVecEnv {dummy:,.0f} env-steps/s, adapter {native:,.0f} env-steps/s = {native / dummy:.2f}x")


if __name__ == "__main__":
    main()
