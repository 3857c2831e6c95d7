"""How the ``nmpc`` presets were chosen: a grid of horizons and weights scored on the validation
list of a task (never the test list or a split's ranges), ranked by divergence, then rmse_ss IQM.

Run: ``python -m baselines.experiments.nmpc_tuning --env backlash_envs/Example1-v1`` (a few
minutes a task); ``--grid key=v1,v2 ...`` replaces the default grid; ``--preset --dt 0.005`` scores
the task's preset alone at another period (scaled to it, :func:`~baselines.presets.mpc_at_period`);
``--env-kwargs load_encoder=True`` on other env keywords; ``--policy adaptive_nmpc`` scores the adaptive MPC.
"""

from __future__ import annotations

import argparse
import ast
import itertools
import time
from typing import Any

import gymnasium as gym
import numpy as np

from backlash_envs.checks import check_choice
from backlash_envs.registration import DRIVE_SCENARIOS
from backlash_envs.rollout import run_batch
from backlash_envs.statistics import iqm
from backlash_envs.suites import make_suite
from baselines.factory import make_policy

#: The default grid (every combination is scored).
GRID: dict[str, tuple[Any, ...]] = {"horizon": (10, 20), "q_v": (0.0, 10.0, 100.0), "r_du": (1e-3, 1e-2, 1e-1), "d_gain": (0.3, 1.0)}
#: A drive's (:mod:`baselines.drive_mpc`), in its own 1 ms periods (a grid's values are the user's, not
#: scaled as a preset is): its EKF has no gain to choose, its model a rounding of the gap.
DRIVE_GRID: dict[str, tuple[Any, ...]] = {"horizon": (20, 30, 50), "q_v": (10.0,), "r_du": (0.3, 1.0, 3.0), "rounding": (1e-3,)}


def validation_score(
    env_id: str,
    count: int | None = None,
    dt: float | None = None,
    env_kwargs: dict[str, Any] | None = None,
    policy: str = "nmpc",
    **constants: Any,
) -> dict[str, float]:
    """``nmpc`` (or ``policy``) with ``constants`` on the validation list of ``env_id``'s task: rmse_ss
    IQM (a diverged episode counts as +inf), divergence rate, median tv_rate, wall time.

    :param env_id: a base id.
    :param count: scenarios (default: the whole list).
    :param dt: the env's control period (default: the id's); the presets follow it.
    :param env_kwargs: more env keywords (``load_encoder=True`` on the drive).
    :param policy: ``nmpc`` or ``adaptive_nmpc``.
    :param constants: :class:`~baselines.constants.NMPCConstants` fields.
    """
    suite = make_suite("validation", count, task=env_id)
    period: dict[str, Any] = {} if dt is None else {"dt": dt}
    envs = gym.make_vec(env_id, num_envs=len(suite), vectorization_mode="vector_entry_point", **suite.env_kwargs, **period, **(env_kwargs or {}))
    controller = make_policy(check_choice("policy", policy, ("nmpc", "adaptive_nmpc")), envs, **constants)
    start = time.perf_counter()
    trajectory, metrics = run_batch(envs, controller, list(suite.seeds))
    rmse = np.array([np.inf if m["diverged"] else m["rmse_ss"] for m in metrics])
    rates = np.array([np.inf if m["diverged"] else m["tv_rate"] for m in metrics])
    return {
        "rmse_ss_iqm": float(iqm(rmse)),
        "diverged_rate": float(np.mean([m["diverged"] for m in metrics])),
        "tv_rate_median": float(np.median(rates)),
        "seconds": time.perf_counter() - start,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--env", required=True, help="a base id, e.g. backlash_envs/Example1-v1")
    parser.add_argument("--count", type=int, help="validation scenarios (default: all 50)")
    parser.add_argument("--dt", type=float, help="the control period (default: the id's, 0.01); the presets follow it")
    parser.add_argument("--policy", default="nmpc", choices=("nmpc", "adaptive_nmpc"), help="the MPC scored (default nmpc)")
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="more env keywords, e.g. load_encoder=True")
    parser.add_argument("--grid", nargs="*", default=[], metavar="KEY=V1,V2", help="replace the grid's values of KEY")
    parser.add_argument("--preset", action="store_true", help="score the task's preset alone (at --dt, scaled to it), not a grid")
    args = parser.parse_args()
    env_kwargs = {key: ast.literal_eval(value) for key, _, value in (item.partition("=") for item in args.env_kwargs)}
    if args.preset:
        score = validation_score(args.env, args.count, args.dt, env_kwargs, args.policy)
        print("preset", {key: round(value, 6) for key, value in score.items()}, flush=True)
        return
    grid = dict(DRIVE_GRID if args.env in DRIVE_SCENARIOS else GRID)
    for item in args.grid:
        key, _, values = item.partition("=")
        grid[key] = tuple(ast.literal_eval(value) for value in values.split(","))
    rows = []
    for values in itertools.product(*grid.values()):
        constants = dict(zip(grid, values))
        score = validation_score(args.env, args.count, args.dt, env_kwargs, args.policy, **constants)
        rows.append((score["diverged_rate"], score["rmse_ss_iqm"], constants, score))
        print(constants, {key: round(value, 6) for key, value in score.items()}, flush=True)
    print("best:", min(rows, key=lambda row: row[:2])[2:])


if __name__ == "__main__":
    main()
