"""How far the told controllers stay behind their delay-free errors, and the predictor's own error (issue 53).

For each task, on the ``input_delay`` split's env (two periods) and the first ``--scenarios``
validation seeds: the rmse_ss IQM (a failed episode counting as +inf) of ``nmpc`` and ``scheme1_aw`` without the delay and of their told
versions with it, and the error of the predictor itself: the rms and the mean's magnitude (its bias), over each episode's
steady state, of the predicted ``x1`` for the moment a command lands against the ``x1`` the plant
reached then, their IQM over the episodes, for the nominal model's prediction
(:meth:`DelayPredictor.landing`) and for the corrected one that the controller is handed
(:meth:`DelayPredictor.corrected`).

Run: ``python benchmarks/delay_told.py [--scenarios 8] [--envs ...] [--delay K]``.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import gymnasium as gym
import numpy as np

from backlash_envs.metrics import T_SS
from backlash_envs.registration import ENV_IDS
from backlash_envs.rollout import run_episode
from backlash_envs.statistics import iqm
from backlash_envs.suites import OOD_SPLITS, held_out_seeds
from baselines import make_policy
from baselines.delay_predictor import DelayPredictor

#: The controllers and their told versions.
PAIRS = (("nmpc", "nmpc_told"), ("scheme1_aw", "scheme1_aw_told"))


def recorded_landings() -> dict[str, list[float]]:
    """Record every prediction's ``x1``, the model's and the corrected one, in the lists returned."""
    landings: dict[str, list[float]] = {"model": [], "corrected": []}
    corrected = DelayPredictor.corrected

    def recording(self: DelayPredictor, x: list[Any], obs: dict[str, Any], state: Any, xp: Any) -> list[Any]:
        out = corrected(self, x, obs, state, xp)
        landings["model"].append(float(x[0]))
        landings["corrected"].append(float(out[0]))
        return out

    DelayPredictor.corrected = recording  # type: ignore[method-assign]
    return landings


def rmse_ss_iqm(env_id: str, policy: str, seeds: tuple[int, ...], **env_kwargs: Any) -> float:
    """``policy``'s rmse_ss IQM on ``env_id`` with ``env_kwargs`` over ``seeds``.

    :param env_id: the env.
    :param policy: a baseline's name.
    :param seeds: the reset seeds.
    :param env_kwargs: the env's keywords.
    """
    env = gym.make(env_id, **env_kwargs)
    controller = make_policy(policy, env)
    metrics = [run_episode(env, controller, seed=seed)[1] for seed in seeds]
    return float(iqm([math.inf if m["failed"] else m["rmse_ss"] for m in metrics]))  # a failed episode counts as +inf


def prediction_error(env_id: str, seeds: tuple[int, ...], landings: dict[str, list[float]], **env_kwargs: Any) -> dict[str, tuple[float, float]]:
    """The IQM over ``seeds`` of the predictions' steady-state rms and mean error of ``x1``, under
    ``nmpc_told``: the model's and the corrected one's.

    :param env_id: the env.
    :param seeds: the reset seeds.
    :param landings: the recorded predictions (:func:`recorded_landings`).
    :param env_kwargs: the env's keywords, with ``input_delay``.
    """
    env = gym.make(env_id, **env_kwargs)
    controller, k = make_policy("nmpc_told", env), env_kwargs["input_delay"]
    errors: dict[str, list[tuple[float, float]]] = {key: [] for key in landings}
    for seed in seeds:
        for made in landings.values():
            made.clear()
        trajectory, _ = run_episode(env, controller, seed=seed)
        t, x1 = trajectory["t"], trajectory["x"][:, 0]
        for key, made in landings.items():
            at = np.arange(len(made) - k)  # the prediction made at observation j is for observation j + k
            steady = t[at + k] >= T_SS
            off = np.asarray(made)[at][steady] - x1[at + k][steady]
            errors[key].append((float(np.sqrt(np.mean(off**2))), abs(float(np.mean(off)))))
    return {key: (float(iqm([e[0] for e in pairs])), float(iqm([e[1] for e in pairs]))) for key, pairs in errors.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS))
    parser.add_argument("--scenarios", type=int, default=8, help="validation seeds per task")
    parser.add_argument(
        "--delay", type=int, default=OOD_SPLITS["input_delay"][0]["input_delay"], help="the loop's delay, periods (default: the split's)"
    )
    args = parser.parse_args()
    landings = recorded_landings()
    seeds = held_out_seeds("validation", args.scenarios)
    delayed = {**OOD_SPLITS["input_delay"][0], "input_delay": args.delay}
    for env_id in args.envs:
        randomized = env_id.replace("-v", "Randomized-v")
        errors = prediction_error(randomized, seeds, landings, **delayed)
        print(
            f"{env_id}: x1 at landing (input_delay={delayed['input_delay']}), rms and |mean| error: the model's "
            f"{errors['model'][0]:.3g}, {errors['model'][1]:.3g}; the corrected {errors['corrected'][0]:.3g}, {errors['corrected'][1]:.3g}"
        )
        for plain, told in PAIRS:
            alone = rmse_ss_iqm(randomized, plain, seeds, randomize=True)
            behind = rmse_ss_iqm(randomized, told, seeds, **delayed)
            print(f"  {plain} {alone:.3g} without the delay, {told} {behind:.3g} with it: {behind / alone:.2f}x")


if __name__ == "__main__":
    main()
