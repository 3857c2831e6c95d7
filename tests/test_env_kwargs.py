"""Your own settings and envs in every command: ``--env-kwargs key=value`` on score, compare and
evaluate (RL Zoo's convention), and ``--envs`` taking any registered id of a backlash env."""

import json

import gymnasium as gym
import pytest

import backlash_envs  # noqa: F401
from agents import cli
from agents.evaluation.jobs import check_task_id, make_suite, run_suite
from agents.evaluation.score import score

EX1 = "backlash_envs/Example1-v1"


def test_env_kwargs_are_read_as_python_literals():
    assert cli.env_keyword("input_delay=1") == ("input_delay", 1)
    assert cli.env_keyword("reward={'error_scale': 0.05}") == ("reward", {"error_scale": 0.05})
    assert cli.env_keyword("reference=point_to_point") == ("reference", "point_to_point")  # no literal: a string
    assert cli.env_keyword("x0=(0.1, 0.2)") == ("x0", (0.1, 0.2))


def test_score_with_env_kwargs_writes_a_card_and_settings_that_name_them(tmp_path, capsys):
    out = tmp_path / "card"
    argv = ["score", "examples/sliding_mode.py:make_policy", "--envs", "Example1-v1", "--scenarios", "1", "--workers", "1"]
    assert cli.main([*argv, "--no-progress", "--env-kwargs", "input_delay=1", "--out", str(out)]) == 0
    card = (out / "card.md").read_text()
    assert "env settings `input_delay=1` (yours; the shipped rows ran with the registered ones)" in card
    settings = json.loads((out / "settings.json").read_text())
    assert settings["env_kwargs"] == {"input_delay": 1} and settings["splits"] == ["test"] and settings["scenarios"] == 1
    assert "input_delay=1" in capsys.readouterr().out


def test_the_env_kwargs_reach_every_episode():
    suite = make_suite("test", 3)
    plain = run_suite(EX1, "pid", None, suite)[1]
    delayed = run_suite(EX1, "pid", None, suite, env_kwargs={"input_delay": 2})[1]
    assert all(a["rmse_ss"] != b["rmse_ss"] for a, b in zip(plain, delayed))
    envs = gym.make_vec(EX1, num_envs=3, vectorization_mode="vector_entry_point", input_delay=2, **suite.env_kwargs)
    from backlash_envs.rollout import run_batch
    from baselines import make_policy

    by_hand = run_batch(envs, make_policy("pid", envs), list(suite.seeds))[1]
    assert [m["rmse_ss"] for m in by_hand] == [m["rmse_ss"] for m in delayed]


def test_a_bad_env_keyword_or_one_a_split_sets_is_one_line():
    with pytest.raises(ValueError, match=r"^unknown keyword 'dtt'; did you mean 'dt'\?"):
        score("pid", [EX1], 1, env_kwargs={"dtt": 0.01}, progress=False)
    with pytest.raises(ValueError, match=r"^--env-kwargs input_delay: set by the split 'input_delay' itself"):
        score("pid", [EX1], 1, env_kwargs={"input_delay": 1}, splits=("input_delay",), progress=False)
    with pytest.raises(SystemExit):
        cli.main(["score", "pid", "--env-kwargs", "input_delay"])


def test_a_registered_env_of_ones_own_is_scored(capsys):
    if "mypkg/MyPlant-v1" not in gym.registry:
        gym.register("mypkg/MyPlant-v1", entry_point="backlash_envs.tracking_env:BacklashTrackingEnv", kwargs={"plant": "robot_arm", "M": 2.5})
    assert check_task_id("mypkg/MyPlant-v1") == "mypkg/MyPlant-v1"
    assert cli.main(["score", "scheme1_aw", "--envs", "mypkg/MyPlant-v1", "--scenarios", "2", "--workers", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "### MyPlant-v1, split `test`" in out and "No shipped rows for mypkg/MyPlant-v1 on test" in out
    assert "| **scheme1_aw** (yours) | 1 | 2 | 0.00 [" in out  # the arm's preset, on the heavier arm: no divergence


def test_a_training_id_is_scored_as_its_task_and_says_so(capsys):
    from agents.evaluation import jobs as jobs_module
    from agents.evaluation.jobs import make_jobs

    jobs_module._SAID.clear()  # a note is said once per process: this test may not be its first
    jobs = make_jobs(["backlash_envs/RobotArmRandomized-v1"], ["pid"], 1)
    assert {job.env_id for job in jobs} == {"backlash_envs/RobotArm-v1"}
    assert capsys.readouterr().err == (
        "note: backlash_envs/RobotArmRandomized-v1 is scored as its task, backlash_envs/RobotArm-v1: the held-out splits draw their "
        "randomised scenarios themselves, and the rows carry the task's id\n"
    )
    make_jobs(["backlash_envs/RobotArm-v1"], ["pid"], 1)
    assert capsys.readouterr().err == ""


def test_short_and_training_ids_name_their_task_and_others_are_refused():
    assert check_task_id("backlash_envs/RobotArmRandomized-v1") == "backlash_envs/RobotArm-v1"
    with pytest.raises(ValueError, match=r"^unknown env id 'mypkg/Nothing-v1'; the tasks: "):
        check_task_id("mypkg/Nothing-v1")
    with pytest.raises(ValueError, match=r"^env id 'CartPole-v1' is not a backlash env"):
        check_task_id("CartPole-v1")
