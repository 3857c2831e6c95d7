"""Learning curves of the shipped agents on the validation list, per task: the rmse_ss IQM against
env steps and against wall time (each run's ``wall_time_s`` spread evenly along its steps: the
validation points cost the same each), the mean over training seeds with a 95 % bootstrap interval across seeds, and the
classical controllers (and each residual agent's base) as horizontal lines at their own
validation IQM. The table gives each agent's last point, its shipped (best) point, and for a
residual agent its worst point over every seed as a multiple of its base's IQM: whether learning
ever undid the base ("safe learning").

Run: ``python -m agents.evaluation.learning_curves --out DIR`` (writes ``learning_curves_<task>.png`` and
``learning_curves.md``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from scipy import stats

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.common.config import AGENT_NAMES as _ALL_AGENTS
from agents.common.config import RESIDUAL_AGENTS
from agents.common.model_files import trained_seeds
from agents.common.names import IMITATION_AGENTS
from agents.common.pretrained import pretrained_folder, shipped_seeds
from agents.evaluation.residual_table import base_of
from agents.training.model_selection import read_curve, score_policy
from backlash_envs.registration import ENV_IDS
from baselines import make_policy
from baselines.experiments.output_dir import prepare_output_dir

#: The agents whose curve is one of env steps (an imitation agent's is one of DAgger rounds, in its metadata).
AGENT_NAMES = tuple(name for name in _ALL_AGENTS if name not in IMITATION_AGENTS)

#: The controllers drawn as horizontal lines.
REFERENCES = ("scheme1_aw", "pid")


def curves(env_id: str, beside: str | Path | None = None) -> dict[str, dict[str, np.ndarray]]:
    """Per shipped agent: ``timesteps``, per-seed IQMs (seeds x points), their mean and 95 % interval;
    with ``beside``, also each grid ``beside/<algo>-<Task>`` found there (``backlash train --seeds``),
    named by its algorithm and training path (``ppo, jax``), unless it is the shipped agent's own
    runs (every seed's metadata the same).

    :param env_id: the task.
    :param beside: a folder of retrained grids.
    """
    sources = {name: {seed: pretrained_folder(name, env_id, seed) for seed in shipped_seeds(name, env_id)} for name in AGENT_NAMES}
    if beside is not None:
        for name in AGENT_NAMES:
            grid = Path(beside) / f"{name}-{env_id.split('/')[-1].rsplit('-', 1)[0]}"
            folders = {seed: grid / f"seed{seed}" for seed in trained_seeds(grid)}
            # A grid that ships (the same runs, seed for seed) is already drawn as the shipped agent.
            shipped = sources[name]
            if folders and not (
                set(folders) == set(shipped) and all(read_metadata(folders[seed]) == read_metadata(shipped[seed]) for seed in folders)
            ):
                sources[f"{name}, {read_metadata(next(iter(folders.values()))).get('backend', 'sb3')}"] = folders
    return {name: _curve(name, env_id, folders) for name, folders in sources.items() if folders}


def _curve(name: str, env_id: str, by_seed: dict[int, Any]) -> dict[str, np.ndarray]:
    """One agent's curve over its seeds' model folders (see :func:`curves`).

    :param name: the agent's name.
    :param env_id: the task.
    :param by_seed: seed -> model folder.
    """
    seeds, folders = list(by_seed), list(by_seed.values())
    per_seed = [read_curve(folder) for folder in folders]
    every = np.array([point["rmse_ss_iqm"] for curve in per_seed for point in curve])
    best = np.array([min(point["rmse_ss_iqm"] for point in curve) for curve in per_seed])
    # Seeds may validate at different steps (another budget; a resumed on-policy run ends on its own
    # rollout boundary): the curve keeps the steps they share, then each seed's last point as the end.
    by_step = [{point["timesteps"]: point["rmse_ss_iqm"] for point in curve} for curve in per_seed]
    shared = sorted(set.intersection(*(set(points) for points in by_step)))
    if not shared:
        raise ValueError(f"the seeds {seeds} of {name} on {env_id} share no validation point: train them with one budget")
    rows = [[points[step] for step in shared] for points in by_step]
    ends = [curve[-1] for curve in per_seed]
    if any(end["timesteps"] != shared[-1] for end in ends):
        shared.append(max(end["timesteps"] for end in ends))
        rows = [row + [end["rmse_ss_iqm"]] for row, end in zip(rows, ends)]
    steps, values = np.array(shared), np.array(rows)
    low, high = values.min(axis=0), values.max(axis=0)
    if len(seeds) > 1 and np.isfinite(values).all():
        result = stats.bootstrap(
            (values,), np.mean, axis=0, n_resamples=2000, confidence_level=0.95, method="percentile", random_state=np.random.default_rng(0)
        )
        low, high = result.confidence_interval.low, result.confidence_interval.high
    # Seconds per env step of each seed's run (its metadata's wall time, validation included; a
    # program that trained several seeds at once on one core counts its share).
    runs = [read_metadata(folder) for folder in folders]
    pace = float(np.mean([run["wall_time_s"] / len(run.get("trained_with_seeds", [0])) / run["timesteps"] for run in runs]))
    return {
        "timesteps": steps,
        "minutes": steps * pace / 60.0,
        "values": values,
        "mean": values.mean(axis=0),
        "low": low,
        "high": high,
        "seeds": np.array(seeds),
        "best": best,
        "worst": np.array(every.max()),
    }


def read_metadata(folder: Path) -> dict[str, Any]:
    """A model folder's ``metadata.json``.

    :param folder: the folder.
    """
    import json

    return json.loads((Path(folder) / "metadata.json").read_text())


def reference_levels(env_id: str, names: tuple[str, ...] = REFERENCES) -> dict[str, float]:
    """Each controller's rmse_ss IQM on the same validation list.

    :param env_id: the task.
    :param names: the controllers (default: :data:`REFERENCES`).
    """
    return {name: float(score_policy(make_policy(name, gym.make(env_id)), env_id)["rmse_ss_iqm"]) for name in names}


def plot(env_id: str, data: dict[str, dict[str, np.ndarray]], levels: dict[str, float], path: Path) -> Path:
    """Draw the curves of one task.

    :param env_id: the task.
    :param data: from :func:`curves`.
    :param levels: from :func:`reference_levels`.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(14, 5.5), dpi=100)
    axes = figure.subplots(1, 2, sharey=True)
    for axis, key, label in ((axes[0], "timesteps", "env steps"), (axes[1], "minutes", "wall time of one run, minutes (one core)")):
        for name, curve in data.items():
            line = axis.semilogy(curve[key], curve["mean"], lw=1.5, label=f"{name} ({len(curve['seeds'])} seeds)")[0]
            axis.fill_between(curve[key], curve["low"], curve["high"], color=line.get_color(), alpha=0.2, lw=0)
        for k, (name, level) in enumerate(levels.items()):
            axis.axhline(level, color=f"C{7 + k}", ls="--", lw=1.2, label=f"{name} (controller)")
        axis.set_xlabel(label)
        axis.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("validation rmse_ss IQM (diverged = inf)")
    axes[1].legend(fontsize=8)
    figure.suptitle(f"{env_id}: learning curves on the validation list (mean over seeds, 95 % interval)")
    figure.tight_layout()
    figure.savefig(path)
    return path


