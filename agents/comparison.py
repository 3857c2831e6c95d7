"""``backlash compare``: every policy on both envs over one evaluation suite, as tables and a plot.

The suite, the same for every policy: the paper's scenario (reset seed 0, no randomisation) and
``K`` randomised scenarios (``randomize=True``: backlash, initial state and sine reference drawn
from reset seeds 1000..1000+K-1). Metrics come from :mod:`backlash_envs.metrics`.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.agent_policy import AgentPolicy
from agents.config import ALGOS
from agents.pretrained import load_pretrained
from backlash_envs.metrics import METRIC_NAMES
from backlash_envs.registration import check_env_id
from backlash_envs.rollout import run_episode
from baselines import POLICY_NAMES, make_policy
from baselines.output_dir import prepare_output_dir

POLICIES = POLICY_NAMES + ALGOS
DEFAULT_EPISODES = 10
RANDOM_SEED_BASE = 1000
TABLE_METRICS = ("rmse_ss", "max_abs_ss", "rmse", "iae", "tv_rate", "peak_v")


def suite(episodes: int) -> list[tuple[str, dict[str, Any], int]]:
    """The evaluation suite as ``(scenario, env keywords, reset seed)``.

    :param episodes: randomised scenarios besides the paper's, >= 0.
    """
    if episodes < 0:
        raise ValueError(f"episodes must be >= 0, got {episodes}")
    return [("paper", {}, 0)] + [(f"random-{k}", {"randomize": True}, RANDOM_SEED_BASE + k) for k in range(episodes)]


def build_policy(name: str, env: gym.Env, env_id: str) -> Any:
    """A baseline by name, a shipped agent (``ppo``, ``sac``, ``td3``), or a model folder.

    :param name: the policy.
    :param env: the env it will act on.
    :param env_id: that env's id (for the shipped agents).
    :raises ValueError: listing the valid names if ``name`` is none of these.
    """
    check_policy(name)
    if name in POLICY_NAMES:
        return make_policy(name, env)
    if name in ALGOS:
        return load_pretrained(name, env_id)
    return AgentPolicy.load(name)


def check_policy(name: str) -> str:
    """Return ``name`` if it is a baseline, a shipped agent or a model folder.

    :param name: the policy.
    :raises ValueError: listing the valid names otherwise.
    """
    if name not in POLICIES and not Path(name).is_dir():
        raise ValueError(f"unknown policy {name!r}; valid: {', '.join(POLICIES)}, or a model folder written by backlash train")
    return name


def evaluate_suite(env_ids: list[str], policies: list[str], episodes: int, progress: bool = True) -> list[dict[str, Any]]:
    """One row of metrics per env, policy and scenario; the paper scenario's row keeps its trajectory.

    :param env_ids: the envs.
    :param policies: the policies.
    :param episodes: randomised scenarios besides the paper's.
    :param progress: show a progress bar.
    """
    for env_id in env_ids:
        check_env_id(env_id)
    scenarios = suite(episodes)
    builders = {}
    for env_id in env_ids:
        for name in policies:
            builders[(env_id, name)] = build_policy(name, gym.make(env_id), env_id)
    rows = []
    with tqdm(total=len(env_ids) * len(policies) * len(scenarios), desc="compare", disable=not progress) as bar:
        for env_id in env_ids:
            for name in policies:
                policy = builders[(env_id, name)]
                for scenario, kwargs, seed in scenarios:
                    env = gym.make(env_id, **kwargs)
                    try:
                        trajectory, metrics = run_episode(env, policy, seed=seed)
                    except ArithmeticError:  # e.g. the Nussbaum gain overflowed: the episode failed
                        trajectory, metrics = None, {key: math.nan for key in METRIC_NAMES} | {"diverged": 1.0}
                    rows.append({"env": env_id, "policy": name, "scenario": scenario, "seed": seed, **metrics, "trajectory": trajectory if scenario == "paper" else None})
                    bar.update()
    return rows


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per env and policy: episode count, diverged share, and mean and spread (std) of each metric over
    the episodes where it is defined, plus the paper scenario's figures.

    :param rows: from :func:`evaluate_suite`.
    """
    summary = []
    for key in dict.fromkeys((row["env"], row["policy"]) for row in rows):
        group = [row for row in rows if (row["env"], row["policy"]) == key]
        paper = next(row for row in group if row["scenario"] == "paper")
        entry: dict[str, Any] = {"env": key[0], "policy": key[1], "episodes": len(group)}
        for metric in TABLE_METRICS:
            values = np.array([row[metric] for row in group], dtype=np.float64)
            finite = values[np.isfinite(values)]
            entry[metric] = float(finite.mean()) if finite.size else math.nan
            entry[f"{metric}_std"] = float(finite.std()) if finite.size else math.nan
        entry["diverged"] = float(np.mean([row["diverged"] for row in group]))
        for metric in ("rmse_ss", "max_abs_ss", "tv_rate"):
            entry[f"paper_{metric}"] = paper[metric]
        entry["paper_diverged"] = paper["diverged"]
        summary.append(entry)
    return summary


