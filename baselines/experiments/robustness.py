"""Robustness of the baselines, three ways, each a table and a plot:

- the paper's schemes over backlash width 0.5x to 2x, slope ratio (both orders of the slopes) and
  other references, on the paper's two envs (``robustness.md``, at ``--dt``, default 1e-3);
- every baseline against the initial error ``e(0)`` from -2 to 2 (``initial_error.md``, at the
  envs' default ``dt = 0.01``; :mod:`baselines.experiments.initial_error`);
- every baseline over the 100 held-out randomised scenarios of the test list, at ``dt = 0.01`` and
  at ``dt = 1e-3`` (``held_out.md``; :mod:`baselines.experiments.held_out`).

Run: ``python -m baselines.experiments.robustness --out DIR [--dt 1e-3] [--duration 40] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import csv
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.registration import PAPER_ENV_IDS, PAPER_SCENARIOS
from baselines.experiments import held_out, initial_error
from baselines.experiments.output_dir import prepare_output_dir
from baselines.experiments.simulation import add_run_arguments, simulate

#: The paper's plants: the robustness study is the paper's, on its two examples.
ENV_IDS = PAPER_ENV_IDS
SCHEMES = ("scheme1", "scheme2")
WIDTH_SCALES = (0.5, 1.0, 1.5, 2.0)
SLOPE_RATIOS = (0.95, 1.0, 1.05, 1.1)
#: Other references than the paper's ``sin t``: faster, slower with an offset, and a sum of sines.
REFERENCES = {
    "0.5 sin(2t)": {"kind": "sine", "amplitude": 0.5, "frequency": 2.0},
    "1.2 sin(0.5t) + 0.3": {"kind": "sine", "amplitude": 1.2, "frequency": 0.5, "offset": 0.3},
    "sin t + 0.3 sin(2.3t)": {"kind": "sum_of_sines", "amplitudes": (1.0, 0.3), "frequencies": (1.0, 2.3)},
}
#: The band the issue asks every scheme to stay within after 10 s off the paper's scenario.
BOUND = 0.1
V_MAX = 50.0


@dataclass(frozen=True)
class RobustnessRun:
    """One robustness run.

    :param env_id: the env.
    :param scheme: the baseline.
    :param label: what is varied, for the table.
    :param env_kwargs: keywords for ``gym.make``.
    """

    env_id: str
    scheme: str
    label: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)


def scenarios(dt: float, duration: float) -> list[RobustnessRun]:
    """Every scenario: the width x ratio grid on the paper's reference, then each other reference.

    Where a backlash's ``|v*|`` falls below the envs' ``v_max`` of 50, ``v_max`` is lowered to
    ``|v*|`` (Assumption 1).

    :param dt: the control period, s.
    :param duration: the episode length, s.
    """
    runs = []
    for env_id in ENV_IDS:
        nominal = AsymmetricBacklash.from_spec(PAPER_SCENARIOS[env_id]["backlash"])
        for scheme in SCHEMES:
            for width in WIDTH_SCALES:
                for ratio in SLOPE_RATIOS:
                    backlash = AsymmetricBacklash(nominal.m_l, ratio * nominal.m_l, width * nominal.b_l, width * nominal.b_r)
                    kwargs = {"dt": dt, "duration": duration, "backlash": backlash, "v_max": min(V_MAX, backlash.v_bound)}
                    runs.append(RobustnessRun(env_id, scheme, f"width x{width:g}, r = {ratio:g}", kwargs))
            for label, reference in REFERENCES.items():
                runs.append(RobustnessRun(env_id, scheme, f"y_r = {label}", {"dt": dt, "duration": duration, "reference": reference}))
    return runs


def run_scenario(scenario: RobustnessRun) -> dict[str, Any]:
    """The figures of one scenario (a diverged or failed run is reported, not raised).

    :param scenario: the run.
    """
    try:
        metrics = simulate(scenario.env_id, scenario.scheme, env_kwargs=scenario.env_kwargs)["metrics"]
        error = ""
    except ArithmeticError as failure:
        metrics, error = {"max_abs_ss": math.nan, "tv_rate": math.nan, "peak_v": math.nan, "diverged": 1.0}, str(failure)
    passed = metrics["diverged"] == 0.0 and metrics["max_abs_ss"] <= BOUND
    return {
        "env": scenario.env_id,
        "scheme": scenario.scheme,
        "scenario": scenario.label,
        "max_abs_ss": metrics["max_abs_ss"],
        "tv_rate": metrics["tv_rate"],
        "peak_v": metrics["peak_v"],
        "diverged": int(metrics["diverged"]),
        "within_bound": bool(passed),
        "error": error,
    }


def sweep(dt: float = 1e-3, duration: float = 40.0, workers: int = 2, progress: bool = True) -> list[dict[str, Any]]:
    """Run every scenario of :func:`scenarios` over ``workers`` processes.

    :param dt: the control period, s.
    :param duration: the episode length, s.
    :param workers: processes.
    :param progress: show a progress bar.
    """
    todo = scenarios(dt, duration)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(tqdm(pool.map(run_scenario, todo), total=len(todo), desc="robustness", disable=not progress))


def robustness_table(rows: list[dict[str, Any]], dt: float, duration: float) -> str:
    """The sweep as markdown: one row per scenario, a column pair per env and scheme.

    :param rows: from :func:`sweep`.
    :param dt: the control period used.
    :param duration: the episode length used.
    """
    columns = [(env, scheme) for env in ENV_IDS for scheme in SCHEMES]
    labels = list(dict.fromkeys(row["scenario"] for row in rows))
    cell = {(row["env"], row["scheme"], row["scenario"]): row for row in rows}
    header = " | ".join(f"{env.split('/')[-1]} {scheme}: max abs e / tv_rate" for env, scheme in columns)
    lines = [
        f"One episode per cell from the paper's initial state; dt = {dt:g} s, {duration:g} s; max |e| over t >= 10 s "
        f"(bound {BOUND:g}; **bold** where exceeded or diverged) / total variation of v per second.",
        "",
        f"| scenario | {header} |",
        "|---|" + "---|" * len(columns),
    ]
    for label in labels:
        entries = []
        for env, scheme in columns:
            row = cell[(env, scheme, label)]
            text = "diverged" if row["diverged"] else f"{row['max_abs_ss']:.4f} / {row['tv_rate']:.0f}"
            entries.append(text if row["within_bound"] else f"**{text}**")
        lines.append(f"| {label} | " + " | ".join(entries) + " |")
    passed = sum(row["within_bound"] for row in rows)
    lines += ["", f"{passed} of {len(rows)} runs within {BOUND:g} after 10 s, none diverged: {all(r['diverged'] == 0 for r in rows)}."]
    return "\n".join(lines) + "\n"


def plot(rows: list[dict[str, Any]], path: Path) -> Path:
    """Heat maps of ``max_abs_ss`` over backlash width and slope ratio, one per env and scheme.

    :param rows: from :func:`sweep`.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(12, 9), dpi=100)
    axes = figure.subplots(len(ENV_IDS), len(SCHEMES), squeeze=False)
    for i, env in enumerate(ENV_IDS):
        for j, scheme in enumerate(SCHEMES):
            grid = np.full((len(WIDTH_SCALES), len(SLOPE_RATIOS)), np.nan)
            for row in rows:
                if row["env"] == env and row["scheme"] == scheme and row["scenario"].startswith("width"):
                    width, ratio = (float(part.split()[-1].lstrip("x")) for part in row["scenario"].split(","))
                    grid[WIDTH_SCALES.index(width), SLOPE_RATIOS.index(ratio)] = row["max_abs_ss"]
            image = axes[i, j].imshow(grid, origin="lower", cmap="viridis", vmin=0.0, vmax=BOUND)
            for (a, b), value in np.ndenumerate(grid):
                axes[i, j].text(b, a, "div." if np.isnan(value) else f"{value:.3f}", ha="center", va="center", color="w")
            axes[i, j].set_xticks(range(len(SLOPE_RATIOS)), [f"{r:g}" for r in SLOPE_RATIOS])
            axes[i, j].set_yticks(range(len(WIDTH_SCALES)), [f"x{w:g}" for w in WIDTH_SCALES])
            axes[i, j].set_xlabel("slope ratio r = m_r / m_l")
            axes[i, j].set_ylabel("backlash width")
            axes[i, j].set_title(f"{env.split('/')[-1]}, {scheme}: max |e|, t >= 10 s")
            figure.colorbar(image, ax=axes[i, j])
    figure.tight_layout()
    figure.savefig(path)
    return path


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m baselines.experiments.robustness", description=__doc__.split("\n\n")[0])
    add_run_arguments(parser, "folder for the table and plot")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    args = parser.parse_args(argv)
    out = prepare_output_dir(args.out, args.force)
    rows = sweep(args.dt, args.duration, args.workers)
    _write_csv(out / "robustness.csv", rows)
    table = robustness_table(rows, args.dt, args.duration)
    (out / "robustness.md").write_text(table)
    print(f"wrote {plot(rows, out / 'robustness.png')}")
    print(table)
    e0_rows = initial_error.initial_error_sweep()
    _write_csv(out / "initial_error.csv", e0_rows)
    e0_table = initial_error.initial_error_table(e0_rows, 0.01, 20.0)
    (out / "initial_error.md").write_text(e0_table)
    print(f"wrote {initial_error.plot(e0_rows, out / 'initial_error.png')}")
    print(e0_table)
    tables = []
    for dt in (0.01, 1e-3):
        figures = held_out.held_out_figures(dt=dt)
        _write_csv(out / f"held_out_dt{dt:g}.csv", figures)
        tables.append(held_out.held_out_table(figures, dt, 20.0))
    (out / "held_out.md").write_text("\n".join(tables))
    print("\n".join(tables))
    return 0


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    raise SystemExit(main())
