import pytest

from backlash_envs.actuator import AsymmetricBacklash
from baselines.experiments.reproduce import CASES, main, reproduction_table
from baselines.experiments.robustness import RobustnessRun, run_scenario, scenarios
from baselines.experiments.simulation import simulate


@pytest.mark.parametrize("case", CASES, ids=lambda case: f"{case.env_id.split('/')[-1]}-{case.policy}")
@pytest.mark.slow
def test_paper_figures_of_merit_within_their_bounds(case):
    # dt = 1e-3 as in the issue; 20 s instead of 40 s keeps the suite fast (the steady state starts at 10 s).
    run = simulate(case.env_id, case.policy, env_kwargs={"dt": 1e-3, "duration": 20.0})
    metrics = run["metrics"]
    assert metrics["diverged"] == 0.0
    assert metrics["max_abs_ss"] <= case.bound
    assert metrics["peak_v"] <= 50.0 <= run["backlash"].v_bound
    assert run["trajectory"]["adaptive"]["W"].shape[1] == 2


@pytest.mark.parametrize(
    ("env_id", "policy", "band"),
    # The paper's bands of the reproduction table at dt = 0.01 (docs/results.md: measured 0.0171,
    # 0.0386, 0.0192, 0.0269 over 40 s); over 20 s the max after 10 s can only be smaller.
    [
        ("backlash_envs/Example1-v1", "scheme1", 0.02),
        ("backlash_envs/Example1-v1", "scheme2", 0.05),
        ("backlash_envs/RobotArm-v1", "scheme1", 0.05),
        ("backlash_envs/RobotArm-v1", "scheme2", 0.05),
    ],
)
def test_presets_stay_in_the_papers_bands_at_the_default_dt(env_id, policy, band):
    metrics = simulate(env_id, policy, env_kwargs={"duration": 20.0})["metrics"]
    assert metrics["diverged"] == 0.0 and metrics["max_abs_ss"] <= band


def test_reproduce_command_writes_figures_and_refuses_to_overwrite(tmp_path, capsys):
    assert main(["--out", str(tmp_path / "r"), "--dt", "0.01", "--duration", "12"]) == 0
    names = sorted(path.name for path in (tmp_path / "r").iterdir())
    assert names == ["fig3_example1_scheme1.png", "fig4_example1_scheme2.png", "fig6_robot_arm.png", "reproduction.json", "reproduction.md"]
    assert "Fig. 3(b)" in capsys.readouterr().out
    with pytest.raises(FileExistsError, match="not empty"):
        main(["--out", str(tmp_path / "r")])


def test_robustness_scenarios_and_a_run_with_mr_below_ml():
    todo = scenarios(dt=0.01, duration=12.0)
    assert len(todo) == 2 * 2 * (4 * 4 + 3)
    narrow = AsymmetricBacklash(1.0, 0.95, -1.5, 2.0)
    row = run_scenario(RobustnessRun("backlash_envs/Example1-v1", "scheme1", "m_r < m_l", {"dt": 0.01, "duration": 12.0, "backlash": narrow}))
    assert row["diverged"] == 0 and row["within_bound"]
    assert "scheme1" in reproduction_table(
        [
            {
                "env": "backlash_envs/Example1-v1",
                "policy": "scheme1",
                **{k: 0.01 for k in ("max_abs_ss", "rmse_ss", "rmse", "peak_v", "tv_rate")},
                "diverged": 0.0,
                "bound": 0.02,
                "within_bound": True,
                "paper": "claim",
            }
        ],
        0.01,
        12.0,
    )
