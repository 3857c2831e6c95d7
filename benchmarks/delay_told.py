"""Why ``nmpc_told`` stays behind its delay-free error where ``scheme1_aw_told`` does not (issue 53).

For each task, on the ``input_delay`` split's env (two periods) and the first ``--scenarios``
validation seeds: the rmse_ss IQM (a failed episode counting as +inf) of ``nmpc`` and ``scheme1_aw`` without the delay and of their told
versions with it, and the error of the predictor itself: the rms, over each episode's steady state,
of the model's predicted ``x1`` for the moment a command lands (:meth:`DelayPredictor.landing`)
against the ``x1`` the plant reached then, its IQM over the episodes. A told controller can track
no better than the prediction it acts on, so the predictor's error, set against each controller's
delay-free error, says which of them a delay can cost anything.

Run: ``python benchmarks/delay_told.py [--scenarios 8] [--envs ...]``.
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


def recorded_landings() -> list[float]:
    """Record every prediction of :meth:`DelayPredictor.landing` (its ``x1``) in the list returned."""
    landings: list[float] = []
    landing = DelayPredictor.landing

    def recording(self: DelayPredictor, obs: dict[str, Any], state: Any, xp: Any) -> list[Any]:
        x = landing(self, obs, state, xp)
        landings.append(float(x[0]))
        return x

    DelayPredictor.landing = recording  # type: ignore[method-assign]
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


def prediction_error(env_id: str, seeds: tuple[int, ...], landings: list[float], **env_kwargs: Any) -> float:
    """The IQM over ``seeds`` of the predictor's steady-state rms error of ``x1``, under ``nmpc_told``.

    :param env_id: the env.
    :param seeds: the reset seeds.
    :param landings: the recorded predictions (:func:`recorded_landings`).
    :param env_kwargs: the env's keywords, with ``input_delay``.
    """
    env = gym.make(env_id, **env_kwargs)
    controller, k = make_policy("nmpc_told", env), env_kwargs["input_delay"]
    errors = []
    for seed in seeds:
        landings.clear()
        trajectory, _ = run_episode(env, controller, seed=seed)
        t, x1 = trajectory["t"], trajectory["x"][:, 0]
        made = np.arange(len(landings) - k)  # the prediction made at observation j is for observation j + k
        steady = t[made + k] >= T_SS
        predicted = np.asarray(landings)[made]
        errors.append(np.sqrt(np.mean((predicted[steady] - x1[made + k][steady]) ** 2)))
    return float(iqm(errors))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS))
    parser.add_argument("--scenarios", type=int, default=8, help="validation seeds per task")
    args = parser.parse_args()
    landings = recorded_landings()
    seeds = held_out_seeds("validation", args.scenarios)
    delayed = dict(OOD_SPLITS["input_delay"][0])
    for env_id in args.envs:
        randomized = env_id.replace("-v", "Randomized-v")
        predictor = prediction_error(randomized, seeds, landings, **delayed)
        print(f"{env_id}: the predictor's x1 error at landing (input_delay={delayed['input_delay']}): {predictor:.3g}")
        for plain, told in PAIRS:
            alone = rmse_ss_iqm(randomized, plain, seeds, randomize=True)
            behind = rmse_ss_iqm(randomized, told, seeds, **delayed)
            print(
                f"  {plain} {alone:.3g} without the delay, {told} {behind:.3g} with it: {behind / alone:.2f}x;"
                f" the predictor's error is {predictor / alone:.2f}x {plain}'s delay-free error"
            )


if __name__ == "__main__":
    main()
