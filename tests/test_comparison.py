import csv

import numpy as np
import pytest

from agents.common.pretrained import shipped_seeds
from agents.evaluation.comparison import compare
from agents.evaluation.jobs import evaluate_suite, make_jobs
from agents.evaluation.summary import RESULT_COLUMNS
from backlash_envs.suites import make_suite

ARM, EX1 = "backlash_envs/RobotArm-v1", "backlash_envs/Example1-v1"


def read(path):
    with open(path) as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_compare_writes_results_episodes_table_and_plots(tmp_path):
    table = compare([ARM, EX1], ["pid", "zero", "oracle"], 4, tmp_path, progress=False)
    results = read(tmp_path / "results.csv")
    assert [(row["env"], row["policy"]) for row in results] == [(env, name) for env in (ARM, EX1) for name in ("pid", "zero", "oracle")]
    assert list(results[0]) == list(RESULT_COLUMNS)
    zero = next(row for row in results if row["policy"] == "zero" and row["env"] == EX1)
    assert float(zero["diverged_rate"]) == 1.0 and zero["rmse_ss_iqm"] == "inf" and float(zero["diverged_lo"]) > 0.3
    oracle = next(row for row in results if row["policy"] == "oracle" and row["env"] == ARM)
    assert oracle["privileged"] == "True" and float(oracle["rmse_ss_lo"]) <= float(oracle["rmse_ss_iqm"]) <= float(oracle["rmse_ss_hi"])
    episodes = read(tmp_path / "episodes.csv")
    assert len(episodes) == 2 * 3 * (1 + 4)
    assert {row["reason"] for row in episodes if row["policy"] == "zero" and row["env"] == EX1} == {"left the state bound"}
    assert "oracle (*privileged*)" in table and (tmp_path / "results.md").read_text() == table
    for name in ("paper_scenario", "profiles", "distributions"):
        assert (tmp_path / f"{name}_RobotArm-v1.png").stat().st_size > 0


def test_every_policy_sees_the_same_held_out_scenarios():
    rows, _ = evaluate_suite([ARM], ["zero", "pid"], 3, progress=False)
    test = make_suite("test", 3)
    for name in ("zero", "pid"):
        assert [row["reset_seed"] for row in rows if row["policy"] == name] == [0, *test.seeds]
    # Zero input: the arm's response to the scenario alone; different scenarios give different episodes.
    assert len({round(row["rmse"], 9) for row in rows if row["policy"] == "zero"}) == 4


@pytest.mark.slow
def test_a_policy_giving_up_on_a_scenario_fails_that_scenario_only(tmp_path):
    # Scheme II overflows its Nussbaum gain on some of these arm scenarios (eta_max lowered to make it happen).
    from agents.evaluation import jobs, policies

    rows, _ = evaluate_suite([ARM], ["scheme2"], 6, progress=False)
    assert all(np.isfinite(row["rmse"]) for row in rows)
    job = jobs.EvaluationJob(ARM, "scheme2", None, 6)
    original = policies.make_policy
    policies.make_policy = lambda name, envs: original(name, envs, eta_max=5.0)
    try:
        failed = [row for row in jobs.evaluate_job(job)["rows"] if row["reason"].startswith("NussbaumOverflowError")]
    finally:
        policies.make_policy = original
    assert 0 < len(failed) < 7 and all(row["diverged"] == 1.0 for row in failed)


def test_unknown_names_and_bad_counts_are_refused():
    with pytest.raises(ValueError, match="unknown policy"):
        make_jobs([ARM], ["mpc"], 1)
    with pytest.raises(ValueError, match="env id"):
        make_jobs(["CartPole-v1"], ["pid"], 1)
    with pytest.raises(ValueError, match="scenarios must be an integer >= 0"):
        make_jobs([ARM], ["pid"], -1)


