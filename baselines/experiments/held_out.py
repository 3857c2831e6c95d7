"""The baselines over the held-out ``test`` list of randomised scenarios: how often each leaves the
state bound, and the median and 90th percentile of ``max|e|`` after 10 s (a diverged run counts as
the worst; the percentile is the value at rank ``ceil(0.9 N)``), with the median ``tv_rate``. Presets were tuned on the ``validation`` list only.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

import backlash_envs  # noqa: F401  (registers the env ids)
from backlash_envs.registration import PAPER_ENV_IDS
from backlash_envs.rollout import run_batch
from backlash_envs.suites import make_suite
from baselines.factory import PRIVILEGED, make_policy

POLICIES = ("scheme1", "scheme1_aw", "scheme2", "scheme2_aw", "pid", "uncompensated", "oracle")


def held_out_figures(dt: float = 0.01, duration: float = 20.0, count: int = 100, policies: tuple[str, ...] = POLICIES) -> list[dict[str, Any]]:
    """One row per env and policy over the first ``count`` scenarios of the test list.

    :param dt: the control period, s.
    :param duration: the episode length, s.
    :param count: scenarios.
    :param policies: the baselines.
    """
    suite = make_suite("test", count)
    rows = []
    for env_id in PAPER_ENV_IDS:
        for name in policies:
            envs = gym.make_vec(env_id, num_envs=len(suite), vectorization_mode="vector_entry_point", dt=dt, duration=duration, **suite.env_kwargs)
            trajectory, metrics = run_batch(envs, make_policy(name, envs), list(suite.seeds))
            errors = np.array([np.inf if m["diverged"] else m["max_abs_ss"] for m in metrics])
            rates = np.array([np.inf if m["diverged"] else m["tv_rate"] for m in metrics])
            rows.append(
                {
                    "env": env_id,
                    "policy": name,
                    "scenarios": len(suite),
                    "diverged": int(trajectory["diverged"].sum()),
                    "max_abs_ss_median": float(np.median(errors)),
                    "max_abs_ss_p90": float(np.percentile(errors, 90, method="higher")),
                    "tv_rate_median": float(np.median(rates)),
                    "dt": dt,
                }
            )
    return rows


def held_out_table(rows: list[dict[str, Any]], dt: float, duration: float) -> str:
    """The figures as markdown.

    :param rows: from :func:`held_out_figures`.
    :param dt: the control period used.
    :param duration: the episode length used.
    """
    count = rows[0]["scenarios"]
    lines = [
        f"{count} held-out randomised scenarios per env (the `test` list), dt = {dt:g} s, {duration:g} s; a diverged run "
        "counts as the worst in the median and percentile. *privileged*: reads the hidden state.",
        "",
        "| env | policy | left the state bound | median max abs e (t>=10) | 90th percentile | median tv_rate (1/s) |",
        "|---|---|---|---|---|---|",
    ]

    def figure(value: float, digits: str) -> str:
        if not np.isfinite(value):
            return "diverged"
        return format(value, ".1e") if 0.0 < value < 1e-3 else format(value, digits)

    for row in rows:
        name = f"{row['policy']} (*privileged*)" if row["policy"] in PRIVILEGED else row["policy"]
        lines.append(
            f"| {row['env'].split('/')[-1]} | {name} | {row['diverged']}/{row['scenarios']} | {figure(row['max_abs_ss_median'], '.4f')} | "
            f"{figure(row['max_abs_ss_p90'], '.4f')} | {figure(row['tv_rate_median'], '.0f')} |"
        )
    return "\n".join(lines) + "\n"
