import re

import pytest

from agents.cli import main


def run(capsys, *argv):
    with pytest.raises(SystemExit) as exit_info:
        main(list(argv))
    return exit_info.value.code, capsys.readouterr().err


def test_list_shows_envs_policies_and_agents(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in (
        "backlash_envs/Example1-v1",
        "backlash_envs/RobotArm-v1",
        "backlash_envs/Example1Randomized-v1",
        "scheme1",
        "scheme2",
        "scheme1_aw",
        "scheme2_aw",
        "oracle",
        "pid",
        "uncompensated",
        "zero",
        "ppo",
        "sac",
        "td3",
    ):
        assert name in out
    # Every split on its own line with what it moves, and how to set a keyword of one's own.
    from backlash_envs.suites import EVALUATION_SPLITS, OOD_DESCRIPTIONS

    lines = out.splitlines()
    for split in EVALUATION_SPLITS:
        assert sum(line.startswith(f"  {split}: ") for line in lines) == 1
        assert split == "test" or f"  {split}: {OOD_DESCRIPTIONS[split]}" in lines
    assert "plant_uncertainty=0.3" in out


def test_unknown_algo_env_and_policy_are_clear_errors(capsys, tmp_path):
    code, err = run(capsys, "train", "--algo", "dqn", "--env", "backlash_envs/Example1-v1", "--out", str(tmp_path / "m"))
    assert code == 2 and "valid: ppo, sac, td3, ppo_lstm, ampc" in err  # the imitation agents are train's too
    code, err = run(capsys, "train", "--algo", "ppo", "--env", "CartPole-v1", "--out", str(tmp_path / "m"))
    assert code == 2 and "backlash_envs/Example1-v1" in err
    code, err = run(capsys, "compare", "--policies", "mpc", "--out", str(tmp_path / "c"))
    assert code == 2 and "scheme1" in err and "td3" in err
    assert not (tmp_path / "c").exists()


def test_compare_refuses_a_non_empty_output_folder(capsys, tmp_path):
    (tmp_path / "keep.txt").write_text("mine")
    code, err = run(capsys, "compare", "--policies", "zero", "--scenarios", "0", "--out", str(tmp_path))
    assert code == 2 and "not empty" in err


def test_evaluate_prints_the_summary_table(capsys):
    assert main(["evaluate", "--policies", "pid", "zero", "--envs", "backlash_envs/RobotArm-v1", "--scenarios", "2"]) == 0
    captured = capsys.readouterr()
    out = captured.out
    assert "| RobotArm-v1 | pid | the observation | 1 | 2 |" in out and "| RobotArm-v1 | zero | nothing | 1 | 2 |" in out
    assert "evaluate (" in captured.err and "compare (" not in captured.err  # the bar names the command that runs
    assert main(["evaluate", "--policies", "pid", "--envs", "backlash_envs/RobotArm-v1", "--scenarios", "1", "--no-progress"]) == 0
    assert "evaluate (" not in capsys.readouterr().err  # --no-progress, as score and train have it


@pytest.mark.slow
def test_train_and_reproduce_subcommands(capsys, tmp_path):
    import yaml

    hyperparams = tmp_path / "ppo.yml"
    entry = {
        "policy": "MlpPolicy",
        "n_envs": 2,
        "n_timesteps": 128,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "normalize": True,
        "validation_scenarios": 2,
    }
    hyperparams.write_text(yaml.safe_dump({"backlash_envs/RobotArm-v1": entry}))
    argv = [
        "train",
        "--algo",
        "ppo",
        "--env",
        "backlash_envs/RobotArm-v1",
        "--out",
        str(tmp_path / "m"),
        "--hyperparams",
        str(hyperparams),
        "--no-progress",
    ]
    assert main(argv) == 0
    saved = capsys.readouterr().out.strip().splitlines()[-1]
    assert (tmp_path / "m" / "model.zip").is_file()
    # Every figure of the save line is rounded (four significant digits), none printed to the last bit.
    number = r"\d+(\.\d{1,4})?(e-?\d+)?"
    assert re.fullmatch(
        rf"saved \S+: 128 steps in {number} s; selected at \d+ steps \(validation rmse_ss IQM {number}\); "
        rf"paper scenario: rmse_ss {number}, max_abs_ss {number}(, diverged)?",
        saved,
    ), saved
    code, err = run(capsys, *argv)
    assert code == 2 and "exists" in err
    assert main(["reproduce", "--out", str(tmp_path / "r"), "--dt", "0.01", "--duration", "11"]) == 0
    assert (tmp_path / "r" / "fig3_example1_scheme1.png").is_file()


@pytest.mark.slow
def test_train_grid_from_the_command_line_shows_progress_and_resumes(capsys, tmp_path):
    import yaml

    hyperparams = tmp_path / "sac.yml"
    entry = {"policy": "MlpPolicy", "n_timesteps": 120, "learning_starts": 40, "buffer_size": 500, "batch_size": 16, "validation_scenarios": 2}
    hyperparams.write_text(yaml.safe_dump({"backlash_envs/Example1Randomized-v1": entry}))
    argv = ["train", "--algo", "sac", "--env", "backlash_envs/Example1Randomized-v1", "--seeds", "3", "4", "--out", str(tmp_path / "grid")]
    argv += ["--hyperparams", str(hyperparams)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "seed 3:" in captured.out and "seed 4:" in captured.out and "trained in" in captured.out
    # In-process, each run shows its own bar of env steps, and one bar counts the runs.
    assert "sac backlash_envs/Example1Randomized-v1 seed 3" in captured.err and "120/120" in captured.err and "2/2" in captured.err
    grid = tmp_path / "grid"
    assert sorted(path.name for path in grid.iterdir()) == ["seed3", "seed4"]  # no lock file left
    assert main(argv) == 0
    assert captured.out.count("skipped") == 0 and capsys.readouterr().out.count("already there, skipped") == 2
    # The grid's folder is not a model folder: each command that takes one names its seeds' folders.
    said = f"{grid} is a grid written by backlash train --seeds (seeds 3, 4), not a model folder: name one seed's folder, e.g. {grid / 'seed3'}"
    for command in (["score", str(grid)], ["compare", "--policies", str(grid)]):
        code, err = run(capsys, *command, "--envs", "Example1-v1", "--scenarios", "1", "--out", str(tmp_path / command[0]), "--no-progress")
        assert code == 2 and said in err, err
    import agents

    with pytest.raises(
        ValueError, match=rf"^load_pretrained loads a shipped agent by name; '{grid / 'seed3'}' is a folder: load it with agents.load_agent"
    ):
        agents.load_pretrained(str(grid / "seed3"), "Example1-v1")
    assert agents.load_agent(grid / "seed3").metadata["seed"] == 3


@pytest.mark.slow
def test_train_residual_scale_threads_and_tensorboard_reach_the_run(capsys, tmp_path):
    import json

    import torch
    import yaml

    hyperparams = tmp_path / "residual_sac.yml"
    entry = {"policy": "MlpPolicy", "n_timesteps": 100, "learning_starts": 40, "buffer_size": 500, "batch_size": 16, "validation_scenarios": 2}
    hyperparams.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": entry}))
    threads = torch.get_num_threads()
    argv = ["train", "--algo", "sac", "--env", "backlash_envs/RobotArmRandomized-v1", "--residual", "scheme1_aw", "--residual-scale", "7.5"]
    argv += [
        "--threads",
        "1",
        "--tensorboard",
        str(tmp_path / "tb"),
        "--out",
        str(tmp_path / "m"),
        "--hyperparams",
        str(hyperparams),
        "--no-progress",
    ]
    try:
        torch.set_num_threads(2)
        assert main(argv) == 0
        assert torch.get_num_threads() == 1  # the run's torch threads
    finally:
        torch.set_num_threads(threads)
    metadata = json.loads((tmp_path / "m" / "metadata.json").read_text())
    assert metadata["base"] == "scheme1_aw" and metadata["residual_scale"] == 7.5
    assert any(path.name.startswith("events.out.tfevents") for path in (tmp_path / "tb").rglob("*"))
    code, err = run(capsys, *argv[:-6], "--residual-scale", "-1", "--out", str(tmp_path / "n"), "--hyperparams", str(hyperparams), "--no-progress")
    assert code == 2 and "residual" in err and not (tmp_path / "n").exists()


def test_compare_force_writes_into_a_non_empty_folder_and_refuses_without_it(capsys, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    base = ["compare", "--envs", "backlash_envs/RobotArm-v1", "--policies", "zero", "--scenarios", "2", "--out", str(out)]
    code, err = run(capsys, *base)
    assert code == 2 and "--force" in err and not (out / "results.csv").exists()
    assert main(base + ["--force"]) == 0
    assert (out / "results.csv").is_file() and (out / "keep.txt").read_text() == "mine"


def test_list_gives_a_shipped_agents_note_on_its_line_and_only_there(capsys):
    from agents.common import pretrained

    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    noted = [line for line in lines if line.startswith("  ppo ") and "MotorArm-v1" in line]
    assert len(noted) == 1 and noted[0].endswith(": " + pretrained.shipped_note("ppo", "MotorArmRandomized-v1"))
    assert "does not learn the task" in noted[0]
    assert pretrained.shipped_note("ppo", "backlash_envs/RobotArm-v1") is None
    assert not any("does not learn" in line for line in lines if "RobotArm" in line)