@pytest.mark.slow
def test_two_runs_with_the_same_arguments_write_identical_results(tmp_path):
    # Envs, baselines and one machine's agents are deterministic: the files agree byte for byte.
    arguments = ([EX1], ["scheme1_aw", "pid"], 3)
    compare(*arguments, tmp_path / "first", progress=False)
    compare(*arguments, tmp_path / "second", progress=False)
    for name in ("results.csv", "episodes.csv", "results.md"):
        assert (tmp_path / "first" / name).read_bytes() == (tmp_path / "second" / name).read_bytes()
    assert not (tmp_path / "first" / "residual.md").exists()  # no residual agent scored


@pytest.mark.skipif(not shipped_seeds("residual_sac", EX1), reason="no shipped residual_sac")
@pytest.mark.slow
def test_compare_writes_each_residual_agent_against_its_base(tmp_path):
    compare([EX1], ["scheme1_aw", "residual_sac"], 2, tmp_path / "r", progress=False)
    seeds = len(shipped_seeds("residual_sac", EX1))
    assert f"| Example1-v1 | residual_sac | scheme1_aw | {seeds} | {2 * seeds} |" in (tmp_path / "r" / "residual.md").read_text()


def test_default_policies_run_each_agent_on_the_tasks_it_is_shipped_for(monkeypatch):
    from agents.evaluation import jobs as comparison

    shipped = {("residual_ppo", "backlash_envs/Example1-v1"): [0, 1]}
    monkeypatch.setattr(comparison, "shipped_seeds", lambda name, env_id: shipped.get((name, env_id), []))
    env_ids = ["backlash_envs/Example1-v1", ARM]
    policies = comparison.default_policies(env_ids)
    assert "residual_ppo" in policies and "sac" not in policies
    jobs = comparison.make_jobs(env_ids, policies, 1, shipped_only=True)
    assert [(job.env_id, job.seed) for job in jobs if job.policy == "residual_ppo"] == [
        ("backlash_envs/Example1-v1", 0),
        ("backlash_envs/Example1-v1", 1),
    ]
    # Asked for by name, an agent with no shipped seed on a task is an error.
    with pytest.raises(ValueError, match="no shipped residual_ppo agent for backlash_envs/RobotArm-v1"):
        comparison.make_jobs(env_ids, ["residual_ppo"], 1)


def test_compare_over_splits_writes_the_robustness_matrix(tmp_path):
    table = compare([ARM], ["pid", "zero"], 2, tmp_path, progress=False, splits=("test", "input_delay"))
    results = read(tmp_path / "results.csv")
    assert [(row["policy"], row["split"]) for row in results] == [("pid", "test"), ("pid", "input_delay"), ("zero", "test"), ("zero", "input_delay")]
    episodes = read(tmp_path / "episodes.csv")
    assert sorted({row["split"] for row in episodes}) == ["input_delay", "paper", "test"]
    assert sum(row["split"] == "input_delay" for row in episodes) == 2 * 2
    matrix = (tmp_path / "matrix.md").read_text()
    assert "| policy | `test` | `input_delay` |" in matrix and "- `input_delay`: the command reaches the actuator 2 control periods" in matrix
    assert matrix in table and (tmp_path / "matrix_RobotArm-v1.png").stat().st_size > 0
    # The test split's table is the plain comparison's: the matrix adds to it, it does not change it.
    assert (tmp_path / "results.md").read_text().startswith("Test split: 2 held-out")


def test_a_comparison_off_the_test_split_writes_its_matrix_and_no_empty_test_files(tmp_path):
    import warnings

    # A told row alone is scored on the delayed split only; one split that is not test gets its matrix too.
    for folder, policies, splits in (
        (tmp_path / "told", ["scheme1_aw_told"], ("test", "input_delay")),
        (tmp_path / "one", ["pid"], ("input_delay",)),
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            table = compare([ARM], policies, 2, folder, progress=False, splits=splits)
        written = sorted(path.name for path in folder.iterdir())
        assert written == [
            "episodes.csv",
            "holds_everywhere.md",
            "matrix.md",
            "matrix_RobotArm-v1.png",
            "paper_scenario_RobotArm-v1.png",
            "results.csv",
            "settings.json",
        ]
        assert table.startswith("Robustness matrix: every policy on 2 held-out scenarios") and f"| {policies[0]} |" in table


def test_splits_are_checked_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="split"):
        compare([ARM], ["pid"], 1, tmp_path / "never", splits=("tset",))
    assert not (tmp_path / "never").exists()
    assert make_jobs([ARM], ["pid"], 1, splits=("all",))[0].splits[-4:] == ("quantization", "plant_mismatch", "friction", "nominal_plant")


