"""Does a reward rank policies as the benchmark's table does? The rule of ``backlash compare``'s
``reward_ranking.md`` (:func:`agents.evaluation.tables.ranking_table`), on the validation list, where
v1's reward (:class:`backlash_envs.rewards.LogTrackingReward`) was chosen: of two policies on a task
where one has at most half the other's rmse_ss IQM (failures counted) and at most 1.5 times its
median tv_rate, the more accurate should earn the higher mean reward per step. Every default policy
of the compare (the told rows aside) and every shipped seed, on each task's ids of ``--version``
(v1's reward and uncertain plant, or v0's reward and exact plant), printed as the pairs, those the
reward orders the other way, and the smallest margin.

Run: ``python benchmarks/reward_ranking.py [--version v1|v0] [--reward v1|v0] [--scenarios 30]``
(about 20 minutes for 30 scenarios); ``--version v0 --reward v1`` is how v1's reward was chosen: on
v0's trajectories (the exact plant), v0's reward against v1's.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from agents.common.pretrained import shipped_seeds
from agents.evaluation.jobs import default_policies, load_job_agent, run_suite
from agents.evaluation.policies import spec_kind
from agents.evaluation.summary import scores
from agents.evaluation.tables import ranking_table
from backlash_envs.registration import ENV_IDS, VERSION_KWARGS, VERSIONS, versioned
from backlash_envs.rewards import LogTrackingReward
from backlash_envs.statistics import iqm
from backlash_envs.suites import make_suite
from baselines.factory import TOLD

#: Each version's reward.
VERSION_REWARDS = {version: VERSION_KWARGS[version].get("reward", LogTrackingReward()) for version in VERSIONS}


def figures(env_id: str, policy: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The figures the rule reads, as ``backlash compare``'s summary has them (failures as +inf)."""
    return {
        "env": env_id,
        "policy": policy,
        "split": "validation",
        "rmse_ss_iqm": float(iqm(np.concatenate(scores(rows, "rmse_ss")))),
        "tv_rate_median": float(np.median(np.concatenate(scores(rows, "tv_rate")))),
        "reward_mean": float(np.mean(np.concatenate(scores(rows, "reward")))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--version", default="v1", choices=VERSIONS, help="the ids' version: its reward and distribution")
    parser.add_argument("--reward", choices=VERSIONS, help="score with this version's reward instead (default: the ids' own)")
    parser.add_argument("--scenarios", type=int, default=30, help="validation scenarios per seed")
    args = parser.parse_args()
    suite = make_suite("validation", args.scenarios)
    reward = {} if args.reward is None else {"reward": VERSION_REWARDS[args.reward]}
    summary = []
    for task in ENV_IDS:
        env_id = versioned(task, args.version)
        for name in default_policies([task]):
            if name in TOLD:
                continue
            rows = []
            for seed in [None] if spec_kind(name) == "baseline" else shipped_seeds(name, task):
                _, metrics = run_suite(env_id, name, seed, suite, load_job_agent(name, task, seed), reward)
                rows += [{"seed": -1 if seed is None else seed, **m} for m in metrics]
            summary.append(figures(env_id, name, rows))
    print(ranking_table(summary, split="validation") or "no pair of the rule on the validation list")


if __name__ == "__main__":
    main()
