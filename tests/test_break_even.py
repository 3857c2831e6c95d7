"""The break-even figure: each width is the test list with the plant drawn that wide, the learned
policies are chosen on validation, and "passes nmpc" reads the widths from the first one ahead on."""

import math

import pytest

from agents.evaluation.jobs import evaluate_suite
from agents.evaluation.summary import summarize
from agents.experiments import break_even

ARM = "backlash_envs/RobotArm-v1"


def cell(policy, width, iqm, env=ARM, failed=0.0):
    return {"env": env, "policy": policy, "width": width, "rmse_ss_iqm": iqm, "rmse_ss_lo": iqm, "rmse_ss_hi": iqm, "failed_rate": failed}


def test_a_policy_passes_the_mpc_from_the_first_width_it_stays_ahead_at():
    nmpc = [cell("nmpc", w, iqm) for w, iqm in ((0.0, 1e-4), (0.1, 1e-3), (0.25, 1e-2), (0.5, math.inf))]
    summary = [
        *nmpc,
        *(cell("late", w, iqm) for w, iqm in ((0.0, 1e-3), (0.1, 2e-3), (0.25, 5e-3), (0.5, 1e-2))),
        # ahead at 0.1, behind at 0.25, ahead again at 0.5: it passes from 0.5 on
        *(cell("back and forth", w, iqm) for w, iqm in ((0.0, 1e-3), (0.1, 5e-4), (0.25, 2e-2), (0.5, 1e-1))),
        *(cell("never", w, iqm) for w, iqm in ((0.0, 1e-3), (0.1, 2e-3), (0.25, 5e-2), (0.5, math.inf))),  # inf is not ahead of inf
        *(cell("always", w, 1e-5) for w in (0.0, 0.1, 0.25, 0.5)),
        *(cell("late", w, 1e-9, env="other") for w in (0.0, 0.1)),  # another task's cells are not read
    ]
    assert break_even.passes_from(summary, ARM, "late") == 0.25
    assert break_even.passes_from(summary, ARM, "back and forth") == 0.5
    assert break_even.passes_from(summary, ARM, "never") is None
    assert break_even.passes_from(summary, ARM, "always") == 0.0
    table = break_even.break_even_table(summary, {ARM: {"late": "best agent", "never": "best imitation"}}, 3)
    assert "| task | policy | +-0% | +-10% | +-25% | +-50% | passes nmpc |" in table
    assert "| RobotArm-v1 | late (best agent) | 0.0010 [0.0010, 0.0010] | 0.0020 [0.0020, 0.0020] | 0.0050 [0.0050, 0.0050] |" in table
    assert "| 0.0100 [0.0100, 0.0100] | +-25% |\n" in table
    assert "| RobotArm-v1 | never (best imitation) |" in table and "| never |\n" in table
    assert "| RobotArm-v1 | nmpc | " in table and "| inf [inf, inf] |" in table
    sentence = break_even.break_even_sentence(summary, {ARM: {"late": "best agent", "never": "best imitation"}, "other": {}})
    assert (
        sentence
        == "Where each task's best learned policies pass `nmpc` as the plant's error widens (+-0% to +-50%): RobotArm-v1: `late` from +-25%, `never` never.\n"
    )


def test_each_width_is_the_test_list_with_the_plant_drawn_that_wide():
    # 10 % is v1's test itself and 0 its nominal_plant split: the same episodes, to the last digit.
    summary = break_even.measure([ARM], {ARM: ["pid", "zero"]}, 2, widths=(0.0, 0.1), progress=False)
    rows, _ = evaluate_suite([ARM], ["pid", "zero"], 2, progress=False, splits=("test", "nominal_plant"))
    reference = {(entry["policy"], entry["split"]): entry for entry in summarize(rows)}
    assert [(entry["policy"], entry["width"]) for entry in summary] == [("pid", 0.0), ("zero", 0.0), ("pid", 0.1), ("zero", 0.1)]
    for entry in summary:
        split = "test" if entry["width"] == 0.1 else "nominal_plant"
        same = reference[(entry["policy"], split)]
        assert {key: value for key, value in entry.items() if key not in ("split", "width")} == {
            key: value for key, value in same.items() if key != "split"
        }
    assert summary[0]["rmse_ss_iqm"] != summary[2]["rmse_ss_iqm"]  # the plant's error moves pid
    with pytest.raises(ValueError, match=r"plant_uncertainty must be in \[0, 0.5\], got 0.6"):
        break_even.measure([ARM], {ARM: ["pid"]}, 1, widths=(0.6,), progress=False)


@pytest.mark.slow
def test_the_learned_policies_are_chosen_on_validation(monkeypatch):
    monkeypatch.setattr(break_even, "UNTAUGHT_AGENTS", ("ppo", "sac"))
    monkeypatch.setattr(break_even, "IMITATION_AGENTS", {"ampc": "nmpc"})
    monkeypatch.setattr(break_even, "shipped_seeds", lambda name, env_id: [0] if name != "sac" else [0, 1])
    chosen = break_even.best_learned(ARM, scenarios=2)
    agent = next(name for name, kind in chosen.items() if kind == "best agent")
    assert chosen["ampc"] == "best imitation" and agent in ("ppo", "sac") and len(chosen) == 2
    from agents.evaluation.jobs import EvaluationJob, evaluate_job

    iqm = {}
    for name, seeds in (("ppo", [0]), ("sac", [0, 1])):
        rows = [row for seed in seeds for row in evaluate_job(EvaluationJob(ARM, name, seed, 2, ("validation",)))["rows"]]
        (entry,) = (entry for entry in summarize(rows) if entry["split"] == "validation")
        iqm[name] = entry["rmse_ss_iqm"]
    assert iqm[agent] == min(iqm.values())
    monkeypatch.setattr(break_even, "shipped_seeds", lambda name, env_id: [])
    assert break_even.best_learned(ARM) == {}


def test_the_command_writes_the_table_the_data_and_a_figure_per_task(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(break_even, "BASELINES", ("pid",))
    monkeypatch.setattr(break_even, "REFERENCE", "pid")
    out = tmp_path / "break-even"
    argv = ["--out", str(out), "--envs", ARM, "--scenarios", "1", "--widths", "0", "0.5", "--learned", "zero", "--no-progress"]
    assert break_even.main(argv) == 0
    table = (out / "break_even.md").read_text()
    assert table in capsys.readouterr().out and "| RobotArm-v1 | zero (given) |" in table and table.rstrip().endswith("| never |")
    assert (out / "break_even.csv").read_text().splitlines()[0].startswith("env,policy,width,")
    assert len((out / "break_even.csv").read_text().splitlines()) == 1 + 2 * 2 and ",rmse_ss_iqm," in (out / "break_even.csv").read_text()
    assert (out / "break_even_RobotArm-v1.png").stat().st_size > 0
    assert (
        out / "break_even_summary.md"
    ).read_text() == "Where each task's best learned policies pass `pid` as the plant's error widens (+-0% to +-50%): RobotArm-v1: `zero` never.\n"
    with pytest.raises(FileExistsError):
        break_even.main(argv)
