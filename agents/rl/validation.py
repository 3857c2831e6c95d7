"""Learning curves and model selection on the ``validation`` list, never on ``test``.

Every ``interval`` env steps the model being trained acts on the validation scenarios of its task
(the native batched env, deterministic actions, the training run's current normalisation), and
the curve gains a point: env steps, rmse_ss IQM (a diverged episode counts as +inf), divergence
rate, median tv_rate. The best point's model is kept; it is the one a training run ships.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.rl.model_files import MODEL_FILE, STATS_FILE, write_normalization
from backlash_envs.registration import base_env_id
from backlash_envs.rollout import run_batch
from backlash_envs.statistics import iqm
from backlash_envs.suites import make_suite

CURVE_FILE = "learning_curve.csv"
CURVE_COLUMNS = ("timesteps", "rmse_ss_iqm", "diverged_rate", "tv_rate_median")


#: Env keywords that shape what an agent observes: its evaluation envs must have them too.
OBSERVATION_KEYS = ("history", "observe_u")


def observation_kwargs(env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The keywords of ``env_kwargs`` that shape the observation (:data:`OBSERVATION_KEYS`).

    :param env_kwargs: an agent's training keywords.
    """
    return {key: value for key, value in (env_kwargs or {}).items() if key in OBSERVATION_KEYS}


def score_policy(policy: Any, env_id: str, count: int | None = None, env_kwargs: dict[str, Any] | None = None) -> dict[str, float]:
    """A policy's figures on the validation list of ``env_id``'s task.

    :param policy: anything answering ``predict`` on a batch.
    :param env_id: a base or randomised id.
    :param count: scenarios (default: the whole list).
    :param env_kwargs: observation keywords of the policy (``history``, ``observe_u``).
    """
    suite = make_suite("validation", count)
    kwargs = {**suite.env_kwargs, **observation_kwargs(env_kwargs)}
    envs = gym.make_vec(base_env_id(env_id), num_envs=len(suite), vectorization_mode="vector_entry_point", **kwargs)
    trajectory, metrics = run_batch(envs, policy, list(suite.seeds))
    rmse = np.array([np.inf if m["diverged"] else m["rmse_ss"] for m in metrics])
    rates = np.array([np.inf if m["diverged"] else m["tv_rate"] for m in metrics])
    return {"rmse_ss_iqm": iqm(rmse), "diverged_rate": float(trajectory["diverged"].mean()), "tv_rate_median": float(np.median(rates))}


class ValidationCallback(BaseCallback):
    """Score the model on the validation list every ``interval`` steps; keep the best model.

    :param env_id: the id trained on.
    :param make_policy: ``model, venv -> policy`` with raw-observation ``predict`` (the normalisation applied).
    :param interval: env steps between points.
    :param best_dir: where the best model and its normalisation are saved.
    :param count: validation scenarios per point.
    :param env_kwargs: the run's env keywords (the observation ones are kept).
    :param after_point: called with the callback after each point reached during training (the run's checkpoint).
    """

    def __init__(
        self,
        env_id: str,
        make_policy: Any,
        interval: int,
        best_dir: Path,
        count: int | None = None,
        env_kwargs: dict[str, Any] | None = None,
        after_point: Any = None,
    ) -> None:
        super().__init__()
        self.after_point = after_point
        self.env_id, self.make_policy, self.interval, self.best_dir, self.count = env_id, make_policy, interval, Path(best_dir), count
        self.env_kwargs = observation_kwargs(env_kwargs)
        self.curve: list[dict[str, float]] = []
        self.best: dict[str, float] | None = None
        self._next = interval

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.interval
            self.evaluate()
            if self.after_point is not None:
                self.after_point(self)
        return True

    def _on_training_end(self) -> None:
        if not self.curve or self.curve[-1]["timesteps"] != self.num_timesteps:
            self.evaluate()

    def evaluate(self) -> None:
        """Add a point to the curve; save the model if it is the best so far (lowest IQM, then fewest divergences)."""
        point = {
            "timesteps": int(self.num_timesteps),
            **score_policy(self.make_policy(self.model, self.training_env), self.env_id, self.count, self.env_kwargs),
        }
        self.curve.append(point)
        # Written at every point, so a long run's progress can be read while it trains.
        self.write_curve(self.best_dir.parent)
        key = (point["diverged_rate"], point["rmse_ss_iqm"])
        if self.best is None or key < (self.best["diverged_rate"], self.best["rmse_ss_iqm"]):
            self.best = point
            shutil.rmtree(self.best_dir, ignore_errors=True)
            self.best_dir.mkdir(parents=True)
            self.model.save(self.best_dir / MODEL_FILE)
            write_normalization(self.training_env, self.best_dir / STATS_FILE)

    def write_curve(self, folder: Path) -> None:
        """Write ``learning_curve.csv``.

        :param folder: the model folder.
        """
        with open(Path(folder) / CURVE_FILE, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(CURVE_COLUMNS))
            writer.writeheader()
            writer.writerows(self.curve)


def read_curve(folder: str | Path) -> list[dict[str, float]]:
    """A model folder's learning curve.

    :param folder: the model folder.
    :raises FileNotFoundError: naming the file if it is missing.
    """
    path = Path(folder) / CURVE_FILE
    if not path.is_file():
        raise FileNotFoundError(f"learning curve missing: {path}")
    with open(path) as handle:
        return [{key: float(value) for key, value in row.items()} for row in csv.DictReader(handle)]
