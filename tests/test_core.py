"""The one property: every front end of the core steps the same episode, for every task and variant.

The single env is the reference. The batched env (each row seeded as its single env) must give its
rows bit for bit, across episode ends; the gymnax env, with 64-bit floats, the same episode from
the nominal start under the same actions to 1e-6 relative (``tests/test_gymnax.py``, which takes
this module's tables, so that the JAX tests stay out of the NumPy envs' mutation runs). A variant
added to the core is one more entry of ``VARIANTS``, checked on every front end at once.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs
from backlash_envs import core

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
    "point_to_point": {"reference": "point_to_point", "randomize": True},
    "sensor_noise": {"observation_noise": 0.05},
    "staggered": {"randomize": True, "x_limit": 1.2, "history": 2, "observe_u": True},
    "randomized": {"randomize": True, "disturbance": {"kind": "step", "amplitude": (1.0, 2.0), "onset": (0.0, 0.1)}, "backlash_drift": (0.1, 0.3)},
}
STOCHASTIC = ("point_to_point", "sensor_noise", "staggered", "randomized")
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


def test_import_backlash_envs_does_not_import_jax():
    import subprocess
    import sys

    code = "import sys, backlash_envs, gymnasium as gym; gym.make('backlash_envs/Example1-v0').reset(seed=0); print('jax' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
