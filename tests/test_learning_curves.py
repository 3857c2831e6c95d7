"""The learning-curves command: every shipped agent's validation curve beside the controllers."""

import csv

import numpy as np
import pytest

from agents.common.pretrained import pretrained_folder, shipped_seeds
from agents.evaluation import learning_curves
from backlash_envs.registration import ENV_IDS


def shipped():
    return [(env, name) for env in ENV_IDS for name in learning_curves.AGENT_NAMES if shipped_seeds(name, env)]


def _row(table, env, policy):
    row = next(line for line in table.splitlines() if line.startswith(f"| {env.split('/')[1]} | {policy} |"))
    return [cell.strip() for cell in row.strip("|").split("|")]


@pytest.mark.skipif(not shipped(), reason="no shipped agent")
@pytest.mark.slow
def test_learning_curves_table_and_plots_come_from_the_shipped_curves(tmp_path, capsys):
    assert learning_curves.main(["--out", str(tmp_path)]) == 0
    for env in ENV_IDS:
        assert (tmp_path / f"learning_curves_{env.split('/')[1]}.png").stat().st_size > 10_000
    table = (tmp_path / "learning_curves.md").read_text()
    for env, name in shipped():
        seeds = shipped_seeds(name, env)
        points = []
        for seed in seeds:
            with open(pretrained_folder(name, env, seed) / "learning_curve.csv") as handle:
                points.append([float(row["rmse_ss_iqm"]) for row in csv.DictReader(handle)])
        cells = _row(table, env, name)
        assert int(cells[2]) == len(seeds)
        # The table's figures: the mean over seeds of each seed's last point, and of its best point.
        # Minutes: one run's wall time, the mean over seeds of each run's metadata; the seeds of one
        # compiled program (trained_with_seeds) share its wall time.
        runs = [learning_curves.read_metadata(pretrained_folder(name, env, seed)) for seed in seeds]
        shares = [run["wall_time_s"] / len(run.get("trained_with_seeds", [seed])) / run["timesteps"] for run, seed in zip(runs, seeds)]
        assert float(cells[4]) == pytest.approx(int(cells[3]) * np.mean(shares) / 60, abs=0.06)
        assert float(cells[5].split()[0]) == pytest.approx(np.mean([curve[-1] for curve in points]), abs=6e-5)
        assert float(cells[6]) == pytest.approx(np.mean([min(curve) for curve in points]), abs=6e-5)
        if name in learning_curves.RESIDUAL_AGENTS:
            base = float(_row(table, env, "scheme1_aw (controller)")[5])
            assert float(cells[7]) == pytest.approx(max(max(curve) for curve in points) / base, rel=0.02)
        else:
            assert cells[7] == ""
    for env in ENV_IDS:
        for reference in learning_curves.REFERENCES:
            assert f"| {env.split('/')[1]} | {reference} (controller) | 1 | 0 |" in table
    assert "wrote" in capsys.readouterr().out


def test_curves_bootstrap_across_seeds_only_when_there_are_several(monkeypatch, tmp_path):
    points = {0: [0.02, 0.01], 1: [0.03, 0.012], 2: [0.025, 0.011]}
    monkeypatch.setattr(learning_curves, "AGENT_NAMES", ("sac",))
    monkeypatch.setattr(learning_curves, "shipped_seeds", lambda name, env: [0, 1, 2])
    monkeypatch.setattr(learning_curves, "pretrained_folder", lambda name, env, seed: seed)
    monkeypatch.setattr(learning_curves, "read_metadata", lambda seed: {"wall_time_s": 60.0 * (seed + 1), "timesteps": 2000})
    monkeypatch.setattr(
        learning_curves, "read_curve", lambda seed: [{"timesteps": 1000 * (k + 1), "rmse_ss_iqm": v} for k, v in enumerate(points[seed])]
    )
    curve = learning_curves.curves("backlash_envs/Example1-v0")["sac"]
    assert curve["timesteps"].tolist() == [1000, 2000]
    # Each point's wall time: its steps at the seeds' mean pace (1, 2 and 3 minutes a run of 2000 steps).
    assert curve["minutes"].tolist() == pytest.approx([1.0, 2.0])
    assert curve["mean"] == pytest.approx([0.025, 0.011])
    assert np.all(curve["low"] <= curve["mean"]) and np.all(curve["mean"] <= curve["high"])
    # A percentile interval of the mean of three values lies within their range.
    assert np.all(curve["low"] >= np.array([0.02, 0.01]) - 1e-12) and np.all(curve["high"] <= np.array([0.03, 0.012]) + 1e-12)


