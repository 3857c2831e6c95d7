"""Training throughput, in env steps per second of learning, of the old and the new training path,
on one core, in the same run: SB3's SAC with the settings of 0.1.0 (4 envs, 2 gradient steps per 4
env steps), SB3's SAC with today's settings (16 envs, 8 gradient steps per 16: the same ratio of
updates to samples), SBX's SAC with them (the shipped path, ``agents/hyperparams/sac.yml``), and the
same for PPO (0.1.0's 8 envs of 1024-step rollouts, today's 32 of 256: the same samples and
updates per rollout; and SBX's PPO, without gSDE, which SBX lacks); beside Pendulum-v1's step rate, which says how fast this machine is (the results page's
reference machine: 103,269 steps/s).

What is timed is ``model.learn`` after the warm-up (SAC's ``learning_starts``, JAX's compilation),
on the native batched env of ``backlash_envs/Example1Randomized-v0`` with its normalisation, as
``backlash train`` builds it; the validation points are not part of it.

Run: ``python benchmarks/training_throughput.py [--steps N]`` (about 3 minutes). Target (issue 32):
the new SAC at least 4x SB3's SAC of 0.1.0.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

from env_step_rate import step_rate

ENV = "backlash_envs/Example1Randomized-v0"


def ppo_rate(venv: object, timesteps: int, **settings: int) -> float:
    """Env steps per second of SB3's PPO learning on an SB3 ``VecEnv`` (``vector_env_rate.py``'s adapter figure).

    :param venv: the vec env.
    :param timesteps: the budget.
    :param settings: PPO keywords (default ``n_steps=512, batch_size=256``).
    """
    from stable_baselines3 import PPO

    settings = {"n_steps": 512, "batch_size": 256, **settings}
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", verbose=0, **settings)
    start = time.perf_counter()
    model.learn(timesteps)
    return timesteps / (time.perf_counter() - start)


def learn_rate(algo: str, steps: int, backend: str, **overrides: int) -> float:
    """Env steps per second of ``model.learn(steps)`` after a warm-up, for the shipped settings of
    ``algo`` with ``overrides`` on ``backend``.

    :param algo: ``sac`` or ``ppo``.
    :param steps: the timed env steps.
    :param backend: ``sb3`` or ``sbx``.
    :param overrides: settings replaced (``n_envs`` or an algorithm's keyword).
    """
    from agents.rl.config import load_config
    from agents.rl.training import make_training_env, model_class_of

    config = load_config(algo, ENV, backend="sb3")
    n_envs = int(overrides.pop("n_envs", config.n_envs))
    # SBX has no gSDE: its PPO runs with a state-independent Gaussian (the shipped PPO stays on SB3).
    kwargs = {key: value for key, value in config.algo_kwargs.items() if not (backend == "sbx" and key in ("use_sde", "sde_sample_freq"))}
    config = dataclasses.replace(config, n_envs=n_envs, algo_kwargs=kwargs | overrides, backend=backend)
    venv = make_training_env(config, 0)
    cls, kwargs = model_class_of(algo, config)
    model = cls(config.policy, venv, seed=0, device="cpu", verbose=0, **kwargs)
    warm_up = int(kwargs.get("learning_starts", 0)) + 4 * n_envs * int(kwargs.get("n_steps", 64))
    model.learn(warm_up)
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def main() -> None:
    import torch

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=32768, help="timed env steps per SAC run (PPO: 8x)")
    args = parser.parse_args()
    # One core for everything (torch, XLA's threads, the env), as a training run of a grid has.
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    torch.set_num_threads(1)
    pendulum = step_rate("Pendulum-v1", 20000)
    rates = {
        "SB3 SAC, 0.1.0 settings (4 envs, 2 updates / 4 steps)": learn_rate("sac", args.steps, "sb3", n_envs=4, gradient_steps=2),
        "SB3 SAC, today's settings (16 envs, 8 updates / 16 steps)": learn_rate("sac", args.steps, "sb3"),
        "SBX SAC, today's settings (the shipped path)": learn_rate("sac", args.steps, "sbx"),
        "SB3 PPO, 0.1.0 settings (8 envs x 1024 steps, gSDE)": learn_rate("ppo", 8 * args.steps, "sb3", n_envs=8, n_steps=1024),
        "SB3 PPO, today's settings (32 envs x 256 steps, gSDE; the shipped path)": learn_rate("ppo", 8 * args.steps, "sb3"),
        "SBX PPO, today's settings (no gSDE)": learn_rate("ppo", 8 * args.steps, "sbx"),
    }
    sac, ppo = next(iter(rates.values())), rates["SB3 PPO, 0.1.0 settings (8 envs x 1024 steps, gSDE)"]
    for name, rate in rates.items():
        base = sac if "SAC" in name else ppo
        print(f"{name}: {rate:,.0f} env-steps/s = {rate / base:.2f}x SB3's {'SAC' if 'SAC' in name else 'PPO'} of 0.1.0")
    new_sac = rates["SBX SAC, today's settings (the shipped path)"] / sac
    new_ppo = rates["SB3 PPO, today's settings (32 envs x 256 steps, gSDE; the shipped path)"] / ppo
    print(f"new SAC / SB3 SAC of 0.1.0: {new_sac:.2f}x (target >= 4x): {'met' if new_sac >= 4 else 'NOT met'}")
    print(f"new PPO / SB3 PPO of 0.1.0: {new_ppo:.2f}x")
    print(f"Pendulum-v1 in the same run: {pendulum:,.0f} steps/s = {pendulum / 103269:.2f}x the results page's reference machine")


if __name__ == "__main__":
    main()
