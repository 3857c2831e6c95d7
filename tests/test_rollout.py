"""Rolling a policy out: one episode (``run_episode``) and a batch at once (``run_batch``)."""

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401  (registers the ids)
from backlash_envs.metrics import episode_metrics
from backlash_envs.rollout import run_batch, run_episode
from baselines import make_policy

ARM = "backlash_envs/RobotArm-v1"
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
        recorded = {"t": single["t"], "e": single["e"], "v": single["v"], "diverged": False, "reward": single["reward"], "steps": 300}
        assert metrics[i] == pytest.approx(episode_metrics(recorded, 1.0))
        np.testing.assert_allclose(trajectory["reward"][:, i], single["reward"], rtol=1e-12, atol=1e-14)
        assert metrics[i]["reward"] == pytest.approx(np.sum(single["reward"]) / 300, rel=1e-12)
        assert figures["rmse_ss"] != pytest.approx(run_episode(env, make_policy("pid", env), seed=seed)[1]["rmse_ss"])


def test_an_episode_that_leaves_the_state_bound_ends_as_diverged_and_stops_being_recorded():
    # Example 1 with no input leaves its bound (x_1' grows like x_1^3 / (1 + x_1^2) + x_2).
    envs = batch("backlash_envs/Example1-v1", 2, x_limit=3.0)
    policy = Constant(0.0)
    trajectory, metrics = run_batch(envs, policy, [0, 1])
    assert policy.resets == 1
    assert trajectory["diverged"].all() and list(trajectory["reason"]) == ["left the state bound"] * 2
    length = int(trajectory["length"][0])
    assert 1 < length < 2001 and np.all(trajectory["e"][length:, 0] == 0.0)
    # Nothing is recorded after the end: its rewards are 0, of the recorded float dtype.
    assert trajectory["reward"].dtype == np.float64 and np.all(trajectory["reward"][length:, 0] == 0.0)
    single, figures = run_episode(gym.make("backlash_envs/Example1-v1", x_limit=3.0), Constant(0.0), seed=0)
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
    assert np.all(trajectory["reward"][5:, 1] == 0.0) and np.all(trajectory["reward"][1:51, 0] > 0.0)


def test_the_batch_needs_one_seed_per_env():
    with pytest.raises(ValueError, match=r"seeds must hold one seed per env \(2\), got 3"):
        run_batch(batch(ARM, 2), Constant(0.0), [0, 1, 2])


class Recorder(Constant):
    """Answers 0 and records what each call was given; its state counts the calls since the episode began."""

    def __init__(self, size=1):
        super().__init__(0.0)
        self.size, self.calls = size, []

    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        self.calls.append(
            {"state": state, "episode_start": None if episode_start is None else np.array(episode_start), "deterministic": deterministic}
        )
        action = np.zeros((self.size, 1), dtype=np.float32) if self.size > 1 else np.zeros(1, dtype=np.float32)
        return action, (0 if state is None else state + 1)


def test_an_episode_hands_a_recurrent_policy_its_state_back_and_marks_only_its_first_step():
    policy = Recorder()
    trajectory, _ = run_episode(gym.make(ARM, duration=0.05), policy, seed=0)  # 5 periods of 0.01 s
    assert policy.resets == 1 and len(trajectory["e"]) == 6 and len(policy.calls) == 5
    assert [call["state"] for call in policy.calls] == [None, 0, 1, 2, 3]
    assert [call["episode_start"].tolist() for call in policy.calls] == [[True], [False], [False], [False], [False]]
    assert all(call["deterministic"] is True for call in policy.calls)


def test_a_batch_starts_where_options_say_and_marks_the_first_step_and_each_row_just_restarted():
    # Row 0 starts by the bound x_limit = 3 and leaves it at its fifth point; row 1 runs the 0.5 s out.
    policy = Recorder(size=2)
    x0 = np.array([[2.9, 0.0], [0.0, 0.0]])
    trajectory, _ = run_batch(batch("backlash_envs/Example1-v1", 2, x_limit=3.0, duration=0.5), policy, [0, 1], options={"x0": x0})
    np.testing.assert_array_equal(trajectory["e"][0], x0[:, 0] - trajectory["yr"][0])
    assert list(trajectory["length"]) == [5, 51] and list(trajectory["diverged"]) == [True, False]
    starts = [call["episode_start"] for call in policy.calls]
    assert all(start.dtype == bool for start in starts) and all(call["deterministic"] is True for call in policy.calls)
    assert starts[0].tolist() == [True, True] and starts[4].tolist() == [True, False]
    assert not any(start.any() for k, start in enumerate(starts) if k not in (0, 4))
    # Nothing is recorded of a row past its end: its error, input and reference stay 0.
    for key in ("e", "v", "yr"):
        assert np.all(trajectory[key][5:, 0] == 0.0)
    assert np.any(trajectory["yr"][5:, 1] != 0.0)


class GivesUpSilently(GivesUp):
    """Gives up on row 1 as :class:`GivesUp` does, without saying why."""

    def __init__(self):
        super().__init__()
        self.failure_reasons = {}


class FailsAsASingleEnvPolicy(Constant):
    """Flags a failure of shape (1,): a single env's flag, which says nothing about a batch's rows."""

    failed = np.array([True])

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros((2, 1), dtype=np.float32), state


def test_a_row_given_up_without_a_reason_says_so_and_a_flag_of_another_shape_ends_no_row():
    trajectory, _ = run_batch(batch(ARM, 2, duration=0.5), GivesUpSilently(), [0, 1])
    assert list(trajectory["reason"]) == ["", "the policy gave up"] and list(trajectory["length"]) == [51, 5]
    trajectory, _ = run_batch(batch(ARM, 2, duration=0.5), FailsAsASingleEnvPolicy(0.0), [0, 1])
    assert list(trajectory["length"]) == [51, 51] and not trajectory["diverged"].any()


class NeverEnds(gym.Wrapper):
    """Hides the env's truncation: an episode that would never end."""

    def step(self, action):
        obs, reward, terminated, _, info = self.env.step(action)
        return obs, reward, terminated, False, info


def test_an_episode_that_never_ends_is_an_error_not_a_hang():
    with pytest.raises(RuntimeError, match=r"^the episode did not end within the env's max_steps = 5 steps$"):
        run_episode(NeverEnds(gym.make(ARM, duration=0.05)), Constant(0.0), seed=0)