def test_seeds_of_different_budgets_are_compared_at_the_steps_they_share(monkeypatch):
    curves = {0: {30: 0.02, 60: 0.01, 90: 0.015}, 1: {15: 0.05, 30: 0.03, 45: 0.02, 60: 0.012}, 2: {30: 0.04}}
    monkeypatch.setattr(learning_curves, "AGENT_NAMES", ("sac",))
    monkeypatch.setattr(learning_curves, "pretrained_folder", lambda name, env, seed: seed)
    monkeypatch.setattr(learning_curves, "read_metadata", lambda seed: {"wall_time_s": 60.0 * (seed + 1), "timesteps": 2000})
    monkeypatch.setattr(learning_curves, "read_curve", lambda seed: [{"timesteps": t, "rmse_ss_iqm": v} for t, v in curves[seed].items()])
    monkeypatch.setattr(learning_curves, "shipped_seeds", lambda name, env: [0, 1])
    curve = learning_curves.curves("backlash_envs/Example1-v0")["sac"]
    # The shared steps 30 and 60, then the end of each run (its last point) at the longest run's last step.
    assert curve["timesteps"].tolist() == [30, 60, 90]
    np.testing.assert_allclose(curve["values"], [[0.02, 0.01, 0.015], [0.03, 0.012, 0.012]])
    # Each seed's best point is its own, wherever it lies.
    np.testing.assert_allclose(curve["best"], [0.01, 0.012])
    curves[2] = {45: 0.04}
    monkeypatch.setattr(learning_curves, "shipped_seeds", lambda name, env: [0, 2])
    with pytest.raises(ValueError, match=r"the seeds \[0, 2\] of sac on backlash_envs/Example1-v0 share no validation point"):
        learning_curves.curves("backlash_envs/Example1-v0")


def test_a_retrained_grid_is_drawn_beside_the_shipped_agents_at_its_share_of_the_program(tmp_path):
    import json
    import shutil

    env = "backlash_envs/Example1-v0"
    if not shipped_seeds("ppo", env):
        pytest.skip("no shipped ppo")
    grid = tmp_path / "ppo-Example1"
    for seed in (0, 1):
        shutil.copytree(pretrained_folder("ppo", env, seed), grid / f"seed{seed}")
        path = grid / f"seed{seed}" / "metadata.json"
        metadata = json.loads(path.read_text()) | {"backend": "jax", "trained_with_seeds": [0, 1], "wall_time_s": 120.0}
        path.write_text(json.dumps(metadata))
    data = learning_curves.curves(env, beside=tmp_path)
    assert {"ppo", "ppo, jax"} <= set(data) and list(data["ppo, jax"]["seeds"]) == [0, 1]
    # Two seeds in one program of 120 s: a minute a run, spread along its steps.
    curve = data["ppo, jax"]
    steps = json.loads((grid / "seed0" / "metadata.json").read_text())["timesteps"]
    np.testing.assert_allclose(curve["minutes"], curve["timesteps"] * 60.0 / steps / 60.0)
    assert set(learning_curves.curves(env, beside=tmp_path / "nothing")) == set(learning_curves.curves(env))
    # The shipped runs themselves, found in a grid folder, are not drawn twice.
    shipped_copy = tmp_path / "copy"
    for seed in shipped_seeds("ppo", env):
        shutil.copytree(pretrained_folder("ppo", env, seed), shipped_copy / "ppo-Example1" / f"seed{seed}")
    assert set(learning_curves.curves(env, beside=shipped_copy)) == set(learning_curves.curves(env))
