"""PPO (Schulman et al. 2017) as SB3 2.x runs it, with the env, the rollout, the advantages and the
updates in one compiled loop.

What is SB3's and kept: separate policy and value networks (tanh), orthogonal initialisation
(gains sqrt(2), 0.01 for the mean, 1 for the value), one Adam (eps 1e-5) with the gradient's norm
clipped at ``max_grad_norm``, the clipped surrogate with advantages normalised per minibatch, the
squared value error, GAE with a truncated episode bootstrapped from its terminal observation,
``VecNormalize``'s observation and return normalisation, actions clipped to the bounds in the env
but kept unclipped in the rollout, and gSDE (Raffin et al. 2022: state-dependent exploration,
``full_std``, features not learnt, a new exploration matrix per env every ``sde_sample_freq``
steps). What differs: the random numbers (JAX keys).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax

from agents.compiled.common import CLIP, EPSILON, EnvSteps, Stats, forward, mlp, new_stats, normalize, orthogonal_linear, update_stats

#: The keywords of SB3's PPO that this loop runs (others are refused, naming them).
KEYWORDS = {
    "n_steps",
    "batch_size",
    "n_epochs",
    "gamma",
    "gae_lambda",
    "clip_range",
    "ent_coef",
    "vf_coef",
    "max_grad_norm",
    "learning_rate",
    "use_sde",
    "sde_sample_freq",
    "policy_kwargs",
}


@dataclass(frozen=True)
class PPOSettings:
    """A run's settings, SB3's keywords and defaults.

    :param n_envs: envs stepped together.
    :param n_steps: steps per env per rollout.
    :param batch_size: minibatch size.
    :param n_epochs: passes over a rollout.
    :param gamma: the discount.
    :param gae_lambda: GAE's lambda.
    :param clip_range: the surrogate's clip.
    :param ent_coef: the entropy bonus's weight.
    :param vf_coef: the value loss's weight.
    :param max_grad_norm: the gradient's norm bound.
    :param learning_rate: Adam's.
    :param use_sde: gSDE instead of a state-independent Gaussian.
    :param sde_sample_freq: steps between exploration matrices (``-1``: one per rollout).
    :param log_std_init: the initial log-std.
    :param pi_arch: the policy network's hidden layers.
    :param vf_arch: the value network's hidden layers.
    :param normalize_obs: ``VecNormalize(norm_obs=...)``.
    :param normalize_reward: ``VecNormalize(norm_reward=...)``.
    """

    n_envs: int
    n_steps: int = 2048
    batch_size: int = 64
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    learning_rate: float = 3e-4
    use_sde: bool = False
    sde_sample_freq: int = -1
    log_std_init: float = 0.0
    pi_arch: tuple[int, ...] = (64, 64)
    vf_arch: tuple[int, ...] = (64, 64)
    normalize_obs: bool = False
    normalize_reward: bool = False

    @classmethod
    def from_kwargs(cls, n_envs: int, kwargs: dict[str, Any], normalize: dict[str, Any] | None) -> PPOSettings:
        """The settings of SB3's keywords (``agents/hyperparams/ppo.yml``).

        :param n_envs: envs stepped together.
        :param kwargs: PPO's keywords.
        :param normalize: the ``VecNormalize`` keywords, or ``None``.
        :raises ValueError: on a keyword or value this loop does not run, naming it.
        """
        unknown = sorted(set(kwargs) - KEYWORDS)
        if unknown:
            raise ValueError(f"backend jax runs PPO without {', '.join(unknown)}; drop it or use --backend sb3")
        policy_kwargs = dict(kwargs.get("policy_kwargs", {}))
        log_std_init = float(policy_kwargs.pop("log_std_init", 0.0))
        arch = policy_kwargs.pop("net_arch", {"pi": [64, 64], "vf": [64, 64]})
        if isinstance(arch, list):
            arch = {"pi": arch, "vf": arch}
        if policy_kwargs or set(arch) != {"pi", "vf"}:
            raise ValueError(
                f"backend jax runs PPO's policy_kwargs log_std_init and net_arch alone, got {kwargs.get('policy_kwargs')!r}; use --backend sb3"
            )
        # None: no VecNormalize (the identity); {}: VecNormalize's defaults, both normalised.
        given, normalize = normalize is not None, dict(normalize or {})
        if set(normalize) - {"norm_obs", "norm_reward"}:
            raise ValueError(f"backend jax runs normalize with norm_obs and norm_reward alone, got {normalize!r}; use --backend sb3")
        fields = {key: kwargs[key] for key in KEYWORDS - {"policy_kwargs"} if key in kwargs}
        return cls(
            n_envs=n_envs,
            log_std_init=log_std_init,
            pi_arch=tuple(int(width) for width in arch["pi"]),
            vf_arch=tuple(int(width) for width in arch["vf"]),
            normalize_obs=given and bool(normalize.get("norm_obs", True)),
            normalize_reward=given and bool(normalize.get("norm_reward", True)),
            **fields,
        )


class PPOState(NamedTuple):
    """A run's whole state between rollouts."""

    params: dict[str, Any]
    opt: Any
    env_states: Any
    obs: Any
    episode_start: Any
    obs_stats: Stats
    ret_stats: Stats
    returns: Any
    key: Any


