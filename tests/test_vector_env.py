import warnings

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.plants import CustomPlant
from backlash_envs.references import Reference
from backlash_envs.tracking_env import BacklashTrackingEnv
from backlash_envs.vector_env import BacklashTrackingVectorEnv

IDS = backlash_envs.ENV_IDS


def paired(env_id, num_envs, **kwargs):
    batched = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    singles = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync", **kwargs)
    return batched, singles


def test_diverged_env_resets_alone_and_others_go_on():
    env = BacklashTrackingVectorEnv(num_envs=3, x_limit=1.0, duration=5.0)
    env.reset(seed=0)
    actions = np.array([[50.0], [0.0], [0.0]], dtype=np.float32)
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(actions)
        if terminated[0]:
            break
    assert terminated[0] and info["diverged"][0] and reward[0] == 0.0
    assert np.all(np.isfinite(obs))
    steps_before = env.episode_steps[1]
    obs, reward, terminated, truncated, info = env.step(actions)
    assert info["t"][0] == 0.0 and reward[0] == 0.0 and not terminated[0]
    assert env.episode_steps[1] == steps_before + 1


def test_same_step_autoreset_reports_the_final_observation():
    env = BacklashTrackingVectorEnv(num_envs=2, autoreset_mode="SameStep", duration=0.05)
    env.reset(seed=0)
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(np.zeros((2, 1)))
    assert truncated.all() and info["_final_obs"].all() and info["_final_info"].all()
    assert np.all(info["t"] == 0.0) and info["final_info"]["t"][0] == pytest.approx(0.05)
    # Gymnasium's layout: one object entry per env (None where it did not end), masks named "_<key>".
    assert info["final_obs"].dtype == object and info["final_obs"][1].shape == (7,)
    np.testing.assert_array_equal(info["final_info"]["_t"], [True, True])
    np.testing.assert_allclose(obs[:, :2], [[0.5, 0.4], [0.5, 0.4]])


@pytest.mark.parametrize("actions", [np.zeros((3, 2)), np.zeros(4), np.full((3, 1), np.nan), "a", [["a"], ["b"], ["c"]]])
def test_bad_actions_raise_value_error(actions):
    env = BacklashTrackingVectorEnv(num_envs=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        env.step(actions)


def test_bad_keywords_raise_value_error():
    with pytest.raises(ValueError, match="num_envs"):
        BacklashTrackingVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="dt"):
        BacklashTrackingVectorEnv(num_envs=2, dt=-1.0)


