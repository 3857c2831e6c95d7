"""The gymnax front end of the core's property (``tests/test_core.py``): the JAX env steps the single
env's episode to 1e-6 relative with 64-bit floats, its draws follow the NumPy env's distributions,
and a PureJaxRL-style training loop (the env inside ``lax.scan``, vmapped, jitted) runs on it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from test_core import STOCHASTIC, TASKS, VARIANTS, actions

import backlash_envs  # noqa: F401
from backlash_envs.randomization import DEFAULT_RANGES

jax = pytest.importorskip("jax")
jnp = jax.numpy


@pytest.mark.parametrize("variant", [name for name in VARIANTS if name not in STOCHASTIC])
@pytest.mark.parametrize("env_id", TASKS)
def test_the_gymnax_env_steps_the_single_envs_episode_to_1e_6(env_id, variant):
    from backlash_envs import gymnax

    kwargs = VARIANTS[variant]
    commands = actions(env_id, 1)[:, 0]
    env = gym.make(env_id, **kwargs).unwrapped
    obs, info = env.reset(seed=0)
    with jax.enable_x64(True):
        jax_env, params = gymnax.make(env_id, **kwargs)
        jax_obs, state = jax_env.reset(jax.random.key(0), params)
        np.testing.assert_allclose(np.asarray(jax_obs), obs, rtol=1e-6, atol=1e-9)
        assert np.asarray(state.x[0]).dtype == np.float64
        step = jax.jit(jax_env.step_env)
        for k, command in enumerate(commands):
            obs, reward, terminated, truncated, info = env.step(command)
            jax_obs, state, jax_reward, done, jax_info = step(jax.random.key(k), state, command, params)
            np.testing.assert_allclose(np.asarray(jax_info["x"]), info["x"], rtol=1e-6, atol=1e-9)
            np.testing.assert_allclose(float(jax_reward), reward, rtol=1e-6, atol=1e-12)
            np.testing.assert_allclose(np.asarray(jax_obs), obs, rtol=1e-6, atol=2e-3 if variant == "quantization" else 1e-6)
            assert bool(done) == (terminated or truncated) and bool(jax_info["terminated"]) == terminated
            if terminated or truncated:
                break


@pytest.mark.parametrize("env_id", TASKS)
def test_the_gymnax_envs_draws_follow_the_numpy_envs_distribution(env_id):
    from scipy import stats

    from backlash_envs import gymnax

    kwargs = VARIANTS["randomized"] | {"observation_noise": 0.05, "friction": {"coulomb": (0.2, 0.6)}}
    kwargs["randomize"] = {**DEFAULT_RANGES, "plant": ("scale", 0.75, 1.25)}  # the training distribution's and the plant's
    jax_env, params = gymnax.make(env_id, **kwargs)
    count = 400
    jax_obs, state = jax.vmap(jax_env.reset, in_axes=(0, None))(jax.random.split(jax.random.key(1), count), params)
    env = gym.make_vec(env_id, num_envs=count, vectorization_mode="vector_entry_point", **kwargs)
    obs, info = env.reset(seed=1)
    numpy_state = env.unwrapped.state
    drawn = {
        **{key: (np.asarray(state.scenario.backlash[key]), numpy_state.scenario.backlash[key]) for key in ("m_r", "b_l", "b_r")},
        **{key: (np.asarray(state.scenario.reference[key]), numpy_state.scenario.reference[key]) for key in ("amplitude", "frequency", "phase")},
        **{key: (np.asarray(state.scenario.load[key]), numpy_state.scenario.load[key]) for key in ("amplitude", "onset")},
        "wear": (np.asarray(state.scenario.wear_rate), numpy_state.scenario.wear_rate),
        **{key: (np.asarray(state.scenario.plant[key]), numpy_state.scenario.plant[key]) for key in params.randomization.plant},
        "coulomb": (np.asarray(state.scenario.friction["coulomb"]), numpy_state.scenario.friction["coulomb"]),
        "x1": (np.asarray(state.x[0]), numpy_state.x[0]),
        "noisy x1": (np.asarray(jax_obs[:, 0]), obs[:, 0]),
    }
    for name, (jax_values, numpy_values) in drawn.items():
        assert len(np.unique(jax_values)) == count, name  # drawn per env, not shared
        assert stats.ks_2samp(jax_values, numpy_values).pvalue > 1e-3, name


def test_a_purejaxrl_style_training_loop_runs_on_the_gymnax_env():
    # PureJaxRL's shape: the env vmapped inside lax.scan, the rollout and the update in one jitted
    # program. The policy is linear-Gaussian and the update REINFORCE's; what is shown is the loop.
    from backlash_envs import gymnax

    env, params = gymnax.make("backlash_envs/Example1Randomized-v0", duration=0.2)
    num_envs, num_steps, num_updates = 8, 30, 3
    width = env.observation_space(params).shape[0]
    step = jax.vmap(env.step, in_axes=(0, 0, 0, None))

    def act(theta, obs, key):
        mean = obs @ theta["w"] + theta["b"]
        noise = jax.random.normal(key, mean.shape)
        return mean + noise, -0.5 * noise**2

    def rollout(theta, carry):
        def one(carry, _):
            obs, state, key = carry
            key, key_act, key_step = jax.random.split(key, 3)
            action, _ = act(theta, obs, key_act)
            action = jax.lax.stop_gradient(action)
            next_obs, state, reward, done, info = step(jax.random.split(key_step, num_envs), state, action, params)
            return (next_obs, state, key), (obs, action, reward, done)

        return jax.lax.scan(one, carry, None, num_steps)

    def loss(theta, batch):
        obs, action, reward, _ = batch
        mean = obs @ theta["w"] + theta["b"]
        logp = -0.5 * jnp.sum((action - mean) ** 2, axis=-1)
        advantage = reward - reward.mean()
        return -jnp.mean(logp * advantage)

    @jax.jit
    def train(theta, carry):
        def update(state, _):
            theta, carry = state
            carry, batch = rollout(theta, carry)
            value, grads = jax.value_and_grad(loss)(theta, batch)
            theta = jax.tree.map(lambda p, g: p - 1e-3 * g, theta, grads)
            return (theta, carry), (value, batch[2].mean(), batch[3].sum())

        return jax.lax.scan(update, (theta, carry), None, num_updates)

    theta = {"w": jnp.zeros((width, 1)), "b": jnp.zeros(1)}
    obs, state = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(jax.random.key(0), num_envs), params)
    (new_theta, _), (losses, rewards, dones) = train(theta, (obs, state, jax.random.key(1)))
    assert np.all(np.isfinite(np.asarray(losses))) and np.all((np.asarray(rewards) >= 0.0) & (np.asarray(rewards) <= 1.0))
    assert int(np.asarray(dones).sum()) >= num_envs  # 20-step episodes: each env ended and was reset inside the loop
    assert np.all(np.isfinite(np.asarray(new_theta["w"]))) and not np.allclose(np.asarray(new_theta["w"]), 0.0)


def test_what_jax_cannot_run_is_refused_in_one_line_and_a_bad_action_ends_the_episode_flagged():
    from backlash_envs import gymnax
    from backlash_envs.plants import CustomPlant

    for kwargs, name in (({"plant": CustomPlant(2, lambda x: -x)}, "plant"), ({"reference": "point_to_point"}, "reference")):
        with pytest.raises(ValueError, match=rf"^{name}: .* cannot trace") as caught:
            gymnax.make("backlash_envs/Example1-v0", **kwargs)
        assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match="unknown env id"):
        gymnax.make("backlash_envs/Crane-v0")
    env, params = gymnax.make("backlash_envs/RobotArm-v0")
    _, state = env.reset(jax.random.key(0), params)
    obs, state, reward, done, info = env.step_env(jax.random.key(1), state, jnp.array([jnp.nan]), params)
    assert bool(done) and bool(info["terminated"]) and float(reward) == 0.0 and np.all(np.isfinite(np.asarray(obs)))
