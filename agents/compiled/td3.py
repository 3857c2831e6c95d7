"""TD3 (Fujimoto et al. 2018) as SB3 2.x runs it, with the env, the replay buffer and the updates in
one compiled loop (:class:`~agents.compiled.replay.OffPolicy`).

What is SB3's and kept: the deterministic tanh actor and two critics, each with a target copy,
torch's layer initialisation, Adam on the actor and on the critics, the update order of
``TD3.train`` (the critics towards the clipped double-Q target of the smoothed target action; every
``policy_delay``-th update, counted over the whole run, the actor against the first critic and then
both targets' Polyak step), uniform actions before ``learning_starts`` and the action noise of RL
Zoo's ``noise_type: normal`` (``NormalActionNoise``, each env's own) on every action, clipped to
``[-1, 1]``. What differs: the random numbers (JAX keys, not torch's and NumPy's).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from agents.compiled.common import Stats, forward, mlp
from agents.compiled.replay import OffPolicy, ReplaySettings


@dataclass(frozen=True)
class TD3Settings(ReplaySettings):
    """TD3's settings (:class:`~agents.compiled.replay.ReplaySettings`), SB3's defaults.

    :param policy_delay: critic updates per actor update.
    :param target_policy_noise: the std of the target action's smoothing noise.
    :param target_noise_clip: its bound.
    :param action_noise_std: the std of the exploring actions' Gaussian noise (``None``: none, SB3's default).
    """

    NAME: ClassVar[str] = "TD3"
    EXTRA: ClassVar[frozenset[str]] = frozenset({"policy_delay", "target_policy_noise", "target_noise_clip", "action_noise"})

    learning_rate: float = 1e-3
    net_arch: tuple[int, ...] = (400, 300)
    policy_delay: int = 2
    target_policy_noise: float = 0.2
    target_noise_clip: float = 0.5
    action_noise_std: float | None = None

    @classmethod
    def extra(cls, kwargs: dict[str, Any]) -> dict[str, Any]:
        """The delay, the smoothing and the action noise (a zero-mean ``NormalActionNoise`` alone).

        :param kwargs: TD3's keywords.
        :raises ValueError: on another action noise.
        """
        from stable_baselines3.common.noise import NormalActionNoise

        fields: dict[str, Any] = {key: kwargs[key] for key in ("target_policy_noise", "target_noise_clip") if key in kwargs}
        if "policy_delay" in kwargs:
            fields["policy_delay"] = int(kwargs["policy_delay"])
        noise = kwargs.get("action_noise")
        if noise is not None:
            mean, sigma = (np.ravel(getattr(noise, name, [np.nan])) for name in ("_mu", "_sigma"))
            if type(noise) is not NormalActionNoise or mean.size != 1 or mean[0] != 0.0:
                raise ValueError(
                    f"backend jax runs TD3 with a zero-mean normal action noise alone (noise_type: normal), got {noise!r}; use --backend sb3"
                )
            fields["action_noise_std"] = float(sigma[0])
        return fields


class TD3State(NamedTuple):
    """A run's whole state: networks, optimisers, the updates' count, replay, envs, normaliser and key."""

    actor: Any
    actor_target: Any
    critics: Any
    targets: Any
    opt_actor: Any
    opt_critics: Any
    updates: Any
    buffer: dict[str, Any]
    size: Any
    env_states: Any
    obs: Any
    stats: Stats
    key: Any


class TD3(OffPolicy):
    """The compiled TD3 of one task.

    :param steps: the envs (:class:`~agents.compiled.common.EnvSteps`).
    :param settings: the run's settings.
    """

    NETS = ("actor", "actor_target", "critics", "targets", "opt_actor", "opt_critics", "updates")
    settings: TD3Settings

    def init(self, key: Any) -> TD3State:
        """A new run's state (vmap it over keys for several seeds).

        :param key: the run's key.
        """
        key, k_actor, k_critics = jax.random.split(key, 3)
        actor = mlp(k_actor, [self.steps.obs_size, *self.settings.net_arch, 1])
        critics = self.critics(k_critics)
        return TD3State(
            actor,
            jax.tree.map(jnp.copy, actor),
            critics,
            jax.tree.map(jnp.copy, critics),
            self.optimizer.init(actor),
            self.optimizer.init(critics),
            jnp.zeros((), jnp.int32),
            **self.start(key),
        )

    @staticmethod
    def deterministic(actor: Any, obs: Any) -> Any:
        """The actor's action, ``tanh`` of its output.

        :param actor: the actor's layers.
        :param obs: normalised observations.
        """
        return jnp.tanh(forward(actor, obs, jax.nn.relu))

    def explore(self, state: TD3State, obs: Any, key: Any) -> Any:
        """The actor's action (its noise is :meth:`noise`'s).

        :param state: the run's state.
        :param obs: the envs' normalised observations.
        :param key: unused: the actor is deterministic.
        """
        return self.deterministic(state.actor, obs)

    def noise(self, action: Any, key: Any) -> Any:
        """The action plus the run's Gaussian noise, clipped to ``[-1, 1]`` (none without ``action_noise``).

        :param action: actions in ``[-1, 1]``.
        :param key: a JAX key.
        """
        std = self.settings.action_noise_std
        return action if std is None else jnp.clip(action + std * jax.random.normal(key, action.shape), -1.0, 1.0)

    def update(self, nets: tuple[Any, ...], state: TD3State, key: Any) -> tuple[Any, ...]:
        """One gradient step of ``TD3.train``.

        :param nets: ``(actor, actor_target, critics, targets, opt_actor, opt_critics, updates)``.
        :param state: the run's state (its replay and statistics are read).
        :param key: a JAX key.
        :return: the networks, optimisers and count after the step.
        """
        actor, actor_target, critics, targets, opt_actor, opt_critics, updates = nets
        s = self.settings
        key_batch, key_smooth = jax.random.split(key)
        obs, next_obs, batch = self.batch(state, key_batch)
        smoothing = jnp.clip(s.target_policy_noise * jax.random.normal(key_smooth, batch["action"].shape), -s.target_noise_clip, s.target_noise_clip)
        next_action = jnp.clip(self.deterministic(actor_target, next_obs) + smoothing, -1.0, 1.0)
        next_q = jnp.min(self.q_values(targets, next_obs, next_action), axis=0)
        target = jax.lax.stop_gradient(batch["reward"] + (1.0 - batch["terminated"]) * s.gamma * next_q)

        def critic_loss(critics: Any) -> Any:
            # SB3's sum of the two critics' mean squared errors.
            return jnp.sum(jnp.mean((self.q_values(critics, obs, batch["action"]) - target) ** 2, axis=-1))

        critic_update, opt_critics = self.optimizer.update(jax.grad(critic_loss)(critics), opt_critics)
        critics = optax.apply_updates(critics, critic_update)
        updates = updates + 1

        def delayed(delayed_nets: tuple[Any, ...]) -> tuple[Any, ...]:
            actor, actor_target, targets, opt_actor = delayed_nets
            first = [{name: value[0] for name, value in layer.items()} for layer in critics]

            def actor_loss(actor: Any) -> Any:
                action = self.deterministic(actor, obs)
                return -jnp.mean(forward(first, jnp.concatenate([obs, action], axis=-1), jax.nn.relu)[:, 0])

            actor_update, opt_actor = self.optimizer.update(jax.grad(actor_loss)(actor), opt_actor)
            actor = optax.apply_updates(actor, actor_update)
            return actor, self.polyak(actor_target, actor), self.polyak(targets, critics), opt_actor

        actor, actor_target, targets, opt_actor = jax.lax.cond(
            updates % s.policy_delay == 0, delayed, lambda delayed_nets: delayed_nets, (actor, actor_target, targets, opt_actor)
        )
        return actor, actor_target, critics, targets, opt_actor, opt_critics, updates
