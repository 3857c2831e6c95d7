"""Model selection while training: the model is scored on the validation list every ``interval``
steps (:func:`agents.training.model_selection.score_policy`) and the best one is kept. :class:`Validation`
does it for any loop (the compiled one, :mod:`agents.compiled.run`); :class:`ValidationCallback`
is it as SB3's callback."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from agents.common.model_files import MODEL_FILE, STATS_FILE, write_normalization
from agents.training import model_selection
from agents.training.model_selection import CURVE_COLUMNS, CURVE_FILE, observation_kwargs


class Validation:
    """Score a model on the validation list every ``interval`` steps; keep the best model.

    :param env_id: the id trained on.
    :param make_policy: ``model, normalizer -> policy`` with raw-observation ``predict`` (the normalisation applied).
    :param interval: env steps between points.
    :param best_dir: where the best model and its normalisation are saved.
    :param count: validation scenarios per point.
    :param env_kwargs: the run's env keywords (the observation ones are kept).
    :param export: ``model -> SB3 model`` that is scored and saved (a JAX model's torch twin;
        default: the model itself).
    :param tv_bound: a bound on a point's median tv_rate (1/s): a point within it beats every point
        past it (``None``: no bound; :class:`~agents.common.config.TrainingConfig`'s ``validation_tv_bound``).
    """

    def __init__(
        self,
        env_id: str,
        make_policy: Any,
        interval: int,
        best_dir: Path,
        count: int | None = None,
        env_kwargs: dict[str, Any] | None = None,
        export: Any = None,
        tv_bound: float | None = None,
    ) -> None:
        self.tv_bound = tv_bound
        self.export = export if export is not None else (lambda model: model)
        self.env_id, self.make_policy, self.interval, self.best_dir, self.count = env_id, make_policy, interval, Path(best_dir), count
        self.env_kwargs = observation_kwargs(env_kwargs)
        self.curve: list[dict[str, float]] = []
        self.best: dict[str, float] | None = None
        self._next = interval

    def due(self, num_timesteps: int) -> bool:
        """Whether a point is due at ``num_timesteps`` (the next one is then ``interval`` further).

        :param num_timesteps: the env steps trained.
        """
        if num_timesteps < self._next:
            return False
        self._next += self.interval
        return True

    def point(self, model: Any, normalizer: Any, num_timesteps: int) -> None:
        """Add a point to the curve; save the model if it is the best so far (fewest divergences, then
        within the tv bound, then the lowest IQM).

        :param model: the model in training.
        :param normalizer: its ``VecNormalize`` (or what reads as one).
        :param num_timesteps: the env steps trained.
        """
        figures = model_selection.score_policy(self.make_policy(model, normalizer), self.env_id, self.count, self.env_kwargs)
        self.record(model, normalizer, num_timesteps, figures)

    def record(self, model: Any, normalizer: Any, num_timesteps: int, figures: dict[str, float]) -> None:
        """Add a point of figures scored already (:func:`points`); save the model if it is the best so far.

        :param model: the model in training.
        :param normalizer: its ``VecNormalize`` (or what reads as one).
        :param num_timesteps: the env steps trained.
        :param figures: its validation figures (:func:`~agents.training.model_selection.score_policy`).
        """
        point = {"timesteps": int(num_timesteps), **figures}
        self.curve.append(point)
        # Written at every point, so a long run's progress can be read while it trains.
        self.write_curve(self.best_dir.parent)
        if self.best is None or self.rank(point) < self.rank(self.best):
            self.best = point
            shutil.rmtree(self.best_dir, ignore_errors=True)
            self.best_dir.mkdir(parents=True)
            self.export(model).save(self.best_dir / MODEL_FILE)
            write_normalization(normalizer, self.best_dir / STATS_FILE)

    def rank(self, point: dict[str, float]) -> tuple[float, bool, float]:
        """A point's place in the selection, lowest first: its divergence rate, whether its median
        tv_rate is past the bound, its rmse_ss IQM.

        :param point: a curve point.
        """
        past = self.tv_bound is not None and not point["tv_rate_median"] <= self.tv_bound
        return (point["diverged_rate"], past, point["rmse_ss_iqm"])

    def write_curve(self, folder: Path) -> None:
        """Write ``learning_curve.csv``.

        :param folder: the model folder.
        """
        with open(Path(folder) / CURVE_FILE, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(CURVE_COLUMNS))
            writer.writeheader()
            writer.writerows(self.curve)


def points(validations: list[Validation], models: list[Any], normalizers: list[Any], num_timesteps: int) -> None:
    """A point of each of several runs of one task and observation layout (the seeds of a compiled
    program), their policies scored side by side in one batched env
    (:func:`~agents.training.model_selection.score_policies`).

    :param validations: each run's validation.
    :param models: each run's model.
    :param normalizers: each run's normaliser.
    :param num_timesteps: the env steps every run trained.
    """
    first = validations[0]
    policies = [validation.make_policy(model, norm) for validation, model, norm in zip(validations, models, normalizers)]
    scored = model_selection.score_policies(policies, first.env_id, first.count, first.env_kwargs)
    for validation, model, norm, figures in zip(validations, models, normalizers, scored):
        validation.record(model, norm, num_timesteps, figures)


class ValidationCallback(Validation, BaseCallback):
    """:class:`Validation` as SB3's callback, on the model and envs it trains.

    :param env_id: the id trained on.
    :param make_policy: ``model, venv -> policy`` with raw-observation ``predict`` (the normalisation applied).
    :param interval: env steps between points.
    :param best_dir: where the best model and its normalisation are saved.
    :param count: validation scenarios per point.
    :param env_kwargs: the run's env keywords (the observation ones are kept).
    :param after_point: called with the callback after each point reached during training (the run's checkpoint).
    :param export: ``model -> SB3 model`` that is scored and saved (a JAX model's torch twin;
        default: the model itself).
    :param tv_bound: :class:`Validation`'s.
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
        export: Any = None,
        tv_bound: float | None = None,
    ) -> None:
        BaseCallback.__init__(self)
        Validation.__init__(self, env_id, make_policy, interval, best_dir, count, env_kwargs, export, tv_bound)
        self.after_point = after_point

    def _on_step(self) -> bool:
        if self.due(self.num_timesteps):
            self.evaluate()
            if self.after_point is not None:
                self.after_point(self)
        return True

    def _on_training_end(self) -> None:
        if not self.curve or self.curve[-1]["timesteps"] != self.num_timesteps:
            self.evaluate()

    def evaluate(self) -> None:
        """Add a point at the model's step (:meth:`Validation.point`)."""
        self.point(self.model, self.training_env, self.num_timesteps)
