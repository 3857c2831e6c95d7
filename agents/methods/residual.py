"""Residual RL on top of a baseline controller.

The agent does not drive the actuator alone: a base policy (any baseline answering ``predict``,
``scheme1_aw`` for the shipped agents) proposes ``v_base`` from the plain observation, keeping its
own adaptive state across the episode, and the agent adds a bounded correction:

    v = clip(v_base + scale * a, -v_max, v_max),   a in [-1, 1],

seeing the plain observation with ``v_base`` appended. :class:`ResidualWrapper` builds that task on
the single env, :class:`ResidualVectorWrapper` on the native batched env (the base predicts on the
whole batch); :class:`ResidualAgentPolicy` is a trained agent with its base inside, answering
``predict`` on the env's plain observation with the total ``v``. The agent's output layer starts
at zero (:func:`zero_residual`), so before it has learnt anything the policy *is* the base.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorWrapper
from gymnasium.vector.utils import batch_space

from backlash_envs.checks import check_positive
from backlash_envs.history import ObservationHistory
from backlash_envs.registration import base_env_id
from backlash_envs.tracking_env import unwrap_tracking_env

#: Largest correction, in units of ``v`` (20 % of ``v_max = 50``): enough to move a gap crossing
#: (the randomised gap is 5.25 to 10.5 wide) or to cancel a bias, small enough that the base's
#: feedback stays in charge of stability.
DEFAULT_SCALE = 10.0


def residual_spaces(observation_space: spaces.Box, v_max: float) -> tuple[spaces.Box, spaces.Box]:
    """The residual task's observation space (``v_base`` appended) and action space ([-1, 1]).

    :param observation_space: the plain observation space.
    :param v_max: the action bound (``v_base`` lies within it).
    """
    low = np.append(observation_space.low, -v_max).astype(np.float32)
    high = np.append(observation_space.high, v_max).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32), spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def combine(v_base: np.ndarray, action: Any, scale: float, v_max: float) -> np.ndarray:
    """``clip(v_base + scale * clip(a, -1, 1), -v_max, v_max)``, shaped like ``v_base``.

    :param v_base: the base's input(s).
    :param action: the agent's action(s).
    :param scale: the correction's bound.
    :param v_max: the action bound.
    :raises ValueError: on a non-finite action.
    """
    a = np.asarray(action, dtype=np.float64).reshape(np.shape(v_base))
    if not np.isfinite(a).all():
        raise ValueError("action must be finite")
    return np.clip(v_base + scale * np.clip(a, -1.0, 1.0), -v_max, v_max)


class ResidualWrapper(gym.Wrapper):
    """The residual task on a single backlash env.

    :param env: the env.
    :param base: the base policy's name (a baseline) or a policy built for ``env``.
    :param scale: the correction's bound, > 0.
    """

    def __init__(self, env: gym.Env, base: Any = "scheme1_aw", scale: float = DEFAULT_SCALE) -> None:
        from baselines import make_policy

        super().__init__(env)
        self.base = make_policy(base, env) if isinstance(base, str) else base
        self.scale = check_positive("scale", scale)
        self.v_max = unwrap_tracking_env(env).v_max
        if not isinstance(env.observation_space, spaces.Box):
            raise TypeError(f"the residual task needs a Box observation space, got {env.observation_space}")
        self.observation_space, self.action_space = residual_spaces(env.observation_space, self.v_max)
        self._v_base = np.zeros(1, dtype=np.float32)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.base.reset()
        return self._augment(obs, start=True), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        v = combine(self._v_base.astype(np.float64), action, self.scale, self.v_max).astype(np.float32)
        obs, reward, terminated, truncated, info = self.env.step(v)
        info["v_base"] = float(self._v_base[0])
        return self._augment(obs, start=False), float(reward), terminated, truncated, info

    def _augment(self, obs: np.ndarray, start: bool) -> np.ndarray:
        self._v_base, _ = self.base.predict(obs, episode_start=np.array([start]))
        return np.append(obs, self._v_base).astype(np.float32)


class ResidualVectorWrapper(VectorWrapper):
    """The residual task on the native batched env: the base predicts on the whole batch and each
    row resets its base state with its episode.

    With ``SameStep`` autoreset, a finished row's ``final_obs`` gets the ``v_base`` of its last
    step appended (the base is not stepped on a terminal observation).

    :param env: a :class:`~backlash_envs.vector_env.BacklashTrackingVectorEnv`.
    :param base: the base policy's name (a baseline) or a policy built for ``env``.
    :param scale: the correction's bound, > 0.
    """

    def __init__(self, env: Any, base: Any = "scheme1_aw", scale: float = DEFAULT_SCALE) -> None:
        from baselines import make_policy

        super().__init__(env)
        self.base = make_policy(base, env) if isinstance(base, str) else base
        self.scale = check_positive("scale", scale)
        self.v_max = float(env.unwrapped.v_max)
        self.single_observation_space, self.single_action_space = residual_spaces(env.single_observation_space, self.v_max)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._v_base = np.zeros((self.num_envs, 1))
        self._next_start = np.ones(self.num_envs, dtype=bool)

    def reset(self, *, seed: Any = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.base.reset()
        self._next_start = np.zeros(self.num_envs, dtype=bool)
        return self._augment(obs, np.ones(self.num_envs, dtype=bool)), info

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        v = combine(self._v_base, actions, self.scale, self.v_max)
        obs, reward, terminated, truncated, info = self.env.step(v)
        done = terminated | truncated
        previous = self._v_base.copy()
        same_step = self.env.metadata.get("autoreset_mode") == gym.vector.AutoresetMode.SAME_STEP
        # Same step: a finished row's obs is already its next episode's first. Next step: the step
        # after the end is the reset, whose obs starts the episode.
        start = done if same_step else self._next_start
        self._next_start = done
        augmented = self._augment(obs, start)
        if same_step and "final_obs" in info:
            final = info["final_obs"].copy()
            for i in np.flatnonzero(done):
                final[i] = np.append(final[i], previous[i]).astype(np.float32)
            info["final_obs"] = final
        info["v_base"] = previous.reshape(-1)
        return augmented, reward, terminated, truncated, info

    def _augment(self, obs: np.ndarray, start: np.ndarray) -> np.ndarray:
        self._v_base, _ = self.base.predict(obs, episode_start=start)
        self._v_base = self._v_base.astype(np.float64)
        return np.concatenate([obs, self._v_base], axis=1).astype(np.float32)


class ResidualAgentPolicy:
    """A trained residual agent with its base inside: plain observations in, the total ``v`` out.

    An agent trained with ``history=K`` takes the observations of either env: with the history
    entries, or without them (it then rebuilds them, :class:`~backlash_envs.history.ObservationHistory`).

    :param agent: the agent on the residual task (:class:`~agents.common.agent_policy.AgentPolicy`).
    :param base: the base policy, built for the env without history.
    :param scale: the correction's bound.
    :param history: the agent's observation history, if it was trained with one.
    """

    def __init__(self, agent: Any, base: Any, scale: float, history: ObservationHistory | None = None, base_key: Any = None) -> None:
        self.agent, self.base, self.scale, self.history = agent, base, float(scale), history
        self.metadata = agent.metadata
        self.v_max = agent.v_max
        #: What the base was built from (name, task, layout): agents of one key may share one base
        #: over all their rows (:class:`agents.evaluation.policies.StackedPolicy`); ``None``: never.
        self.base_key = base_key

    def reset(self) -> None:
        """Reset the base's adaptive state and the rebuilt history (every row)."""
        self.base.reset()
        if self.history is not None:
            self.history.reset()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The total input for an observation ``(obs_dim,)`` or a batch ``(N, obs_dim)``.

        :param observation: the env's observation(s), without ``v_base``.
        :param state: unused.
        :param episode_start: per-row flags; a true flag resets that row of the base first.
        :param deterministic: the agent's mean action.
        :return: ``v`` of shape ``(1,)`` or ``(N, 1)``, and ``None``.
        """
        base_observation, base_start, seen = self.before_base(observation, episode_start)
        v_base, _ = self.base.predict(base_observation, episode_start=base_start)
        return self.after_base(seen, v_base, deterministic), None

    def before_base(self, observation: Any, episode_start: Any = None) -> tuple[np.ndarray, Any, np.ndarray]:
        """The first half of :meth:`predict`: what the base is asked on, and what the agent will see.

        :param observation: the env's observation(s), without ``v_base``.
        :param episode_start: per-row flags.
        :return: the base's observation, its episode-start flags, and the agent's observation (the
            context of :meth:`after_base`).
        """
        obs = np.asarray(observation, dtype=np.float32)
        plain = seen = obs
        if self.history is not None:
            if obs.shape[-1] == self.history.full_size:
                plain = self.history.strip(obs)
            else:
                seen = self.history.extend(obs, episode_start)
        return plain, episode_start, seen

    def after_base(self, seen: np.ndarray, v_base: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The second half of :meth:`predict`: the total ``v`` from the base's ``v_base``.

        :param seen: the agent's observation (from :meth:`before_base`).
        :param v_base: the base's action on the observation :meth:`before_base` gave it.
        :param deterministic: the agent's mean action.
        """
        augmented = np.concatenate([seen, v_base.astype(np.float32)], axis=-1)
        action = self.agent.raw_action(augmented, deterministic=deterministic)
        return combine(v_base.astype(np.float64), action, self.scale, self.v_max).astype(np.float32)


