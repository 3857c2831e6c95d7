"""SAC (Haarnoja et al. 2018) as SB3 2.x runs it, with the env, the replay buffer and the updates in
one compiled loop.

What is SB3's and kept: the squashed Gaussian actor (log-std clipped to ``[-20, 2]``) and two
critics with target copies, torch's layer initialisation, Adam on each of them, the entropy
coefficient learnt from 1 towards ``-dim(A)``, the update order of ``SAC.train`` (coefficient,
critics, actor, then the targets' Polyak step), uniform actions before ``learning_starts``, the
replay buffer of raw observations normalised when sampled with the statistics of the moment
(``VecNormalize`` beside an off-policy algorithm), and a truncated episode's bootstrap from its
terminal observation. What differs: the random numbers (JAX keys, not torch's and NumPy's).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax

from agents.rl.compiled.common import EnvSteps, Stats, forward, mlp, new_stats, normalize, update_stats

#: SB3's bounds of the actor's log-std.
LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
#: The keywords of SB3's SAC that this loop runs (others are refused, naming them).
KEYWORDS = {
    "learning_rate",
    "buffer_size",
    "batch_size",
    "learning_starts",
    "gamma",
    "tau",
    "train_freq",
    "gradient_steps",
    "policy_kwargs",
    "ent_coef",
}


@dataclass(frozen=True)
class SACSettings:
    """A run's settings, SB3's keywords and defaults.

    :param n_envs: envs stepped together.
    :param learning_rate: Adam's, for every network and the coefficient.
    :param buffer_size: replay capacity, transitions.
    :param batch_size: transitions per gradient step.
    :param learning_starts: env steps of uniform actions before the first update.
    :param gamma: the discount.
    :param tau: the targets' Polyak factor.
    :param gradient_steps: updates per vector step (``train_freq`` 1).
    :param net_arch: the hidden layers of the actor and of each critic.
    :param normalize_obs: whether observations are normalised (``VecNormalize(norm_obs=True)``).
    """

    n_envs: int
    learning_rate: float = 3e-4
    buffer_size: int = 1_000_000
    batch_size: int = 256
    learning_starts: int = 100
    gamma: float = 0.99
    tau: float = 0.005
    gradient_steps: int = 1
    net_arch: tuple[int, ...] = (256, 256)
    normalize_obs: bool = True

    @classmethod
    def from_kwargs(cls, n_envs: int, kwargs: dict[str, Any], normalize: dict[str, Any] | None) -> SACSettings:
        """The settings of SB3's keywords (``agents/hyperparams/sac.yml``).

        :param n_envs: envs stepped together.
        :param kwargs: SAC's keywords.
        :param normalize: the ``VecNormalize`` keywords, or ``None``.
        :raises ValueError: on a keyword or value this loop does not run, naming it.
        """
        unknown = sorted(set(kwargs) - KEYWORDS)
        if unknown:
            raise ValueError(f"backend jax runs SAC without {', '.join(unknown)}; drop it or use --backend sb3")
        if kwargs.get("train_freq", 1) != 1 or kwargs.get("ent_coef", "auto") != "auto":
            raise ValueError("backend jax runs SAC with train_freq 1 and ent_coef 'auto'; use --backend sb3 for other values")
        policy_kwargs = dict(kwargs.get("policy_kwargs", {}))
        arch = policy_kwargs.pop("net_arch", [256, 256])
        if policy_kwargs or not isinstance(arch, list):
            raise ValueError(f"backend jax runs SAC's policy_kwargs net_arch=[...] alone, got {kwargs.get('policy_kwargs')!r}; use --backend sb3")
        # None: no VecNormalize (the identity); {}: VecNormalize's defaults, rewards normalised too.
        given, normalize = normalize is not None, dict(normalize or {})
        if given and (normalize.get("norm_reward", True) or set(normalize) - {"norm_obs", "norm_reward"}):
            raise ValueError(f"backend jax normalises SAC's observations alone, got normalize={normalize!r}; use --backend sb3")
        numbers = {key: kwargs[key] for key in ("learning_rate", "gamma", "tau") if key in kwargs}
        counts = {key: int(kwargs[key]) for key in ("buffer_size", "batch_size", "learning_starts", "gradient_steps") if key in kwargs}
        return cls(
            n_envs=n_envs,
            net_arch=tuple(int(width) for width in arch),
            normalize_obs=given and bool(normalize.get("norm_obs", True)),
            **numbers,
            **counts,
        )


class SACState(NamedTuple):
    """A run's whole state: networks, optimisers, replay, envs, normaliser and key."""

    actor: Any
    critics: Any
    targets: Any
    log_ent: Any
    opt_actor: Any
    opt_critics: Any
    opt_ent: Any
    buffer: dict[str, Any]
    size: Any
    env_states: Any
    obs: Any
    stats: Stats
    key: Any