def curves_table(rows: list[dict[str, Any]]) -> str:
    """The last and the shipped point of each agent's curve beside the references.

    :param rows: ``env, policy, seeds, timesteps, rmse_ss_iqm, low, high`` per agent or reference,
        and for an agent ``best`` (mean over seeds of each seed's best point) and ``worst_ratio``
        (a residual agent's worst point over its base's IQM, else ``None``).
    """
    lines = [
        "Validation list (50 scenarios, never the test list), rmse_ss IQM at the end of training: mean over seeds "
        "[95 % bootstrap interval across seeds]; shipped: the mean over seeds of each seed's best point, the model it "
        "ships; minutes: one run's wall time (its metadata's, validation included; the mean over seeds; a compiled program's shared among the seeds it trained together); worst / base: a residual agent's worst point over every seed and point, over its base's IQM; the "
        "controllers' figure on the same list.",
        "",
        "| env | policy | seeds | env steps | minutes | validation rmse_ss IQM | shipped | worst / base |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        interval = "" if row["low"] is None else f" [{row['low']:.4f}, {row['high']:.4f}]"
        best = "" if row.get("best") is None else f"{row['best']:.4f}"
        worst = "" if row.get("worst_ratio") is None else f"{row['worst_ratio']:.2f}"
        minutes = "" if row.get("minutes") is None else f"{row['minutes']:.1f}"
        lines.append(
            f"| {row['env'].split('/')[-1]} | {row['policy']} | {row['seeds']} | {row['timesteps']} | {minutes} | "
            f"{row['rmse_ss_iqm']:.4f}{interval} | {best} | {worst} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.evaluation.learning_curves", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="folder for the plots and the table (new or empty)")
    parser.add_argument("--force", action="store_true", help="write into a non-empty --out")
    parser.add_argument(
        "--beside",
        help="a folder of retrained grids, DIR/<algo>-<Task> (backlash train --seeds ... --out DIR/ppo-Example1), drawn beside the shipped agents",
    )
    args = parser.parse_args(argv)
    out = prepare_output_dir(args.out, args.force)
    rows = []
    for env_id in ENV_IDS:
        data = curves(env_id, args.beside)
        # Each residual agent's base (its metadata's) is drawn and tabled with the references.
        bases = {name: base_of(name, env_id) for name in data if name in RESIDUAL_AGENTS}
        levels = reference_levels(env_id, tuple(dict.fromkeys((*REFERENCES, *bases.values()))))
        name = env_id.split("/")[-1]
        print(f"wrote {plot(env_id, data, levels, out / f'learning_curves_{name}.png')}")
        for name, curve in data.items():
            base = bases.get(name)
            rows.append(
                {
                    "env": env_id,
                    "policy": name,
                    "seeds": len(curve["seeds"]),
                    "timesteps": int(curve["timesteps"][-1]),
                    "minutes": float(curve["minutes"][-1]),
                    "rmse_ss_iqm": float(curve["mean"][-1]),
                    "low": float(curve["low"][-1]),
                    "high": float(curve["high"][-1]),
                    "best": float(curve["best"].mean()),
                    "worst_ratio": None if base is None else float(curve["worst"]) / levels[base],
                }
            )
        rows += [
            {"env": env_id, "policy": f"{name} (controller)", "seeds": 1, "timesteps": 0, "rmse_ss_iqm": level, "low": None, "high": None}
            for name, level in levels.items()
        ]
    table = curves_table(rows)
    (out / "learning_curves.md").write_text(table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
