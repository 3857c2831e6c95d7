"""The mutation-testing command (.ci/mutation.py): its groups and its report on hand-made mutmut results."""

import json
import shutil
import subprocess

import pytest

pytest.importorskip("mutmut", reason="the mutation extra is not installed")


@pytest.fixture
def mutation(load_repo_module):
    return load_repo_module(".ci/mutation.py")


def write_meta(root, path, codes):
    meta = root / f"{path}.meta"
    meta.parent.mkdir(parents=True, exist_ok=True)
    meta.write_text(json.dumps({"exit_code_by_key": codes}))


@pytest.fixture
def results(tmp_path):
    # mutmut's exit codes: 1 killed, 0 survived, 36 timeout, 33 no tests, 34 skipped.
    write_meta(
        tmp_path / "g1" / "mutants",
        "pkg/a.py",
        {"pkg.a.x_f__mutmut_1": 1, "pkg.a.x_f__mutmut_2": 1, "pkg.a.x_f__mutmut_3": 36, "pkg.a.x_f__mutmut_4": 0},
    )
    codes = {"pkg.sub.b.x_g__mutmut_1": 1, "pkg.sub.b.x_g__mutmut_2": 0, "pkg.sub.b.x_g__mutmut_3": 33, "pkg.sub.b.x_g__mutmut_4": 34}
    write_meta(tmp_path / "g2" / "mutants", "pkg/sub/b.py", codes)
    return tmp_path


def test_every_module_to_mutate_is_in_exactly_one_group(mutation):
    mutation.check_groups()  # raises SystemExit naming the modules otherwise
    modules = [module for modules, _ in mutation.GROUPS.values() for module in modules]
    assert "backlash_envs/tracking_env.py" in modules and "baselines/scheme1.py" in modules
    for _, tests in mutation.GROUPS.values():
        assert all((mutation.ROOT / test).is_file() for test in tests)


def test_scores_count_timeouts_as_killed_and_leave_out_skipped_and_equivalent(mutation, results):
    statuses = mutation.read_statuses([results / "g1" / "mutants", results / "g2" / "mutants"])
    rows = {row["module"]: row for row in mutation.score_rows(statuses, {"pkg.a.x_f__mutmut_4": "same"})}
    assert rows["pkg.a"]["score"] == pytest.approx(100.0)  # 3 killed (one by timeout), the survivor equivalent
    assert (rows["pkg.a"]["mutants"], rows["pkg.a"]["equivalent"]) == (4, 1)
    assert rows["pkg.sub.b"]["score"] == pytest.approx(100 / 3)  # killed 1 of 3: a survivor and an untested one
    assert (rows["pkg.sub.b"]["survived"], rows["pkg.sub.b"]["untested"], rows["pkg.sub.b"]["mutants"]) == (1, 1, 3)
    assert rows["total"]["score"] == pytest.approx(100 * 4 / 6)


def report(mutation, results, *floors):
    return mutation.main(["--report-only", "--module-floor", floors[0], "--overall-floor", floors[1]])


def test_the_report_fails_below_a_floor_on_a_stale_entry_and_on_an_unchecked_mutant(mutation, results, monkeypatch, capsys):
    equivalent = results / "equivalent.txt"
    monkeypatch.setattr(mutation, "EQUIVALENT_FILE", equivalent)
    monkeypatch.setattr(mutation, "WORK", results)
    monkeypatch.setattr(mutation, "GROUPS", {"g1": ((), ()), "g2": ((), ())})
    monkeypatch.setattr(mutation, "check_groups", lambda: None)
    equivalent.write_text("# reviewed\npkg.a.x_f__mutmut_4  # returns the same value either way\n")
    assert report(mutation, results, "30", "60") == 0
    assert report(mutation, results, "40", "60") == 1
    assert "pkg.sub.b: 33.3 % < 40 %" in capsys.readouterr().err
    equivalent.write_text("pkg.a.x_f__mutmut_1  # killed, so not equivalent\n")
    assert report(mutation, results, "0", "0") == 1
    assert "pkg.a.x_f__mutmut_1 is no surviving mutant" in capsys.readouterr().err
    equivalent.write_text("")
    write_meta(results / "g2" / "mutants", "pkg/c.py", {"pkg.c.x_h__mutmut_1": None})
    assert report(mutation, results, "0", "0") == 1
    assert "1 mutants were not checked" in capsys.readouterr().err


