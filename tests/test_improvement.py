"""Every policy against nmpc (agents.evaluation.improvement): the probability of improvement and the
normalised profiles, from a comparison's episodes."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from agents.evaluation import improvement
from agents.evaluation.summary import write_csv


def episode(env, policy, split, seed, rmse, diverged=False):
    return {"env": f"backlash_envs/{env}", "policy": policy, "split": split, "seed": seed, "rmse_ss": rmse, "diverged": diverged}


def rows():
    out = []
    for split in ("test", "noise"):
        out += [episode("A-v1", "nmpc", split, -1, value) for value in (2.0, 4.0)]
        out += [episode("B-v1", "nmpc", split, -1, value) for value in (1.0, 6.0)]
        out += [episode("A-v1", "learned", split, 0, 1.0), episode("A-v1", "learned", split, 1, 2.0), episode("A-v1", "learned", split, 1, 3.0)]
        out += [episode("B-v1", "learned", split, 0, 5.0)]
    out += [episode("A-v1", "pid", "test", -1, 9.0, diverged=True), episode("A-v1", "pid", "paper", -1, 0.1)]
    return out


def test_each_policy_is_measured_against_nmpc_per_split_over_its_tasks():
    entries = improvement.improvement(rows())
    assert [(entry["split"], entry["policy"], entry["tasks"]) for entry in entries] == [
        ("test", "learned", 2),
        ("test", "pid", 1),
        ("noise", "learned", 2),
    ]
    learned = entries[0]
    # A: 0.75 (pairs as in tests/test_statistics.py), B: 5 against 1 and 6: 0.5; their mean.
    assert (learned["poi_A-v1"], learned["poi_B-v1"], learned["poi"]) == pytest.approx((0.75, 0.5, 0.625))
    assert learned["poi_lo"] <= learned["poi"] <= learned["poi_hi"]
    # Normalised by nmpc's IQM on each task (A: 3, B: 3.5): 1/3, 2/3, 1 and 1.43; within 1: 3 of 4, within 1.5: all.
    assert learned["within_1"] == 0.75 and learned["within_1.5"] == 1.0
    assert entries[1]["poi"] == 0.0 and entries[1]["within_10"] == 0.0  # diverged: behind in every pair, never within
    assert improvement.improvement([row for row in rows() if row["policy"] != "nmpc"]) == []


def test_the_table_and_the_csv_hold_every_entry(tmp_path):
    entries = improvement.improvement(rows())
    table = improvement.improvement_table(entries)
    assert "| policy | `test` | `noise` |" in table
    assert f"| learned | 0.62 [{entries[0]['poi_lo']:.2f}, {entries[0]['poi_hi']:.2f}] |" in table
    assert "| pid | 0.00 [0.00, 0.00] | n/a |" in table and "| learned | 1.00 | 1.00 |" in table
    write_csv(tmp_path / "improvement.csv", entries)
    with (tmp_path / "improvement.csv").open() as handle:
        read = list(csv.DictReader(handle))
    assert len(read) == 3 and float(read[0]["poi"]) == pytest.approx(0.625) and read[1]["poi_B-v1"] == ""


def test_the_figure_has_a_panel_per_split(tmp_path):
    pytest.importorskip("matplotlib")
    path = improvement.plot_improvement_profiles(rows(), tmp_path / "profiles.png")
    assert path.stat().st_size > 0
    assert np.all(np.diff(improvement.FIGURE_RATIOS) > 0)


@pytest.mark.slow
def test_compare_writes_every_policy_against_nmpc_where_it_was_scored(tmp_path):
    pytest.importorskip("casadi")
    from agents.evaluation.comparison import compare

    compare(["backlash_envs/RobotArm-v1"], ["nmpc", "pid"], 2, tmp_path / "with", progress=False)
    table = (tmp_path / "with" / "improvement.md").read_text()
    assert "| policy | `test` |" in table and "| pid | " in table and "| nmpc |" not in table
    assert (tmp_path / "with" / "profiles_vs_nmpc.png").stat().st_size > 0
    with (tmp_path / "with" / "improvement.csv").open() as handle:
        (row,) = list(csv.DictReader(handle))
    assert (row["split"], row["policy"], row["reference"], row["tasks"]) == ("test", "pid", "nmpc", "1")
    compare(["backlash_envs/RobotArm-v1"], ["pid"], 2, tmp_path / "without", progress=False)
    assert not (tmp_path / "without" / "improvement.md").exists()


def test_a_reference_that_failed_on_most_episodes_of_a_task_gives_no_scale_there_and_the_rest_still_counts():
    # B's nmpc fails on both episodes (IQM inf): the profile pools A alone; on a split where the
    # reference failed everywhere, the profile's shares are NaN (n/a in the table), not an error.
    rows = [episode("A-v0", "nmpc", "test", -1, value) for value in (2.0, 4.0)]
    rows += [episode("B-v0", "nmpc", "test", -1, 1.0, diverged=True) for _ in range(2)]
    rows += [episode("A-v0", "learned", "test", 0, 1.0), episode("B-v0", "learned", "test", 0, 5.0)]
    rows += [episode("A-v0", "nmpc", "far", -1, 1.0, diverged=True), episode("A-v0", "learned", "far", 0, 1.0)]
    test, far = improvement.improvement(rows)
    assert test["tasks"] == 2 and test["within_1"] == 1.0 and test["poi_B-v0"] == 1.0
    assert far["split"] == "far" and np.isnan(far["within_1.5"]) and far["poi"] == 1.0
    assert "| learned | 1.00 | n/a |" in improvement.improvement_table([test, far])
