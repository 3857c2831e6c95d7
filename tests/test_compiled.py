"""The compiled training path (``--backend jax``, :mod:`agents.compiled`): its parts compute what
SB3's do, its model files are SB3's and act as the JAX networks did, its seeds train in one program,
and an interrupted run resumes from its checkpoint."""

import json

import numpy as np
import pytest
import yaml

pytest.importorskip("jax")
pytest.importorskip("optax")

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from agents.common.config import load_config  # noqa: E402
from agents.compiled.common import EnvSteps, new_stats, normalize, update_stats  # noqa: E402
from agents.compiled.export import TorchModel, normalizer  # noqa: E402
from agents.compiled.ppo import PPO, PPOSettings  # noqa: E402
from agents.compiled.run import exported, learner  # noqa: E402
from agents.compiled.sac import SAC, SACSettings, squashed_sample  # noqa: E402
from agents.compiled.td3 import TD3, TD3Settings  # noqa: E402

ENV = "backlash_envs/RobotArm-v1"
COMMON = {
    "policy": "MlpPolicy",
    "backend": "jax",
    "normalize": "{'norm_obs': True, 'norm_reward': False}",
    "policy_kwargs": "dict(net_arch=[16, 16])",
    "validation_interval": 256,
    "validation_scenarios": 3,
}
TINY = {
    "sac": {**COMMON, "n_envs": 2, "n_timesteps": 600, "learning_starts": 100, "buffer_size": 1000, "batch_size": 32, "gradient_steps": 2},
    "ppo": {
        **COMMON,
        "normalize": "{'norm_obs': True, 'norm_reward': True}",
        "policy_kwargs": "dict(log_std_init=-2, net_arch=dict(pi=[16, 16], vf=[16, 16]))",
        "n_envs": 4,
        "n_timesteps": 768,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 2,
        "use_sde": True,
        "sde_sample_freq": 4,
    },
}
TINY["td3"] = TINY["sac"] | {"noise_type": "normal", "noise_std": 0.1}


def settings(tmp_path, algo, **extra):
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({ENV: TINY[algo] | extra}))
    return path


def test_the_running_statistics_are_sb3s():
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    rng = np.random.default_rng(0)
    ours, theirs = new_stats((3,)), RunningMeanStd(shape=(3,))
    for size in (4, 1, 7, 16):
        batch = rng.normal(2.0, 3.0, (size, 3))
        ours = update_stats(ours, jnp.asarray(batch))
        theirs.update(batch)
    np.testing.assert_allclose(ours.mean, theirs.mean, rtol=1e-5)
    np.testing.assert_allclose(ours.var, theirs.var, rtol=1e-5)
    assert float(ours.count) == pytest.approx(theirs.count)
    obs = rng.normal(0.0, 50.0, (5, 3))
    expected = np.clip((obs - theirs.mean) / np.sqrt(theirs.var + 1e-8), -10, 10)
    np.testing.assert_allclose(normalize(ours, jnp.asarray(obs)), expected, rtol=1e-4, atol=1e-5)


