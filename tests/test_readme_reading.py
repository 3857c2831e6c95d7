"""The results page's reading of v0's tables, sentence by sentence, on a subset of the test list.

Those sentences are v0's (the exact plant; labelled so on the page until v1's full run rewrites
them), so they are checked on the v0 ids, which keep v0's distribution.

Each test re-runs the policies a sentence ranks (an agent's first two shipped seeds, side by side
as the comparison runs them; the controllers) on the first 30 scenarios of the held-out test list
(the MPC on the first 10) and checks the sentence with a margin, so that a change that breaks a
printed claim fails here and not only in the next regenerated table. The margins were set on the episodes of the last full comparison restricted to
the same subset (named in each test); a diverged episode counts as +inf, as in the tables.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from agents.common.agent_policy import one_torch_thread
from agents.common.pretrained import shipped_seeds
from agents.evaluation.jobs import load_job_agent, run_side_by_side, run_suite
from backlash_envs.statistics import iqm
from backlash_envs.suites import make_suite

SCENARIOS = 30
#: The MPC's subset: its first scenarios (it costs ten times an agent's step).
MPC_SCENARIOS = 10
SEEDS = 2
PAPER_TASKS = ("backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0")
MOTOR = "backlash_envs/MotorArm-v0"
CONTROLLERS = ("scheme1", "scheme2", "scheme1_aw", "scheme2_aw", "pid", "uncompensated")
FEED_FORWARD_AGENTS = ("ppo", "sac", "td3", "residual_sac", "residual_ppo", "simplex_sac")
#: Agents whose episodes are loaded by name, as the feed-forward ones (an imitation agent too).
LOADED_AGENTS = (*FEED_FORWARD_AGENTS, "ppo_lstm", "ampc")


@cache
def episodes(env_id: str, policy: str, seed: int | None = None) -> dict[str, np.ndarray]:
    """``policy``'s episodes on the subset (training seed ``seed``, or an agent's first :data:`SEEDS`
    shipped seeds together; a controller has none): ``rmse_ss`` and ``max_abs_ss`` (+inf where
    diverged), ``diverged``, ``tv_rate``."""
    if policy not in LOADED_AGENTS:
        scenarios = MPC_SCENARIOS if policy == "nmpc" else SCENARIOS
        return metrics(run_suite(env_id, policy, None, make_suite("test", scenarios))[1])
    seeds = shipped_seeds(policy, env_id)[:SEEDS]
    if not seeds:
        pytest.skip(f"no {policy} agent is shipped for {env_id}")
    rows = seeds_side_by_side(env_id, policy, tuple(seeds))
    chosen = range(len(seeds)) if seed is None else [seeds.index(seed)]
    return metrics([row for k in chosen for row in rows[k * SCENARIOS : (k + 1) * SCENARIOS]])


@cache
def seeds_side_by_side(env_id: str, policy: str, seeds: tuple[int, ...]) -> list[dict[str, float]]:
    """The rows of ``policy``'s ``seeds`` run on one batch, seed by seed (as the comparison runs them)."""
    with one_torch_thread():
        agents = [load_job_agent(policy, env_id, seed) for seed in seeds]
        return run_side_by_side(env_id, make_suite("test", SCENARIOS), agents)[1]


def metrics(rows: list[dict[str, float]]) -> dict[str, np.ndarray]:
    """The episodes' metrics as arrays, a diverged episode's errors +inf."""
    diverged = np.array([row["diverged"] > 0 for row in rows])
    return {
        "rmse_ss": np.where(diverged, np.inf, [row["rmse_ss"] for row in rows]),
        "max_abs_ss": np.where(diverged, np.inf, [row["max_abs_ss"] for row in rows]),
        "diverged": diverged,
        "tv_rate": np.array([row["tv_rate"] for row in rows]),
    }


def score(env_id: str, policy: str, seed: int | None = None) -> float:
    """rmse_ss IQM over seeds x scenarios (or one seed's scenarios), as the tables give it."""
    return float(iqm(episodes(env_id, policy, seed)["rmse_ss"]))


def activity(env_id: str, policy: str) -> float:
    """Median tv_rate, 1/s."""
    return float(np.median(episodes(env_id, policy)["tv_rate"]))


