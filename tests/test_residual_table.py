"""Residual agents against their base: the IQM ratio, its interval, divergence and tv_rates."""

import csv

import numpy as np
import pytest

from agents.common.pretrained import shipped_seeds
from agents.evaluation import residual_table
from backlash_envs.statistics import iqm

EX1 = "backlash_envs/Example1-v1"


def _rows(policy, seed, rmse, tv, diverged=()):
    return [
        {
            "env": EX1,
            "policy": policy,
            "seed": seed,
            "split": "test",
            "scenario": f"test-{k}",
            "rmse_ss": r,
            "tv_rate": t,
            "diverged": float(k in diverged),
        }
        for k, (r, t) in enumerate(zip(rmse, tv))
    ]


def _episodes():
    rng = np.random.default_rng(0)
    base = _rows("scheme1_aw", -1, rng.uniform(0.010, 0.012, 40), rng.uniform(100, 140, 40))
    agent = [
        row
        for seed in (0, 1)
        for row in _rows("residual_sac", seed, rng.uniform(0.004, 0.006, 40), rng.uniform(120, 160, 40), diverged={3} if seed else ())
    ]
    return base + agent


def test_the_ratio_its_interval_divergence_and_tv_rates():
    rows = _episodes()
    (entry,) = residual_table.residual_summary(rows, {(EX1, "residual_sac"): "scheme1_aw", (EX1, "residual_ppo"): "scheme1_aw"})
    agent = [np.inf if row["diverged"] else row["rmse_ss"] for row in rows if row["policy"] == "residual_sac"]
    base = [row["rmse_ss"] for row in rows if row["policy"] == "scheme1_aw"]
    assert entry["ratio"] == pytest.approx(iqm(np.array(agent)) / iqm(np.array(base)))
    assert entry["ratio_lo"] < entry["ratio"] < entry["ratio_hi"] and entry["failed"] == 1 and entry["seeds"] == 2
    assert entry["tv_rate_median"] > entry["base_tv_rate_median"]
    assert "| Example1-v1 | residual_sac | scheme1_aw | 2 | 80 | 1/80 |" in residual_table.residual_summary_table([entry], 40)


@pytest.mark.skipif(not shipped_seeds("residual_sac", EX1), reason="no shipped residual_sac")
def test_the_command_reads_a_comparisons_episodes_and_each_agents_base(tmp_path):
    rows = _episodes()
    with open(tmp_path / "episodes.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    assert residual_table.main(["--results", str(tmp_path)]) == 0
    assert "| Example1-v1 | residual_sac | scheme1_aw |" in (tmp_path / "residual.md").read_text()
    (tmp_path / "episodes.csv").write_text("env,policy,seed,split,scenario,rmse_ss,tv_rate,diverged\n")
    with pytest.raises(SystemExit, match="no residual agent"):
        residual_table.main(["--results", str(tmp_path)])