def test_summarize_on_synthetic_episodes_counts_divergence_as_inf():
    from agents.evaluation.summary import summarize

    def episode(split, seed, rmse_ss, diverged=False, lost=False, reward=0.5):
        return {
            "env": ARM,
            "policy": "p",
            "seed": seed,
            "split": split,
            "rmse_ss": rmse_ss,
            "max_abs_ss": 2 * rmse_ss,
            "tv_rate": 10.0,
            "peak_v": 5.0,
            "reward": reward,
            "diverged": float(diverged),
            "lost": float(lost),
            "failed": float(diverged or lost),
            "trained_on": "v0",
        }

    rows = [episode("paper", 0, 0.5)] + [episode("test", 0, value, reward=value) for value in (0.1, 0.2, 0.3, 0.4)]
    rows += [episode("test", 0, 0.0, diverged=True, reward=0.0)]
    (entry,) = summarize(rows)
    assert entry["split"] == "test" and entry["episodes"] == 5 and entry["diverged_rate"] == entry["failed_rate"] == 0.2
    # IQM of (0.1, 0.2, 0.3, 0.4, inf): the mean of the middle 50 %, scipy's trim_mean at 0.25 -> (0.2, 0.3, 0.4).
    assert entry["rmse_ss_iqm"] == pytest.approx(0.3) and entry["rmse_ss_mean"] == np.inf
    assert entry["paper_rmse_ss"] == 0.5 and entry["max_abs_ss_iqm"] == pytest.approx(0.6)
    # The reward is as earned, the diverged episode's 0 included: IQM of (0, 0.1, 0.2, 0.3, 0.4) -> (0.1, 0.2, 0.3).
    assert entry["reward_iqm"] == pytest.approx(0.2) and entry["reward_mean"] == pytest.approx(0.2) and entry["paper_reward"] == 0.5
    assert entry["reward_lo"] <= entry["reward_iqm"] <= entry["reward_hi"] and entry["trained_on"] == "v0"
    # An episode that lost tracking is a failure like a diverged one, in the error's every statistic.
    (lost,) = summarize(rows[:-1] + [episode("test", 0, 0.05, lost=True, reward=0.9)])
    assert (lost["failed_rate"], lost["lost_rate"], lost["diverged_rate"]) == (0.2, 0.2, 0.0)
    assert lost["rmse_ss_iqm"] == pytest.approx(0.3) and lost["rmse_ss_mean"] == np.inf and lost["failed_lo"] > 0.0