class PPO:
    """The compiled PPO of one task.

    :param steps: the envs (:class:`~agents.compiled.common.EnvSteps`).
    :param settings: the run's settings.
    """

    def __init__(self, steps: EnvSteps, settings: PPOSettings) -> None:
        self.steps, self.settings = steps, settings
        self.optimizer = optax.chain(optax.clip_by_global_norm(settings.max_grad_norm), optax.adam(settings.learning_rate, eps=1e-5))

    def init(self, key: Any) -> PPOState:
        """A new run's state (vmap it over keys for several seeds).

        :param key: the run's key.
        """
        s, size = self.settings, self.steps.obs_size
        key, k_pi, k_mean, k_vf, k_value, k_env = jax.random.split(key, 6)
        latent = s.pi_arch[-1]
        params = {
            "pi": mlp(k_pi, [size, *s.pi_arch], orthogonal_linear, gain=math.sqrt(2)),
            "mean": orthogonal_linear(k_mean, latent, 1, 0.01),
            "log_std": jnp.full((latent, 1) if s.use_sde else (1,), s.log_std_init, dtype=jnp.float32),
            "vf": mlp(k_vf, [size, *s.vf_arch], orthogonal_linear, gain=math.sqrt(2)),
            "value": orthogonal_linear(k_value, s.vf_arch[-1], 1, 1.0),
        }
        raw, env_states = self.steps.reset(k_env)
        obs_stats = update_stats(new_stats((size,)), raw) if s.normalize_obs else new_stats((size,))
        obs = normalize(obs_stats, raw) if s.normalize_obs else raw
        zeros = jnp.zeros((self.steps.n_envs,))
        return PPOState(params, self.optimizer.init(params), env_states, obs, zeros + 1.0, obs_stats, new_stats(()), zeros, key)

    def _distribution(self, params: dict[str, Any], obs: Any) -> tuple[Any, Any, Any]:
        # (mean, std, latent): the action's Gaussian; gSDE's std is sqrt(latent^2 @ exp(log_std)^2 + 1e-6).
        latent = forward(params["pi"], obs, jnp.tanh, last=True)
        mean = latent @ params["mean"]["kernel"] + params["mean"]["bias"]
        if self.settings.use_sde:
            variance = jax.lax.stop_gradient(latent) ** 2 @ jnp.exp(params["log_std"]) ** 2
            return mean, jnp.sqrt(variance + 1e-6), latent
        return mean, jnp.broadcast_to(jnp.exp(params["log_std"]), mean.shape), latent

    def value(self, params: dict[str, Any], obs: Any) -> Any:
        """The value network's estimate, ``(k,)``.

        :param params: the networks.
        :param obs: normalised observations.
        """
        return (forward(params["vf"], obs, jnp.tanh, last=True) @ params["value"]["kernel"] + params["value"]["bias"])[..., 0]

    @staticmethod
    def _log_prob(mean: Any, std: Any, action: Any) -> Any:
        return jnp.sum(-0.5 * ((action - mean) / std) ** 2 - jnp.log(std) - 0.5 * math.log(2 * math.pi), axis=-1)

    def _norm_obs(self, stats: Stats, raw: Any) -> Any:
        return normalize(stats, raw) if self.settings.normalize_obs else raw

    def rollout(self, state: PPOState) -> tuple[PPOState, dict[str, Any], Any]:
        """``n_steps`` steps of every env: ``(state, samples, last_values)``.

        :param state: the run's state.
        """
        s, n = self.settings, self.steps.n_envs

        def step(carry: tuple[PPOState, Any], t: Any) -> tuple[tuple[PPOState, Any], dict[str, Any]]:
            state, matrices = carry
            key, key_matrix, key_noise, key_env = jax.random.split(state.key, 4)
            mean, std, latent = self._distribution(state.params, state.obs)
            if s.use_sde:
                resample = t % s.sde_sample_freq == 0 if s.sde_sample_freq > 0 else t == 0
                fresh = jax.random.normal(key_matrix, matrices.shape) * jnp.exp(state.params["log_std"])
                matrices = jnp.where(resample, fresh, matrices)
                action = mean + jnp.einsum("ki,kio->ko", jax.lax.stop_gradient(latent), matrices)
            else:
                action = mean + std * jax.random.normal(key_noise, mean.shape)
            log_prob, value = self._log_prob(mean, std, action), self.value(state.params, state.obs)
            raw, env_states, reward, terminated, truncated, terminal_raw = self.steps.step(key_env, state.env_states, action)
            done = terminated | truncated
            obs_stats = update_stats(state.obs_stats, raw) if s.normalize_obs else state.obs_stats
            obs, terminal_obs = self._norm_obs(obs_stats, raw), self._norm_obs(obs_stats, terminal_raw)
            returns, ret_stats = state.returns, state.ret_stats
            if s.normalize_reward:
                returns = returns * s.gamma + reward
                ret_stats = update_stats(ret_stats, returns)
                reward = jnp.clip(reward / jnp.sqrt(ret_stats.var + EPSILON), -CLIP, CLIP)
                returns = jnp.where(done, 0.0, returns)
            # A truncated episode goes on past its end: bootstrap from its terminal observation's value.
            reward = reward + jnp.where(truncated & ~terminated, s.gamma * self.value(state.params, terminal_obs), 0.0)
            sample = {"obs": state.obs, "action": action, "reward": reward, "start": state.episode_start, "value": value, "log_prob": log_prob}
            state = state._replace(
                env_states=env_states,
                obs=obs,
                episode_start=done.astype(reward.dtype),
                obs_stats=obs_stats,
                ret_stats=ret_stats,
                returns=returns,
                key=key,
            )
            return (state, matrices), sample

        matrices = jnp.zeros((n, s.pi_arch[-1], 1))
        (state, _), samples = jax.lax.scan(step, (state, matrices), jnp.arange(s.n_steps))
        return state, samples, self.value(state.params, state.obs)

    def advantages(self, samples: dict[str, Any], last_values: Any, last_done: Any) -> tuple[Any, Any]:
        """GAE over a rollout (``compute_returns_and_advantage``): ``(advantages, returns)``, ``(n_steps, n_envs)``.

        :param samples: the rollout.
        :param last_values: the values after its last step.
        :param last_done: whether each env's last step ended its episode.
        """
        s = self.settings
        next_values = jnp.concatenate([samples["value"][1:], last_values[None]])
        next_live = 1.0 - jnp.concatenate([samples["start"][1:], last_done[None]])
        deltas = samples["reward"] + s.gamma * next_values * next_live - samples["value"]

        def back(gae: Any, inputs: tuple[Any, Any]) -> tuple[Any, Any]:
            delta, live = inputs
            gae = delta + s.gamma * s.gae_lambda * live * gae
            return gae, gae

        _, advantages = jax.lax.scan(back, jnp.zeros_like(last_values), (deltas, next_live), reverse=True)
        return advantages, advantages + samples["value"]

    def loss(self, params: dict[str, Any], batch: dict[str, Any]) -> Any:
        """The clipped surrogate, the value error and the entropy bonus of a minibatch.

        :param params: the networks.
        :param batch: a minibatch of the rollout, with ``advantage`` and ``return``.
        """
        s = self.settings
        mean, std, _ = self._distribution(params, batch["obs"])
        ratio = jnp.exp(self._log_prob(mean, std, batch["action"]) - batch["log_prob"])
        advantage = batch["advantage"]
        advantage = (advantage - jnp.mean(advantage)) / (jnp.std(advantage, ddof=1) + 1e-8)
        policy_loss = -jnp.mean(jnp.minimum(advantage * ratio, advantage * jnp.clip(ratio, 1.0 - s.clip_range, 1.0 + s.clip_range)))
        value_loss = jnp.mean((batch["return"] - self.value(params, batch["obs"])) ** 2)
        entropy = jnp.sum(0.5 + 0.5 * math.log(2 * math.pi) + jnp.log(std), axis=-1)
        return policy_loss - s.ent_coef * jnp.mean(entropy) + s.vf_coef * value_loss

    def iteration(self, state: PPOState) -> PPOState:
        """One rollout and its ``n_epochs`` passes of minibatch updates.

        :param state: the run's state.
        """
        s = self.settings
        state, samples, last_values = self.rollout(state)
        advantages, returns = self.advantages(samples, last_values, state.episode_start)
        total = s.n_steps * self.steps.n_envs
        flat = {name: jnp.reshape(value, (total, *value.shape[2:])) for name, value in samples.items()}
        flat |= {"advantage": jnp.reshape(advantages, (total,)), "return": jnp.reshape(returns, (total,))}
        key, key_epochs = jax.random.split(state.key)
        batches = total // s.batch_size

        def epoch(carry: tuple[Any, Any], key: Any) -> tuple[tuple[Any, Any], None]:
            order = jax.random.permutation(key, total)
            # SB3 also trains on the last, smaller minibatch: here only whole ones (total is a multiple in the shipped settings).
            shuffled = {
                name: jnp.reshape(value[order[: batches * s.batch_size]], (batches, s.batch_size, *value.shape[1:])) for name, value in flat.items()
            }

            def minibatch(carry: tuple[Any, Any], batch: dict[str, Any]) -> tuple[tuple[Any, Any], None]:
                params, opt = carry
                updates, opt = self.optimizer.update(jax.grad(self.loss)(params, batch), opt, params)
                return (optax.apply_updates(params, updates), opt), None

            return jax.lax.scan(minibatch, carry, shuffled)[0], None

        (params, opt), _ = jax.lax.scan(epoch, (state.params, state.opt), jax.random.split(key_epochs, s.n_epochs))
        return state._replace(params=params, opt=opt, key=key)

    def advance(self, state: PPOState, start: Any, count: Any) -> PPOState:
        """``count`` rollouts and updates.

        :param state: the run's state (one seed's; vmap over seeds with ``start``, ``count`` unbatched).
        :param start: the rollouts done (unused: every rollout is alike).
        :param count: the rollouts to do.
        """
        return jax.lax.fori_loop(start, start + count, lambda _, state: self.iteration(state), state)

    def deterministic(self, params: dict[str, Any], obs: Any) -> Any:
        """The deterministic action, the mean (clipped by the env).

        :param params: the networks.
        :param obs: normalised observations.
        """
        return self._distribution(params, obs)[0]