def test_the_advantages_are_sb3s_gae():
    import torch
    from gymnasium import spaces
    from stable_baselines3.common.buffers import RolloutBuffer

    rng = np.random.default_rng(1)
    n_steps, n_envs = 6, 3
    rewards, values = rng.normal(size=(n_steps, n_envs)), rng.normal(size=(n_steps, n_envs))
    starts = (rng.random((n_steps, n_envs)) < 0.3).astype(float)
    last_values, last_done = rng.normal(size=n_envs), np.array([1.0, 0.0, 0.0])
    buffer = RolloutBuffer(n_steps, spaces.Box(-1, 1, (1,)), spaces.Box(-1, 1, (1,)), gae_lambda=0.9, gamma=0.97, n_envs=n_envs)
    for t in range(n_steps):
        buffer.add(np.zeros((n_envs, 1)), np.zeros((n_envs, 1)), rewards[t], starts[t], torch.tensor(values[t]), torch.zeros(n_envs))
    buffer.compute_returns_and_advantage(torch.tensor(last_values), last_done)
    ppo = PPO.__new__(PPO)
    ppo.settings = PPOSettings(n_envs=n_envs, gamma=0.97, gae_lambda=0.9)
    samples = {"reward": jnp.asarray(rewards), "value": jnp.asarray(values), "start": jnp.asarray(starts)}
    advantages, returns = ppo.advantages(samples, jnp.asarray(last_values), jnp.asarray(last_done))
    np.testing.assert_allclose(advantages, buffer.advantages, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(returns, buffer.returns, rtol=1e-5, atol=1e-6)


def _algorithm(tmp_path, algo):
    config = load_config(algo, ENV, settings(tmp_path, algo))
    return config, learner(algo, config)[0]


def test_a_ppo_model_file_computes_the_jax_networks_log_probabilities_and_values(tmp_path):
    import torch

    config, ppo = _algorithm(tmp_path, "ppo")
    state = jax.jit(ppo.init)(jax.random.PRNGKey(3))
    # Moved off the initialisation, so that every layer matters (the mean layer starts near zero).
    params = jax.tree.map(lambda leaf: leaf + 0.3 * jax.random.normal(jax.random.PRNGKey(4), leaf.shape), state.params)
    model = TorchModel("ppo", ENV, {}, config.algo_kwargs).load(params, 0)
    obs = np.random.default_rng(2).normal(size=(8, ppo.steps.obs_size)).astype(np.float32)
    actions = np.random.default_rng(3).normal(size=(8, 1)).astype(np.float32)
    with torch.no_grad():
        values, log_prob, _ = model.policy.evaluate_actions(torch.as_tensor(obs), torch.as_tensor(actions))
        deterministic = model.policy._predict(torch.as_tensor(obs), deterministic=True).numpy()
    mean, std, _ = ppo._distribution(params, jnp.asarray(obs))
    np.testing.assert_allclose(ppo._log_prob(mean, std, jnp.asarray(actions)), log_prob.numpy(), rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(ppo.value(params, jnp.asarray(obs)), values.numpy()[:, 0], rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(ppo.deterministic(params, jnp.asarray(obs)), deterministic, rtol=1e-4, atol=1e-6)


def test_a_sac_model_file_computes_the_jax_actor_and_critics(tmp_path):
    import torch

    config, sac = _algorithm(tmp_path, "sac")
    state = jax.jit(sac.init)(jax.random.PRNGKey(5))
    params, _ = exported("sac", jax.device_get(state))
    model = TorchModel("sac", ENV, {}, config.algo_kwargs).load(params, 0)
    obs = np.random.default_rng(4).normal(size=(8, sac.steps.obs_size)).astype(np.float32)
    actions = np.random.default_rng(5).uniform(-1, 1, size=(8, 1)).astype(np.float32)
    with torch.no_grad():
        q = [head.numpy()[:, 0] for head in model.policy.critic(torch.as_tensor(obs), torch.as_tensor(actions))]
        q_target = [head.numpy()[:, 0] for head in model.policy.critic_target(torch.as_tensor(obs), torch.as_tensor(actions))]
        mean, log_std, _ = model.policy.actor.get_action_dist_params(torch.as_tensor(obs))
        deterministic = model.policy.actor(torch.as_tensor(obs), deterministic=True).numpy()
    np.testing.assert_allclose(sac.q_values(state.critics, jnp.asarray(obs), jnp.asarray(actions)), np.stack(q), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(sac.q_values(state.targets, jnp.asarray(obs), jnp.asarray(actions)), np.stack(q_target), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(sac.deterministic(state.actor, jnp.asarray(obs)), deterministic, rtol=1e-4, atol=1e-6)
    ours_mean, ours_log_std = sac.gaussian(state.actor, jnp.asarray(obs))
    np.testing.assert_allclose(ours_log_std, log_std.numpy(), rtol=1e-4, atol=1e-5)
    # The squashed Gaussian's log-probability, against SB3's distribution on the same draws.
    from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution

    noise = np.random.default_rng(6).normal(size=(8, 1)).astype(np.float32)
    action, log_prob = squashed_sample(ours_mean, ours_log_std, jnp.asarray(noise))
    distribution = SquashedDiagGaussianDistribution(1).proba_distribution(mean, log_std)
    gaussian = mean + torch.exp(log_std) * torch.as_tensor(noise)
    np.testing.assert_allclose(action, torch.tanh(gaussian).numpy(), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(log_prob, distribution.log_prob(torch.tanh(gaussian), gaussian).numpy(), rtol=1e-4, atol=1e-4)
    assert float(model.log_ent_coef.item()) == 0.0  # SB3's 'auto' starts at a coefficient of 1
    assert normalizer(state.stats, False).norm_obs is False and normalizer(state.stats, True).obs_rms.mean.shape == (sac.steps.obs_size,)


def test_a_td3_model_file_computes_the_jax_actor_and_critics(tmp_path):
    import torch

    config, td3 = _algorithm(tmp_path, "td3")
    state = jax.jit(td3.init)(jax.random.PRNGKey(6))
    # The targets moved off the online networks, so that a swap of the two is seen.
    state = state._replace(**{name: jax.tree.map(lambda leaf: leaf + 0.1, getattr(state, name)) for name in ("actor_target", "targets")})
    params, _ = exported("td3", jax.device_get(state))
    model = TorchModel("td3", ENV, {}, config.algo_kwargs).load(params, 0)
    obs = np.random.default_rng(7).normal(size=(8, td3.steps.obs_size)).astype(np.float32)
    actions = np.random.default_rng(8).uniform(-1, 1, size=(8, 1)).astype(np.float32)
    with torch.no_grad():
        q = [head.numpy()[:, 0] for head in model.policy.critic(torch.as_tensor(obs), torch.as_tensor(actions))]
        q_target = [head.numpy()[:, 0] for head in model.policy.critic_target(torch.as_tensor(obs), torch.as_tensor(actions))]
        action, target_action = (net(torch.as_tensor(obs)).numpy() for net in (model.policy.actor, model.policy.actor_target))
        predicted = model.policy._predict(torch.as_tensor(obs), deterministic=True).numpy()
    np.testing.assert_allclose(td3.q_values(state.critics, jnp.asarray(obs), jnp.asarray(actions)), np.stack(q), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(td3.q_values(state.targets, jnp.asarray(obs), jnp.asarray(actions)), np.stack(q_target), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(td3.deterministic(state.actor, jnp.asarray(obs)), action, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(td3.deterministic(state.actor_target, jnp.asarray(obs)), target_action, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(predicted, action)
    assert td3.settings.action_noise_std == 0.1 and td3.settings.policy_delay == 2


@pytest.mark.slow
def test_td3_updates_its_actor_and_targets_every_second_step_and_explores_with_clipped_noise(tmp_path):
    _, td3 = _algorithm(tmp_path, "td3")
    state = jax.jit(td3.init)(jax.random.PRNGKey(7))
    state = jax.jit(td3.advance)(state, 0, 60)  # 120 transitions, the first 20 updates
    assert int(state.updates) == 2 * (60 - 50)
    nets = tuple(getattr(state, name) for name in td3.NETS)
    changed = []
    for k in range(4):
        after = jax.jit(td3.update)(nets, state, jax.random.PRNGKey(k))
        changed.append([not np.allclose(jax.tree.leaves(before)[0], jax.tree.leaves(now)[0]) for before, now in zip(nets[:4], after[:4])])
        nets = after
    # The critics at every step; the actor and both targets at the 22nd and 24th updates alone.
    assert changed == [[False, False, True, False], [True, True, True, True]] * 2
    assert int(nets[-1]) == 24
    greedy = jnp.zeros((4096, 1)) + 0.95
    noisy = td3.noise(greedy, jax.random.PRNGKey(0))
    assert float(jnp.max(noisy)) == 1.0 and abs(float(jnp.std(noisy[noisy < 1.0])) - 0.1) < 0.03
    assert td3.noise(greedy, jax.random.PRNGKey(0)) is not greedy and TD3(td3.steps, TD3Settings(n_envs=2)).noise(greedy, None) is greedy


@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_a_new_state_has_the_types_of_an_advanced_one_so_the_program_compiles_once(tmp_path, algo):
    # A weakly typed leaf of the new state (a Python float) would compile the program a second time.
    _, algorithm = _algorithm(tmp_path, algo)
    state = jax.eval_shape(algorithm.init, jax.random.PRNGKey(0))
    advanced = jax.eval_shape(algorithm.advance, state, 0, 1)
    assert [(leaf.shape, leaf.dtype, leaf.weak_type) for leaf in jax.tree.leaves(state)] == [
        (leaf.shape, leaf.dtype, leaf.weak_type) for leaf in jax.tree.leaves(advanced)
    ]


@pytest.mark.slow
def test_the_env_steps_keep_the_terminal_observation_and_start_a_new_episode():
    from backlash_envs import gymnax

    env, params = gymnax.make(ENV, duration=0.05)  # five steps an episode
    steps = EnvSteps(env, params, 2)
    obs, states = steps.reset(jax.random.PRNGKey(0))
    for t in range(5):
        previous = obs
        obs, states, _, terminated, truncated, terminal = steps.step(jax.random.PRNGKey(t + 1), states, jnp.zeros((2, 1)))
    assert bool(jnp.all(truncated)) and not bool(jnp.any(terminated))
    assert not np.allclose(terminal, obs)  # the episode's last observation, and the next one's first
    assert int(states.steps[0]) == 0 and not np.allclose(previous, terminal)


def _check_model_folder(out, seed, seeds):
    import gymnasium as gym

    from agents.common.loading import load_agent

    metadata = json.loads((out / "metadata.json").read_text())
    assert metadata["backend"] == "jax" and {"jax", "optax", "flax"} <= set(metadata["versions"])
    assert metadata["seed"] == seed and metadata["trained_with_seeds"] == seeds
    curve = (out / "learning_curve.csv").read_text().splitlines()
    assert len(curve) >= 3 and curve[0] == "timesteps,rmse_ss_iqm,diverged_rate,tv_rate_median"
    policy = load_agent(out)  # SB3's file, its digests and its probe checked
    action, _ = policy.predict(gym.make(ENV).reset(seed=0)[0])
    assert np.all(np.isfinite(action)) and not (out.parent / f".{out.name}.partial").exists()
    return metadata


@pytest.mark.parametrize("algo", ["ppo", "td3"])
@pytest.mark.slow
def test_a_grids_seeds_train_in_one_program_and_differ(tmp_path, algo):
    from agents.training.grid import TrainJob, train_grid

    path = settings(tmp_path, algo, validation_interval=384)
    jobs = [TrainJob(algo, ENV, seed, str(tmp_path / f"seed{seed}"), hyperparams=str(path), command="test") for seed in (0, 1)]
    results = train_grid(jobs, progress=False)
    assert [result["skipped"] for result in results] == [False, False]
    saved = [_check_model_folder(tmp_path / f"seed{seed}", seed, [0, 1]) for seed in (0, 1)]
    assert saved[0]["files"]["model.zip"] != saved[1]["files"]["model.zip"]
    assert [result["skipped"] for result in train_grid(jobs, progress=False)] == [True, True]


@pytest.mark.slow
def test_an_interrupted_compiled_run_keeps_its_checkpoint_and_resumes_from_it(tmp_path, monkeypatch, capsys):
    from agents.compiled import run
    from agents.training.train import KEPT_CHECKPOINTS, train

    # Without normalisation (the identity's statistics file), as the stress script's runs.
    path, out = settings(tmp_path, "sac", normalize=None), tmp_path / "model"
    real = run.swap_in

    def interrupted(folder, state):
        real(folder, state)
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "swap_in", interrupted)
    with pytest.raises(KeyboardInterrupt):
        train("sac", ENV, out, seed=0, progress=False, hyperparams=path, command="test")
    assert not out.exists() and (tmp_path / ".model.partial" / "checkpoint" / run.STATE_ARRAYS).is_file()
    assert KEPT_CHECKPOINTS[-1].endswith("at step 256 of 600")
    monkeypatch.setattr(run, "swap_in", real)
    metadata = train("sac", ENV, out, seed=0, progress=False, hyperparams=path, command="test")
    assert f"resumed sac {ENV} seed 0 from its checkpoint at step 256 of 600" in capsys.readouterr().err
    assert metadata["resumed_from_step"] == 256
    _check_model_folder(out, 0, [0])
    assert [int(line.split(",")[0]) for line in (out / "learning_curve.csv").read_text().splitlines()[1:]] == [256, 512, 600]


@pytest.mark.parametrize(
    ("algo", "extra", "message"),
    [
        ("ppo_lstm", {}, "backend jax trains sac, ppo or td3, not 'ppo_lstm'"),
        ("td3", {"optimize_memory_usage": True}, "backend jax runs TD3 without optimize_memory_usage"),
        ("sac", {"use_sde": True}, "backend jax runs SAC without use_sde"),
        ("sac", {"normalize": "{'norm_obs': True, 'norm_reward': True}"}, "backend jax normalises SAC's observations alone"),
        ("ppo", {"target_kl": 0.1}, "backend jax runs PPO without target_kl"),
        ("ppo", {"batch_size": 100}, "batch_size dividing n_steps x n_envs"),
    ],
)
def test_what_the_compiled_path_cannot_train_is_refused_in_one_line(tmp_path, algo, extra, message):
    from agents.training.train import train

    entry = (TINY[algo] | extra) if algo in TINY else {**COMMON, "n_timesteps": 1000}
    path = tmp_path / "settings.yml"
    path.write_text(yaml.safe_dump({ENV: entry}))
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        train(algo, ENV, tmp_path / "model", progress=False, hyperparams=path)
    assert not (tmp_path / "model").exists() and not (tmp_path / ".model.partial").exists()


def test_a_tensorboard_log_is_refused_on_the_compiled_path(tmp_path):
    from agents.training.train import train

    with pytest.raises(ValueError, match="tensorboard: backend jax writes no TensorBoard log"):
        train("sac", ENV, tmp_path / "model", progress=False, hyperparams=settings(tmp_path, "sac"), tensorboard=tmp_path / "tb")
    assert not (tmp_path / "model").exists() and not (tmp_path / "tb").exists()


def test_a_residual_agent_is_refused_on_the_compiled_path():
    with pytest.raises(ValueError, match="backend jax trains plain agents, not a residual one"):
        load_config("sac", "backlash_envs/RobotArmRandomized-v1", residual="scheme1_aw", backend="jax")


def test_the_settings_read_sb3s_keywords():
    ppo = PPOSettings.from_kwargs(
        8, {"n_steps": 1024, "use_sde": True, "policy_kwargs": {"log_std_init": -2, "net_arch": [32]}}, {"norm_reward": False}
    )
    assert (ppo.n_steps, ppo.use_sde, ppo.log_std_init, ppo.pi_arch, ppo.vf_arch) == (1024, True, -2.0, (32,), (32,))
    assert (ppo.normalize_obs, ppo.normalize_reward) == (True, False)
    assert not PPOSettings.from_kwargs(8, {}, None).normalize_obs
    assert (PPOSettings.from_kwargs(8, {}, {}).normalize_obs, PPOSettings.from_kwargs(8, {}, {}).normalize_reward) == (True, True)
    assert not SACSettings.from_kwargs(4, {}, None).normalize_obs
    with pytest.raises(ValueError, match="normalises SAC's observations alone"):
        SACSettings.from_kwargs(4, {}, {})
    sac = SACSettings.from_kwargs(4, {"tau": 0.01, "gradient_steps": 2}, {"norm_obs": True, "norm_reward": False})
    assert (sac.tau, sac.gradient_steps, sac.normalize_obs, sac.net_arch) == (0.01, 2, True, (256, 256))
    assert isinstance(SAC, type) and isinstance(PPO, type)
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    td3 = TD3Settings.from_kwargs(4, {"policy_delay": 3, "action_noise": NormalActionNoise(np.zeros(1), 0.3 * np.ones(1))}, None)
    assert (td3.policy_delay, td3.action_noise_std, td3.net_arch, td3.learning_rate, td3.target_policy_noise) == (3, 0.3, (400, 300), 1e-3, 0.2)
    assert TD3Settings.from_kwargs(4, {}, None).action_noise_std is None
    for noise in (OrnsteinUhlenbeckActionNoise(np.zeros(1), np.ones(1)), NormalActionNoise(np.ones(1), np.ones(1))):
        with pytest.raises(ValueError, match="backend jax runs TD3 with a zero-mean normal action noise alone"):
            TD3Settings.from_kwargs(4, {"action_noise": noise}, None)
    with pytest.raises(ValueError, match="backend jax runs SAC with ent_coef 'auto', got 0.1"):
        SACSettings.from_kwargs(4, {"ent_coef": 0.1}, None)
    with pytest.raises(ValueError, match="backend jax runs TD3 with train_freq 1, got 4"):
        TD3Settings.from_kwargs(4, {"train_freq": 4}, None)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
@pytest.mark.slow
def test_each_seed_of_one_program_equals_its_own_single_seed_run(tmp_path, algo):
    # Seeds vmapped in one program (a grid's, `backlash train --seeds 1 2`) train each as it trains alone.
    import stable_baselines3

    from agents.training.grid import TrainJob, train_grid

    path = settings(tmp_path, algo, validation_interval=384)
    together = [TrainJob(algo, ENV, seed, str(tmp_path / f"together{seed}"), hyperparams=str(path), command="test") for seed in (1, 2)]
    alone = [TrainJob(algo, ENV, 2, str(tmp_path / "alone2"), hyperparams=str(path), command="test")]
    train_grid(together, progress=False)
    train_grid(alone, progress=False)
    cls = {"ppo": stable_baselines3.PPO, "sac": stable_baselines3.SAC}[algo]

    def weights(folder):
        return {name: tensor.numpy() for name, tensor in cls.load(tmp_path / folder / "model.zip", device="cpu").policy.state_dict().items()}

    seed2, single = weights("together2"), weights("alone2")
    assert seed2.keys() == single.keys()
    for name in seed2:
        np.testing.assert_allclose(seed2[name], single[name], rtol=1e-4, atol=1e-5, err_msg=name)
    assert not all(np.allclose(weights("together1")[name], seed2[name]) for name in seed2)  # and seeds differ
    curves = [(tmp_path / folder / "learning_curve.csv").read_text().splitlines()[1:] for folder in ("together2", "alone2")]
    assert [row.split(",")[0] for row in curves[0]] == [row.split(",")[0] for row in curves[1]]
