"""The one property: every front end of the core steps the same episode, for every task and variant.

The single env is the reference. The batched env (each row seeded as its single env) must give its
rows bit for bit, across episode ends; the gymnax env, with 64-bit floats, the same episode from
the nominal start under the same actions to 1e-6 relative (``tests/test_gymnax.py``, which takes
this module's tables, so that the JAX tests stay out of the NumPy envs' mutation runs). A variant
added to the core is one more entry of ``VARIANTS``, checked on every front end at once.
"""

from __future__ import annotations

import dataclasses
import re

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs
from backlash_envs import core
from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.tracking_env import BacklashTrackingEnv
from backlash_envs.vector_env import BacklashTrackingVectorEnv

TASKS = backlash_envs.ENV_IDS
#: Every variant of the env, deterministic ones first; ``None`` marks a draw (compared in distribution).
VARIANTS: dict[str, dict] = {
    "plain": {},
    "input_delay": {"input_delay": 2},
    "history": {"history": 2, "observe_u": True},
    "load_step": {"disturbance": {"kind": "step", "amplitude": 2.0, "onset": 0.05}},
    "load_sine": {"disturbance": {"kind": "sine", "amplitude": 1.5, "frequency": 3.0, "phase": 0.5}},
    "quantization": {"quantization": 1e-3},
    "backlash_wear": {"backlash_drift": 0.5},
    "substeps": {"substeps": 3},
    "divergence": {"x_limit": 0.8},
    "friction": {"friction": {"coulomb": 0.5, "viscous": 0.3, "static": 0.8, "stribeck_velocity": 0.2, "width": 0.05}},
    "other_plant": {"randomize": {"plant": ("scale", 1.2, 1.2)}},
    "point_to_point": {"reference": "point_to_point", "randomize": True},
    "sensor_noise": {"observation_noise": 0.05},
    "staggered": {"randomize": True, "x_limit": 1.2, "history": 2, "observe_u": True},
    "randomized": {"randomize": True, "disturbance": {"kind": "step", "amplitude": (1.0, 2.0), "onset": (0.0, 0.1)}, "backlash_drift": (0.1, 0.3)},
    "model_error": {"randomize": {"plant": ("scale", 0.75, 1.25)}, "friction": {"coulomb": (0.2, 0.6), "viscous": (0.0, 0.2)}},
}
STOCHASTIC = ("point_to_point", "sensor_noise", "staggered", "randomized", "model_error")
STEPS = 60


def actions(env_id: str, rows: int) -> np.ndarray:
    # Large, sign-changing commands: the gap is crossed both ways and the bound is reached.
    rng = np.random.default_rng(len(env_id))
    return rng.uniform(-50.0, 50.0, (STEPS, rows, 1)).astype(np.float32)


def single_episodes(env_id: str, kwargs: dict, seeds: list[int], commands: np.ndarray) -> list[list[tuple]]:
    # Row i: the single env seeded seeds[i], reset by hand at each episode end (as the batch's
    # NEXT_STEP autoreset does one step later, with reward 0).
    rows = []
    for i, seed in enumerate(seeds):
        env = gym.make(env_id, duration=0.25, **kwargs).unwrapped
        obs, info = env.reset(seed=seed)
        record, pending = [(obs, 0.0, False, False, info)], False
        for k in range(STEPS):
            if pending:
                obs, info = env.reset()
                record.append((obs, 0.0, False, False, info))
                pending = False
                continue
            obs, reward, terminated, truncated, info = env.step(commands[k, i])
            record.append((obs, reward, terminated, truncated, info))
            pending = terminated or truncated
        rows.append(record)
    return rows


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("env_id", TASKS)
def test_the_batched_env_steps_each_row_as_its_single_env_bit_for_bit(env_id, variant):
    kwargs, seeds = VARIANTS[variant], [3, 11, 2**33 + 5]
    commands = actions(env_id, len(seeds))
    expected = single_episodes(env_id, kwargs, seeds, commands)
    batch = gym.make_vec(env_id, num_envs=len(seeds), vectorization_mode="vector_entry_point", duration=0.25, **kwargs)
    obs, info = batch.reset(seed=seeds)
    got = [(obs, np.zeros(3), np.zeros(3, bool), np.zeros(3, bool), info)]
    got += [batch.step(commands[k]) for k in range(STEPS)]
    ends, ending_steps = 0, []
    for k, (obs, reward, terminated, truncated, info) in enumerate(got):
        for i in range(len(seeds)):
            want_obs, want_reward, want_terminated, want_truncated, want_info = expected[i][k]
            np.testing.assert_array_equal(obs[i], want_obs)
            assert reward[i] == want_reward and terminated[i] == want_terminated and truncated[i] == want_truncated
            for key in ("t", "x", "u", "v", "yr", "e", "diverged"):
                np.testing.assert_array_equal(info[key][i], want_info[key])
        ends += int(np.sum(terminated | truncated))
        ending_steps += [k] if np.any(terminated | truncated) else []
    assert ends >= len(seeds)  # every row crossed an episode end
    if variant == "staggered":
        assert len(ending_steps) >= 2  # the rows ended at different steps, each reset alone


