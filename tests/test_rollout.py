"""Rolling a policy out: one episode (``run_episode``) and a batch at once (``run_batch``)."""

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401  (registers the ids)
from backlash_envs.metrics import episode_metrics
from backlash_envs.rollout import run_batch, run_episode
from baselines import make_policy

ARM = "backlash_envs/RobotArm-v0"
SEEDS = [3, 11, 42]


def batch(env_id, size, **kwargs):
    return gym.make_vec(env_id, num_envs=size, vectorization_mode="vector_entry_point", **kwargs)


class Constant:
    """Answers every observation with the same input, and counts its resets."""

    def __init__(self, value, size=1):
        self.value, self.size, self.resets = value, size, 0

    def reset(self):
        self.resets += 1

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.full((np.shape(obs)[0] if np.ndim(obs) > 1 else 1, 1), self.value, dtype=np.float32).squeeze(0 if np.ndim(obs) == 1 else ()), state


def test_a_batch_records_what_each_single_episode_records():
    kwargs = {"randomize": True, "duration": 3.0}
    trajectory, metrics = run_batch(batch(ARM, len(SEEDS), **kwargs), make_policy("pid", batch(ARM, len(SEEDS), **kwargs)), SEEDS, t_ss=1.0)
    assert trajectory["t"].shape == (301,) and trajectory["e"].shape == (301, 3)
    np.testing.assert_array_equal(trajectory["length"], [301, 301, 301])
    for i, seed in enumerate(SEEDS):
        env = gym.make(ARM, **kwargs)
        single, figures = run_episode(env, make_policy("pid", env), seed=seed, t_ss=1.0)
        np.testing.assert_allclose(trajectory["e"][:, i], single["e"], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(trajectory["v"][:, i], single["v"], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(trajectory["yr"][:, i], single["yr"], rtol=1e-12, atol=1e-14)
        assert metrics[i] == pytest.approx(figures, rel=1e-10)
        # The figures are those of the recorded error and input from t_ss on.
        assert metrics[i] == pytest.approx(episode_metrics({"t": single["t"], "e": single["e"], "v": single["v"], "diverged": False}, 1.0))
        assert figures["rmse_ss"] != pytest.approx(run_episode(env, make_policy("pid", env), seed=seed)[1]["rmse_ss"])


def test_an_episode_that_leaves_the_state_bound_ends_as_diverged_and_stops_being_recorded():
    # Example 1 with no input leaves its bound (x_1' grows like x_1^3 / (1 + x_1^2) + x_2).
    envs = batch("backlash_envs/Example1-v0", 2, x_limit=3.0)
    policy = Constant(0.0)
    trajectory, metrics = run_batch(envs, policy, [0, 1])
    assert policy.resets == 1
    assert trajectory["diverged"].all() and list(trajectory["reason"]) == ["left the state bound"] * 2
    length = int(trajectory["length"][0])
    assert 1 < length < 2001 and np.all(trajectory["e"][length:, 0] == 0.0)
    single, figures = run_episode(gym.make("backlash_envs/Example1-v0", x_limit=3.0), Constant(0.0), seed=0)
    assert len(single["e"]) == length and figures["diverged"] == 1.0
    assert metrics[0] == pytest.approx(figures, rel=1e-10, nan_ok=True)


class GivesUp(Constant):
    """Gives up on row 1 at its fifth step, with a reason."""

    def __init__(self):
        super().__init__(0.0)
        self.calls, self.failed, self.failure_reasons = 0, None, {1: "gain overflowed"}

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        self.failed = np.array([False, self.calls >= 5])
        return np.zeros((2, 1), dtype=np.float32), state


def test_a_row_the_policy_gives_up_on_ends_with_its_reason_while_the_others_go_on():
    trajectory, metrics = run_batch(batch(ARM, 2, duration=0.5), GivesUp(), [0, 1])
    assert list(trajectory["length"]) == [51, 5]
    assert list(trajectory["diverged"]) == [False, True]
    assert list(trajectory["reason"]) == ["", "gain overflowed"]
    assert metrics[0]["diverged"] == 0.0 and metrics[1]["diverged"] == 1.0
    assert np.all(trajectory["e"][5:, 1] == 0.0) and np.any(trajectory["e"][5:, 0] != 0.0)


def test_the_batch_needs_one_seed_per_env():
    with pytest.raises(ValueError, match=r"seeds must hold one seed per env \(2\), got 3"):
        run_batch(batch(ARM, 2), Constant(0.0), [0, 1, 2])