@pytest.mark.slow
def test_reuse_takes_over_the_held_out_episodes_it_holds_and_runs_the_rest(tmp_path):
    compare([EX1], ["pid"], 3, tmp_path / "first", progress=False, splits=("test", "far_start"))
    compare([EX1], ["pid"], 3, tmp_path / "again", progress=False, splits=("test", "far_start"), reuse=tmp_path / "first")
    for name in ("results.csv", "episodes.csv"):
        assert (tmp_path / "first" / name).read_bytes() == (tmp_path / "again" / name).read_bytes()
    # The reused rows are read, not recomputed: a marked value in the earlier file comes through,
    # while the paper's scenario and a policy the file lacks are run.
    episodes = read(tmp_path / "first" / "episodes.csv")
    marked = next(row for row in episodes if row["split"] == "far_start")
    marked["rmse_ss"] = "12.5"
    with open(tmp_path / "first" / "episodes.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(episodes[0]))
        writer.writeheader()
        writer.writerows(episodes)
    compare([EX1], ["pid", "zero"], 3, tmp_path / "third", progress=False, splits=("test", "far_start"), reuse=tmp_path / "first")
    third = read(tmp_path / "third" / "episodes.csv")
    assert [row["rmse_ss"] for row in third if row["scenario"] == marked["scenario"] and row["policy"] == "pid" and row["split"] == "far_start"] == [
        "12.5"
    ]
    paper = [row for row in third if row["split"] == "paper" and row["policy"] == "pid"]
    assert paper and paper[0]["rmse_ss"] == next(row["rmse_ss"] for row in episodes if row["split"] == "paper")
    assert len([row for row in third if row["policy"] == "zero"]) == 1 + 2 * 3
    # Asking for more scenarios than the file holds runs the job in full.
    compare([EX1], ["pid"], 4, tmp_path / "fourth", progress=False, splits=("test", "far_start"), reuse=tmp_path / "first")
    assert "12.5" not in {row["rmse_ss"] for row in read(tmp_path / "fourth" / "episodes.csv")}


def test_a_retrained_agent_does_not_take_over_its_predecessors_episodes():
    from agents.common.pretrained import trained_version
    from agents.evaluation.jobs import plan_jobs, shipped_version
    from agents.evaluation.reuse import reusable_rows
    from backlash_envs.metrics import METRIC_NAMES
    from backlash_envs.suites import make_suite

    suite = make_suite("test", 2)
    rows = [
        {"split": "test", "scenario": label, "reset_seed": seed, "trained_on": "v0", **dict.fromkeys(METRIC_NAMES, 0.0)}
        for label, seed in zip(suite.labels(), suite.seeds)
    ]
    key = (EX1, "ppo", 0)
    assert reusable_rows({key: rows}, key, ("test",), 2, "v0") == tuple(rows)
    assert reusable_rows({key: rows}, key, ("test",), 2, "v1") == ()
    # A baseline's rows carry no version: a row that claims one is not a baseline's.
    assert reusable_rows({key: rows}, key, ("test",), 2) == ()
    jobs = {spec: job for job in plan_jobs([EX1], ["pid", "ppo", "simplex_sac"], 2) for spec in [job.policy]}
    assert shipped_version(jobs["pid"]) == ""
    assert shipped_version(jobs["ppo"]) == trained_version("ppo", EX1)
    assert shipped_version(jobs["simplex_sac"]) == trained_version("sac", EX1)


def test_reuse_of_a_folder_without_episodes_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(FileNotFoundError, match="episodes.csv"):
        compare([EX1], ["pid"], 3, tmp_path / "out", progress=False, reuse=tmp_path)
    assert not (tmp_path / "out").exists()


def same_rows(first, second):
    # Row by row, NaN equal to NaN (a diverged episode's steady-state figures).
    return len(first) == len(second) and all(
        a.keys() == b.keys() and all(a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]) for key in a) for a, b in zip(first, second)
    )


def test_jobs_run_as_groups_of_one_agents_seeds_on_one_task():
    from agents.evaluation.jobs import EvaluationJob, group_jobs

    jobs = make_jobs([ARM, EX1], ["pid", "sac", "ppo"], 2)
    groups = group_jobs(jobs)
    assert [job for group in groups for job in group] == jobs
    assert [(group[0].env_id, group[0].policy, len(group)) for group in groups] == [
        (env, name, len(shipped_seeds(name, env)) if name != "pid" else 1) for env in (ARM, EX1) for name in ("pid", "sac", "ppo")
    ]
    # Only jobs that differ in their seed alone share a batch: not a baseline's, not another split's or count's.
    pid = EvaluationJob(ARM, "pid", None, 2)
    sac = [EvaluationJob(ARM, "sac", seed, 2) for seed in (0, 1)]
    assert [
        len(group) for group in group_jobs([pid, pid, *sac, EvaluationJob(ARM, "sac", 2, 3), EvaluationJob(ARM, "sac", 3, 3, ("far_start",))])
    ] == [1, 1, 2, 1, 1]