def test_an_entry_without_a_reason_is_refused(mutation, tmp_path):
    path = tmp_path / "equivalent.txt"
    path.write_text("pkg.a.x_f__mutmut_4\n")
    with pytest.raises(SystemExit, match="gives no reason"):
        mutation.read_equivalent(path)


@pytest.fixture
def project(tmp_path, mutation, monkeypatch):
    """A repository of one group (a module, its test, a helper) with mutmut's results of a finished run."""
    for relative, text in {
        "pyproject.toml": '[tool.mutmut]\nsource_paths = ["pkg"]\n',
        "pkg/a.py": "def f(x):\n    return x + 1\n",
        "pkg/other.py": "def g():\n    return 0\n",
        "tests/test_a.py": "def test_f():\n    assert f(1) == 2\n",
        "tests/helpers.py": "ONE = 1\n",
    }.items():
        (tmp_path / relative).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / relative).write_text(text)
    for name, value in {"ROOT": tmp_path, "WORK": tmp_path / ".mutation", "RECORD": tmp_path / ".ci" / "record", "LINKED": ("tests",)}.items():
        monkeypatch.setattr(mutation, name, value)
    monkeypatch.setattr(mutation, "GROUPS", {"g": (("pkg/a.py",), ("tests/test_a.py",))})
    mutants = tmp_path / ".mutation" / "g" / "mutants"
    write_meta(mutants, "pkg/a.py", {"pkg.a.x_f__mutmut_1": 1, "pkg.a.x_f__mutmut_2": 0})
    (mutants / "mutmut-stats.json").write_text(json.dumps({"tests_by_mangled_function_name": {"pkg.a.x_f": ["tests/test_a.py::test_f"]}}))
    return tmp_path


class FakeMutmut:
    """Stands in for ``mutmut run``: records each call (its folder, whether earlier results were there) and succeeds."""

    def __init__(self):
        self.calls = []

    def __call__(self, command, cwd, **kwargs):
        mutants = cwd / "mutants"
        self.calls.append((cwd, mutants.is_dir()))
        if not mutants.is_dir():
            write_meta(mutants, "pkg/a.py", {"pkg.a.x_f__mutmut_1": 1})
            (mutants / "mutmut-stats.json").write_text("{}")
        return subprocess.CompletedProcess(command, 0)


def test_a_group_starts_from_its_record_and_is_re_tested_only_when_an_input_changed(mutation, project, monkeypatch):
    mutmut = FakeMutmut()
    monkeypatch.setattr(mutation.subprocess, "run", mutmut)
    mutation.run_group("g", 1)  # no fingerprint yet: mutmut runs, then the record is written
    assert mutmut.calls == [(project / ".mutation" / "g", True)] and (project / ".ci" / "record" / "g.json").is_file()
    shutil.rmtree(project / ".mutation")  # a clean clone: only the record
    mutation.run_group("g", 1)
    assert len(mutmut.calls) == 1  # unchanged: not re-tested
    statuses = mutation.read_statuses([project / ".mutation" / "g" / "mutants"])
    assert statuses == {"pkg.a": {"pkg.a.x_f__mutmut_1": "killed", "pkg.a.x_f__mutmut_2": "survived"}}
    stats = json.loads((project / ".mutation" / "g" / "mutants" / "mutmut-stats.json").read_text())
    assert stats["tests_by_mangled_function_name"] == {"pkg.a.x_f": ["tests/test_a.py::test_f"]}
    (project / "pkg" / "other.py").write_text("def g():\n    return 1\n")  # not the group's
    mutation.run_group("g", 1)
    assert len(mutmut.calls) == 1
    for changed in ("tests/test_a.py", "tests/helpers.py", "pkg/a.py"):
        (project / changed).write_text((project / changed).read_text() + "\n# edited\n")
        mutation.run_group("g", 1)
        assert mutmut.calls[-1] == (project / ".mutation" / "g", True)  # from the earlier results
    assert len(mutmut.calls) == 4
    mutation.run_group("g", 1, fresh=True)
    assert mutmut.calls[-1] == (project / ".mutation" / "g", False)  # every mutant re-tested
    record = json.loads((project / ".ci" / "record" / "g.json").read_text())
    assert record["meta"]["pkg/a.py.meta"]["exit_code_by_key"] == {"pkg.a.x_f__mutmut_1": 1}