def test_sb3s_native_adapter_equals_sb3s_dummy_vec_env_step_for_step():
    # The SB3 path of a training run with n_envs > 1 against SB3's own path with one env per process.
    from gymnasium.wrappers import RescaleAction
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.common.vec_env_adapter import NativeVecEnv

    env_id, kwargs, count = "backlash_envs/Example1Randomized-v0", {"duration": 0.3}, 3
    native = NativeVecEnv(env_id, count, kwargs)
    dummy = DummyVecEnv([lambda: RescaleAction(gym.make(env_id, **kwargs), np.float32(-1.0), np.float32(1.0)) for _ in range(count)])
    native.seed(11)
    dummy.seed(11)
    np.testing.assert_allclose(native.reset(), dummy.reset(), rtol=1e-6)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(70):  # two episodes of 30 steps and the start of a third
        actions = rng.uniform(-1.2, 1.2, (count, 1)).astype(np.float32)  # beyond [-1, 1]: both clip
        obs_n, reward_n, done_n, info_n = native.step(actions)
        obs_d, reward_d, done_d, info_d = dummy.step(actions)
        np.testing.assert_allclose(obs_n, obs_d, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(reward_n, reward_d, rtol=1e-5, atol=1e-7)
        assert np.array_equal(done_n, done_d)
        for i in np.flatnonzero(done_n):
            ends += 1
            np.testing.assert_allclose(info_n[i]["terminal_observation"], info_d[i]["terminal_observation"], rtol=1e-5, atol=1e-6)
            assert info_n[i]["TimeLimit.truncated"] == info_d[i]["TimeLimit.truncated"] is True
    assert ends == 2 * count


def test_every_info_entry_and_the_privileged_state_are_the_single_envs_row_by_row():
    seeds = [4, 9, 2**33]
    batched, singles = paired("backlash_envs/MotorArm-v0", 3, randomize=True, duration=0.2, v_max=20.0)
    batched.reset(seed=seeds)
    singles.reset(seed=seeds)
    actions = np.array([[60.0], [-60.0], [3.0]])  # beyond v_max both ways: clipped as each single env clips
    for _ in range(5):
        *_, info_b = batched.step(actions)
        *_, info_s = singles.step(actions)
    assert info_b["x"].shape == (3, 3)
    for key in ("t", "x", "u", "v", "yr", "e", "diverged"):
        np.testing.assert_allclose(np.asarray(info_b[key], dtype=float), np.asarray(info_s[key], dtype=float), rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(info_b["v"], [20.0, -20.0, 3.0])
    truth = batched.privileged_state()
    for i, env in enumerate(singles.envs):
        single = env.unwrapped.privileged_state()
        np.testing.assert_allclose([component[i] for component in truth["x"]], single["x"], rtol=1e-9)
        assert truth["u"][i] == pytest.approx(single["u"]) and truth["t"][i] == pytest.approx(single["t"])
        assert {key: value[i] for key, value in truth["backlash"].items()} == pytest.approx(single["backlash"])
        np.testing.assert_allclose(
            [derivative[i] for derivative in truth["reference"].derivatives(truth["t"], 3)],
            single["reference"].derivatives(single["t"], 3),
            rtol=1e-12,
        )


def test_the_batch_is_built_as_asked_or_refused_with_what_it_accepts():
    env = BacklashTrackingVectorEnv()
    single = gym.make("backlash_envs/Example1-v0").unwrapped
    assert env.num_envs == 1 and env.render_mode is None and env.obs_names == single.obs_names
    assert gym.make_vec("backlash_envs/Example1-v0", num_envs=4, vectorization_mode="vector_entry_point").observation_space.shape == (4, 7)
    assert BacklashTrackingVectorEnv(num_envs=4).action_space.shape == (4, 1)
    for bad in (0, True, 1.5):
        with pytest.raises(ValueError, match=rf"^num_envs must be an integer >= 1, got {bad!r}$"):
            BacklashTrackingVectorEnv(num_envs=bad)
    with pytest.raises(ValueError, match=r"^render_mode must be None for the batched env; render a single env instead$"):
        BacklashTrackingVectorEnv(num_envs=2, render_mode="rgb_array")
    with pytest.raises(ValueError, match=r"^autoreset_mode must be NextStep or SameStep$"):
        BacklashTrackingVectorEnv(num_envs=2, autoreset_mode="Disabled")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^actions must be finite$"):
        env.step(np.array([[np.inf]]))


def test_initial_states_from_options_hold_for_that_reset_only_as_on_single_envs():
    # history=2: the lags start from the initial error, as the single env's do.
    batched, singles = paired("backlash_envs/Example1-v0", 2, duration=0.05, history=2)
    start = np.array([0.3, -0.2])
    np.testing.assert_allclose(batched.reset(seed=3, options={"x0": start})[0], singles.reset(seed=3, options={"x0": start})[0], rtol=1e-6)
    for _ in range(8):  # across the episode's end at step 5: the autoreset starts from the nominal x0
        obs_b, *_, info_b = batched.step(np.full((2, 1), 2.0))
        obs_s, *_, info_s = singles.step(np.full((2, 1), 2.0))
        np.testing.assert_allclose(obs_b, obs_s, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(info_b["x"], info_s["x"], rtol=1e-9)
    rows = np.array([[0.3, -0.2], [-0.1, 0.4]])  # one start per env
    obs, info = batched.reset(options={"x0": rows})
    np.testing.assert_array_equal(info["x"], rows)
    for i, env in enumerate(singles.envs):
        np.testing.assert_allclose(obs[i], env.reset(options={"x0": rows[i]})[0], rtol=1e-6)
    with pytest.raises(ValueError, match=r"^x0 must have shape \(2,\) or \(2, 2\), got \(3,\)$"):
        batched.reset(options={"x0": [0.1, 0.2, 0.3]})
    with pytest.raises(ValueError, match=r"^x0 must lie within \[-x_limit, x_limit\]"):
        batched.reset(options={"x0": [[0.1, 0.2], [0.1, 99.0]]})
    with pytest.raises(ValueError, match=r"^x0 must be 2 finite numbers"):
        batched.reset(options={"x0": ["a", "b"]})


def test_seeds_are_one_int_or_one_per_env():
    batched, singles = paired("backlash_envs/Example1-v0", 2, randomize=True, duration=0.1)
    np.testing.assert_allclose(batched.reset(seed=[5, 11])[0], singles.reset(seed=[5, 11])[0], rtol=1e-6)
    np.testing.assert_allclose(batched.reset(seed=5)[0], singles.reset(seed=[5, 6])[0], rtol=1e-6)
    with pytest.raises(ValueError, match=r"^seed must be an int or 2 seeds, got 3$"):
        batched.reset(seed=[1, 2, 3])


class SineOfItsOwn(Reference):
    """A user's reference whose ``derivatives`` needs the array namespace it is passed (no default)."""

    def derivatives(self, t, order, xp):
        sin, cos = xp.sin(0.8 * t), xp.cos(0.8 * t)
        return [0.5 * 0.8**k * (sin, cos, -sin, -cos)[k % 4] for k in range(order + 1)]


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_a_users_reference_is_passed_numpy_in_every_step_and_reset(mode):
    batched = BacklashTrackingVectorEnv(num_envs=2, reference=SineOfItsOwn(), duration=0.05, history=1, autoreset_mode=mode)
    singles = gym.vector.SyncVectorEnv([lambda: BacklashTrackingEnv(reference=SineOfItsOwn(), duration=0.05, history=1)] * 2, autoreset_mode=mode)
    np.testing.assert_allclose(batched.reset(seed=0)[0], singles.reset(seed=0)[0], rtol=1e-6)
    for _ in range(12):  # two episode ends
        obs_b, *_, info_b = batched.step(np.full((2, 1), 1.0))
        obs_s, *_, info_s = singles.step(np.full((2, 1), 1.0))
        np.testing.assert_allclose(obs_b, obs_s, rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(info_b["yr"], info_s["yr"], rtol=1e-9)


@pytest.mark.parametrize(
    "load", [{"kind": "step", "amplitude": 3.0, "onset": 0.1}, {"kind": "sine", "amplitude": 3.0, "frequency": 9.0, "phase": 0.5}]
)
def test_a_load_enters_a_users_plant_over_its_input_gain_as_on_the_single_env(load):
    # The registered plants have unit input gains; this one's is 2.5, so the load d acts as u + d / 2.5.
    plant = CustomPlant(2, lambda x: np.array([0.0 * x[0], -x[1]]), input_gain=2.5)
    kwargs = {"plant": plant, "disturbance": load, "duration": 0.5}
    batched = BacklashTrackingVectorEnv(num_envs=2, **kwargs)
    singles = gym.vector.SyncVectorEnv([lambda: BacklashTrackingEnv(**kwargs)] * 2)
    obs_b, _ = batched.reset(seed=0)
    singles.reset(seed=0)
    for _ in range(40):  # past the step's onset
        actions = np.clip(-4.0 * obs_b[:, :1], -10.0, 10.0)
        obs_b, *_, info_b = batched.step(actions)
        *_, info_s = singles.step(actions)
        np.testing.assert_allclose(info_b["x"], info_s["x"], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_state_on_the_bound_is_inside_as_on_the_single_env(side):
    plant = CustomPlant(1, lambda x: 0.0 * x)  # x' = u: at rest with u = 0
    kwargs = {"plant": plant, "x_limit": 2.0, "x0": [2.0 * side], "duration": 0.1}
    batched = BacklashTrackingVectorEnv(num_envs=2, **kwargs)
    single = BacklashTrackingEnv(**kwargs)
    batched.reset(seed=0)
    single.reset(seed=0)
    *_, terminated, _, info = batched.step(np.zeros((2, 1)))
    *_, single_terminated, _, single_info = single.step(np.zeros(1))
    assert not terminated.any() and not single_terminated and np.all(info["x"] == 2.0 * side) and single_info["x"][0] == 2.0 * side


def stay(x):
    return 0.0 * x  # x' = u


@pytest.mark.parametrize(
    "f, x0, action, kept_at",
    [
        (stay, 0.95, 100.0, 1.0),  # past the upper bound by 0.02 in one period (x' = u = 97)
        (stay, -0.95, -100.0, -1.0),
        (lambda x: 1e200 * x**3, 0.5, 0.0, 1.0),  # overflows to +inf within the RK4 step
        (lambda x: 1e200 * x**3, -0.5, 0.0, -1.0),  # to -inf
        (lambda x: np.log(1.0 + x), -0.9, -100.0, 1.0),  # the log of a negative number: NaN, kept at +x_limit
    ],
)
def test_a_state_that_leaves_the_bound_or_blows_up_is_flagged_and_kept_at_it_quietly_as_on_the_single_env(f, x0, action, kept_at):
    kwargs = {"plant": CustomPlant(1, f), "x_limit": 1.0, "x0": [x0], "duration": 0.1, "v_max": 100.0}
    batched = BacklashTrackingVectorEnv(num_envs=2, **kwargs)
    single = BacklashTrackingEnv(**kwargs)
    batched.reset(seed=0)
    single.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the batched env is quiet (the single env leaves NumPy's warnings to the user's f)
        obs, reward, terminated, _, info = batched.step(np.full((2, 1), action))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        *_, single_terminated, _, single_info = single.step(np.array([action]))
    assert terminated.all() and info["diverged"].all() and single_terminated and np.all(reward == 0.0) and np.isfinite(obs).all()
    assert np.all(info["x"] == kept_at) and single_info["x"][0] == kept_at


def test_the_first_state_alone_leaving_the_bound_ends_the_episode_as_on_the_single_env():
    # x1' = x2, x2' = u = 0 from (5.999, 0.5): x1 leaves [-6, 6] within the period (by 0.004), x2 stays at 0.5.
    kwargs = {"plant": CustomPlant(2, stay), "x_limit": 6.0, "x0": [5.999, 0.5], "duration": 0.1}
    batched = BacklashTrackingVectorEnv(num_envs=2, **kwargs)
    single = BacklashTrackingEnv(**kwargs)
    batched.reset(seed=0)
    single.reset(seed=0)
    *_, terminated, _, info = batched.step(np.zeros((2, 1)))
    *_, single_terminated, _, single_info = single.step(np.zeros(1))
    assert terminated.all() and single_terminated and np.all(info["x"] == [6.0, 0.5]) and list(single_info["x"]) == [6.0, 0.5]


def test_the_delay_line_starts_at_rest_on_every_reset_as_on_the_single_env():
    # A narrow gap (|b| = 0.1), so a command left in the line would move u; two episodes end in the loop.
    kwargs = {"input_delay": 3, "backlash": {"m_l": 1.0, "m_r": 1.0, "b_l": -0.1, "b_r": 0.1}, "duration": 0.05}
    batched = BacklashTrackingVectorEnv(num_envs=2, **kwargs)
    singles = gym.vector.SyncVectorEnv([lambda: BacklashTrackingEnv(**kwargs)] * 2)
    obs_b, info_b = batched.reset(seed=0)
    _, info_s = singles.reset(seed=0)
    assert not info_b["diverged"].any() and not info_s["diverged"].any()
    for step in range(14):
        actions = np.full((2, 1), 5.0 if step % 2 else -5.0)
        obs_b, *_, info_b = batched.step(actions)
        *_, info_s = singles.step(actions)
        np.testing.assert_allclose(info_b["u"], info_s["u"], rtol=1e-12)
        assert not info_b["diverged"].any()
