import re

import pytest

from agents.experiments.readme_results import FIGURE_DIR, FIGURES, TARGETS, copy_figures, main, paste, paste_everywhere, ship_results


def test_paste_replaces_only_its_block():
    readme = "intro\n<!-- results:a -->\nold\n<!-- /results:a -->\n<!-- results:b -->\nkeep\n<!-- /results:b -->\n"
    updated = paste(readme, "a", "| new |\n")
    assert "| new |" in updated and "old" not in updated and "keep" in updated
    assert paste(updated, "a", "| new |\n") == updated


def test_paste_needs_the_block(tmp_path):
    with pytest.raises(ValueError, match="results:c"):
        paste("no blocks", "c", "x")
    readme, table = tmp_path / "README.md", tmp_path / "t.md"
    readme.write_text("<!-- results:t -->\n<!-- /results:t -->\n")
    table.write_text("| 1 |\n")
    assert main(["--into", str(readme), "--paste", f"t={table}"]) == 0
    assert "| 1 |" in readme.read_text()


def test_each_block_goes_to_every_file_that_has_it_with_its_figures(tmp_path):
    readme, page, figures = tmp_path / "README.md", tmp_path / "results.md", tmp_path / "figures"
    readme.write_text("<!-- results:comparison -->\nold\n<!-- /results:comparison -->\n")
    page.write_text("<!-- results:comparison -->\nold\n<!-- /results:comparison -->\n<!-- results:held_out -->\n<!-- /results:held_out -->\n")
    made = tmp_path / "run"
    made.mkdir()
    (made / "results.md").write_text("| new |\n")
    (made / "held_out.md").write_text("| held |\n")
    (made / "results.csv").write_text("env,policy\n")
    for name in FIGURES["comparison"]:
        (made / name).write_bytes(b"png " + name.encode())
    argv = [
        "--into",
        str(readme),
        str(page),
        "--figures",
        str(figures),
        "--shipped",
        str(tmp_path / "shipped" / "results.csv"),
        "--paste",
        f"comparison={made / 'results.md'}",
        f"held_out={made / 'held_out.md'}",
    ]
    assert main(argv) == 0
    assert "| new |" in readme.read_text() and "| held |" not in readme.read_text()
    assert "| new |" in page.read_text() and "| held |" in page.read_text()
    assert sorted(path.name for path in figures.iterdir()) == sorted(FIGURES["comparison"])
    assert (figures / FIGURES["comparison"][0]).read_bytes() == b"png " + FIGURES["comparison"][0].encode()
    assert (tmp_path / "shipped" / "results.csv").read_text() == "env,policy\n"  # what backlash score reads


def test_a_block_no_file_has_or_a_missing_figure_is_an_error(tmp_path):
    page = tmp_path / "results.md"
    page.write_text("<!-- results:comparison -->\n<!-- /results:comparison -->\n")
    with pytest.raises(ValueError, match="results:robustness"):
        paste_everywhere({page: page.read_text()}, "robustness", "x")
    table = tmp_path / "results_table.md"
    table.write_text("| t |\n")
    with pytest.raises(FileNotFoundError, match="profiles_Example1-v1.png"):
        copy_figures("comparison", table, tmp_path / "figures")
    with pytest.raises(FileNotFoundError, match="results.csv is missing"):
        ship_results("comparison", table, tmp_path / "shipped.csv")
    assert ship_results("robustness", table, tmp_path / "shipped.csv") is None


def test_the_readme_and_the_results_page_hold_every_block():
    text = "".join(path.read_text() for path in TARGETS)
    for name in (
        "reproduction",
        "reproduction_default_dt",
        "robustness",
        "initial_error",
        "held_out",
        "comparison",
        "learning_curves",
        "benchmarks",
        "memory_ablation",
        "residual",
        "mutation",
        "holds_everywhere",
        "headline",
        "drive_headline",
        "drive_matrix",
        "improvement",
        "imitation_ablation",
        "break_even",
        "break_even_summary",
    ):
        assert f"<!-- results:{name} -->" in text and f"<!-- /results:{name} -->" in text
    # The README keeps the headline table and the heat maps; the results page has every table, and the figures.
    readme = TARGETS[0].read_text()
    assert "<!-- results:headline -->" in readme and "<!-- results:comparison -->" in TARGETS[1].read_text()
    for name in FIGURES["matrix"]:
        assert f"](docs/figures/{name})" in readme
    page = TARGETS[1].read_text()
    for figures in FIGURES.values():
        for name in figures:
            assert f"figures/{name}" in page and (FIGURE_DIR / name).is_file()


