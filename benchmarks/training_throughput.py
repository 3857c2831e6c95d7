"""Training throughput of every training path, on one core, in the same run, against SB3 with
0.1.0's settings.

- **Rates** (env steps per second of ``model.learn`` after a warm-up: ``learning_starts``, JAX's
  compilation; no validation): SB3's SAC with 0.1.0's settings (4 envs, 2 gradient steps per 4 env
  steps), SBX's SAC with the file's, SB3's PPO with 0.1.0's (8 envs of 1024-step rollouts, gSDE)
  and with the file's, SBX's PPO (no gSDE, which SBX lacks); and the compiled path's
  (``--backend jax``) over the same window.
- **Seeds in one program**: the compiled loop's wall time for ten seeds vmapped in one program, as
  ``backlash train --backend jax --seeds 0 ... 9`` runs them, against one seed's, the same steps per
  seed (targets, issue 48: PPO at most 3x, SAC at most 4x).
- **Whole runs** of the compiled path at the shipped budget: ``backlash train --backend jax`` as a
  new process (start-up, compilation with an empty cache, every validation point and the model
  folder included), against SB3's whole run estimated as the budget at its rate above (its
  start-up and validation left out: the ratio favours SB3).

Beside them, Pendulum-v1's step rate, by which every time is also given normalised to 60,000
steps/s (the guide's quiet-day machine). Run: ``python benchmarks/training_throughput.py [--steps N]
[--task Example1] [--seeds-only | --no-seeds]`` (about 15 minutes). Targets (issue 40): the compiled SAC's whole run at least
12x SB3's SAC of 0.1.0, PPO's at least 15x SB3's PPO of 0.1.0; normalised, a SAC run within 2
minutes and a PPO run within 30 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

from env_step_rate import step_rate

ENV = "backlash_envs/Example1Randomized-v1"
#: The guide's reference rate of Pendulum-v1, steps/s.
QUIET_DAY = 60_000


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
    from agents.common.config import load_config
    from agents.training.train import make_training_env, model_class_of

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


def compiled_wall(algo: str, steps: int, env_id: str = ENV, seeds: int = 1) -> float:
    """The wall time of ``steps`` env steps of each of ``seeds`` seeds of the compiled path's loop
    (``--backend jax``, the file's settings), vmapped over the seeds in one program as
    ``backlash train --seeds`` runs them, after a warm-up that compiles it; no validation, s.

    :param algo: ``sac`` or ``ppo``.
    :param steps: the timed env steps of each seed.
    :param env_id: the task.
    :param seeds: how many seeds the program runs.
    """
    import jax

    from agents.common.config import load_config
    from agents.compiled.run import learner

    algorithm, per_unit = learner(algo, load_config(algo, env_id, backend="jax"))
    state = jax.jit(jax.vmap(algorithm.init))(jax.vmap(jax.random.PRNGKey)(jax.numpy.arange(seeds, dtype=jax.numpy.uint32)))
    advance = jax.jit(jax.vmap(algorithm.advance, in_axes=(0, None, None)), donate_argnums=0)
    warm = max(1, -(-int(getattr(algorithm.settings, "learning_starts", 0)) // per_unit) + 1)
    count = max(1, steps // per_unit)
    state = jax.block_until_ready(advance(state, 0, warm))  # compiles it (the count is data)
    start = time.perf_counter()
    jax.block_until_ready(advance(state, warm, count))
    return time.perf_counter() - start


def compiled_rate(algo: str, steps: int, env_id: str = ENV) -> float:
    """Env steps per second of the compiled path's loop (one seed; :func:`compiled_wall`).

    :param algo: ``sac`` or ``ppo``.
    :param steps: the timed env steps.
    :param env_id: the task.
    """
    from agents.common.config import load_config
    from agents.compiled.run import learner

    _, per_unit = learner(algo, load_config(algo, env_id, backend="jax"))
    return max(1, steps // per_unit) * per_unit / compiled_wall(algo, steps, env_id)


def compiled_whole_run(algo: str, env_id: str, folder: str) -> float:
    """The wall time of ``backlash train --algo ALGO --env ENV --backend jax`` at the shipped budget,
    a new process on this core with an empty compilation cache, s.

    :param algo: ``sac`` or ``ppo``.
    :param env_id: the task.
    :param folder: a scratch folder (the model and the cache go there).
    """
    import subprocess
    import sys
    from pathlib import Path

    backlash = str(Path(sys.executable).parent / "backlash")
    environment = {**os.environ, "JAX_COMPILATION_CACHE_DIR": str(Path(folder) / f"cache-{algo}")}
    argv = [backlash, "train", "--algo", algo, "--env", env_id, "--backend", "jax", "--out", str(Path(folder) / algo), "--no-progress"]
    start = time.perf_counter()
    subprocess.run(argv, check=True, env=environment, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    import tempfile

    import torch

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=16384, help="timed env steps per SAC rate (PPO: 8x)")
    parser.add_argument("--seeds-only", action="store_true", help="only the ten seeds against one (a few minutes)")
    parser.add_argument("--no-seeds", action="store_true", help="leave the ten seeds out")
    parser.add_argument("--task", default="Example1", choices=("Example1", "RobotArm", "MotorArm"), help="the task of the whole runs")
    args = parser.parse_args()
    # One core for everything (torch, XLA's threads, the env), as a training run of a grid has.
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    torch.set_num_threads(1)
    pendulum = step_rate("Pendulum-v1", 20000)
    for algo, steps, limit in () if args.no_seeds else (("ppo", 8 * args.steps, 3.0), ("sac", args.steps, 4.0)):
        one, ten = compiled_wall(algo, steps), compiled_wall(algo, steps, seeds=10)
        print(
            f"compiled {algo.upper()}, 10 seeds in one program: {ten:.2f} s against one seed's {one:.2f} s for {steps:,} steps each "
            f"= {ten / one:.2f}x (target <= {limit:.0f}x: {'met' if ten / one <= limit else 'NOT met'})",
            flush=True,
        )
    if args.seeds_only:
        return
    rates = {
        "SB3 SAC, 0.1.0 settings (4 envs, 2 updates / 4 steps)": learn_rate("sac", args.steps, "sb3", n_envs=4, gradient_steps=2),
        "SBX SAC, the file's settings": learn_rate("sac", args.steps, "sbx"),
        "compiled SAC (--backend jax), the file's settings": compiled_rate("sac", args.steps),
        "SB3 PPO, 0.1.0 settings (8 envs x 1024 steps, gSDE)": learn_rate("ppo", 8 * args.steps, "sb3", n_envs=8, n_steps=1024),
        "SB3 PPO, the file's settings (32 envs x 256 steps, gSDE)": learn_rate("ppo", 8 * args.steps, "sb3"),
        "SBX PPO, the file's settings (no gSDE)": learn_rate("ppo", 8 * args.steps, "sbx"),
        "compiled PPO (--backend jax), the file's settings (gSDE)": compiled_rate("ppo", 8 * args.steps),
    }
    sac, ppo = rates["SB3 SAC, 0.1.0 settings (4 envs, 2 updates / 4 steps)"], rates["SB3 PPO, 0.1.0 settings (8 envs x 1024 steps, gSDE)"]
    print(f"Pendulum-v1 in the same run: {pendulum:,.0f} steps/s ({pendulum / QUIET_DAY:.2f}x the quiet day's 60,000)")
    for name, rate in rates.items():
        base = sac if "SAC" in name else ppo
        print(f"{name}: {rate:,.0f} env-steps/s = {rate / base:.2f}x SB3's {'SAC' if 'SAC' in name else 'PPO'} of 0.1.0")
    from agents.common.config import load_config

    env_id = f"backlash_envs/{args.task}Randomized-v1"
    with tempfile.TemporaryDirectory() as folder:
        for algo, base, target, limit in (("sac", sac, 12.0, 120.0), ("ppo", ppo, 15.0, 30.0)):
            budget = load_config(algo, env_id, backend="jax").n_timesteps
            wall = compiled_whole_run(algo, env_id, folder)
            ratio, normalised = budget / base / wall, wall * pendulum / QUIET_DAY
            print(
                f"compiled {algo.upper()} whole run on {args.task}, {budget:,} steps: {wall:.1f} s = {normalised:.1f} s normalised "
                f"(target {limit:.0f} s: {'met' if normalised <= limit else 'NOT met'}); SB3's of 0.1.0 at its rate: {budget / base:.0f} s; "
                f"{ratio:.1f}x (target {target:.0f}x: {'met' if ratio >= target else 'NOT met'})"
            )


if __name__ == "__main__":
    main()
