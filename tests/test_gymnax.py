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
@pytest.mark.slow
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


@pytest.mark.slow
def test_a_purejaxrl_style_training_loop_runs_on_the_gymnax_env():
    # PureJaxRL's shape: the env vmapped inside lax.scan, the rollout and the update in one jitted
    # program. The policy is linear-Gaussian and the update REINFORCE's; what is shown is the loop.
    from backlash_envs import gymnax

    env, params = gymnax.make("backlash_envs/Example1Randomized-v1", duration=0.2)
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
            gymnax.make("backlash_envs/Example1-v1", **kwargs)
        assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match="unknown env id"):
        gymnax.make("backlash_envs/Crane-v1")
    env, params = gymnax.make("backlash_envs/RobotArm-v1")
    _, state = env.reset(jax.random.key(0), params)
    obs, state, reward, done, info = env.step_env(jax.random.key(1), state, jnp.array([jnp.nan]), params)
    assert bool(done) and bool(info["terminated"]) and float(reward) == 0.0 and np.all(np.isfinite(np.asarray(obs)))


def _tree_close(actual, expected, rtol=1e-6):
    for got, want in zip(jax.tree.leaves(actual), jax.tree.leaves(expected), strict=True):
        np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=rtol, atol=1e-7)


def _row(tree, *index):
    return jax.tree.map(lambda leaf: leaf[index], tree)


def _kept_where(done, fresh, old):
    return jax.tree.map(lambda new, was: jnp.where(jnp.reshape(done, done.shape + (1,) * (new.ndim - done.ndim)), new, was), fresh, old)


@pytest.mark.slow
def test_reset_where_resets_exactly_the_ended_envs_each_from_its_own_key():
    # Whichever branch runs (none ended, a few, up to the share, past it, all), the result is that of
    # resetting every env from its key and keeping the reset where done.
    from backlash_envs import gymnax

    env, params = gymnax.make("backlash_envs/MotorArmRandomized-v1", observation_noise=0.01)
    num_envs = 300
    share = int(num_envs * gymnax.RESET_SHARE)
    obs, states = jax.vmap(env.reset)(jax.random.split(jax.random.key(0), num_envs))
    keys = jax.random.split(jax.random.key(5), num_envs)
    folded = jax.vmap(jax.random.fold_in, in_axes=(None, 0))(jax.random.key(6), jnp.arange(num_envs))
    fresh, fresh_folded = jax.vmap(env.reset)(keys), jax.vmap(env.reset)(folded)
    reset_where = jax.jit(env.reset_where)
    rng = np.random.default_rng(num_envs)
    for ended in (0, 1, share, share + 1, 90, num_envs):
        done = np.zeros(num_envs, bool)
        done[rng.choice(num_envs, ended, replace=False)] = True
        got = reset_where(jnp.asarray(done), keys, obs, states)
        _tree_close(got, _kept_where(jnp.asarray(done), fresh, (obs, states)))
        changed = np.asarray(got[1].scenario.backlash["m_r"]) != np.asarray(states.scenario.backlash["m_r"])
        np.testing.assert_array_equal(changed, done)
        # One key for the batch: env i from fold_in(key, i).
        _tree_close(reset_where(jnp.asarray(done), jax.random.key(6), obs, states), _kept_where(jnp.asarray(done), fresh_folded, (obs, states)))
    # A raw uint32 key (jax.random.PRNGKey's) as the typed key of its data.
    _tree_close(reset_where(jnp.asarray(done), jax.random.PRNGKey(6), obs, states), _kept_where(jnp.asarray(done), fresh_folded, (obs, states)))


@pytest.mark.slow
def test_one_key_per_seed_resets_each_seeds_envs_as_that_seed_alone():
    # reset_where under a vmap over seeds, one key per seed (the compiled loop's way): seed s's envs
    # are reset as a run of seed s alone would reset them.
    from backlash_envs import gymnax

    env, params = gymnax.make("backlash_envs/Example1Randomized-v1")
    seeds, num_envs = 3, 70
    obs, states = jax.vmap(jax.vmap(env.reset))(jax.random.split(jax.random.key(0), (seeds, num_envs)))
    done = jnp.asarray(np.random.default_rng(1).random((seeds, num_envs)) < np.array([[0.0], [0.01], [0.5]]))
    keys = jax.random.split(jax.random.key(2), seeds)
    together = jax.jit(jax.vmap(env.reset_where))(done, keys, obs, states)
    for seed in range(seeds):
        alone = jax.jit(env.reset_where)(done[seed], keys[seed], obs[seed], _row(states, seed))
        _tree_close(_row(together, seed), alone)