@pytest.mark.parametrize("env_id", PAPER_TASKS)
@pytest.mark.slow
def test_every_feed_forward_agent_beats_every_controller(env_id):
    # "every feed-forward agent trained on the distribution beats every controller but the MPC on both tasks".
    # On the subset the worst agent's IQM was at most 0.62 of the best controller's (residual_ppo
    # against scheme1_aw on the arm); the margin asks for 0.8.
    best_controller = min(score(env_id, policy) for policy in CONTROLLERS)
    for agent in FEED_FORWARD_AGENTS:
        assert score(env_id, agent) <= 0.8 * best_controller, agent


@pytest.mark.parametrize("env_id", PAPER_TASKS)
def test_sac_or_ppo_is_the_best_agent_and_sac_never_diverges(env_id):
    # "SAC most on Example 1 and PPO on the arm, SAC without a divergence" (simplex_sac is SAC under
    # a supervisor, read separately). On the subset the better of the two was at most 0.77 of any
    # other agent's IQM (SAC against TD3 on Example 1); margin 0.9. Which of the two leads the arm
    # (0.0022 against 0.0026 over all 5 seeds) the subset's first two seeds cannot tell (PPO's seed 0
    # is its weakest): it is read from the pasted table (tests/test_readme_results.py).
    assert not episodes(env_id, "sac")["diverged"].any()
    best = min(score(env_id, "sac"), score(env_id, "ppo"))
    for agent in FEED_FORWARD_AGENTS + ("ppo_lstm",):
        if agent not in ("sac", "ppo", "simplex_sac"):
            assert best <= 0.9 * score(env_id, agent), agent


@pytest.mark.parametrize("env_id", PAPER_TASKS)
def test_the_recurrent_ppo_does_not_learn_the_task_reliably(env_id):
    # "the recurrent ppo_lstm does not learn the task reliably": where the feed-forward agents beat
    # every controller, its IQM was 2.3 times the best controller's on Example 1 and +inf on the arm
    # (half its episodes diverged); checked as at least 1.5 times.
    assert score(env_id, "ppo_lstm") >= 1.5 * min(score(env_id, policy) for policy in CONTROLLERS)


@pytest.mark.parametrize("env_id", PAPER_TASKS)
def test_td3_is_accurate_but_chatters(env_id):
    # "TD3 is accurate but chatters": its IQM was at most 0.40 of the best controller's and its
    # median tv_rate 19 to 62 times SAC's; checked as at most 0.5 and at least 5 times.
    assert score(env_id, "td3") <= 0.5 * min(score(env_id, policy) for policy in CONTROLLERS)
    assert activity(env_id, "td3") >= 5 * activity(env_id, "sac")


@pytest.mark.parametrize("env_id", PAPER_TASKS)
@pytest.mark.parametrize("agent", ["residual_sac", "residual_ppo"])
def test_the_residual_agents_keep_their_base_and_cut_its_error(env_id, agent):
    # "the residual agents keep their base's robustness and cut its error by 40 to 60 %, at an input
    # activity of 0.8 to 1.45 times the base's": IQM ratios 0.40 to 0.60 and tv_rate ratios 0.79 to
    # 1.44 on the test list (residual_ppo and Example 1's residual_sac retrained on their task's
    # preset); on the subset the IQM ratios are 0.42 to 0.59 and the tv_rate ratios 0.82 to 1.93;
    # checked as no divergence, a ratio of at most 0.75 (a cut of a quarter at least) and a median
    # tv_rate within 0.5 to 2.5 times the base's.
    assert not episodes(env_id, agent)["diverged"].any()
    assert score(env_id, agent) <= 0.75 * score(env_id, "scheme1_aw")
    assert 0.5 * activity(env_id, "scheme1_aw") <= activity(env_id, agent) <= 2.5 * activity(env_id, "scheme1_aw")


@pytest.mark.parametrize("env_id", PAPER_TASKS)
def test_the_supervised_sac_tracks_as_sac_does(env_id):
    # "simplex_sac tracks as SAC does": IQM ratios 1.00 and 1.03 on the subset; checked within 15 %.
    assert score(env_id, "simplex_sac") == pytest.approx(score(env_id, "sac"), rel=0.15)


