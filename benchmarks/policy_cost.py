"""Cost of Scheme I's ``predict``: one observation (target <= 30 us), ``memberships=5`` (15,625 rules
for Z_2) against 3 (729 rules) (target <= 1.5x), a batch of 1024 observations (target <= 1 ms), and
the saturation-aware ``scheme1_aw`` against ``scheme1`` on one observation (target <= 1.5x); and
``nmpc`` (issue 33) per control step in a closed loop on each task, its median and 99th percentile
(target: the median within the control period, 10 ms), with ``nmpc_told`` on the 2-period delay,
and ``adaptive_nmpc`` (issue 38) on the ``plant_mismatch`` split's model error (target: the median
within half the period, 5 ms, on a machine where Pendulum-v1 steps 60,000 times a second: each MPC
cost is also printed scaled to that rate, measured in the same run); and the shipped ``ampc``
(issue 41, seed 0) in the same loop, against ``nmpc``'s median (target: at most 1/20 of it).
Printed beside the cost of one env step measured in the same run, for scale.

Run: ``python benchmarks/policy_cost.py``.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
from _timing import best_rate
from env_step_rate import step_rate

import backlash_envs  # noqa: F401
from agents import load_pretrained
from backlash_envs.suites import OOD_SPLITS
from baselines import make_policy
from baselines.fuzzy_backstepping import make_fuzzy_system

ENV_ID = "backlash_envs/Example1-v1"
#: Pendulum-v1's step rate on the machine the wall-time targets are set for.
REFERENCE_RATE = 60_000


def cost_us(call, repeats: int) -> float:
    """Best per-call cost in microseconds.

    :param call: the workload.
    :param repeats: calls per timed run.
    """

    def run() -> int:
        for _ in range(repeats):
            call()
        return repeats

    return 1e6 / best_rate(run)


def main() -> None:
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    action = np.array([1.0], dtype=np.float32)
    step = cost_us(lambda: env.step(action) if env.unwrapped.episode_steps < 1900 else env.reset(), 20000)
    costs = {}
    for memberships in (3, 5):
        policy = make_policy("scheme1", env, memberships=memberships)
        rules = make_fuzzy_system(policy.facts.n, memberships).n_rules
        costs[memberships] = cost_us(lambda policy=policy: policy.predict(obs), 20000)
        print(f"scheme1 predict, one observation, memberships={memberships} ({rules} rules for Z_2): {costs[memberships]:.1f} us")
    print(f"memberships=5 / memberships=3: {costs[5] / costs[3]:.2f}x (target <= 1.5x)")
    robust = make_policy("scheme1_aw", env)
    robust_cost = cost_us(lambda: robust.predict(obs), 20000)
    print(f"scheme1_aw predict, one observation: {robust_cost:.1f} us = {robust_cost / costs[3]:.2f}x scheme1 (target <= 1.5x)")
    print(f"one env step of {ENV_ID} in the same run: {step:.1f} us; scheme1 predict = {costs[3] / step:.2f}x an env step")
    batch = np.tile(obs, (1024, 1))
    policy = make_policy("scheme1", env)
    batch_cost = cost_us(lambda: policy.predict(batch), 200)
    print(f"scheme1 predict, batch of 1024: {batch_cost / 1000:.3f} ms (target <= 1 ms); {batch_cost / 1024 / costs[3]:.3f}x the single cost per row")
    mismatch = OOD_SPLITS["plant_mismatch"][0]
    pendulum = step_rate("Pendulum-v1", 20000)
    scale = pendulum / REFERENCE_RATE  # a cost on this machine, times this, is the reference machine's
    print(f"Pendulum-v1 in the same run: {pendulum:,.0f} steps/s = {pendulum / REFERENCE_RATE:.2f}x the reference {REFERENCE_RATE:,} steps/s")
    for task in ("Example1-v1", "RobotArm-v1", "MotorArm-v1"):
        # Alternated, three loops each, so that a slower minute of the machine falls on both.
        mpc, learned, p99 = [], [], []
        for _ in range(3):
            mpc.append(loop_cost(f"backlash_envs/{task}", "nmpc", {})[0])
            median, tail = loop_cost(f"backlash_envs/{task}", "ampc", {}, build=lambda env, task=task: load_pretrained("ampc", task, 0).for_env(env))
            learned.append(median)
            p99.append(tail)
        ratio = float(np.median(mpc)) / float(np.median(learned))
        print(
            f"ampc (seed 0) on {task}, one env, per control step: median {np.median(learned) * 1e3:.1f} us, 99th percentile "
            f"{np.median(p99) * 1e3:.1f} us; nmpc's median {np.median(mpc) * 1e3:.0f} us, alternated with it in the same run: "
            f"ampc = 1/{ratio:.1f} of it (target <= 1/20)"
        )
    for task in ("Example1-v1", "RobotArm-v1", "MotorArm-v1"):
        for name, kwargs, target in (("nmpc", {}, 10), ("nmpc_told", {"input_delay": 2}, 10), ("adaptive_nmpc", mismatch, 5)):
            median, p99 = loop_cost(f"backlash_envs/{task}", name, kwargs)
            where = " (input_delay=2)" if name == "nmpc_told" else " (plant_mismatch)" if kwargs else ""
            print(
                f"{name} on {task}{where}, one env, per control step: median {median:.2f} ms ({median * scale:.2f} ms at the reference rate), "
                f"99th percentile {p99:.2f} ms (target: median <= {target} ms{', the period' if target == 10 else ', half the period'})"
            )


def loop_cost(env_id: str, name: str, env_kwargs: dict, steps: int = 2000, build=None) -> tuple[float, float]:
    """Median and 99th percentile of one ``predict`` in a closed loop over the paper's scenario, ms.

    :param env_id: the task.
    :param name: the policy (a baseline's name, unless ``build`` is given).
    :param env_kwargs: env keywords.
    :param steps: control steps timed.
    :param build: ``env -> policy``, for a policy that is not a baseline.
    """
    env = gym.make(env_id, **env_kwargs)
    policy = make_policy(name, env) if build is None else build(env)
    obs, _ = env.reset(seed=0)
    times = []
    for _ in range(steps):
        start = time.perf_counter()
        action, _ = policy.predict(obs)
        times.append(time.perf_counter() - start)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset()
    return 1e3 * float(np.median(times)), 1e3 * float(np.percentile(times, 99))


if __name__ == "__main__":
    main()