def test_the_core_is_pure_a_state_is_never_changed_by_a_step():
    params = core.make_params(plant="robot_arm", history=2, input_delay=1)
    from backlash_envs.array_ops import SCALAR

    state = core.start(params, core.nominal_scenario(params), 0.0, SCALAR)
    before = (list(state.x), state.u, state.v, state.steps, state.lags_e, list(state.line))
    new, reward, terminated, truncated = core.advance(params, state, 10.0, SCALAR)
    assert (list(state.x), state.u, state.v, state.steps, state.lags_e, list(state.line)) == before
    assert new.steps == 1 and new.line == [10.0] and new.v == 10.0 and new.u == 0.0  # the command is one period late
    assert reward > 0.0 and terminated is False and truncated is False


def test_the_step_hands_its_new_state_and_its_step_count_to_a_lazy_namespaces_settle():
    # The namespace's contract that the JAX env relies on (its settle divides by (count + 1) / (count + 1)):
    # a namespace that is not eager gets the integrated state, before the bound's check, and the steps
    # done before this one; an eager one has no settle.
    from types import SimpleNamespace

    from backlash_envs.array_ops import SCALAR

    params = core.make_params(plant="robot_arm")
    state = core.start(params, core.nominal_scenario(params), 0.0, SCALAR)
    calls = []

    def settle(values, count):
        calls.append((list(values), count))
        return [2.0 * value for value in values]

    recording = SimpleNamespace(**{**vars(SCALAR), "settle": settle, "eager": False})
    assert not hasattr(SCALAR, "settle")
    once, *_ = core.advance(params, state, 10.0, SCALAR)
    twice, *_ = core.advance(params, once, 10.0, recording)
    assert len(calls) == 1 and calls[0][1] == 1
    plain, *_ = core.advance(params, once, 10.0, SCALAR)
    assert calls[0][0] == plain.x and twice.x == [2.0 * value for value in plain.x]  # what it returns is the state


def test_import_backlash_envs_does_not_import_jax():
    import subprocess
    import sys

    code = "import sys, backlash_envs, gymnasium as gym; gym.make('backlash_envs/Example1-v0').reset(seed=0); print('jax' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"


def test_the_spaces_are_float32_boxes_of_the_params_on_both_numpy_front_ends():
    single = gym.make("backlash_envs/MotorArm-v0", history=1).unwrapped
    batch = gym.make_vec("backlash_envs/MotorArm-v0", num_envs=2, vectorization_mode="vector_entry_point", history=1)
    for observation_space, action_space in (
        (single.observation_space, single.action_space),
        (batch.single_observation_space, batch.single_action_space),
    ):
        assert observation_space == gym.spaces.Box(single.params.obs_low, single.params.obs_high, dtype=np.float32)
        assert action_space == gym.spaces.Box(-50.0, 50.0, shape=(1,), dtype=np.float32)
        assert observation_space.dtype == action_space.dtype == np.float32 and action_space.shape == (1,)
        assert observation_space.high[0] == 50.0 and observation_space.high[single.obs_names.index("v_lag1")] == 50.0


def test_before_the_first_reset_an_env_is_at_its_nominal_start():
    env = gym.make("backlash_envs/RobotArm-v0", render_mode="rgb_array").unwrapped
    truth = env.privileged_state()
    assert truth["x"] == [0.3, 0.1] and truth["u"] == 0.0 and truth["t"] == 0.0 and truth["reference"] is env.reference
    assert type(truth["u"]) is float and env.episode_steps == 0 and env.render().ndim == 3  # an empty frame, no error
    np.testing.assert_array_equal(env.check_initial_state([0.1, -0.2]), [0.1, -0.2])
    with pytest.raises(ValueError, match=r"x0 must lie within \[-x_limit, x_limit\]"):
        env.check_initial_state([11.0, 0.0])


