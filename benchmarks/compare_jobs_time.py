"""Where ``backlash compare``'s time goes: each of its job groups (one policy on one task, the seeds
of a shipped agent side by side, as the command runs them) timed alone in this process, and within
each group its runs (the paper's scenario, each split or batch of splits that share one env:
:func:`agents.evaluation.jobs.suite_batches`) and the agents' loading, beside Pendulum-v1's step
rate measured in the same run. Each group's time is printed as it ends, the tables at the end.

Run: ``python benchmarks/compare_jobs_time.py`` (the default compare's jobs: every task, every
default policy, the test split); ``--splits all`` for the full matrix, ``--envs``, ``--policies``,
``--scenarios`` as the command takes them. The sum is the compare's time on one worker without its
start-up and its tables; on two workers the longest groups bound the wall time. The process runs as
the compare's workers do, one thread per numeric library (:data:`agents.executors.THREAD_VARIABLES`):
under more, a policy's small matrices cost several times as much on a loaded machine.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from env_step_rate import step_rate

from agents.evaluation import jobs
from agents.evaluation.policies import spec_name
from agents.evaluation.settings import DEFAULT_SCENARIOS
from agents.executors import worker_threads
from backlash_envs.registration import ENV_IDS
from backlash_envs.suites import EVALUATION_SPLITS

#: The developers' quiet-day reference of Pendulum-v1's step rate (the README's wall-time targets).
REFERENCE_RATE = 60_000

#: Seconds of the group being timed, by run (``paper``, a split, splits joined by ``+``, ``loading``).
_RUNS: dict[str, float] = defaultdict(float)


def _timed(function: Callable[..., Any], label: Callable[..., str]) -> Callable[..., Any]:
    # ``function`` with its time added to _RUNS under the label of its arguments.
    def timed(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            _RUNS[label(*args, **kwargs)] += time.perf_counter() - start

    return timed


def _instrument() -> None:
    # The compare's own functions, each timed where evaluate_jobs calls it.
    jobs.load_job_agent = _timed(jobs.load_job_agent, lambda *args, **kwargs: "loading")
    jobs.run_paper_alone = _timed(jobs.run_paper_alone, lambda *args, **kwargs: "paper")
    jobs.run_suites = _timed(
        jobs.run_suites, lambda job, suites, *args, **kwargs: "+".join(suite.name for suite in suites) if len(suites) > 1 else ""
    )
    jobs.run_suite = _timed(jobs.run_suite, lambda env_id, spec, seed, suite, *args, **kwargs: suite.name)
    jobs.run_side_by_side = _timed(jobs.run_side_by_side, lambda env_id, suite, *args, **kwargs: suite.name)


def _as_a_worker() -> None:
    # This script again, with the thread variables the compare's workers get (a value set is kept):
    # the libraries read them when they load.
    if missing := worker_threads():
        os.environ.update(missing)
        os.execv(sys.executable, [sys.executable, *sys.argv])


def main() -> None:
    _as_a_worker()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS))
    parser.add_argument("--policies", nargs="+", help="default: the compare's default policies")
    parser.add_argument("--splits", nargs="+", default=["test"], help="held-out splits, or all")
    parser.add_argument("--scenarios", type=int, default=DEFAULT_SCENARIOS)
    args = parser.parse_args()
    splits = jobs.check_splits(list(EVALUATION_SPLITS) if args.splits == ["all"] else args.splits)
    pendulum = step_rate("Pendulum-v1", 20000)
    groups = jobs.group_jobs(jobs.plan_jobs(args.envs, args.policies, args.scenarios, splits))
    _instrument()
    seconds: dict[tuple[str, str], float] = {}
    runs: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    for group in groups:
        _RUNS.clear()
        start = time.perf_counter()
        jobs.evaluate_jobs(group)
        key = (group[0].env_id.split("/")[-1], spec_name(group[0].policy))
        seconds[key] = time.perf_counter() - start
        for run, value in _RUNS.items():
            if run:
                runs[key[1]][run] += value
        parts = ", ".join(f"{run} {value:.1f}" for run, value in _RUNS.items() if run)
        print(f"{key[0]} {key[1]}: {seconds[key]:.1f} s ({parts})", flush=True)
    total = sum(seconds.values())
    by_policy: dict[str, float] = defaultdict(float)
    for (_, policy), value in seconds.items():
        by_policy[policy] += value
    print(f"Pendulum-v1: {pendulum:,.0f} steps/s; {len(groups)} job groups, splits {', '.join(splits)}, {args.scenarios} scenarios each")
    print("| task | policy | seconds | share | at the reference speed |\n|---|---|---:|---:|---:|")
    for (task, policy), value in sorted(seconds.items(), key=lambda item: -item[1]):
        print(f"| {task} | {policy} | {value:.1f} | {value / total:.1%} | {value * pendulum / REFERENCE_RATE:.1f} |")
    names = list(dict.fromkeys(run for entry in runs.values() for run in entry))
    print("\nEvery task, seconds by run:\n\n| policy | " + " | ".join(names) + " | all |\n|---|" + "---:|" * (len(names) + 1))
    for policy, value in sorted(by_policy.items(), key=lambda item: -item[1]):
        print(f"| {policy} | " + " | ".join(f"{runs[policy].get(name, 0.0):.1f}" for name in names) + f" | {value:.1f} |")
    sums = [sum(entry.get(name, 0.0) for entry in runs.values()) for name in names]
    print("| every policy | " + " | ".join(f"{value:.1f}" for value in sums) + f" | {total:.1f} |")
    print(f"\nsum: {total:.0f} s here, {total * pendulum / REFERENCE_RATE:.0f} s at Pendulum-v1 = {REFERENCE_RATE:,} steps/s (one worker)")


if __name__ == "__main__":
    main()
