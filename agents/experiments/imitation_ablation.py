"""The imitation ablation: what closes the gap between the learned policies and ``nmpc``?

Scored on the validation list only (the list every model selection uses; never ``test`` or a split),
each variant's rmse_ss IQM per training seed, their median, and its ratio to ``nmpc``'s IQM on the
same list. The variants take one cause away each:

- ``ampc``: the shipped agent (DAgger on ``nmpc``, the estimates ``u_hat, d`` in, the planned output
  through ``nmpc``'s inverse), at the inverse's deadband 0 as every imitation variant (the shipped
  deadband trades a little accuracy for less chattering: ``deadband_choice`` of its metadata);
- ``ampc_bc``: no DAgger: the teacher acts in every round (behaviour cloning on the teacher's states,
  the same amount of data);
- ``ampc_observation``: no estimates in: the network reads the observation (``v_prev`` in place of
  ``u_hat, d``), the inverse kept;
- ``ampc_command``: neither estimates nor inverse: the network maps the observation to ``v``, the
  interface of every RL agent here, but taught by ``nmpc``;
- ``ppo``, ``sac``: no teacher: the shipped agents, trained on the default reward;
- ``ppo_sharp_reward``: no teacher, a reward ten times sharper in the error
  (``agents/hyperparams/ablation/ppo_sharp_reward.yml``), the arm only (the task whose shipped PPO
  came from the same compiled path and settings).

The imitation variants are trained with ``agents/hyperparams/ampc.yml``'s settings and one change
each (:data:`VARIANTS`), on Example 1 with seeds 0 and 1 (:data:`VARIANT_TASKS`, :data:`SEEDS`), into
``agents/pretrained/ablation/<variant>-<task>/seed<k>/``; the arm has the shipped ``ampc``, the
agents without a teacher and the sharper reward's PPO.

Run: ``python -m agents.experiments.imitation_ablation --out DIR`` (``--train`` first trains what is
missing; writes ``imitation_ablation.md`` and ``.csv``).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.pretrained import PRETRAINED_DIR, load_pretrained, shipped_seeds
from agents.evaluation.tables import format_cell
from backlash_envs.registration import base_env_id

#: Where the ablation's own agents live.
ABLATION_DIR = PRETRAINED_DIR / "ablation"
#: The tasks it scores, the task its imitation variants are trained on, and their training seeds.
TASKS = ("backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0")
VARIANT_TASKS = ("backlash_envs/Example1-v0",)
SEEDS = (0, 1)

#: Imitation variant -> (its change to the shipped settings, what it takes away).
VARIANTS: dict[str, tuple[dict[str, Any], str]] = {
    "ampc": ({}, "nothing: DAgger on nmpc, u_hat and d in, the planned output through nmpc's inverse (shipped)"),
    "ampc_bc": ({"beta": 1.0}, "DAgger: the teacher acts in every round (behaviour cloning)"),
    "ampc_observation": ({"inputs": "observation"}, "the estimates: the observation in (v_prev for u_hat, d), the inverse kept"),
    "ampc_command": ({"inputs": "observation", "output": "command"}, "the estimates and the inverse: observation in, v out, taught by nmpc"),
}
#: Learned without a teacher -> (where it is, what it takes away).
UNTAUGHT: dict[str, tuple[str, str]] = {
    "ppo": ("shipped", "the teacher: PPO on the default reward"),
    "sac": ("shipped", "the teacher: SAC on the default reward"),
    "ppo_sharp_reward": ("ablation", "the teacher, with a reward ten times sharper in the error (error_scale 0.002)"),
}


def folder(variant: str, env_id: str, seed: int) -> Path:
    """Where an ablation agent lives.

    :param variant: a variant of :data:`VARIANTS` (not ``ampc``, which ships) or ``ppo_sharp_reward``.
    :param env_id: the task.
    :param seed: the training seed.
    """
    return ABLATION_DIR / f"{variant}-{base_env_id(env_id).split('/')[-1]}" / f"seed{seed}"


def train_missing(tasks: tuple[str, ...] = VARIANT_TASKS, seeds: tuple[int, ...] = SEEDS, log: Any = print) -> None:
    """Train every imitation variant (but the shipped ``ampc``) that is not there yet.

    :param tasks: the tasks.
    :param seeds: the training seeds.
    :param log: where each round's line goes.
    """
    from agents.imitation.dagger import task_settings, train_ampc

    for env_id in tasks:
        for variant, (change, _) in VARIANTS.items():
            for seed in seeds:
                if variant == "ampc" or folder(variant, env_id, seed).is_dir():
                    continue
                train_ampc(env_id, seed, folder(variant, env_id, seed), **{**task_settings(env_id), **change}, log=log)


def _agents(name: str, env_id: str, seeds: tuple[int, ...]) -> dict[int, Any]:
    # The loaded agents of ``name`` on ``env_id`` by seed, where they exist.
    from agents.common.loading import load_agent

    if name in VARIANTS and name != "ampc" or UNTAUGHT.get(name, ("",))[0] == "ablation":
        return {seed: load_agent(folder(name, env_id, seed)) for seed in seeds if folder(name, env_id, seed).is_dir()}
    agents = {seed: load_pretrained(name, env_id, seed) for seed in seeds if seed in shipped_seeds(name, env_id)}
    if name == "ampc":  # as its variants were trained: the inverse's deadband 0 (the shipped one trades accuracy for tv_rate)
        from agents.imitation.policy import LoadedApproximateMPC

        agents = {seed: LoadedApproximateMPC(agent.network, agent.task, {**agent.metadata, "deadband": 0.0}) for seed, agent in agents.items()}
    return agents


def ablation(tasks: tuple[str, ...] = TASKS, seeds: tuple[int, ...] = SEEDS) -> list[dict[str, Any]]:
    """Every variant's validation figures, per task: one row per task and variant.

    :param tasks: the tasks.
    :param seeds: the training seeds.
    """
    import gymnasium as gym

    from agents.training.model_selection import score_policies, score_policy
    from baselines import make_policy

    rows = []
    for env_id in tasks:
        mpc = score_policy(make_policy("nmpc", gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point")), env_id)
        rows.append({"task": env_id, "variant": "nmpc", "takes_away": "nothing: the teacher itself", "seeds": 1, **_figures([mpc], mpc)})
        for name, what in [(name, change[1]) for name, change in VARIANTS.items()] + [(name, where[1]) for name, where in UNTAUGHT.items()]:
            agents = _agents(name, env_id, seeds)
            if not agents:
                continue
            figures = score_policies(list(agents.values()), env_id) if len(agents) > 1 else [score_policy(next(iter(agents.values())), env_id)]
            rows.append({"task": env_id, "variant": name, "takes_away": what, "seeds": len(agents), **_figures(figures, mpc)})
    return rows


def _figures(figures: list[dict[str, float]], mpc: dict[str, float]) -> dict[str, Any]:
    iqms = np.array([figure["rmse_ss_iqm"] for figure in figures])
    median = float(np.median(iqms))
    return {
        "iqm_median": median,
        "iqm_min": float(iqms.min()),
        "iqm_max": float(iqms.max()),
        "ratio_to_nmpc": median / mpc["rmse_ss_iqm"],
        "diverged_rate": float(np.mean([figure["diverged_rate"] for figure in figures])),
        "tv_rate_median": float(np.median([figure["tv_rate_median"] for figure in figures])),
    }


def imitation_ablation_table(rows: list[dict[str, Any]]) -> str:
    """The ablation as markdown.

    :param rows: from :func:`ablation`.
    """
    lines = [
        "What closes the gap to `nmpc`, on the validation list (never `test`): per variant, the rmse_ss IQM of each training seed "
        "(median [min, max]), its ratio to `nmpc`'s, the diverged share and the median tv_rate; each variant takes one thing away.",
        "",
        "| task | variant | takes away | seeds | validation rmse_ss IQM, median [min, max] | / nmpc | diverged | tv_rate (1/s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        spread = f"{format_cell(row['iqm_median'], '.3g')} [{format_cell(row['iqm_min'], '.3g')}, {format_cell(row['iqm_max'], '.3g')}]"
        lines.append(
            f"| {row['task'].split('/')[-1]} | {row['variant']} | {row['takes_away']} | {row['seeds']} | {spread} | "
            f"{row['ratio_to_nmpc']:.2f}x | {row['diverged_rate']:.3f} | {row['tv_rate_median']:.0f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.experiments.imitation_ablation --out DIR [--train]``."""
    from agents.common.names import full_env_id
    from baselines.experiments.output_dir import prepare_output_dir

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="a new (or empty) folder for imitation_ablation.md and .csv")
    parser.add_argument("--train", action="store_true", help="first train the imitation variants that are missing")
    parser.add_argument("--force", action="store_true", help="write into a non-empty --out")
    parser.add_argument("--tasks", nargs="+", type=full_env_id, default=list(TASKS), help="the tasks scored (default: Example 1 and the arm)")
    parser.add_argument("--seeds", nargs="+", type=int, default=list(SEEDS), help="the training seeds scored (default 0 1)")
    args = parser.parse_args(argv)
    out = prepare_output_dir(args.out, args.force)
    if args.train:
        train_missing(tuple(task for task in args.tasks if task in VARIANT_TASKS), tuple(args.seeds))
    rows = ablation(tuple(args.tasks), tuple(args.seeds))
    table = imitation_ablation_table(rows)
    (out / "imitation_ablation.md").write_text(table)
    with (out / "imitation_ablation.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