def test_an_episode_that_diverges_at_its_last_step_is_terminated_not_truncated():
    # One step long, from next to the bound, pushed out: terminated (and so not truncated), on both NumPy front ends.
    kwargs = {"plant": "robot_arm", "x0": (0.0, 0.95), "x_limit": 1.0, "dt": 0.1, "duration": 0.1}
    single = BacklashTrackingEnv(**kwargs)
    single.reset(seed=0)
    _, reward, terminated, truncated, info = single.step(np.array([50.0], dtype=np.float32))
    assert terminated is True and truncated is False and reward == 0.0 and info["diverged"] is True
    truth = single.privileged_state()["x"]
    assert all(type(value) is float and abs(value) <= 1.0 for value in truth)  # clipped to the bound, still floats
    batch = BacklashTrackingVectorEnv(num_envs=2, **kwargs)
    batch.reset(seed=0)
    _, reward, terminated, truncated, _ = batch.step(np.array([[50.0], [0.0]]))
    assert terminated.tolist() == [True, False] and truncated.tolist() == [False, True] and reward[0] == 0.0


def test_the_measured_state_is_the_truth_plus_the_generators_normals_times_the_noise_level():
    from gymnasium.utils import seeding

    env = gym.make("backlash_envs/Example1-v0", observation_noise=0.1).unwrapped
    obs, info = env.reset(seed=5)
    rng = seeding.np_random(5)[0]  # no randomisation: the noise is the reset's first draw
    draws = [rng.standard_normal() for _ in range(2)]
    np.testing.assert_allclose(obs[:2], info["x"] + 0.1 * np.array(draws), rtol=1e-6)


def test_a_state_holds_its_true_error_until_observed_and_the_history_shifts_what_was_measured():
    from backlash_envs.array_ops import SCALAR

    params = core.make_params(plant="robot_arm", history=2, observation_noise=0.1)
    _, state = core.observe(params, core.start(params, core.nominal_scenario(params), 0.0, SCALAR), [1.0, -2.0], SCALAR)
    assert state.last_e == 0.3 + 0.1 - state.ref[0]  # the measured error: x1 with its noise
    once, *_ = core.advance(params, state, 5.0, SCALAR)
    assert once.last_e == once.x[0] - once.ref[0] and once.lags_e == (state.last_e, 0.3)  # the start fills the history with its true error
    obs, seen = core.observe(params, once, [-1.0, 0.5], SCALAR)
    assert seen.last_e == once.x[0] - 0.1 - once.ref[0] == pytest.approx(obs[params.obs_names.index("e")], rel=1e-6)
    twice, *_ = core.advance(params, seen, 5.0, SCALAR)
    assert twice.lags_e == (seen.last_e, state.last_e) and twice.lags_v == (5.0, 0.0)
    quiet = core.make_params(plant="robot_arm", history=2)
    _, same = core.observe(
        quiet, once_quiet := core.advance(quiet, core.start(quiet, core.nominal_scenario(quiet), 0.0, SCALAR), 5.0, SCALAR)[0], None, SCALAR
    )
    assert same is once_quiet  # without noise or an encoder the measured error is the true one: no new state


