"""Reproduce the paper's two examples with both schemes: figures as Figs. 3, 4 and 6, and the
figures of merit beside the paper's claims.

Run: ``python -m baselines.experiments.reproduce --out DIR [--dt 1e-3] [--duration 40]``.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from baselines.experiments.output_dir import staged_output
from baselines.experiments.reproduction_figures import comparison_figure, scheme_figure
from baselines.experiments.simulation import add_run_arguments, simulate
from baselines.factory import make_policy
from baselines.scheme2 import SchemeII

EX1, ARM = "backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1"


@dataclass(frozen=True)
class Case:
    """One of the paper's runs and what the paper reports of it.

    :param env_id: the env.
    :param policy: the scheme.
    :param bound: the target for ``max_abs_ss`` (``|e|`` after 10 s).
    :param claim: the paper's words.
    """

    env_id: str
    policy: str
    bound: float
    claim: str


CASES = (
    Case(EX1, "scheme1", 0.02, "Fig. 3(b): error within about [-0.02, 0.02] after 10 s"),
    Case(EX1, "scheme2", 0.05, "Fig. 4: error converges to a small neighbourhood; larger control amplitude"),
    Case(ARM, "scheme1", 0.05, "Fig. 6: good position tracking"),
    Case(ARM, "scheme2", 0.05, "Fig. 6: good position tracking"),
    Case(EX1, "scheme1_aw", 0.02, "Fig. 3(b)'s band, kept by the saturation-aware Scheme I"),
    Case(EX1, "scheme2_aw", 0.05, "Fig. 4's neighbourhood, kept by the saturation-aware Scheme II"),
    Case(ARM, "scheme1_aw", 0.05, "Fig. 6, saturation-aware Scheme I"),
    Case(ARM, "scheme2_aw", 0.05, "Fig. 6, saturation-aware Scheme II"),
)

FIGURE_COLUMNS = ("max_abs_ss", "rmse_ss", "rmse", "peak_v", "tv_rate", "diverged")


def reproduce(dt: float = 1e-3, duration: float = 40.0, progress: bool = True) -> tuple[list[dict[str, Any]], dict[tuple[str, str], dict[str, Any]]]:
    """Run every case of :data:`CASES`.

    :param dt: the control period, s.
    :param duration: the episode length, s.
    :param progress: show a progress bar.
    :return: one row of figures per case, and the runs by ``(env_id, policy)``.
    """
    rows, runs = [], {}
    for case in tqdm(CASES, desc="reproduce", disable=not progress):
        run = simulate(case.env_id, case.policy, env_kwargs={"dt": dt, "duration": duration})
        runs[(case.env_id, case.policy)] = run
        metrics = run["metrics"]
        passed = metrics["diverged"] == 0.0 and metrics["max_abs_ss"] <= case.bound
        rows.append(
            {
                "env": case.env_id,
                "policy": case.policy,
                **{key: metrics[key] for key in FIGURE_COLUMNS},
                "bound": case.bound,
                "within_bound": bool(passed),
                "paper": case.claim,
            }
        )
    return rows, runs


def reproduction_table(rows: list[dict[str, Any]], dt: float, duration: float) -> str:
    """The figures of merit beside the paper's claims, as markdown.

    :param rows: from :func:`reproduce`.
    :param dt: the control period used.
    :param duration: the episode length used.
    """
    lines = [
        f"One episode per row, the paper's scenario, dt = {dt:g} s, {duration:g} s; steady state t >= 10 s.",
        "",
        "| env | scheme | max abs e (t>=10) | bound | rmse_ss | peak v | tv_rate (1/s) | diverged | paper |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        mark = "yes" if row["within_bound"] else "**no**"
        lines.append(
            f"| {row['env'].split('/')[-1]} | {row['policy']} | {row['max_abs_ss']:.4f} ({mark}) | {row['bound']:g} | "
            f"{row['rmse_ss']:.4f} | {row['peak_v']:.1f} | {row['tv_rate']:.1f} | {int(row['diverged'])} | {row['paper']} |"
        )
    return "\n".join(lines) + "\n"


def write_figures(runs: dict[tuple[str, str], dict[str, Any]], out: Path) -> list[Path]:
    """Figs. 3, 4 and 6 as PNG files in ``out``.

    :param runs: from :func:`reproduce`.
    :param out: the folder.
    """
    nussbaum = partial(cast(SchemeII, make_policy("scheme2", gym.make(EX1))).nussbaum, xp=np)
    return [
        scheme_figure(runs[(EX1, "scheme1")], "Example 1, Scheme I (cf. Fig. 3)", 0.02, out / "fig3_example1_scheme1.png"),
        scheme_figure(runs[(EX1, "scheme2")], "Example 1, Scheme II (cf. Fig. 4)", 0.05, out / "fig4_example1_scheme2.png", nussbaum),
        comparison_figure(
            {"Scheme I": runs[(ARM, "scheme1")], "Scheme II": runs[(ARM, "scheme2")]},
            "Robot arm, Schemes I and II (cf. Fig. 6)",
            0.05,
            out / "fig6_robot_arm.png",
        ),
    ]


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m baselines.experiments.reproduce", description=__doc__.split("\n\n")[0])
    add_run_arguments(parser, "folder for the figures and tables")
    args = parser.parse_args(argv)
    with staged_output(args.out, args.force) as staging:
        rows, runs = reproduce(args.dt, args.duration)
        table = reproduction_table(rows, args.dt, args.duration)
        (staging / "reproduction.md").write_text(table)
        (staging / "reproduction.json").write_text(
            json.dumps([{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()} for row in rows], indent=2)
        )
        figures = write_figures(runs, staging)
    for path in figures:
        print(f"wrote {Path(args.out) / path.name}")
    print(table)
    return 0 if all(row["within_bound"] for row in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
