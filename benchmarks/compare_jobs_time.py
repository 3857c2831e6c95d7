"""Where ``backlash compare``'s time goes: each of its job groups (one policy on one task, the seeds
of a shipped agent side by side, as the command runs them) timed alone in this process, beside
Pendulum-v1's step rate measured in the same run, with each group's share of the sum (each group's
time is printed as it ends, the tables at the end).

Run: ``python benchmarks/compare_jobs_time.py`` (the default compare's jobs: every task, every
default policy, the test split); ``--splits all`` for the full matrix, ``--envs``, ``--policies``,
``--scenarios`` as the command takes them. The sum is the compare's time on one worker without its
start-up and its tables; on two workers the longest groups bound the wall time.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

from env_step_rate import step_rate

from agents.evaluation.jobs import check_splits, evaluate_jobs, group_jobs, plan_jobs
from agents.evaluation.policies import spec_name
from agents.evaluation.settings import DEFAULT_SCENARIOS
from backlash_envs.registration import ENV_IDS
from backlash_envs.suites import EVALUATION_SPLITS

#: The developers' quiet-day reference of Pendulum-v1's step rate (the README's wall-time targets).
REFERENCE_RATE = 60_000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS))
    parser.add_argument("--policies", nargs="+", help="default: the compare's default policies")
    parser.add_argument("--splits", nargs="+", default=["test"], help="held-out splits, or all")
    parser.add_argument("--scenarios", type=int, default=DEFAULT_SCENARIOS)
    args = parser.parse_args()
    splits = check_splits(list(EVALUATION_SPLITS) if args.splits == ["all"] else args.splits)
    pendulum = step_rate("Pendulum-v1", 20000)
    groups = group_jobs(plan_jobs(args.envs, args.policies, args.scenarios, splits))
    seconds: dict[tuple[str, str], float] = {}
    for group in groups:
        start = time.perf_counter()
        evaluate_jobs(group)
        key = (group[0].env_id.split("/")[-1], spec_name(group[0].policy))
        seconds[key] = time.perf_counter() - start
        print(f"{key[0]} {key[1]}: {seconds[key]:.1f} s", flush=True)
    total = sum(seconds.values())
    by_policy: dict[str, float] = defaultdict(float)
    for (_, policy), value in seconds.items():
        by_policy[policy] += value
    print(f"Pendulum-v1: {pendulum:,.0f} steps/s; {len(groups)} job groups, splits {', '.join(splits)}, {args.scenarios} scenarios each")
    print("| task | policy | seconds | share | at the reference speed |\n|---|---|---:|---:|---:|")
    for (task, policy), value in sorted(seconds.items(), key=lambda item: -item[1]):
        print(f"| {task} | {policy} | {value:.1f} | {value / total:.1%} | {value * pendulum / REFERENCE_RATE:.1f} |")
    print("\n| policy, every task | seconds | share |\n|---|---:|---:|")
    for policy, value in sorted(by_policy.items(), key=lambda item: -item[1]):
        print(f"| {policy} | {value:.1f} | {value / total:.1%} |")
    print(f"\nsum: {total:.0f} s here, {total * pendulum / REFERENCE_RATE:.0f} s at Pendulum-v1 = {REFERENCE_RATE:,} steps/s (one worker)")


if __name__ == "__main__":
    main()
