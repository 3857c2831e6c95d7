"""``ampc``'s training by DAgger (Ross et al., AISTATS 2011): ``nmpc`` as the teacher shadowing the learner (:class:`Shadowed`), the rounds' data (:func:`gather`), one run (:func:`train_ampc`) and a grid of seeds (:func:`train_ampc_grid`)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.model_files import METADATA_FILE, NETWORK_FILE
from agents.imitation.network import INPUTS, OUTPUTS, Network, features, fit
from agents.imitation.policy import NAME, LoadedApproximateMPC, choose_deadband, record_fingerprint
from backlash_envs.registration import randomized_id
from baselines.nmpc import NMPC
from baselines.policy import EnvFacts


class Shadowed(NMPC):
    """``nmpc`` as DAgger's teacher: each period it plans, records ``(features, its label)`` (its first
    planned output less ``u_hat``, or its command ``v`` with ``output="command"``) and then applies the
    learner's output on the rows not left to it (each row's period is the teacher's with probability
    ``beta``), so that its estimator follows the commands actually given.

    :param learner: the current network, or ``None`` (the teacher acts everywhere).
    :param beta: the share of periods the teacher acts in.
    :param rng: the generator of the mixture's draws.
    :param inputs: what the network reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    """

    def __init__(
        self,
        *args: Any,
        learner: Network | None,
        beta: float,
        rng: np.random.Generator,
        inputs: str = "estimates",
        output: str = "plan",
        **kwargs: Any,
    ) -> None:
        self.learner, self.beta, self.rng, self.kind = learner, beta, rng, (inputs, output)
        self.inputs: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        # This period's teacher output, the rows it acts in, and the learner's outputs (``None`` without one).
        self._first, self._teacher = np.zeros(0), np.zeros(0, dtype=bool)
        self._mine: np.ndarray | None = None
        super().__init__(*args, **kwargs)

    def required_entries(self) -> list[str]:
        return super().required_entries() + (["v_prev"] if self.kind[0] == "observation" else [])

    def planned(
        self, obs: dict[str, Any], x: np.ndarray, u: np.ndarray, d: np.ndarray, plan: np.ndarray, primed: np.ndarray, model: Any
    ) -> np.ndarray:
        try:
            plan = super().planned(obs, x, u, d, plan, primed, model)
        except np.linalg.LinAlgError:  # a singular step somewhere in the batch: row by row, no label where it fails
            plan = np.column_stack([self._row_plan(obs, x, u, d, plan, primed, model, i) for i in range(x.shape[1])])
        inputs = features(obs, x, u, d, self.facts.n, self.kind[0])
        self.inputs.append(inputs.astype(np.float32))
        self._first = plan[0].copy()
        self._teacher = np.ones(x.shape[1], dtype=bool) if self.learner is None else (self.rng.random(x.shape[1]) < self.beta) & np.isfinite(plan[0])
        self._mine = None if self.learner is None else self.learner(inputs)
        if self.kind[1] == "plan":
            self.labels.append((plan[0] - u).astype(np.float32))
            if self._mine is not None:
                plan = plan.copy()
                plan[0] = np.where(self._teacher, plan[0], np.clip(u + self._mine, self.u_low, self.u_high))
        return np.where(np.isfinite(plan), plan, u)

    def invert(self, u_d: Any, u: Any, v_prev: Any, xp: Any = np) -> Any:
        v = super().invert(u_d, u, v_prev, xp)
        if self.kind[1] == "command":  # the teacher's command is the label; the learner's is applied where it acts
            self.labels.append(np.where(np.isfinite(self._first), v, np.nan).astype(np.float32))
            if self._mine is not None:
                v = np.where(self._teacher, v, np.clip(self._mine, -self.facts.v_max, self.facts.v_max))
        return v

    def _row_plan(
        self, obs: dict[str, Any], x: np.ndarray, u: np.ndarray, d: np.ndarray, plan: np.ndarray, primed: np.ndarray, model: Any, i: int
    ) -> np.ndarray:
        # Row ``i``'s plan alone, or the shifted last plan with a first output of NaN (no label) where its step is singular.
        row = slice(i, i + 1)
        entries = {name: np.atleast_1d(value)[row] if np.ndim(value) else value for name, value in obs.items()}
        try:
            return super().planned(entries, x[:, row], u[row], d[row], plan[:, row], primed[row], tuple(m[:, row] for m in model))[:, 0]
        except np.linalg.LinAlgError:
            return np.concatenate([[np.nan], plan[2:, i], plan[-1:, i]])


def make_teacher(
    envs: Any, learner: Network | None, beta: float, rng: np.random.Generator, inputs: str = "estimates", output: str = "plan"
) -> Shadowed:
    """DAgger's teacher for ``envs``: ``nmpc`` with its preset, shadowing ``learner`` (:class:`Shadowed`).

    :param envs: the env it acts on.
    :param learner: the current network, or ``None``.
    :param beta: the teacher's share of the periods.
    :param rng: the mixture's generator.
    :param inputs: what the network reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    """
    from baselines.factory import _single_env, nominal_model, preset_constants

    facts = EnvFacts.of(envs)
    constants = preset_constants("nmpc", facts.task)
    teacher = Shadowed(
        facts,
        constants,
        *nominal_model(envs),
        x_limit=float(_single_env(envs).x_limit),
        learner=learner,
        beta=beta,
        rng=rng,
        inputs=inputs,
        output=output,
    )
    teacher.follow_episodes(envs)
    return teacher


def gather(
    env_id: str, seeds: list[int], learner: Network | None, beta: float, rng: np.random.Generator, inputs: str = "estimates", output: str = "plan"
) -> tuple[np.ndarray, np.ndarray, float]:
    """One round's data: ``nmpc`` shadowing the learner (or acting alone) on one episode per seed of
    the ``Randomized`` task.

    :param env_id: the task's base id.
    :param seeds: reset seeds (training seeds, below ``2**31``).
    :param learner: the current network, or ``None``.
    :param beta: the teacher's share of the periods.
    :param rng: the mixture's generator.
    :param inputs: what the network reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    :return: features, labels, and the share of episodes that diverged.
    """
    import gymnasium as gym

    from backlash_envs.rollout import run_batch

    envs = gym.make_vec(randomized_id(env_id), num_envs=len(seeds), vectorization_mode="vector_entry_point")
    teacher = make_teacher(envs, learner, beta, rng, inputs, output)
    trajectory, _ = run_batch(envs, teacher, seeds)
    steps = trajectory["length"]
    data, labels = np.stack(teacher.inputs), np.stack(teacher.labels)  # (T, rows, F), (T, rows)
    alive = np.arange(len(data))[:, None] < (steps[None, :] - 1)  # the periods of each row's own episode
    alive &= np.isfinite(labels)  # a period whose plan failed has no label
    return data[alive], labels[alive], float(trajectory["diverged"].mean())


#: The settings :func:`train_ampc` takes from ``agents/hyperparams/ampc.yml``, per task.
SETTINGS = ("rounds", "episodes", "beta", "hidden", "epochs", "inputs", "output")


def check_settings(rounds: int, episodes: int, beta: float, hidden: tuple[int, ...], epochs: int, inputs: str, output: str) -> None:
    """Refuse a training setting out of its range, in one line that names it.

    :raises ValueError: naming the setting and its range.
    """
    for name, value, low in (("rounds", rounds, 0), ("episodes", episodes, 1), ("epochs", epochs, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if isinstance(beta, bool) or not isinstance(beta, (int, float)) or not 0.0 <= beta <= 1.0:
        raise ValueError(f"beta must be a number in [0, 1] (the teacher's share of the periods), got {beta!r}")
    if not hidden or any(isinstance(width, bool) or not isinstance(width, (int, np.integer)) or width < 1 for width in hidden):
        raise ValueError(f"hidden must list one or more layer widths, each an integer >= 1, got {list(hidden)!r}")
    if inputs not in INPUTS:
        raise ValueError(f"inputs must be one of {', '.join(INPUTS)}, got {inputs!r}")
    if output not in OUTPUTS:
        raise ValueError(f"output must be one of {', '.join(OUTPUTS)}, got {output!r}")


def task_settings(env_id: str, path: str | Path | None = None) -> dict[str, Any]:
    """The training settings of ``env_id``'s task from ``agents/hyperparams/ampc.yml`` (or ``path``).

    :param env_id: a task's base or ``Randomized`` id.
    :param path: a YAML file of one's own, of the same layout.
    :raises ValueError: if the file does not set the task up, or names an unknown setting.
    """
    import yaml

    from agents.common.config import HYPERPARAMS_DIR
    from backlash_envs.registration import base_env_id

    source = Path(path) if path is not None else HYPERPARAMS_DIR / f"{NAME}.yml"
    task = base_env_id(env_id)
    settings = (yaml.safe_load(source.read_text()) or {}).get(task)
    if settings is None:
        raise ValueError(f"{source} sets no {NAME} up for {task}")
    unknown = sorted(set(settings) - set(SETTINGS))
    if unknown:
        raise ValueError(f"{source}: unknown {NAME} settings {unknown} for {task}; valid: {list(SETTINGS)}")
    return {**settings, "hidden": tuple(settings["hidden"])} if isinstance(settings.get("hidden"), list) else dict(settings)


def train_ampc_grid(
    env_id: str, seeds: list[int], out: str | Path, hyperparams: str | Path | None = None, command: str | None = None
) -> list[dict[str, Any]]:
    """``backlash train --algo ampc``: one run per seed into ``out/seed<k>``; a seed whose folder holds
    a network already is skipped.

    :param env_id: a task's base or ``Randomized`` id.
    :param seeds: the training seeds.
    :param out: the grid's folder.
    :param hyperparams: a settings file of one's own (default ``agents/hyperparams/ampc.yml``).
    :param command: the command line, kept in each run's metadata.
    :return: per seed ``seed``, ``out``, ``skipped`` and ``wall_time_s``.
    """
    from backlash_envs.suites import check_training_seed

    settings = task_settings(env_id, hyperparams)
    results = []
    for seed in seeds:
        check_training_seed(seed)
    for seed in seeds:
        folder = Path(out) / f"seed{seed}"
        if (folder / NETWORK_FILE).is_file():
            results.append({"seed": seed, "out": str(folder), "skipped": True, "wall_time_s": 0.0})
            continue
        begun = time.perf_counter()
        train_ampc(env_id, seed, folder, **settings, command=command)
        results.append({"seed": seed, "out": str(folder), "skipped": False, "wall_time_s": round(time.perf_counter() - begun, 1)})
    return results


def train_ampc(
    env_id: str,
    seed: int,
    out: str | Path,
    rounds: int = 4,
    episodes: int = 64,
    beta: float = 0.5,
    hidden: tuple[int, ...] = (128, 128),
    epochs: int = 30,
    validation_count: int | None = None,
    log: Any = print,
    command: str | None = None,
    inputs: str = "estimates",
    output: str = "plan",
) -> dict[str, Any]:
    """Train one ``ampc`` by DAgger (module docstring) and write its model folder to ``out``.

    :param env_id: a task's base or ``Randomized`` id.
    :param seed: the training seed (its episodes' reset seeds and the networks' initialisation).
    :param out: the model folder.
    :param rounds: DAgger rounds after the teacher's own (round 0).
    :param episodes: episodes gathered per round.
    :param beta: the teacher's share of the periods in the learner's rounds.
    :param hidden: the hidden layers' widths.
    :param epochs: passes over the data per round.
    :param validation_count: validation scenarios per round (default: the whole list).
    :param log: where each round's line goes.
    :param command: the command line, kept in the metadata.
    :param inputs: what the network reads (:data:`INPUTS`; ``observation``: an ablation).
    :param output: what it gives (:data:`OUTPUTS`; ``command``: an ablation).
    :return: the metadata written (the rounds' validation figures included).
    :raises ValueError: on a setting out of its range.
    """
    import gymnasium as gym

    from agents.training.model_selection import score_policy
    from backlash_envs.registration import base_env_id
    from backlash_envs.suites import TRAINING_SEED_LIMIT, check_training_seed

    task = base_env_id(env_id)
    seed = check_training_seed(seed)
    check_settings(rounds, episodes, beta, hidden, epochs, inputs, output)
    dt = EnvFacts.of(gym.make(task)).dt
    rng = np.random.default_rng([seed, 0x41AC])
    out = Path(out)
    partial = out.with_name(out.name + ".partial")
    partial.mkdir(parents=True, exist_ok=True)
    data, labels, network, curve, best = None, None, None, [], None
    begun = time.perf_counter()
    for round_ in range(rounds + 1):
        seeds = [int(s) for s in rng.integers(0, TRAINING_SEED_LIMIT, size=episodes)]
        clock = [time.perf_counter()]
        new_inputs, new_labels, diverged = gather(task, seeds, network, 1.0 if network is None else beta, rng, inputs, output)
        data = new_inputs if data is None else np.concatenate([data, new_inputs])
        labels = new_labels if labels is None else np.concatenate([labels, new_labels])
        clock.append(time.perf_counter())
        network = fit(
            data.astype(np.float64), labels.astype(np.float64), seed * 100 + round_, hidden, epochs, network, inputs=inputs, output=output, dt=dt
        )
        clock.append(time.perf_counter())
        figures = score_policy(LoadedApproximateMPC(network, task, {}), task, validation_count)
        clock.append(time.perf_counter())
        gathering, fitting, scoring = np.diff(clock)
        point = {"round": round_, "samples": len(labels), "gather_diverged": diverged, **figures, "seconds": clock[-1] - begun}
        curve.append(point)
        log(
            f"ampc {task} seed {seed} round {round_}: {len(labels):,} samples, validation rmse_ss IQM {figures['rmse_ss_iqm']:.3g}, "
            f"diverged {figures['diverged_rate']:.2f}; gather {gathering:.0f} s, fit {fitting:.0f} s, score {scoring:.0f} s"
        )
        if best is None or (figures["diverged_rate"], figures["rmse_ss_iqm"]) < (best[1]["diverged_rate"], best[1]["rmse_ss_iqm"]):
            best = (network, figures, round_)
    assert best is not None
    best[0].save(partial / NETWORK_FILE)
    metadata = {
        "algo": NAME,
        "task": task,
        "env_id": randomized_id(task),  # what it trained on, whichever id it was given
        "seed": seed,
        "teacher": "nmpc",
        "command": command,
        "wall_time_s": round(time.perf_counter() - begun, 1),
        "settings": {
            "rounds": rounds,
            "episodes": episodes,
            "beta": beta,
            "hidden": list(hidden),
            "epochs": epochs,
            "inputs": inputs,
            "output": output,
        },
        "selected_round": best[2],
        "validation": best[1],
        "curve": curve,
    }
    (partial / METADATA_FILE).write_text(json.dumps(metadata, indent=1) + "\n")
    choose_deadband(partial)
    metadata = record_fingerprint(partial)
    if out.exists():
        import shutil

        shutil.rmtree(out)
    partial.rename(out)  # the folder appears whole, or not at all
    return metadata