@pytest.mark.parametrize("namespace", ["SCALAR", "NUMPY"])
def test_the_namespaces_agree_with_numpy(namespace):
    from backlash_envs import array_ops

    xp = getattr(array_ops, namespace)
    values = np.array([1.5, np.nan, np.inf, -np.inf])
    np.testing.assert_array_equal(xp.nan_to_num(values, nan=5.0), np.nan_to_num(values, nan=5.0))
    np.testing.assert_array_equal(xp.nan_to_num(values), np.nan_to_num(values))  # NaN to 0 by default, as NumPy
    np.testing.assert_array_equal(xp.clip(values, -1.0, 1.0), np.clip(values, -1.0, 1.0))
    for value, low, high in ((3.0, -1.0, 1.0), (-3.0, -1.0, 1.0), (0.5, -1.0, 1.0)):
        assert xp.clip(value, low, high) == np.clip(value, low, high)
    assert xp.nan_to_num(np.nan, nan=2.0) == 2.0 and xp.nan_to_num(0.25, nan=2.0) == 0.25
    like = 0.0 if namespace == "SCALAR" else np.zeros(3)
    for dtype, kind in ((float, "f"), (int, "i"), (bool, "b")):
        full = xp.full(like, 1, dtype)
        assert np.asarray(full).dtype.kind == kind and np.shape(full) == np.shape(like) and np.all(np.asarray(full) == 1)
    if namespace == "SCALAR":
        assert type(xp.clip(3.0, -1.0, 1.0)) is float and type(xp.nan_to_num(np.nan, nan=2.0)) is float
    np.testing.assert_array_equal(xp.stack([1.0, 2.0]), [1.0, 2.0])
    assert xp.floats == (namespace == "SCALAR") and hasattr(xp, "spread") != xp.floats and hasattr(xp, "copy") != xp.floats
    if not xp.floats:
        spread = xp.spread(2.0, like)
        assert np.shape(spread) == np.shape(like) and np.all(np.asarray(spread) == 2.0)
        assert np.shares_memory(xp.spread(like, like), like) is False and np.shares_memory(xp.copy(like), like) is False


def test_make_params_takes_the_envs_keywords_with_the_envs_defaults_and_checks_them_by_name():
    import inspect

    shown = inspect.signature(BacklashTrackingEnv).parameters
    assert list(shown) == [*core.ENV_KEYWORDS, "render_mode", "plant_params"]
    assert {name: p.default for name, p in shown.items() if name in core.ENV_KEYWORDS} == {
        name: p.default for name, p in inspect.signature(core.make_params).parameters.items() if name in core.ENV_KEYWORDS
    }
    with pytest.raises(TypeError, match="positional"):
        BacklashTrackingEnv("robot_arm")  # the signature shows keywords only, and the env takes nothing else
    # Every keyword the docs' table gives is one the env takes, and every one it takes is in the table.
    table = re.findall(r"^    \| ``(\w+)``", BacklashTrackingEnv.__doc__ or "", flags=re.M)
    assert [name for name in table if name in core.ENV_KEYWORDS or name == "render_mode"] == [*core.ENV_KEYWORDS, "render_mode"]
    # Every field a keyword fixes is an attribute of both front ends, with its docstring.
    viewed = [f.name for f in dataclasses.fields(core.EnvParams) if "view" in f.metadata]
    assert {"dt", "plant", "v_max", "randomization"} <= set(viewed) and "obs_low" not in viewed
    env = BacklashTrackingEnv(plant="robot_arm", dt=0.02)
    assert [getattr(env, name) is getattr(env.params, name) for name in viewed] == [True] * len(viewed)
    assert type(env).dt.__doc__ == "The control period, s."
    params = core.make_params()
    assert (params.duration, params.x_limit, params.max_steps, params.dt) == (20.0, 10.0, 2000, 0.01)
    assert params.obs_low.dtype == params.obs_high.dtype == np.float32
    assert core.make_params(v_max=AsymmetricBacklash().v_bound).v_max == AsymmetricBacklash().v_bound  # |v*| itself is allowed
    with pytest.raises(ValueError, match=r"^history must be an integer >= 0, got -1$"):
        core.make_params(history=-1)


def test_the_nominal_scenario_is_shaped_as_a_draw_with_the_ranges_low_ends():
    params = core.make_params(
        randomize={"amplitude": (0.5, 1.0)}, disturbance={"kind": "step", "amplitude": (2.0, 3.0), "onset": 4.0}, backlash_drift=(0.1, 0.2)
    )
    scenario = core.nominal_scenario(params)
    assert scenario.load == {"amplitude": 2.0, "onset": 4.0} and scenario.wear_rate == 0.0
    assert scenario.reference == {"amplitude": 1.0, "frequency": 1.0, "phase": 0.0, "offset": 0.0}
    drawn = core.draw_scenario(params, np.random.default_rng(0), backlash_envs.array_ops.SCALAR)
    assert set(drawn.reference) == set(scenario.reference) and set(drawn.load) == set(scenario.load) and 0.1 <= drawn.wear_rate <= 0.2


