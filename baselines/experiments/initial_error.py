"""Where each baseline gives way as the initial tracking error grows: ``e(0)`` from -2 to 2.

Each env starts from ``x = (e(0), x_2(0))`` with the paper's ``x_2(0)`` and reference ``sin t``
(``y_r(0) = 0``), at the envs' default ``dt = 0.01`` and 20 s, the setting of the benchmark; all
initial errors of one env and policy run as one batch.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import backlash_envs  # noqa: F401  (registers the env ids)
from backlash_envs.registration import PAPER_ENV_IDS, PAPER_SCENARIOS
from backlash_envs.rollout import run_batch
from baselines.factory import make_policy

INITIAL_ERRORS = tuple(float(value) for value in np.round(np.linspace(-2.0, 2.0, 17), 2))
POLICIES = ("scheme1", "scheme2", "scheme1_aw", "scheme2_aw", "pid", "oracle")


def initial_error_sweep(dt: float = 0.01, duration: float = 20.0, policies: tuple[str, ...] = POLICIES) -> list[dict[str, Any]]:
    """One row per env, policy and initial error: ``max_abs_ss``, ``tv_rate``, ``diverged`` and why.

    :param dt: the control period, s.
    :param duration: the episode length, s.
    :param policies: the baselines.
    """
    rows = []
    errors = np.array(INITIAL_ERRORS)
    for env_id in PAPER_ENV_IDS:
        scenario = PAPER_SCENARIOS[env_id]
        x0 = np.stack([errors, np.full_like(errors, scenario["x0"][1])], axis=1)
        for name in policies:
            envs = gym.make_vec(env_id, num_envs=len(errors), vectorization_mode="vector_entry_point", dt=dt, duration=duration)
            trajectory, metrics = run_batch(envs, make_policy(name, envs), [0] * len(errors), options={"x0": x0})
            for e0, figures, reason in zip(INITIAL_ERRORS, metrics, trajectory["reason"]):
                rows.append(
                    {
                        "env": env_id,
                        "policy": name,
                        "e0": e0,
                        "max_abs_ss": figures["max_abs_ss"],
                        "tv_rate": figures["tv_rate"],
                        "diverged": int(figures["diverged"]),
                        "reason": str(reason),
                    }
                )
    return rows


def initial_error_table(rows: list[dict[str, Any]], dt: float, duration: float) -> str:
    """The sweep as markdown: per env and policy, the range of ``e(0)`` it survives and its errors.

    :param rows: from :func:`initial_error_sweep`.
    :param dt: the control period used.
    :param duration: the episode length used.
    """
    lines = [
        f"`x(0) = (e(0), x_2(0))`, y_r = sin t, dt = {dt:g} s, {duration:g} s; e(0) from {INITIAL_ERRORS[0]:g} to "
        f"{INITIAL_ERRORS[-1]:g} in steps of {INITIAL_ERRORS[1] - INITIAL_ERRORS[0]:g}. A run that leaves the state bound or that "
        "the policy gives up on is diverged.",
        "",
        "| env | policy | diverged (of 17) | e(0) that diverge | worst max abs e (t>=10) of the others |",
        "|---|---|---|---|---|",
    ]
    for key in dict.fromkeys((row["env"], row["policy"]) for row in rows):
        group = [row for row in rows if (row["env"], row["policy"]) == key]
        failed = [row["e0"] for row in group if row["diverged"]]
        alive = [row["max_abs_ss"] for row in group if not row["diverged"]]
        lines.append(
            f"| {key[0].split('/')[-1]} | {key[1]} | {len(failed)} | {', '.join(f'{e:g}' for e in failed) or 'none'} | {max(alive):.2e} |"
            if alive
            else f"| {key[0].split('/')[-1]} | {key[1]} | {len(failed)} | all | n/a |"
        )
    return "\n".join(lines) + "\n"


def plot(rows: list[dict[str, Any]], path: Path) -> Path:
    """``max |e|`` after 10 s against ``e(0)``, one panel per env, diverged runs marked at the top.

    :param rows: from :func:`initial_error_sweep`.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    envs = list(dict.fromkeys(row["env"] for row in rows))
    figure = Figure(figsize=(12, 4.5), dpi=100)
    axes = figure.subplots(1, len(envs), squeeze=False)[0]
    ceiling = 3.0
    for axis, env_id in zip(axes, envs):
        for k, name in enumerate(dict.fromkeys(row["policy"] for row in rows)):
            group = [row for row in rows if row["env"] == env_id and row["policy"] == name]
            e0 = np.array([row["e0"] for row in group])
            error = np.array([ceiling if row["diverged"] else row["max_abs_ss"] for row in group])
            line = axis.semilogy(e0, np.maximum(error, 1e-8), marker="o", ms=3, lw=1, label=name)[0]
            failed = np.array([bool(row["diverged"]) for row in group])
            axis.plot(e0[failed], np.full(failed.sum(), ceiling * (1.3 + 0.15 * k)), "x", color=line.get_color(), ms=7)
        axis.set_xlabel("initial error e(0)")
        axis.set_ylabel("max |e|, t >= 10 s (x: diverged)")
        axis.set_title(env_id.split("/")[-1])
        axis.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left")
    figure.tight_layout()
    figure.savefig(path)
    return path