def base_record(name: str, policy: Any) -> dict[str, Any]:
    """What a learned policy's base (or fallback) controller was built with, for its metadata: the
    name, the constants and their digest (the first 16 hex digits of the SHA-256 of both as JSON).

    :param name: the baseline's name.
    :param policy: the baseline, as :func:`baselines.make_policy` built it.
    """
    constants = getattr(policy, "constants", None)
    values = None if constants is None else json.loads(json.dumps(dataclasses.asdict(constants)))
    digest = hashlib.sha256(json.dumps({"name": name, "constants": values}, sort_keys=True).encode()).hexdigest()[:16]
    return {"name": name, "constants": values, "digest": digest}


def check_base(recorded: dict[str, Any] | None, name: str, policy: Any, what: str) -> None:
    """Refuse to run a learned policy on a base other than the one it was made with.

    :param recorded: the base record of its metadata (:func:`base_record`); ``None`` for a folder
        written before bases were recorded (nothing to check).
    :param name: the base's name.
    :param policy: the base as built now.
    :param what: the learned policy, as the error names it.
    :raises ValueError: naming both digests when they differ.
    """
    if recorded is None:
        return
    current = base_record(name, policy)
    if current["digest"] != recorded["digest"]:
        given = f" {recorded['constants']}" if recorded.get("constants") is not None else ""
        raise ValueError(
            f"{what} was made on base {recorded['name']} with constants {recorded['digest']}, but {name} is built here with "
            f"{current['digest']} (the task's preset changed?): make it again on this base, or build the base with the recorded constants{given}"
        )


