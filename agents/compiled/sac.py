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
from typing import Any, ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import optax

from agents.compiled.common import Stats, forward, mlp
from agents.compiled.replay import OffPolicy, ReplaySettings

#: SB3's bounds of the actor's log-std.
LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


@dataclass(frozen=True)
class SACSettings(ReplaySettings):
    """SAC's settings (:class:`~agents.compiled.replay.ReplaySettings`): SB3's defaults, the
    entropy coefficient ``'auto'`` (the only one this loop runs)."""

    NAME: ClassVar[str] = "SAC"
    EXTRA: ClassVar[frozenset[str]] = frozenset({"ent_coef"})

    @classmethod
    def extra(cls, kwargs: dict[str, Any]) -> dict[str, Any]:
        """No field: ``ent_coef`` is refused unless ``'auto'``.

        :param kwargs: SAC's keywords.
        :raises ValueError: on another ``ent_coef``.
        """
        if kwargs.get("ent_coef", "auto") != "auto":
            raise ValueError(f"backend jax runs SAC with ent_coef 'auto', got {kwargs['ent_coef']!r}; use --backend sb3")
        return {}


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


class SAC(OffPolicy):
    """The compiled SAC of one task (:class:`~agents.compiled.replay.OffPolicy`'s loop).

    :param steps: the envs (:class:`~agents.compiled.common.EnvSteps`).
    :param settings: the run's settings.
    """

    NETS = ("actor", "critics", "targets", "log_ent", "opt_actor", "opt_critics", "opt_ent")

    def init(self, key: Any) -> SACState:
        """A new run's state (vmap it over keys for several seeds).

        :param key: the run's key.
        """
        key, k_actor, k_critics = jax.random.split(key, 3)
        hidden = list(self.settings.net_arch)
        actor = {"body": mlp(k_actor, [self.steps.obs_size, *hidden]), "mu": mlp(jax.random.fold_in(k_actor, 1), [hidden[-1], 1])[0]}
        actor["log_std"] = mlp(jax.random.fold_in(k_actor, 2), [hidden[-1], 1])[0]
        critics = self.critics(k_critics)
        log_ent = jnp.zeros(())  # log(1.0): SB3's 'auto' starts the coefficient at 1
        return SACState(
            actor,
            critics,
            jax.tree.map(jnp.copy, critics),
            log_ent,
            self.optimizer.init(actor),
            self.optimizer.init(critics),
            self.optimizer.init(log_ent),
            **self.start(key),
        )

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
        obs, next_obs, batch = self.batch(state, key_batch)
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
        targets = self.polyak(targets, critics)
        return actor, critics, targets, log_ent, opt_actor, opt_critics, opt_ent

    def explore(self, state: SACState, obs: Any, key: Any) -> Any:
        """A draw of the actor's squashed Gaussian.

        :param state: the run's state.
        :param obs: the envs' normalised observations.
        :param key: a JAX key.
        """
        return self.act(state.actor, obs, key)[0]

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