def test_the_state_holds_integer_steps_and_flags_of_the_batchs_shape_from_the_start():
    single = BacklashTrackingEnv()
    batch = BacklashTrackingVectorEnv(num_envs=3)
    assert type(single.state.steps) is int and type(single.state.diverged) is bool
    assert batch.state.steps.dtype == np.int64 and batch.state.diverged.shape == batch.state.steps.shape == (3,)
    _, info = batch.reset(seed=0)
    assert info["yr"].shape == (3,) and info["diverged"].dtype == bool and batch.episode_steps.dtype == np.int64
    batch.episode_steps[:] = 7  # a copy: the env's count is its own
    assert batch.state.steps.tolist() == [0, 0, 0]


def test_the_batched_env_steps_from_its_nominal_start_before_any_reset():
    batch = BacklashTrackingVectorEnv(num_envs=2, plant="robot_arm", x0=(0.3, 0.1))
    obs, reward, terminated, truncated, _ = batch.step(np.zeros((2, 1)))
    assert batch.episode_steps.tolist() == [1, 1] and np.all(reward > 0.0) and not terminated.any() and not truncated.any()
    assert obs[0, 0] != 0.3  # stepped, not reset


def test_an_action_array_of_strings_gets_the_one_line_message_not_a_conversion_error():
    env = BacklashTrackingEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^action must be a finite number of shape \(1,\), got array\(\['a'\]"):
        env.step(np.array(["a"]))
    with pytest.raises(ValueError, match=r"^action must be finite, got nan$"):
        env.step(np.array([None]))
    assert env.step(np.array([3], dtype=np.int64))[4]["v"] == 3.0  # an integer array is read as its number


def test_spaces_of_a_bound_float32_cannot_hold_exactly_are_built_without_a_precision_warning():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for env in (BacklashTrackingEnv(v_max=0.1), BacklashTrackingVectorEnv(num_envs=2, v_max=0.1)):
            assert env.params.action_high.dtype == np.float32 and env.params.action_high[0] == np.float32(0.1)


def test_a_state_starts_with_the_true_initial_error_as_its_last_error():
    from backlash_envs.array_ops import SCALAR

    params = core.make_params(plant="robot_arm", reference={"kind": "sine", "phase": 1.0})
    state = core.start(params, core.nominal_scenario(params), 0.0, SCALAR)
    assert state.last_e == 0.3 - np.sin(1.0) and state.ref[0] == np.sin(1.0)


def test_a_batch_of_actions_that_are_not_numbers_gets_the_batchs_one_line_message():
    batch = BacklashTrackingVectorEnv(num_envs=2)
    batch.reset(seed=0)
    with pytest.raises(ValueError, match=r"^actions must be finite numbers of shape \(2, 1\), got 'a'$"):
        batch.step("a")
    with pytest.raises(ValueError, match=r"^actions must be finite$"):
        batch.step(np.array([[1.0], [np.inf]]))


def test_the_float_namespaces_min_and_max_are_pythons_signed_zeros_types_and_nan_alike():
    import math

    from backlash_envs.array_ops import SCALAR

    pairs = [(0.0, -0.0), (-0.0, 0.0), (1, 1.0), (1.0, 1), (math.nan, 1.0), (1.0, math.nan), (2.0, 3.0), (3.0, 2.0), (-1.5, -1.5)]
    for a, b in pairs:
        for ours, python in ((SCALAR.minimum, min), (SCALAR.maximum, max)):
            got, want = ours(a, b), python(a, b)
            assert type(got) is type(want) and math.copysign(1.0, got) == math.copysign(1.0, want), (ours, a, b)
            assert got == want or (math.isnan(got) and math.isnan(want)), (ours, a, b)


def test_quietly_gives_numpys_inf_and_nan_without_a_warning_and_lets_floats_raise():
    import math
    import warnings

    from backlash_envs.array_ops import NUMPY, SCALAR

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isposinf(NUMPY.quietly(np.power)(np.array([1e200]), 3)).all()
        assert np.isnan(NUMPY.quietly(np.log)(np.array([-1.0]))).all() and np.isneginf(NUMPY.quietly(np.log)(np.array([0.0]))).all()
    assert np.geterr()["over"] == "warn"  # NumPy's own state is left as it was
    assert SCALAR.quietly(math.exp) is math.exp and SCALAR.quietly(math.exp)(1.0) == math.e
    with pytest.raises(OverflowError):
        SCALAR.quietly(math.exp)(1000.0)  # floats raise, and the core catches it