def test_a_failed_run_leaves_the_record_as_it_was(mutation, project, monkeypatch):
    monkeypatch.setattr(mutation.subprocess, "run", lambda command, **kwargs: subprocess.CompletedProcess(command, 1))
    mutation.run_group("g", 1)
    assert not (project / ".ci" / "record").exists() and not (project / ".mutation" / "g" / "fingerprint").exists()


def test_ci_refuses_a_group_without_a_record(mutation, project, monkeypatch, capsys):
    monkeypatch.setattr(mutation, "check_groups", lambda: None)
    monkeypatch.setattr(mutation.subprocess, "run", FakeMutmut())
    assert mutation.main(["--ci"]) == 1
    assert "no record for g" in capsys.readouterr().err


def test_the_results_pages_table_is_the_committed_records(mutation, tmp_path, monkeypatch):
    # The record of every group is committed, and the page shows what it scores (read into a scratch folder).
    monkeypatch.setattr(mutation, "WORK", tmp_path)
    assert all(mutation.restore_record(name) for name in mutation.GROUPS), "a group has no record in .ci/mutation_record/"
    statuses = mutation.read_statuses([tmp_path / name / "mutants" for name in mutation.GROUPS])
    table = mutation.markdown_table(mutation.score_rows(statuses, mutation.read_equivalent(mutation.EQUIVALENT_FILE)))
    assert table in (mutation.ROOT / "docs" / "results.md").read_text()


def test_a_mutated_module_left_empty_by_a_stopped_run_is_made_again(mutation, project):
    torn = project / ".mutation" / "g" / "mutants" / "pkg" / "a.py"
    torn.write_text("")
    kept = project / ".mutation" / "g" / "mutants" / "pkg" / "b.py"
    kept.write_text("def h():\n    return 2\n")
    mutation.prepare_group("g")
    assert not torn.exists() and kept.exists() and (torn.parent / "a.py.meta").exists()  # the verdicts stay


def test_local_results_give_way_to_a_record_of_the_current_inputs_only(mutation, project, monkeypatch):
    monkeypatch.setattr(mutation.subprocess, "run", FakeMutmut())
    mutation.run_group("g", 1)  # the record, of the current inputs
    meta = project / ".mutation" / "g" / "mutants" / "pkg" / "a.py.meta"
    write_meta(project / ".mutation" / "g" / "mutants", "pkg/a.py", {"pkg.a.x_f__mutmut_1": 0})  # older local results
    (project / ".mutation" / "g" / "fingerprint").write_text("an older run")
    mutation.prepare_group("g")
    assert json.loads(meta.read_text())["exit_code_by_key"] == {"pkg.a.x_f__mutmut_1": 1, "pkg.a.x_f__mutmut_2": 0}
    write_meta(project / ".mutation" / "g" / "mutants", "pkg/a.py", {"pkg.a.x_f__mutmut_1": 0})
    (project / "pkg" / "a.py").write_text("def f(x):\n    return x + 2\n")  # now the record is stale too
    mutation.prepare_group("g")
    assert json.loads(meta.read_text())["exit_code_by_key"] == {"pkg.a.x_f__mutmut_1": 0}  # kept: mutmut goes on from them


def test_a_group_that_runs_alone_takes_every_core_and_groups_side_by_side_one_each(mutation, project, monkeypatch):
    monkeypatch.setattr(mutation, "GROUPS", {"g": (("pkg/a.py",), ("tests/test_a.py",)), "h": (("pkg/other.py",), ("tests/test_a.py",))})
    monkeypatch.setattr(mutation, "check_groups", lambda: None)
    children = {}
    monkeypatch.setattr(mutation, "run_group", lambda name, count, fresh=False: children.__setitem__(name, count))
    mutation.main(["--groups", "g", "h", "--jobs", "2"])
    assert children == {"g": 1, "h": 1}  # neither has results of its current inputs
    (project / ".mutation" / "g" / "fingerprint").write_text(mutation.fingerprint("g"))
    mutation.main(["--groups", "g", "h", "--jobs", "2"])
    assert children == {"g": 2, "h": 2}  # g is current (not re-tested), so h runs alone on both cores
    mutation.main(["--groups", "g", "h", "--jobs", "2", "--fresh"])
    assert children == {"g": 1, "h": 1}  # every group re-tested
