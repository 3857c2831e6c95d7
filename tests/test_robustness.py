"""The robustness tables: the width/ratio/reference sweep, the initial-error sweep, the held-out table.

Short episodes (12 s; the steady state starts at 10 s) keep these fast; the figures the README
quotes come from ``python -m baselines.experiments.robustness`` at full length.
"""

import math

import numpy as np
import pytest

from baselines.experiments import held_out, initial_error, robustness

SHORT = 12.0


@pytest.fixture(scope="module")
def sweep_rows():
    return [robustness.run_scenario(scenario) for scenario in robustness.scenarios(0.01, SHORT)]


@pytest.mark.slow
def test_the_sweep_covers_every_env_scheme_and_scenario(sweep_rows, tmp_path):
    labels = dict.fromkeys(row["scenario"] for row in sweep_rows)
    assert len(labels) == len(robustness.WIDTH_SCALES) * len(robustness.SLOPE_RATIOS) + len(robustness.REFERENCES)
    assert len(sweep_rows) == len(labels) * len(robustness.ENV_IDS) * len(robustness.SCHEMES)
    for row in sweep_rows:
        # Either a finite figure or a run marked diverged: never a silent NaN.
        assert row["diverged"] or (math.isfinite(row["max_abs_ss"]) and math.isfinite(row["tv_rate"]))
    # Where v* falls below 50, v_max was lowered to |v*| (Assumption 1), so no run asks for more.
    assert all(row["peak_v"] <= robustness.V_MAX + 1e-9 for row in sweep_rows if not row["diverged"])
    table = robustness.robustness_table(sweep_rows, 0.01, SHORT)
    assert sum(line.startswith("| width") or line.startswith("| y_r") for line in table.splitlines()) == len(labels)
    assert f"{sum(row['within_bound'] for row in sweep_rows)} of {len(sweep_rows)} runs" in table
    assert robustness.plot(sweep_rows, tmp_path / "r.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_documented_sweep_holds_on_a_subset_at_its_period():
    # The results page: "76 of 76 runs within 0.1 after 10 s, none diverged" (dt = 1e-3, 40 s; the
    # worst 0.055). Ten of the runs, at that period for 12 s: the window 10-12 s lies inside the
    # page's 10-40 s, so each must stay within the bound (a margin of almost 2 on the worst). The two
    # Scheme II runs on Example 1 that diverge at the envs' default dt = 0.01 are among them.
    runs = robustness.scenarios(1e-3, SHORT)
    assert len(runs) == 76
    chosen = runs[::10] + [
        run
        for run in runs
        if run.scheme == "scheme2" and run.env_id.endswith("Example1-v1") and run.label in ("width x0.5, r = 1.1", "y_r = 1.2 sin(0.5t) + 0.3")
    ]
    for run in chosen:
        row = robustness.run_scenario(run)
        assert not row["diverged"] and row["max_abs_ss"] <= robustness.BOUND == 0.1, run


def test_a_failing_run_is_reported_not_raised(monkeypatch):
    def overflow(*args, **kwargs):
        raise OverflowError("Nussbaum gain overflowed")

    monkeypatch.setattr(robustness, "simulate", overflow)
    row = robustness.run_scenario(robustness.scenarios(0.01, SHORT)[0])
    assert row["diverged"] == 1 and not row["within_bound"] and "Nussbaum" in row["error"]


def test_saturation_aware_scheme_survives_initial_errors_the_paper_law_does_not(tmp_path):
    rows = initial_error.initial_error_sweep(duration=SHORT, policies=("scheme1", "scheme1_aw"))
    assert len(rows) == 2 * 2 * len(initial_error.INITIAL_ERRORS)
    by = {(row["env"], row["policy"], row["e0"]): row for row in rows}
    for env in ("backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1"):
        assert not any(by[(env, "scheme1_aw", e0)]["diverged"] for e0 in initial_error.INITIAL_ERRORS)
        # The paper's law leaves the state bound from the largest initial errors (issue 9's finding).
        assert by[(env, "scheme1", 2.0)]["diverged"] and by[(env, "scheme1", -2.0)]["diverged"]
        assert by[(env, "scheme1", 2.0)]["reason"]
    table = initial_error.initial_error_table(rows, 0.01, SHORT)
    assert "| Example1-v1 | scheme1_aw | 0 | none |" in table
    assert initial_error.plot(rows, tmp_path / "e0.png").stat().st_size > 10_000


def test_held_out_table_counts_every_scenario_and_marks_the_oracle():
    rows = held_out.held_out_figures(duration=SHORT, count=8, policies=("scheme1_aw", "oracle"))
    assert [(row["env"].split("/")[1], row["policy"]) for row in rows] == [
        ("Example1-v1", "scheme1_aw"),
        ("Example1-v1", "oracle"),
        ("RobotArm-v1", "scheme1_aw"),
        ("RobotArm-v1", "oracle"),
    ]
    assert all(row["scenarios"] == 8 and row["diverged"] == 0 for row in rows)
    oracle = [row for row in rows if row["policy"] == "oracle"]
    controller = [row for row in rows if row["policy"] == "scheme1_aw"]
    assert all(o["max_abs_ss_median"] < 1e-3 < c["max_abs_ss_median"] for o, c in zip(oracle, controller))
    table = held_out.held_out_table(rows, 0.01, SHORT)
    assert "oracle (*privileged*) | 0/8 |" in table and "e-0" in table  # small figures in scientific notation


def test_held_out_table_marks_a_diverged_median():
    rows = [
        {"env": "backlash_envs/Example1-v1", "policy": "scheme2", "scenarios": 4, "diverged": 3, "max_abs_ss_median": np.inf},
    ]
    rows[0].update(max_abs_ss_p90=np.inf, tv_rate_median=np.inf, dt=0.01)
    assert "| Example1-v1 | scheme2 | 3/4 | diverged | diverged | diverged |" in held_out.held_out_table(rows, 0.01, 20.0)


def test_the_command_writes_every_table_and_plot(sweep_rows, monkeypatch, tmp_path, capsys):
    e0_rows = initial_error.initial_error_sweep(duration=SHORT, policies=("scheme1_aw",))
    held = held_out.held_out_figures(duration=SHORT, count=4, policies=("pid",))
    monkeypatch.setattr(robustness, "sweep", lambda dt, duration, workers: sweep_rows)
    monkeypatch.setattr(initial_error, "initial_error_sweep", lambda: e0_rows)
    monkeypatch.setattr(held_out, "held_out_figures", lambda dt: [{**row, "dt": dt} for row in held])
    assert robustness.main(["--out", str(tmp_path / "r"), "--dt", "0.01", "--duration", str(SHORT)]) == 0
    written = sorted(path.name for path in (tmp_path / "r").iterdir())
    assert written == sorted(
        ["robustness.csv", "robustness.md", "robustness.png", "initial_error.csv", "initial_error.md", "initial_error.png", "held_out.md"]
        + ["held_out_dt0.01.csv", "held_out_dt0.001.csv"]
    )
    held_table = (tmp_path / "r" / "held_out.md").read_text()
    assert "dt = 0.01 s" in held_table and "dt = 0.001 s" in held_table
    assert "runs within" in capsys.readouterr().out
