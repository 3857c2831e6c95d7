"""``backlash score``: one policy scored on every task and placed among shipped rows it does not rerun."""

import csv
import math

import pytest

from agents.evaluation.comparison import compare
from agents.evaluation.jobs import default_policies
from agents.evaluation.score import SHIPPED_RESULTS, card, score, verdict
from agents.evaluation.summary import RESULT_COLUMNS, read_summary
from backlash_envs.registration import ENV_IDS

ARM = "backlash_envs/RobotArm-v1"


def row(lo, hi, **extra):
    return {"rmse_ss_lo": lo, "rmse_ss_hi": hi, **extra}


def test_the_verdict_is_decided_by_disjoint_intervals_only():
    assert verdict(row(0.001, 0.002), row(0.003, 0.004)) == "better"
    assert verdict(row(0.003, 0.004), row(0.001, 0.002)) == "worse"
    assert verdict(row(0.001, 0.0031), row(0.003, 0.004)) == "not distinguishable"
    assert verdict(row(0.01, math.inf), row(0.003, 0.004)) == "worse"  # diverged on more than a quarter
    assert verdict(row(math.inf, math.inf), row(math.inf, math.inf)) == "not distinguishable"
    assert verdict(row(math.nan, math.nan), row(0.003, 0.004)) == "not distinguishable"


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """A small 'last full compare' of two baselines on the arm."""
    out = tmp_path_factory.mktemp("shipped")
    compare([ARM], ["pid", "zero"], 3, out, force=True, progress=False)
    return out / "results.csv"


@pytest.mark.slow
def test_score_places_the_policy_among_the_shipped_rows_without_rerunning_them(tmp_path, shipped):
    text = score("scheme1_aw", [ARM], 3, out=tmp_path / "card", shipped=shipped, progress=False)
    lines = [line for line in text.splitlines() if line.startswith("| ")]

    names = [line.split(" | ")[0].lstrip("| ") for line in lines[1:]]
    assert names == ["**scheme1_aw** (yours)", "pid", "zero"]  # best rmse_ss IQM first
    zero_line = lines[-1]
    assert zero_line.endswith("| better |")  # zero leaves the arm hanging: its interval lies far above
    with open(tmp_path / "card" / "results.csv") as handle:
        written = list(csv.DictReader(handle))
    assert list(written[0]) == list(RESULT_COLUMNS) and [entry["policy"] for entry in written] == ["scheme1_aw"]
    assert (tmp_path / "card" / "card.md").read_text() == text


def test_the_card_tells_where_the_shipped_rows_stand_on_other_scenarios(shipped):
    summary = read_summary(shipped)
    text = card([dict(summary[0], policy="mine")], summary, 5)
    assert "The shipped rows stand on 3 test scenarios per seed, yours on 5." in text


def test_a_broken_policy_gets_its_card_with_the_reason(tmp_path, shipped):
    (tmp_path / "broken.py").write_text("def make(env):\n    raise KeyError('gains')\n")
    text = score(f"{tmp_path / 'broken.py'}:make", [ARM], 2, shipped=shipped, progress=False)
    assert "| 1.00 [" in text  # every episode failed
    assert "RobotArm-v1: 3 x the factory raised KeyError: 'gains'" in text


def test_bad_arguments_leave_no_folder(tmp_path, shipped):
    with pytest.raises(ValueError, match="unknown policy"):
        score("mpc", [ARM], 1, out=tmp_path / "never", shipped=shipped)
    assert not (tmp_path / "never").exists()
    with pytest.raises(FileNotFoundError, match="no shipped results"):
        score("pid", [ARM], 1, shipped=tmp_path / "missing.csv")


def test_the_shipped_results_hold_every_default_policy_on_every_task():
    rows = read_summary(SHIPPED_RESULTS)
    for env_id in ENV_IDS:
        expected = set(default_policies([env_id]))
        assert expected <= {entry["policy"] for entry in rows if entry["env"] == env_id}
    assert all(entry["episodes"] == 100 * entry["seeds"] for entry in rows)
