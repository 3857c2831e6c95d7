"""The supervisor's error bound of ``simplex_sac`` by its rule, on the validation list only: twice
the 99th percentile, over the learned agent's shipped seeds x the 50 validation scenarios, of each
episode's largest ``|e|`` on ``t >= 5`` s, rounded up to a multiple of 0.005 (in distribution the
learned policy keeps the wheel). ``agents/hyperparams/simplex_sac.yml`` holds the result.

Run: ``python -m agents.experiments.simplex_bound [--envs ID ...]``.
"""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.common.pretrained import load_pretrained, shipped_seeds, supervised_settings
from backlash_envs.rollout import run_batch
from backlash_envs.suites import make_suite

#: The rule's settling time (s), percentile, factor and rounding step.
SETTLED, PERCENTILE, FACTOR, STEP = 5.0, 99.0, 2.0, 0.005


def largest_errors(learned: str, env_id: str) -> np.ndarray:
    """Each validation episode's largest ``|e|`` on ``t >= SETTLED``, over every shipped seed of ``learned``.

    :param learned: the learned agent (``sac``).
    :param env_id: the task's base id.
    """
    suite = make_suite("validation")
    out = []
    for seed in shipped_seeds(learned, env_id):
        envs = gym.make_vec(env_id, num_envs=len(suite), vectorization_mode="vector_entry_point", **suite.env_kwargs)
        trajectory, metrics = run_batch(envs, load_pretrained(learned, env_id, seed), list(suite.seeds))
        settled = np.asarray(trajectory["t"]) >= SETTLED
        errors = np.abs(np.asarray(trajectory["e"])[settled])
        largest = np.where([m["diverged"] for m in metrics], np.inf, np.nanmax(errors, axis=0))
        out.append(largest)
    return np.concatenate(out)


def rule_bound(learned: str, env_id: str) -> tuple[float, float]:
    """``(percentile, bound)``: the rule's 99th percentile of the largest errors and the bound it gives.

    :param learned: the learned agent.
    :param env_id: the task's base id.
    """
    value = float(np.percentile(largest_errors(learned, env_id), PERCENTILE))
    return value, math.ceil(FACTOR * value / STEP - 1e-9) * STEP


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.experiments.simplex_bound", description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", nargs="+", default=["backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1"])
    args = parser.parse_args(argv)
    for env_id in args.envs:
        settings = supervised_settings("simplex_sac", env_id)
        learned = "sac" if settings is None else settings["learned"]
        value, bound = rule_bound(learned, env_id)
        current = None if settings is None else settings["bound"]
        print(f"{env_id}: 99th percentile of the largest |e| on t >= {SETTLED:g} s: {value:.4f}; bound {bound:.3f} (simplex_sac.yml: {current})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
