import csv

import numpy as np

from agents.comparison import compare, evaluate_suite, suite


def test_suite_is_the_same_for_every_policy():
    assert suite(2) == [("paper", {}, 0), ("random-0", {"randomize": True}, 1000), ("random-1", {"randomize": True}, 1001)]


def test_compare_writes_table_csv_and_plot(tmp_path):
    table = compare(["backlash_envs/RobotArm-v0", "backlash_envs/Example1-v0"], ["pid", "zero"], 1, tmp_path)
    assert "| RobotArm-v0 | pid | 2 |" in table
    with open(tmp_path / "results.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 4
    assert {"env", "policy", "episodes", "rmse", "rmse_ss", "max_abs_ss", "iae", "tv_rate", "peak_v", "diverged"} <= set(rows[0])
    zero = next(row for row in rows if row["policy"] == "zero" and row["env"].endswith("Example1-v0"))
    assert float(zero["diverged"]) == 1.0
    assert (tmp_path / "results.md").read_text() == table
    assert (tmp_path / "paper_scenario_RobotArm-v0.png").stat().st_size > 0


def test_every_policy_sees_the_same_scenarios():
    rows = evaluate_suite(["backlash_envs/RobotArm-v0"], ["zero", "pid"], 2, progress=False)
    by_policy = {name: [row for row in rows if row["policy"] == name] for name in ("zero", "pid")}
    assert [row["seed"] for row in by_policy["zero"]] == [row["seed"] for row in by_policy["pid"]] == [0, 1000, 1001]
    # Zero input: the arm's response to the scenario alone; different scenarios give different episodes.
    assert len({round(row["rmse"], 9) for row in by_policy["zero"]}) == 3
    assert all(np.isfinite(row["rmse"]) for row in rows)


def test_two_runs_with_the_same_arguments_write_identical_results(tmp_path):
    # Envs, baselines and one machine's agents are deterministic: the files agree byte for byte.
    arguments = (["backlash_envs/Example1-v0"], ["scheme1", "pid", "sac"], 1)
    compare(*arguments, tmp_path / "first")
    compare(*arguments, tmp_path / "second")
    for name in ("results.csv", "episodes.csv", "results.md"):
        assert (tmp_path / "first" / name).read_bytes() == (tmp_path / "second" / name).read_bytes()