@pytest.mark.parametrize(
    ("env_id", "name", "shared"),
    [("backlash_envs/MotorArm-v1", "sac", False), (ARM, "ppo_lstm", False), (ARM, "residual_sac", True), (EX1, "simplex_sac", True)],
)
@pytest.mark.slow
def test_seeds_side_by_side_give_each_seed_its_results_alone(env_id, name, shared):
    from agents.evaluation.jobs import evaluate_job, evaluate_jobs, load_job_agent
    from agents.evaluation.policies import StackedPolicy

    jobs = tuple(make_jobs([env_id], [name], 2)[:2])
    # Residual and supervised agents share one copy of their base over every seed's rows.
    stacked = StackedPolicy([load_job_agent(job.policy, job.env_id, job.seed) for job in jobs], 2)
    assert (stacked.shared_base is not None) == shared
    together = evaluate_jobs(jobs)
    for job, result in zip(jobs, together):
        alone = evaluate_job(job)
        assert same_rows(result["rows"], alone["rows"]) and {row["seed"] for row in result["rows"]} == {job.seed}
        assert all(np.array_equal(result["paper"][key], alone["paper"][key]) for key in ("t", "e", "v", "yr"))


def test_the_ranking_table_counts_the_pairs_of_the_rule_and_names_each_pair_the_reward_orders_the_other_way():
    from agents.evaluation.tables import policy_label, ranking_pairs, ranking_table, ranking_tables

    def row(policy, iqm, tv, reward, env=ARM, split="test", trained_on=""):
        return {
            "env": env,
            "policy": policy,
            "split": split,
            "privileged": False,
            "rmse_ss_iqm": iqm,
            "tv_rate_median": tv,
            "reward_mean": reward,
            "trained_on": trained_on,
        }

    summary = [
        row("accurate", 1e-4, 150.0, 0.8),
        row("good", 2e-4, 100.0, 0.7),  # exactly half of its error and 1.5x its activity: a pair
        row("chatters", 1e-5, 1000.0, 0.25),  # more accurate than good, but 10x as active: no pair with it
        row("lost", np.inf, 1000.0, 0.1),  # failed on most episodes: never the better one
        row("other task", 1e-6, 1.0, 0.0, env=EX1),
        row("off split", 1e-6, 1.0, 0.0, split="far_start"),
    ]
    pairs = {(better["policy"], worse["policy"]) for better, worse in ranking_pairs(summary)}
    assert pairs == {("accurate", "good"), ("accurate", "lost"), ("good", "lost"), ("chatters", "lost")}
    table = ranking_table(summary)
    assert "| RobotArm-v1 | 4 | 0 | +0.1000 (accurate over good) |" in table and "\n- " not in table
    summary[1]["reward_mean"] = 0.85  # the reward now orders accurate and good the other way
    table = ranking_table(summary)
    assert "| RobotArm-v1 | 4 | 1 | -0.0500 (accurate over good) |" in table
    assert "- RobotArm-v1: accurate (rmse_ss 1.00e-04, tv_rate 150, reward 0.8000) earns no more than good (rmse_ss 2.00e-04" in table
    assert ranking_table([row("alone", 1e-4, 1.0, 0.5)]) == ""
    # Every split with a pair, test first, whatever the summary's order.
    summary.insert(0, row("off split worse", 1e-3, 1.0, 0.5, split="far_start"))
    tables = ranking_tables(summary)
    assert tables == ranking_table(summary) + "\n" + ranking_table(summary, "far_start") and "on `far_start`" in tables
    assert ranking_tables([row("alone", 1e-4, 1.0, 0.5, split="far_start")]) == ""
    assert policy_label(row("ppo", 1e-3, 1.0, 0.5, trained_on="v0")) == "ppo (*trained on v0*)"
    assert policy_label(row("ppo", 1e-3, 1.0, 0.5, env="backlash_envs/RobotArm-v0", trained_on="v0")) == "ppo"
    assert policy_label(row("pid", 1e-3, 1.0, 0.5)) == "pid"