def with_base(agent: Any, metadata: dict[str, Any]) -> ResidualAgentPolicy:
    """A residual agent with its base inside, the base built for the task without history.

    :param agent: the agent on the residual task.
    :param metadata: the run's settings: ``env_id``, ``base``, ``residual_scale`` and ``env_kwargs``
        (their observation keywords: ``observe_u`` shapes the base's env too, ``history`` only the
        agent's), and ``base_constants`` (:func:`base_record`), which the base built here must match.
    :raises ValueError: if the base built here is not the one recorded.
    """
    from agents.training.model_selection import observation_kwargs
    from baselines import make_policy

    shape = observation_kwargs(metadata.get("env_kwargs"))
    lags = int(shape.pop("history", 0))
    with warnings.catch_warnings():
        # An agent trained on v0 builds its base on v0's id (the same nominal plant): an older id on purpose.
        warnings.filterwarnings("ignore", message=".*is out of date", category=DeprecationWarning)
        task = gym.make(base_env_id(metadata["env_id"]), **shape)
    history = ObservationHistory(unwrap_tracking_env(task).obs_names, lags) if lags else None
    base_key = (metadata["base"], base_env_id(metadata["env_id"]), repr(sorted(shape.items())))
    base = make_policy(metadata["base"], task)
    check_base(
        metadata.get("base_constants"), metadata["base"], base, f"the residual agent ({metadata.get('algo', 'agent')}, seed {metadata.get('seed')})"
    )
    return ResidualAgentPolicy(agent, base, metadata["residual_scale"], history, base_key)


def zero_residual(model: Any) -> None:
    """Set the output layer of the agent's actor to zero: its first deterministic correction is 0,
    so the untrained residual policy is exactly its base.

    :param model: an SB3 SAC, TD3 or PPO model.
    """
    import torch

    policy = model.policy
    layers = []
    if hasattr(policy, "actor") and hasattr(policy.actor, "mu"):
        mu = policy.actor.mu
        layers.append(mu if isinstance(mu, torch.nn.Linear) else next(m for m in mu if isinstance(m, torch.nn.Linear)))
        target = getattr(policy, "actor_target", None)
        if target is not None:
            target_mu = target.mu
            layers.append(target_mu if isinstance(target_mu, torch.nn.Linear) else next(m for m in target_mu if isinstance(m, torch.nn.Linear)))
    elif hasattr(policy, "action_net"):
        layers.append(policy.action_net)
    with torch.no_grad():
        for layer in layers:
            layer.weight.zero_()
            layer.bias.zero_()
