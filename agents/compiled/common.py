"""What the compiled algorithms share: the env's step with its terminal observation, SB3's
``VecNormalize`` statistics, and multilayer perceptrons initialised as SB3's are.

Everything here is a pure function of JAX arrays (pytrees of dicts and tuples), so that a run's
whole state can be carried through ``lax`` loops, vmapped over seeds and written to a checkpoint.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

#: SB3's ``VecNormalize`` defaults: observations and rewards clipped at 10, variances padded by 1e-8.
CLIP, EPSILON = 10.0, 1e-8


class Stats(NamedTuple):
    """Running mean and variance (SB3's ``RunningMeanStd``, started at count 1e-4).

    :param mean: the mean per entry.
    :param var: the variance per entry.
    :param count: the samples seen.
    """

    mean: Any
    var: Any
    count: Any


def new_stats(shape: tuple[int, ...]) -> Stats:
    """Statistics of nothing seen yet: mean 0, variance 1, count 1e-4 (SB3's start).

    :param shape: one sample's shape.
    """
    return Stats(jnp.zeros(shape), jnp.ones(shape), jnp.asarray(1e-4))


def update_stats(stats: Stats, batch: Any) -> Stats:
    """The statistics after a batch (its first axis), by Chan et al.'s parallel update, as SB3 does.

    :param stats: the statistics so far.
    :param batch: the samples, ``(k, *shape)``.
    """
    count = batch.shape[0]
    mean, var = jnp.mean(batch, axis=0), jnp.var(batch, axis=0)
    delta, total = mean - stats.mean, stats.count + count
    m2 = stats.var * stats.count + var * count + delta**2 * stats.count * count / total
    return Stats(stats.mean + delta * count / total, m2 / total, total)


def normalize(stats: Stats, obs: Any) -> Any:
    """``clip((obs - mean) / sqrt(var + 1e-8), -10, 10)``, as ``VecNormalize.normalize_obs``.

    :param stats: the observation statistics.
    :param obs: observations.
    """
    return jnp.clip((obs - stats.mean) / jnp.sqrt(stats.var + EPSILON), -CLIP, CLIP)


class EnvSteps:
    """The gymnax env over ``n_envs`` copies, with actions in ``[-1, 1]`` (``RescaleAction``) and the
    terminal observation kept beside the next episode's first, as SB3's ``VecEnv`` keeps it.

    :param env: the gymnax env (:mod:`backlash_envs.gymnax`).
    :param params: its parameters.
    :param n_envs: the copies.
    """

    def __init__(self, env: Any, params: Any, n_envs: int) -> None:
        self.env, self.params, self.n_envs = env, params, n_envs
        self.v_max = float(params.v_max)
        self.obs_size = len(params.obs_names)

    def reset(self, key: Any) -> tuple[Any, Any]:
        """``(obs, states)`` of ``n_envs`` new episodes.

        :param key: a JAX key.
        """
        return jax.vmap(self.env.reset_env, in_axes=(0, None))(jax.random.split(key, self.n_envs), self.params)

    def step(self, key: Any, states: Any, action: Any) -> tuple[Any, Any, Any, Any, Any, Any]:
        """One step of every copy, a finished episode replaced by a new one (reset only where one
        ended: :meth:`~backlash_envs.gymnax.BacklashGymnaxEnv.reset_where`).

        :param key: a JAX key.
        :param states: the copies' states.
        :param action: ``(n_envs, 1)`` in ``[-1, 1]`` (clipped here).
        :return: ``(obs, states, reward, terminated, truncated, terminal_obs)``: ``obs`` is the new
            episode's first where one ended, ``terminal_obs`` the step's own.
        """
        key_step, key_reset = jax.random.split(key)
        v = jnp.clip(action, -1.0, 1.0) * self.v_max
        step = jax.vmap(self.env.step_env, in_axes=(0, 0, 0, None))
        terminal_obs, stepped, reward, done, info = step(jax.random.split(key_step, self.n_envs), states, v, self.params)
        obs, states = self.env.reset_where(done, key_reset, terminal_obs, stepped, self.params)
        return obs, states, reward, info["terminated"], info["truncated"], terminal_obs


def torch_linear(key: Any, fan_in: int, fan_out: int) -> dict[str, Any]:
    """A dense layer initialised as torch's ``nn.Linear`` (SAC's and TD3's networks in SB3): weight
    and bias uniform in ``+-1/sqrt(fan_in)``. The kernel is ``(in, out)``.

    :param key: a JAX key.
    :param fan_in: inputs.
    :param fan_out: outputs.
    """
    bound = 1.0 / math.sqrt(fan_in)
    key_w, key_b = jax.random.split(key)
    return {
        "kernel": jax.random.uniform(key_w, (fan_in, fan_out), minval=-bound, maxval=bound),
        "bias": jax.random.uniform(key_b, (fan_out,), minval=-bound, maxval=bound),
    }


def orthogonal_linear(key: Any, fan_in: int, fan_out: int, gain: float) -> dict[str, Any]:
    """A dense layer initialised as SB3's on-policy networks (``ortho_init``): orthogonal weight of
    ``gain``, zero bias.

    :param key: a JAX key.
    :param fan_in: inputs.
    :param fan_out: outputs.
    :param gain: the weight's scale.
    """
    return {"kernel": jax.nn.initializers.orthogonal(scale=gain)(key, (fan_in, fan_out)), "bias": jnp.zeros((fan_out,))}


def mlp(key: Any, sizes: list[int], init: Any = torch_linear, **kwargs: Any) -> list[dict[str, Any]]:
    """Dense layers of ``sizes`` (``[in, hidden..., out]``).

    :param key: a JAX key.
    :param sizes: the layers' widths.
    :param init: the layer's initialiser.
    :param kwargs: its keywords.
    """
    keys = jax.random.split(key, len(sizes) - 1)
    return [init(k, fan_in, fan_out, **kwargs) for k, fan_in, fan_out in zip(keys, sizes[:-1], sizes[1:])]


def forward(layers: list[dict[str, Any]], x: Any, activation: Any, last: bool = False) -> Any:
    """``x`` through the layers, ``activation`` after each but the last (after the last too with ``last``).

    :param layers: from :func:`mlp`.
    :param x: inputs, ``(..., in)``.
    :param activation: e.g. ``jax.nn.relu``.
    :param last: also activate the last layer's output (a network's body).
    """
    for index, layer in enumerate(layers):
        x = x @ layer["kernel"] + layer["bias"]
        if last or index < len(layers) - 1:
            x = activation(x)
    return x