@pytest.mark.slow
def test_vmapped_step_equals_the_per_env_step_under_nested_vmaps_and_per_env_params():
    # Seeds x envs in two vmaps, and params of one's own per env: each env steps as it does alone.
    from backlash_envs import gymnax

    env, params = gymnax.make("backlash_envs/Example1Randomized-v1", duration=0.05, x_limit=1.5)
    seeds, num_envs, steps = 3, 40, 12
    keys = jax.random.split(jax.random.key(2), (seeds, num_envs))
    obs, states = jax.vmap(jax.vmap(env.reset))(keys)
    actions = jax.random.uniform(jax.random.key(3), (steps, seeds, num_envs, 1), minval=-params.v_max, maxval=params.v_max)
    batched = jax.jit(jax.vmap(jax.vmap(env.step)))
    alone = jax.jit(env.step)
    many = jax.tree.map(lambda leaf: jnp.broadcast_to(leaf, (seeds, num_envs, *jnp.shape(leaf))), params)
    own = jax.jit(jax.vmap(jax.vmap(env.step)))
    ended = 0
    for k in range(steps):
        step_keys = jax.random.split(jax.random.key(100 + k), (seeds, num_envs))
        out = batched(step_keys, states, actions[k])
        _tree_close(own(step_keys, states, actions[k], many)[:4], out[:4])
        for s, e in ((0, 0), (1, 17), (2, 39)):
            one = alone(step_keys[s, e], _row(states, s, e), actions[k, s, e])
            _tree_close(one[:4], _row(out[:4], s, e))
        ended += int(np.asarray(out[3]).sum())
        states = out[1]
    assert ended > seeds * num_envs  # 5-step episodes and divergences: every env was reset on the way


def test_the_autoreset_draws_new_episodes_from_the_tasks_distribution():
    # The scenarios `step` resets to, at scattered ends (divergences and timeouts), against the NumPy
    # env's resets: the same distribution of every drawn quantity.
    from scipy import stats

    from backlash_envs import gymnax

    kwargs = {"duration": 0.07, "x_limit": 1.2, "disturbance": {"kind": "step", "amplitude": (1.0, 2.0), "onset": (0.0, 0.1)}}
    env, params = gymnax.make("backlash_envs/RobotArmRandomized-v1", **kwargs)
    num_envs, steps = 128, 60
    _, states = jax.vmap(env.reset)(jax.random.split(jax.random.key(0), num_envs))
    actions = jax.random.uniform(jax.random.key(1), (steps, num_envs, 1), minval=-params.v_max, maxval=params.v_max)
    step = jax.vmap(env.step)

    @jax.jit
    def run(states):
        def body(carry, xs):
            states, key = carry
            key, sub = jax.random.split(key)
            _, states, _, done, _ = step(jax.random.split(sub, num_envs), states, xs)
            return (states, key), (done, states.scenario, states.x)

        return jax.lax.scan(body, (states, jax.random.key(2)), actions)[1]

    done, scenario, x = run(states)
    done = np.asarray(done)
    assert done.sum() > 600 and len(np.unique(done.sum(axis=1))) > 5  # many ends, not all at once
    numpy = gym.make_vec("backlash_envs/RobotArmRandomized-v1", num_envs=2000, vectorization_mode="vector_entry_point", **kwargs)
    numpy.reset(seed=4)
    drawn = numpy.unwrapped.state.scenario
    quantities = {
        **{f"backlash {key}": (scenario.backlash[key], drawn.backlash[key]) for key in ("m_r", "m_l", "b_l", "b_r")},
        **{f"reference {key}": (scenario.reference[key], drawn.reference[key]) for key in ("amplitude", "frequency", "phase")},
        **{f"load {key}": (scenario.load[key], drawn.load[key]) for key in ("amplitude", "onset")},
        **{f"plant {key}": (scenario.plant[key], drawn.plant[key]) for key in params.randomization.plant},
        "x1": (x[0], numpy.unwrapped.state.x[0]),
    }
    for name, (jax_values, numpy_values) in quantities.items():
        fresh = np.asarray(jax_values)[done]
        assert fresh.min() >= numpy_values.min() - 0.05 * np.ptp(numpy_values) and fresh.max() <= numpy_values.max() + 0.05 * np.ptp(numpy_values), (
            name
        )
        assert stats.ks_2samp(fresh, numpy_values).pvalue > 1e-3, name