class SAC:
    """The compiled SAC of one task.

    :param steps: the envs (:class:`~agents.rl.compiled.common.EnvSteps`).
    :param settings: the run's settings.
    """

    def __init__(self, steps: EnvSteps, settings: SACSettings) -> None:
        self.steps, self.settings = steps, settings
        self.optimizer = optax.adam(settings.learning_rate)
        self.capacity = settings.buffer_size

    def init(self, key: Any) -> SACState:
        """A new run's state (vmap it over keys for several seeds).

        :param key: the run's key.
        """
        s, size = self.settings, self.steps.obs_size
        key, k_actor, k_q0, k_q1, k_env = jax.random.split(key, 5)
        hidden = list(s.net_arch)
        actor = {"body": mlp(k_actor, [size, *hidden]), "mu": mlp(jax.random.fold_in(k_actor, 1), [hidden[-1], 1])[0]}
        actor["log_std"] = mlp(jax.random.fold_in(k_actor, 2), [hidden[-1], 1])[0]
        pair = [mlp(k, [size + 1, *hidden, 1]) for k in (k_q0, k_q1)]
        critics = jax.tree.map(lambda *layers: jnp.stack(layers), *pair)
        log_ent = jnp.zeros(())  # log(1.0): SB3's 'auto' starts the coefficient at 1
        obs, env_states = self.steps.reset(k_env)
        cap = self.capacity
        buffer = {
            "obs": jnp.zeros((cap, size)),
            "action": jnp.zeros((cap, 1)),
            "reward": jnp.zeros((cap,)),
            "next_obs": jnp.zeros((cap, size)),
            "terminated": jnp.zeros((cap,)),
        }
        stats = update_stats(new_stats((size,)), obs) if s.normalize_obs else new_stats((size,))
        return SACState(
            actor,
            critics,
            jax.tree.map(jnp.copy, critics),
            log_ent,
            self.optimizer.init(actor),
            self.optimizer.init(critics),
            self.optimizer.init(log_ent),
            buffer,
            jnp.zeros((), jnp.int32),
            env_states,
            obs,
            stats,
            key,
        )

    def _norm(self, stats: Stats, obs: Any) -> Any:
        return normalize(stats, obs) if self.settings.normalize_obs else obs

    def act(self, actor: Any, obs: Any, key: Any) -> tuple[Any, Any]:
        """A sampled action in ``[-1, 1]`` and its log-probability (the tanh's correction included).

        :param actor: the actor's layers.
        :param obs: normalised observations, ``(k, size)``.
        :param key: a JAX key.
        """
        mean, log_std = self.gaussian(actor, obs)
        return squashed_sample(mean, log_std, jax.random.normal(key, mean.shape))

    @staticmethod
    def gaussian(actor: Any, obs: Any) -> tuple[Any, Any]:
        """The actor's Gaussian before the tanh: ``(mean, log_std)``, the log-std clipped to SB3's bounds.

        :param actor: the actor's layers.
        :param obs: normalised observations.
        """
        latent = forward(actor["body"], obs, jax.nn.relu, last=True)
        mean = latent @ actor["mu"]["kernel"] + actor["mu"]["bias"]
        return mean, jnp.clip(latent @ actor["log_std"]["kernel"] + actor["log_std"]["bias"], LOG_STD_MIN, LOG_STD_MAX)

    @staticmethod
    def q_values(critics: Any, obs: Any, action: Any) -> Any:
        """Both critics' values, ``(2, k)``: the critics are one stack of layers, ``(2, in, out)``.

        :param critics: the two critics' layers, stacked.
        :param obs: normalised observations, ``(k, size)``.
        :param action: actions in ``[-1, 1]``, ``(k, 1)``.
        """
        x = jnp.concatenate([obs, action], axis=-1)
        for index, layer in enumerate(critics):
            x = (x @ layer["kernel"] if index == 0 else jnp.einsum("cki,cio->cko", x, layer["kernel"])) + layer["bias"][:, None, :]
            if index < len(critics) - 1:
                x = jax.nn.relu(x)
        return x[..., 0]

    def update(self, nets: tuple[Any, ...], state: SACState, key: Any) -> tuple[Any, ...]:
        """One gradient step of ``SAC.train`` on a batch drawn from the replay.

        SB3's order, with the same values: the coefficient's loss reads the log-probabilities of the
        actor's draws that the actor's loss reads after the critics' step, so both come from one pass.

        :param nets: ``(actor, critics, targets, log_ent, opt_actor, opt_critics, opt_ent)``.
        :param state: the run's state (its replay and statistics are read).
        :param key: a JAX key.
        :return: the networks and optimisers after the step.
        """
        actor, critics, targets, log_ent, opt_actor, opt_critics, opt_ent = nets
        s = self.settings
        key_batch, key_pi, key_next = jax.random.split(key, 3)
        index = jax.random.randint(key_batch, (s.batch_size,), 0, state.size)
        batch = {name: values[index] for name, values in state.buffer.items()}
        obs, next_obs = self._norm(state.stats, batch["obs"]), self._norm(state.stats, batch["next_obs"])
        alpha = jnp.exp(log_ent)
        # The critics, towards the soft target of the target networks.
        next_action, next_log_prob = self.act(actor, next_obs, key_next)
        next_q = jnp.min(self.q_values(targets, next_obs, next_action), axis=0) - alpha * next_log_prob
        target = jax.lax.stop_gradient(batch["reward"] + (1.0 - batch["terminated"]) * s.gamma * next_q)

        def critic_loss(critics: Any) -> Any:
            return 0.5 * jnp.sum(jnp.mean((self.q_values(critics, obs, batch["action"]) - target) ** 2, axis=-1))

        critic_update, opt_critics = self.optimizer.update(jax.grad(critic_loss)(critics), opt_critics)
        critics = optax.apply_updates(critics, critic_update)

        # The actor, against the critics just updated.
        def actor_loss(actor: Any) -> tuple[Any, Any]:
            action, log_prob = self.act(actor, obs, key_pi)
            return jnp.mean(alpha * log_prob - jnp.min(self.q_values(critics, obs, action), axis=0)), log_prob

        actor_grad, log_prob = jax.grad(actor_loss, has_aux=True)(actor)
        actor_update, opt_actor = self.optimizer.update(actor_grad, opt_actor)
        actor = optax.apply_updates(actor, actor_update)
        # The coefficient: the gradient of -mean(log_ent * (log_prob + target entropy)), target entropy -dim(A) = -1.
        ent_update, opt_ent = self.optimizer.update(-jnp.mean(jax.lax.stop_gradient(log_prob) - 1.0), opt_ent)
        log_ent = optax.apply_updates(log_ent, ent_update)
        targets = jax.tree.map(lambda target, online: (1.0 - s.tau) * target + s.tau * online, targets, critics)
        return actor, critics, targets, log_ent, opt_actor, opt_critics, opt_ent

    def iteration(self, step: Any, state: SACState) -> SACState:
        """One vector step of the envs (``n_envs`` env steps) and its gradient steps.

        :param step: the vector steps done before this one (unbatched over seeds).
        :param state: the run's state.
        """
        s, n = self.settings, self.steps.n_envs
        key, key_act, key_env, key_update = jax.random.split(state.key, 4)
        warm = step * n < s.learning_starts
        sampled, _ = self.act(state.actor, self._norm(state.stats, state.obs), key_act)
        action = jnp.where(warm, jax.random.uniform(key_act, (n, 1), minval=-1.0, maxval=1.0), sampled)
        obs, env_states, reward, terminated, _, terminal_obs = self.steps.step(key_env, state.env_states, action)
        rows = (state.size + jnp.arange(n)) % self.capacity
        transition = {"obs": state.obs, "action": action, "reward": reward, "next_obs": terminal_obs, "terminated": terminated.astype(reward.dtype)}
        buffer = {name: values.at[rows].set(transition[name]) for name, values in state.buffer.items()}
        stats = update_stats(state.stats, obs) if s.normalize_obs else state.stats
        state = state._replace(buffer=buffer, size=jnp.minimum(state.size + n, self.capacity), env_states=env_states, obs=obs, stats=stats, key=key)

        # Only the networks pass through the branch, so that the replay is never copied.
        nets = (state.actor, state.critics, state.targets, state.log_ent, state.opt_actor, state.opt_critics, state.opt_ent)

        def train(nets: tuple[Any, ...]) -> tuple[Any, ...]:
            return jax.lax.fori_loop(0, s.gradient_steps, lambda k, nets: self.update(nets, state, jax.random.fold_in(key_update, k)), nets)

        nets = jax.lax.cond((step + 1) * n > s.learning_starts, train, lambda nets: nets, nets)
        return state._replace(**dict(zip(("actor", "critics", "targets", "log_ent", "opt_actor", "opt_critics", "opt_ent"), nets)))

    def advance(self, state: SACState, start: Any, count: Any) -> SACState:
        """``count`` vector steps from vector step ``start``.

        :param state: the run's state (one seed's; vmap over seeds with ``start``, ``count`` unbatched).
        :param start: the vector steps done.
        :param count: the vector steps to do.
        """
        return jax.lax.fori_loop(start, start + count, self.iteration, state)

    def deterministic(self, actor: Any, obs: Any) -> Any:
        """The deterministic action, ``tanh`` of the mean.

        :param actor: the actor's layers.
        :param obs: normalised observations.
        """
        return jnp.tanh(self.gaussian(actor, obs)[0])


def squashed_sample(mean: Any, log_std: Any, noise: Any) -> tuple[Any, Any]:
    """``tanh(mean + std * noise)`` and its log-probability (SB3's ``SquashedDiagGaussianDistribution``,
    epsilon 1e-6 in the tanh's correction).

    :param mean: the Gaussian's mean, ``(k, 1)``.
    :param log_std: its log-std.
    :param noise: standard normal draws.
    """
    action = jnp.tanh(mean + jnp.exp(log_std) * noise)
    log_prob = jnp.sum(-0.5 * noise**2 - log_std - 0.5 * jnp.log(2 * jnp.pi), axis=-1)
    return action, log_prob - jnp.sum(jnp.log(1.0 - action**2 + 1e-6), axis=-1)