@pytest.mark.parametrize(
    ("env_id", "name", "scenarios"),
    [(EX1, "scheme1_aw", 3), pytest.param(ARM, "ppo", 16, marks=pytest.mark.slow), pytest.param(ARM, "residual_sac", 16, marks=pytest.mark.slow)],
)
def test_splits_of_one_rule_share_a_batch_and_give_each_episode_as_its_split_alone(env_id, name, scenarios, monkeypatch):
    # A torch agent's rows are compared at 16 scenarios a split: its products round a row in blocks
    # of rows, so a row's last bit may move with its place in the batch (docs/results.md).
    from agents.evaluation import jobs as jobs_module

    splits = ("test", "point_to_point", "friction", "nominal_plant", "input_delay", "load_disturbance")
    batches = jobs_module.suite_batches(env_id, [make_suite(split, 2) for split in splits])
    assert [[suite.name for suite in batch] for batch in batches] == [
        ["test", "friction", "nominal_plant", "load_disturbance"],
        ["point_to_point"],
        ["input_delay"],
    ]
    group = tuple(make_jobs([env_id], [name], scenarios, splits=splits)[:2])
    together = jobs_module.evaluate_jobs(group)
    monkeypatch.setattr(jobs_module, "suite_batches", lambda env_id, suites, env_kwargs=None: [(suite,) for suite in suites])
    alone = jobs_module.evaluate_jobs(group)
    assert all(same_rows(a["rows"], b["rows"]) for a, b in zip(together, alone))
    assert [row["split"] for row in together[0]["rows"]] == ["paper"] + [split for split in splits for _ in range(scenarios)]


def test_the_drives_jobs_leave_out_the_splits_and_baselines_that_do_not_apply(capsys):
    from agents.evaluation.jobs import default_policies
    from backlash_envs.suites import EVALUATION_SPLITS, task_splits

    drive = "backlash_envs/TwoMassDrive-v1"
    policies = default_policies([drive])
    assert {"cascade", "cascade_gap", "nmpc", "adaptive_nmpc", "zero"} <= set(policies)
    assert not {"scheme1", "pid", "oracle", "nmpc_told"} & set(policies)
    assert "cascade" not in default_policies([EX1])
    jobs = make_jobs([drive, EX1], ["zero", "cascade", "scheme1"], 2, shipped_only=True, splits=EVALUATION_SPLITS)
    assert {(job.env_id, job.policy) for job in jobs} == {(drive, "zero"), (drive, "cascade"), (EX1, "zero"), (EX1, "scheme1")}
    assert all(job.splits == (task_splits(drive) if job.env_id == drive else EVALUATION_SPLITS) for job in jobs)
    said = capsys.readouterr().err
    assert "TwoMassDrive-v1 has no far_start" in said
    from agents.evaluation import jobs as planning

    planning._SAID.clear()  # each note is said once a process: start afresh
    make_jobs([drive], ["zero"], 2, shipped_only=True, splits=("input_delay",))
    assert "told rows" not in capsys.readouterr().err  # nmpc_told and scheme1_aw_told do not steer the drive
    make_jobs([EX1], ["zero"], 2, shipped_only=True, splits=("input_delay",))
    assert "told rows" in capsys.readouterr().err
    with pytest.raises(ValueError, match="cascade does not steer backlash_envs/Example1-v1's plant"):
        make_jobs([EX1], ["cascade"], 2)
    with pytest.raises(ValueError, match="nmpc_told does not steer backlash_envs/TwoMassDrive-v1's plant \\(TwoMassDrive\\)"):
        make_jobs([drive], ["nmpc_told"], 2, splits=("input_delay",))
    told = make_jobs([drive, EX1], ["nmpc_told", "nmpc"], 2, shipped_only=True, splits=("input_delay",))
    assert {(job.env_id, job.policy) for job in told} == {(drive, "nmpc"), (EX1, "nmpc_told"), (EX1, "nmpc")}