def markdown_table(summary: list[dict[str, Any]], episodes: int) -> str:
    """The summary as markdown.

    :param summary: from :func:`summarize`.
    :param episodes: randomised scenarios besides the paper's.
    """
    lines = [
        f"Each row: 1 paper scenario + {episodes} randomised scenarios (reset seeds {RANDOM_SEED_BASE}.."
        f"{RANDOM_SEED_BASE + max(episodes - 1, 0)}), default env settings (dt = 0.01 s, 20 s). "
        "Mean ± std over the episodes where the metric is defined (steady state t >= 10 s); "
        "diverged: share of episodes that ended early.",
        "",
        "| env | policy | episodes | rmse_ss (paper) | max_abs_ss (paper) | rmse_ss | max_abs_ss | tv_rate (1/s) | peak v | diverged |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def number(value: float, digits: int = 4) -> str:
        return "n/a" if not np.isfinite(value) else f"{value:.{digits}f}"

    for entry in summary:
        lines.append(
            f"| {entry['env'].split('/')[-1]} | {entry['policy']} | {entry['episodes']} | {number(entry['paper_rmse_ss'])} | "
            f"{number(entry['paper_max_abs_ss'])} | {number(entry['rmse_ss'])} ± {number(entry['rmse_ss_std'])} | "
            f"{number(entry['max_abs_ss'])} ± {number(entry['max_abs_ss_std'])} | {number(entry['tv_rate'], 1)} | "
            f"{number(entry['peak_v'], 1)} | {entry['diverged']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def plot_paper_scenario(rows: list[dict[str, Any]], env_id: str, path: Path) -> Path:
    """Error and input of every policy on the paper's scenario of ``env_id``.

    :param rows: from :func:`evaluate_suite`.
    :param env_id: the env.
    :param path: where to write the PNG.
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11, 8), dpi=100)
    axes = figure.subplots(3, 1, sharex=True)
    for row in rows:
        if row["env"] != env_id or row["scenario"] != "paper" or row["trajectory"] is None:
            continue
        trajectory = row["trajectory"]
        axes[0].plot(trajectory["t"], trajectory["x"][:, 0], lw=1, label=row["policy"])
        axes[1].plot(trajectory["t"], trajectory["e"], lw=1, label=row["policy"])
        axes[2].plot(trajectory["t"], trajectory["v"], lw=0.8, label=row["policy"])
    first = next(row["trajectory"] for row in rows if row["env"] == env_id and row["trajectory"] is not None)
    axes[0].plot(first["t"], first["yr"], "k--", lw=1, label="y_r")
    axes[0].set_ylabel("y")
    axes[1].set_ylabel("e = y - y_r")
    axes[1].set_ylim(-0.3, 0.3)
    axes[2].set_ylabel("v")
    axes[2].set_xlabel("t [s]")
    axes[0].legend(loc="upper right", ncol=3, fontsize=8)
    axes[0].set_title(f"{env_id}: every policy on the paper's scenario")
    figure.tight_layout()
    figure.savefig(path)
    return path


def compare(env_ids: list[str], policies: list[str], episodes: int, out: Path, force: bool = False) -> str:
    """Run the comparison and write ``results.csv``, ``episodes.csv``, ``results.md`` and a PNG per env.

    :param env_ids: the envs.
    :param policies: the policies.
    :param episodes: randomised scenarios besides the paper's.
    :param out: the output folder (new or empty unless ``force``).
    :param force: write into a non-empty folder.
    :return: the markdown table.
    """
    # Every argument is checked before the folder is made: a failed command leaves nothing behind.
    for name in policies:
        check_policy(name)
    for env_id in env_ids:
        check_env_id(env_id)
    suite(episodes)
    out = prepare_output_dir(out, force)
    rows = evaluate_suite(env_ids, policies, episodes)
    summary = summarize(rows)
    _write_csv(out / "results.csv", summary)
    _write_csv(out / "episodes.csv", [{key: value for key, value in row.items() if key != "trajectory"} for row in rows])
    table = markdown_table(summary, episodes)
    (out / "results.md").write_text(table)
    for env_id in env_ids:
        plot_paper_scenario(rows, env_id, out / f"paper_scenario_{env_id.split('/')[-1]}.png")
    return table


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