def test_the_papers_schemes_fail_on_the_third_task_as_printed():
    # "Scheme I lags by an rmse_ss of 1.3, Scheme II diverges on 97 of 100 scenarios": 1.3 and 29
    # of 30 on the subset; checked as above 1.0 and at least 80 %.
    assert score(MOTOR, "scheme1") > 1.0
    assert episodes(MOTOR, "scheme2")["diverged"].mean() >= 0.8


def test_the_saturation_aware_scheme_tracks_the_third_task_at_a_chattering_input():
    # "scheme1_aw tracks (0 diverged, median max|e| after 10 s 0.028) ... at a chattering input
    # (median tv_rate 801 /s)": 0.026 and 801 /s on the subset; checked as at most 0.03 (the
    # issue's target) and at least 400 /s.
    assert not episodes(MOTOR, "scheme1_aw")["diverged"].any()
    assert np.median(episodes(MOTOR, "scheme1_aw")["max_abs_ss"]) <= 0.03
    assert activity(MOTOR, "scheme1_aw") >= 400


def test_pid_with_its_acceleration_term_stays_near_0_07():
    # "PID with its acceleration term stays near 0.07": 0.076 on the subset; checked in [0.04, 0.12].
    assert 0.04 <= score(MOTOR, "pid") <= 0.12


@pytest.mark.slow
def test_ppo_beats_every_controller_on_the_third_task():
    # "PPO beats every controller": 0.22 of the best controller's IQM (scheme2_aw) on the subset;
    # checked as at most 0.8.
    assert score(MOTOR, "ppo") <= 0.8 * min(score(MOTOR, policy) for policy in CONTROLLERS)


def test_sac_learned_the_third_task_on_one_seed_and_not_on_the_other():
    # "SAC learned on four of its five seeds and not on the other (seeds 0, 2, 3 and 4: 0.0090, 0.0114,
    # 0.0194 and 0.0058; seed 1: 3.6, worse than the uncompensated loop's 1.26)": on the subset (the first two seeds)
    # seed 0 is at 0.60 of the best controller's IQM (checked as at most 0.8) and seed 1 at 3.1 times
    # the uncompensated loop's (at least 1.5).
    assert score(MOTOR, "sac", 0) <= 0.8 * min(score(MOTOR, policy) for policy in CONTROLLERS)
    assert score(MOTOR, "sac", 1) >= 1.5 * score(MOTOR, "uncompensated")


def test_the_residual_sac_barely_improves_its_base_on_the_third_task():
    # "the residual SAC barely improves on its base (IQM ratio 0.94 [0.86, 1.04], 5 seeds)": 0.96 on
    # the subset (its first two seeds); checked in [0.8, 1.1].
    assert 0.8 <= score(MOTOR, "residual_sac") / score(MOTOR, "scheme1_aw") <= 1.1


@pytest.mark.parametrize("env_id", (*PAPER_TASKS, MOTOR))
@pytest.mark.slow
def test_the_mpc_beats_every_agent_without_a_divergence(env_id):
    # "the MPC on the nominal model beats every agent by an order of magnitude and diverges nowhere on
    # the test split": on its subset (10 scenarios) its IQM was at most 0.14 of the best agent's (on 30);
    # checked as at most half.
    agents = [agent for agent in FEED_FORWARD_AGENTS if shipped_seeds(agent, env_id)]
    assert not episodes(env_id, "nmpc")["diverged"].any()
    assert score(env_id, "nmpc") <= 0.5 * min(score(env_id, agent) for agent in agents)


@pytest.mark.parametrize("env_id", (*PAPER_TASKS, MOTOR))
@pytest.mark.slow
def test_the_imitated_mpc_beats_every_agent_trained_without_a_teacher_and_never_diverges(env_id):
    # "ampc ... tracks 7.6, 13 and 46 times more accurately than the best agent trained without a
    # teacher, 0 diverged": on the subset (two seeds, 30 scenarios) its IQM was 0.11, 0.10 and 0.021 of
    # the best such agent's; checked as at most a quarter.
    agents = [agent for agent in FEED_FORWARD_AGENTS if shipped_seeds(agent, env_id)]
    assert not episodes(env_id, "ampc")["diverged"].any()
    assert score(env_id, "ampc") <= 0.25 * min(score(env_id, agent) for agent in agents)