def test_the_readme_counts_the_cells_that_hold_from_the_shipped_results():
    # The count the README prints is the comparison's own, on the rows backlash score ships.
    import re

    from agents.evaluation.score import SHIPPED_RESULTS
    from agents.evaluation.summary import read_summary
    from agents.evaluation.tables import holds_sentences

    readme = TARGETS[0].read_text()
    block = re.search(r"<!-- results:holds_everywhere -->\n(.*?)\n<!-- /results:holds_everywhere -->", readme, re.S)
    assert block is not None and block.group(1) == holds_sentences(read_summary(SHIPPED_RESULTS))


def test_holds_everywhere_counts_by_the_stated_rule():
    from agents.evaluation.tables import holds_everywhere

    def row(env, policy, split, failed, rmse, tv):
        return {"env": env, "policy": policy, "split": split, "failed_rate": failed, "rmse_ss_iqm": rmse, "tv_rate_median": tv}

    summary = [
        row("a/A-v1", "scheme1_aw", "test", 0.0, 0.02, 100.0),
        row("a/A-v1", "simplex_sac", "test", 0.0, 0.01, 150.0),  # exactly at both bounds: met
        row("a/A-v1", "scheme1_aw", "noise", 0.0, 0.02, 100.0),
        row("a/A-v1", "simplex_sac", "noise", 0.01, 0.001, 10.0),  # one failure (diverged or lost): missed
        row("a/B-v1", "scheme1_aw", "noise", 0.0, 0.02, 100.0),
        row("a/B-v1", "simplex_sac", "noise", 0.0, 0.0101, 10.0),  # above half the error: missed
    ]
    assert holds_everywhere(summary) == (
        "`simplex_sac` meets it on 1 of the 3 split x task cells (0 of the 2 off the distribution) and misses on `noise` (A-v1, B-v1)."
    )
    assert holds_everywhere(summary[:2]) == "`simplex_sac` meets it on 1 of the 1 split x task cells."
    # nominal_plant is the training distribution's (its nominal plant), not off it.
    nominal = [row("a/A-v1", "scheme1_aw", "nominal_plant", 0.0, 0.02, 100.0), row("a/A-v1", "simplex_sac", "nominal_plant", 0.0, 0.001, 10.0)]
    assert holds_everywhere(summary + nominal) == (
        "`simplex_sac` meets it on 2 of the 4 split x task cells (0 of the 2 off the distribution) and misses on `noise` (A-v1, B-v1)."
    )
    assert holds_everywhere([row("a/A-v1", "pid", "test", 0.0, 0.1, 1.0)]) == ""


def test_the_readmes_headline_table_is_the_shipped_results():
    import re

    from agents.evaluation.score import SHIPPED_RESULTS
    from agents.evaluation.summary import read_summary
    from agents.evaluation.tables import headline_table

    readme = TARGETS[0].read_text()
    block = re.search(r"<!-- results:headline -->\n(.*?)<!-- /results:headline -->", readme, re.S)
    assert block is not None and block.group(1) == headline_table(read_summary(SHIPPED_RESULTS))


def test_the_headline_puts_what_leads_with_an_exact_and_a_wrong_model_side_by_side():
    from agents.evaluation.tables import headline_table

    def row(policy, split, rmse, failed=0.0, lost=0.0):
        bounds = {f"rmse_ss_{end}": rmse for end in ("iqm", "lo", "hi")}
        base = {
            "env": "a/A-v1",
            "policy": policy,
            "split": split,
            "privileged": policy == "oracle",
            "seeds": 1,
            "failed_rate": failed,
            "lost_rate": lost,
        }
        return base | bounds | {"tv_rate_median": 100.0, "reward_iqm": 0.5}

    summary = [
        row("nmpc", "test", 1e-4),
        row("pid", "test", 0.01),
        row("oracle", "test", 1e-6),
        row("adaptive_nmpc", "test", 2e-4),
        row("nmpc", "plant_mismatch", 0.3, failed=0.25, lost=0.002),
        row("pid", "plant_mismatch", 0.02),
        row("adaptive_nmpc", "plant_mismatch", 3e-4),
        row("sac", "test", 0.003),
        row("sac", "plant_mismatch", 0.004),
    ]
    lines = headline_table(summary, best=1, references=("oracle",)).splitlines()
    assert (
        lines[0] == "| task | policy | knows | seeds | `test` rmse_ss IQM [95 % CI] | `plant_mismatch` rmse_ss IQM [95 % CI] | tv_rate median (1/s) |"
    )
    # Sorted by the test figure: the best on test (nmpc), the best on the wrong model (adaptive_nmpc), the
    # reference, and the best agent that learned without a teacher (sac), though it leads on neither.
    assert [line.split(" | ")[1] for line in lines[2:]] == ["oracle (*privileged*)", "nmpc", "adaptive_nmpc", "sac"]
    assert lines[3] == (
        "| A-v1 | nmpc | the nominal model | 1 | 1.00e-04 [1.00e-04, 1.00e-04]; reward 0.500 | 0.3000 [0.3000, 0.3000], 0.25 failed (0.002 lost); "
        "reward 0.500 | 100 |"
    )
    assert "| not scored |" in headline_table(summary + [row("pid_told", "test", 1e-5)], best=1, references=())
    # Without a model-error split, only the test column.
    assert "plant_mismatch" not in headline_table([entry for entry in summary if entry["split"] == "test"])