def test_one_vmap_over_eight_plants_and_backlashes_steps_eight_numpy_envs_made_with_those_keywords():
    from backlash_envs import gymnax

    rng = np.random.default_rng(8)
    keywords = [
        {
            "backlash": {"m_l": m_l, "m_r": m_r, "b_l": -b_l, "b_r": b_r},
            "c_1": c_1,
            "c_2": c_2,
            "input_gain": gain,
            "v_max": 20.0,
        }
        for m_l, m_r, b_l, b_r, c_1, c_2, gain in rng.uniform([0.95, 1.05, 2.5, 3.5, 0.05, 0.3, 0.7], [1.0, 1.1, 3.5, 4.5, 0.2, 0.7, 1.3], (8, 7))
    ]
    commands = rng.uniform(-20.0, 20.0, (40, 8))
    with jax.enable_x64(True):
        made = [gymnax.make("backlash_envs/Example1-v1", **kw) for kw in keywords]
        env = made[0][0]
        stacked = gymnax.stack_params(*(params for _, params in made))
        obs, states = jax.vmap(env.reset)(jax.random.split(jax.random.key(0), 8), stacked)
        step = jax.jit(jax.vmap(env.step))
        numpy_envs = [gym.make("backlash_envs/Example1-v1", **kw).unwrapped for kw in keywords]
        for i, numpy_env in enumerate(numpy_envs):
            np.testing.assert_allclose(np.asarray(obs[i]), numpy_env.reset(seed=i)[0], rtol=1e-6, atol=1e-9)
        for k, command in enumerate(commands):
            obs, states, reward, done, info = step(jax.random.split(jax.random.key(k), 8), states, jnp.asarray(command[:, None]), stacked)
            for i, numpy_env in enumerate(numpy_envs):
                numpy_obs, numpy_reward, *_ = numpy_env.step(np.array([command[i]], np.float32))
                np.testing.assert_allclose(np.asarray(obs[i]), numpy_obs, rtol=1e-6, atol=1e-6)
                np.testing.assert_allclose(float(reward[i]), numpy_reward, rtol=1e-6, atol=1e-12)
        assert len({float(np.asarray(o[0])) for o in obs}) == 8  # eight plants, eight trajectories
        # The batch's autoreset with the stacked params: each env reset as its own plant's.
        done = jnp.arange(8) % 3 == 0
        got = jax.jit(env.reset_where)(done, jax.random.split(jax.random.key(9), 8), obs, states, stacked)
        for i, (own_env, own_params) in enumerate(made):
            expected = own_env.reset(jax.random.split(jax.random.key(9), 8)[i], own_params) if bool(done[i]) else (obs[i], _row(states, i))
            _tree_close(_row(got, i), expected)


def test_a_second_params_object_of_the_same_structure_runs_without_recompiling():
    from jax import monitoring

    from backlash_envs import gymnax

    compiled: list[str] = []

    def listen(event, duration, **_):
        if event == "/jax/core/compile/backend_compile_duration":
            compiled.append(event)

    env, params = gymnax.make("backlash_envs/Example1Randomized-v1", c_1=0.12)
    _, other = gymnax.make("backlash_envs/Example1Randomized-v1", c_1=0.2, backlash={"m_l": 1.0, "m_r": 1.05, "b_l": -3.2, "b_r": 4.3})
    key = jax.random.key(0)
    monitoring.register_event_duration_secs_listener(listen)
    try:
        _, state = env.reset(key, params)
        out = env.step(key, state, jnp.ones(1), params)
        first = len(compiled)
        _, other_state = env.reset(key, other)
        other_out = env.step(key, other_state, jnp.ones(1), other)
        assert first >= 2 and len(compiled) == first  # the second params object reused both programs
    finally:
        monitoring.unregister_event_duration_listener(listen)
    assert float(out[2]) != float(other_out[2])  # and it is another plant


def test_gymnax_habits_default_params_no_params_and_one_line_errors():
    from backlash_envs import gymnax

    env, params = gymnax.make("backlash_envs/RobotArm-v1")
    assert env.default_params is params
    key = jax.random.key(3)
    obs, state = env.reset(key)
    _tree_close(env.reset(key, params), (obs, state))
    _tree_close(env.step(key, state, jnp.array([0.5])), env.step(key, state, jnp.array(0.5), params))
    assert env.action_space().shape == (1,) and env.observation_space().shape == obs.shape
    with pytest.raises(ValueError, match=r"^action must have shape \(1,\) or \(\) for one env, got shape \(2,\)") as caught:
        env.step(key, state, jnp.ones(2))
    assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match=r"got shape \(3, 1\)"):
        jax.jit(env.step_env)(key, state, jnp.ones((3, 1)), params)
    _, noisy = gymnax.make("backlash_envs/RobotArm-v1", observation_noise=0.1)
    _, other_plant = gymnax.make("backlash_envs/Example1-v1")
    for other in (noisy, other_plant):
        with pytest.raises(ValueError, match=r"^params: not of backlash_envs/RobotArm-v1's structure") as caught:
            env.step(key, state, jnp.ones(1), other)
        assert "\n" not in str(caught.value)


