"""The paper's scenario of a comparison job runs on the single env, and its row and trajectory are
those of the batched env it ran on before (agents.evaluation.jobs.run_paper_alone)."""

import numpy as np
import pytest

from agents.evaluation import jobs as jobs_module
from agents.evaluation.jobs import EvaluationJob, evaluate_jobs, run_paper_alone, run_suite
from backlash_envs.suites import make_suite

TASKS = ("backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1", "backlash_envs/MotorArm-v1")


def batched_paper(job, agent=None):
    return run_suite(job.env_id, job.policy, job.seed, make_suite("paper"), agent, dict(job.env_kwargs))


@pytest.mark.parametrize("env_id", TASKS)
@pytest.mark.parametrize("policy", ["scheme1_aw", "scheme2", "pid", "oracle", "zero"])
def test_the_jobs_paper_row_and_trajectory_are_the_batched_envs(env_id, policy):
    # Every outcome: a tracking run, a diverged one (zero), one whose controller gives up on the
    # single env (scheme2's Nussbaum gain on MotorArm), which then runs on the batched env.
    job = EvaluationJob(env_id, policy, None, 0)
    expected_trajectory, expected_metrics = batched_paper(job)
    alone = run_paper_alone((job,), [None], {})
    assert (alone is None) == (policy == "scheme2" and env_id.endswith("MotorArm-v1"))
    if alone is not None:
        trajectory, metrics = alone
        np.testing.assert_equal(metrics, expected_metrics)
        assert trajectory["length"].tolist() == expected_trajectory["length"].tolist()
        assert trajectory["reason"].tolist() == expected_trajectory["reason"].tolist()
    result = evaluate_jobs((job,))[0]
    (row,) = result["rows"]
    np.testing.assert_equal({key: row[key] for key in expected_metrics[0]}, expected_metrics[0])
    assert row["reason"] == expected_trajectory["reason"][0]
    length = int(expected_trajectory["length"][0])
    for key in ("t", "e", "v", "yr"):
        column = expected_trajectory[key][:length] if key == "t" else expected_trajectory[key][:length, 0]
        assert np.array_equal(result["paper"][key], column), key


def test_a_shipped_agents_seeds_each_run_the_paper_alone_as_in_one_batch():
    env_id = "backlash_envs/RobotArm-v1"
    group = tuple(EvaluationJob(env_id, "sac", seed, 0) for seed in (0, 1))
    results = evaluate_jobs(group)
    agents = [jobs_module.load_job_agent("sac", env_id, seed) for seed in (0, 1)]
    trajectory, _ = jobs_module.run_side_by_side(env_id, make_suite("paper"), agents, {})
    for k, result in enumerate(results):
        length = int(trajectory["length"][k])
        assert np.array_equal(result["paper"]["e"], trajectory["e"][:length, k])
        assert np.array_equal(result["paper"]["v"], trajectory["v"][:length, k])


def test_a_diverging_paper_run_has_the_batched_envs_length_reason_and_metrics():
    # A state bound the uncompensated loop leaves: the episode ends early, as diverged, in both runs.
    job = EvaluationJob("backlash_envs/Example1-v1", "uncompensated", None, 0, env_kwargs=(("x_limit", 0.6),))
    trajectory, metrics = run_paper_alone((job,), [None], {"x_limit": 0.6})
    expected_trajectory, expected_metrics = batched_paper(job)
    np.testing.assert_equal(metrics, expected_metrics)
    assert metrics[0]["diverged"] == 1.0
    assert trajectory["length"].tolist() == expected_trajectory["length"].tolist()
    assert trajectory["reason"].tolist() == expected_trajectory["reason"].tolist() == ["left the state bound"]


def test_a_users_factory_and_a_policy_that_raises_go_to_the_batched_env(monkeypatch):
    factory_job = EvaluationJob("backlash_envs/Example1-v1", "examples/sliding_mode.py:make_policy", None, 0)
    assert run_paper_alone((factory_job,), [None], {}) is None

    def raising(*args, **kwargs):
        raise np.linalg.LinAlgError("singular matrix")

    monkeypatch.setattr(jobs_module, "run_episode", raising)
    assert run_paper_alone((EvaluationJob("backlash_envs/Example1-v1", "pid", None, 0),), [None], {}) is None
    # ... and the job still has its paper row, from the batched env.
    result = evaluate_jobs((EvaluationJob("backlash_envs/Example1-v1", "pid", None, 0),))[0]
    assert [row["split"] for row in result["rows"]] == ["paper"] and len(result["paper"]["e"]) > 1000