def test_the_captions_say_the_env_settings_and_count_scenarios_right():
    from agents.evaluation.plots import matrix_label
    from agents.evaluation.tables import results_table

    assert "Test split: 1 held-out randomised scenario per seed" in results_table([], 1)
    assert "100 held-out randomised scenarios per seed" in results_table([], 100) and "default env settings (dt = 0.01 s, 20 s)" in results_table(
        [], 100
    )
    caption = results_table([], 5, {"dt": 0.005, "input_delay": 1})
    assert "env settings: the ids' defaults with dt = 0.005, input_delay = 1;" in caption and "dt = 0.01 s" not in caption
    # A heat map's cell that was not scored says so, unlike one that diverged.
    assert matrix_label(None) == "not\nscored"
    assert matrix_label({"rmse_ss_iqm": float("inf"), "failed_rate": 0.3}) == "inf\n30% failed"
    assert matrix_label({"rmse_ss_iqm": 0.00123, "failed_rate": 0.0}) == "0.0012"
    assert matrix_label({"rmse_ss_iqm": 0.0025, "failed_rate": 0.002}) == "0.0025\n0.2% failed"  # 1 of 500: never "0%"


@pytest.mark.parametrize(("policies", "splits"), [(2, 2), (1, 1), (12, 12)])
def test_the_heat_maps_title_lies_within_its_figure_at_any_size(policies, splits):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from agents.evaluation.plots import matrix_figure

    summary = [
        {"env": "backlash_envs/RobotArm-v1", "policy": f"policy{i}", "split": f"split{j}", "rmse_ss_iqm": 0.001 * (1 + i + j), "failed_rate": 0.0}
        for i in range(policies)
        for j in range(splits)
    ]
    figure = matrix_figure(summary, "backlash_envs/RobotArm-v1")
    FigureCanvasAgg(figure).draw()
    title, frame = figure.axes[0].title.get_window_extent(), figure.bbox
    assert frame.x0 <= title.x0 and title.x1 <= frame.x1 and frame.y0 <= title.y0 and title.y1 <= frame.y1, (title, frame)


def test_the_readme_is_the_short_tour():
    readme = TARGETS[0].read_text()
    assert len(readme.splitlines()) <= 250
    sections = re.findall(r"^## (.*)$", readme, re.M)
    assert sections[:2] == ["Set-up", "Quickstart"]


def test_the_readings_leaders_are_the_shipped_results():
    # The reading (README, In short): adaptive_nmpc leads on Example 1 and the motor-driven arm and
    # nmpc on the arm, none diverged; the uncertain plant costs nmpc about 1.9x and 110x its
    # exact-plant error there; the best agent without a teacher is 9.6, 7.3 and 194 times the leader's.
    from agents.evaluation.score import SHIPPED_RESULTS
    from agents.evaluation.summary import read_summary
    from agents.evaluation.tables import UNTAUGHT_AGENTS

    rows = read_summary(SHIPPED_RESULTS)
    cell = {(row["env"].split("/")[-1], row["policy"], row["split"]): row for row in rows}
    for task, leader, ratio in (("Example1-v1", "adaptive_nmpc", 9.6), ("RobotArm-v1", "nmpc", 7.3), ("MotorArm-v1", "adaptive_nmpc", 194)):
        test = {name: row for (env, name, split), row in cell.items() if env == task and split == "test" and not row["privileged"]}
        assert min(test, key=lambda name: test[name]["rmse_ss_iqm"]) == leader and test[leader]["diverged_rate"] == 0.0
        best = min(row["rmse_ss_iqm"] for name, row in test.items() if name in UNTAUGHT_AGENTS)
        assert best / test[leader]["rmse_ss_iqm"] == pytest.approx(ratio, rel=0.03)
    for task, cost in (("Example1-v1", 1.9), ("MotorArm-v1", 110)):
        assert cell[task, "nmpc", "test"]["rmse_ss_iqm"] / cell[task, "nmpc", "nominal_plant"]["rmse_ss_iqm"] == pytest.approx(cost, rel=0.03)