def test_the_float32_sine_and_cosine_are_within_2e_7_of_the_true_values():
    from backlash_envs import gymnax

    x = np.concatenate([np.linspace(-8192.0, 8192.0, 400_001), np.random.default_rng(0).uniform(-10.0, 10.0, 100_000)]).astype(np.float32)
    for ours, true in ((gymnax.sin, np.sin), (gymnax.cos, np.cos)):
        got = np.asarray(jax.jit(ours)(jnp.asarray(x)))
        assert got.dtype == np.float32
        assert np.max(np.abs(got - true(x.astype(np.float64)))) <= 2e-7
        assert np.all(np.isnan(np.asarray(ours(jnp.array([np.inf, -np.inf, np.nan], jnp.float32)))))
    with jax.enable_x64(True):
        np.testing.assert_array_equal(np.asarray(gymnax.sin(jnp.asarray(x, jnp.float64))), np.asarray(jnp.sin(jnp.asarray(x, jnp.float64))))


def test_the_readmes_vmap_over_plants_runs_as_printed_and_gives_one_trajectory_per_plant():
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    (block,) = [code for code in re.findall(r"```python\n(.*?)```", readme, re.S) if "stack_params" in code]
    namespace: dict = {}
    exec(compile(block, "README gymnax", "exec"), namespace)
    assert namespace["obs"].shape == (3, len(namespace["env"].default_params.obs_names))
    assert len({float(x) for x in np.asarray(namespace["states"].x[1])}) == 3  # three plants, three velocities


def test_the_gymnax_env_steps_the_two_mass_drives_episode_to_1e_9():
    # The drive's switches are located inside each RK4 step the same way under JAX (tests/test_two_mass.py).
    from test_two_mass import BASE, drive_actions

    from backlash_envs import gymnax

    actions, _ = drive_actions()
    env = gym.make(BASE, duration=0.4).unwrapped
    env.reset(seed=0)
    with jax.enable_x64(True):
        jax_env, params = gymnax.make(BASE, duration=0.4)
        _, state = jax_env.reset(jax.random.key(0), params)
        step = jax.jit(jax_env.step_env)
        for k, action in enumerate(actions):
            info = env.step(action[0])[4]
            _, state, _, _, jax_info = step(jax.random.key(k), state, action[0], params)
            np.testing.assert_allclose(np.asarray(jax_info["x"]), info["x"], rtol=1e-9, atol=1e-12)


def test_the_jax_switch_search_steps_each_row_as_numpys_batch_vmapped_or_on_arrays():
    # Under vmap the search's while loop runs as long as some row still has a switch; the rows that
    # met none, or fewer, keep their step as the NumPy batch does (tests/test_integrators.py).
    from backlash_envs.array_ops import NUMPY
    from backlash_envs.integrators import rk4_events
    from backlash_envs.plants import TwoMassDrive

    rows = np.array([[0.0, 0.0, 0.029, 1.0], [0.0, 0.0, 0.0, 0.0], [0.1, -0.5, 0.1 - 0.0195, -1.0], [0.0, 0.0, 0.0299, 30.0], [0.0, 0.0, 0.01, 0.2]])
    torques = np.array([0.5, 0.0, -0.3, -14.0, 0.1])
    plant = TwoMassDrive()
    expected = np.stack(rk4_events(plant, list(rows.T), torques, 1e-3, 3, NUMPY), axis=1)
    assert len({float(m) for m in plant.mode(list(expected.T), NUMPY)} | {float(m) for m in plant.mode(list(rows.T), NUMPY)}) >= 3
    with jax.enable_x64(True):
        from backlash_envs.gymnax import JAX

        one = jax.jit(jax.vmap(lambda x, u: jnp.stack(rk4_events(plant, list(x), u, 1e-3, 3, JAX))))
        np.testing.assert_allclose(np.asarray(one(jnp.asarray(rows), jnp.asarray(torques))), expected, rtol=1e-12, atol=1e-15)
        batch = jax.jit(lambda x, u: jnp.stack(rk4_events(plant, list(x.T), u, 1e-3, 3, JAX), axis=1))  # rows as arrays, no vmap
        np.testing.assert_allclose(np.asarray(batch(jnp.asarray(rows), jnp.asarray(torques))), expected, rtol=1e-12, atol=1e-15)
