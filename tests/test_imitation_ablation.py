"""The imitation ablation's table (agents.experiments.imitation_ablation)."""

from __future__ import annotations

import pytest

from agents.experiments import imitation_ablation


def test_each_variant_takes_one_thing_away_from_the_shipped_settings():
    changes = {name: change for name, (change, _) in imitation_ablation.VARIANTS.items()}
    assert changes == {
        "ampc": {},
        "ampc_bc": {"beta": 1.0},
        "ampc_observation": {"inputs": "observation"},
        "ampc_command": {"inputs": "observation", "output": "command"},
    }
    assert imitation_ablation.folder("ampc_bc", "backlash_envs/Example1Randomized-v0", 1).parts[-2:] == ("ampc_bc-Example1-v0", "seed1")


def test_the_figures_are_the_seeds_median_and_its_ratio_to_nmpc():
    mpc = {"rmse_ss_iqm": 0.002, "diverged_rate": 0.0, "tv_rate_median": 100.0}
    seeds = [
        {"rmse_ss_iqm": value, "diverged_rate": rate, "tv_rate_median": tv}
        for value, rate, tv in ((0.001, 0.0, 50.0), (0.004, 0.02, 70.0), (0.003, 0.0, 60.0))
    ]
    figures = imitation_ablation._figures(seeds, mpc)
    assert figures == pytest.approx(
        {"iqm_median": 0.003, "iqm_min": 0.001, "iqm_max": 0.004, "ratio_to_nmpc": 1.5, "diverged_rate": 0.02 / 3, "tv_rate_median": 60.0}
    )
    row = {"task": "backlash_envs/Example1-v0", "variant": "ampc_bc", "takes_away": "DAgger", "seeds": 3, **figures}
    table = imitation_ablation.imitation_ablation_table([row])
    assert "| Example1-v0 | ampc_bc | DAgger | 3 | 0.003 [0.001, 0.004] | 1.50x | 0.007 | 60 |" in table


@pytest.mark.slow
def test_the_command_scores_the_shipped_variants_on_the_validation_list(tmp_path, capsys):
    pytest.importorskip("casadi")
    assert imitation_ablation.main(["--out", str(tmp_path), "--tasks", "Example1-v0", "--seeds", "0"]) == 0
    table = (tmp_path / "imitation_ablation.md").read_text()
    assert table in capsys.readouterr().out
    rows = {line.split(" | ")[1]: line for line in table.splitlines() if line.startswith("| Example1-v0 |")}
    assert list(rows) == ["nmpc", "ampc", "ampc_bc", "ampc_observation", "ampc_command", "ppo", "sac"]
    assert "| 1.00x |" in rows["nmpc"] and all(" | 1 | " in line for line in rows.values())
    assert (tmp_path / "imitation_ablation.csv").read_text().startswith("task,variant,takes_away,seeds,iqm_median")
