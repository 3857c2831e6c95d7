"""The simplex supervisor: the learned policy drives inside the bound, the fallback outside, with
hysteresis; the shipped simplex_sac is the shipped SAC under scheme1_aw."""

import numpy as np
import pytest

from agents.methods.simplex import SimplexPolicy


class Constant:
    def __init__(self, value):
        self.value, self.starts = value, []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.starts.append(np.array(episode_start))
        return np.full((len(obs), 1), self.value, dtype=np.float32), None


def obs_with_errors(errors):
    obs = np.zeros((len(errors), 7), dtype=np.float32)
    obs[:, 5] = errors
    return obs


def test_hand_over_outside_the_bound_and_back_after_the_dwell():
    supervisor = SimplexPolicy(Constant(1.0), Constant(-1.0), e_index=5, dt=0.1, bound=0.1, back=0.5, dwell=0.2)
    errors = [0.05, 0.2, 0.08, 0.04, 0.04, 0.04, 0.02]
    # 0.2 leaves the bound; 0.08 is inside it but above back * bound; then 3 calm steps > dwell (2 steps).
    expected = [1.0, -1.0, -1.0, -1.0, -1.0, 1.0, 1.0]
    actions = []
    for k, error in enumerate(errors):
        action, _ = supervisor.predict(obs_with_errors([error]), episode_start=np.array([k == 0]))
        actions.append(float(action[0, 0]))
    assert actions == expected


def test_rows_are_supervised_apart_and_restart_with_their_episode():
    fallback = Constant(-1.0)
    supervisor = SimplexPolicy(Constant(1.0), fallback, e_index=5, dt=0.01, bound=0.1, dwell=1.0)
    first, _ = supervisor.predict(obs_with_errors([0.5, 0.0]), episode_start=np.array([True, True]))
    assert first[:, 0].tolist() == [-1.0, 1.0] and supervisor.fallback_active.tolist() == [True, False]
    again, _ = supervisor.predict(obs_with_errors([0.0, 0.0]), episode_start=np.array([True, False]))
    assert again[:, 0].tolist() == [1.0, 1.0]  # a new episode gives the row back to the learned policy
    assert fallback.starts[-1].tolist() == [True, False]  # the fallback runs on every step, with the starts


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="bound"):
        SimplexPolicy(Constant(1.0), Constant(0.0), 5, 0.01, bound=0.0)
    with pytest.raises(ValueError, match=r"back must be in \(0, 1\]"):
        SimplexPolicy(Constant(1.0), Constant(0.0), 5, 0.01, bound=0.1, back=1.5)


@pytest.mark.slow
def test_the_shipped_simplex_is_sac_in_distribution(tmp_path):
    from agents.common.pretrained import load_pretrained, shipped_seeds, supervised_settings
    from agents.evaluation.jobs import default_policies, evaluate_suite

    env_id = "backlash_envs/RobotArm-v1"
    if not shipped_seeds("sac", env_id):
        pytest.skip("no shipped sac")
    assert "simplex_sac" in default_policies([env_id]) and shipped_seeds("simplex_sac", env_id) == shipped_seeds("sac", env_id)
    policy = load_pretrained("simplex_sac", env_id, 0)
    assert policy.metadata["supervisor"]["fallback"] == "SchemeIAW" and policy.bound == supervised_settings("simplex_sac", env_id)["bound"]
    rows, _ = evaluate_suite([env_id], ["simplex_sac", "sac"], 3, progress=False)
    simplex = [row for row in rows if row["policy"] == "simplex_sac" and row["split"] == "test"]
    sac = [row for row in rows if row["policy"] == "sac" and row["split"] == "test"]
    assert len(simplex) == len(sac) == 3 * len(shipped_seeds("sac", env_id))
    # In distribution the error rarely leaves the bound after the start: the two track alike.
    assert np.median([row["rmse_ss"] for row in simplex]) <= 1.5 * np.median([row["rmse_ss"] for row in sac])
