"""The env under JAX, as a gymnax environment: the same core (:mod:`backlash_envs.core`), compiled.

``env, params = backlash_envs.gymnax.make("backlash_envs/Example1-v0", **kwargs)`` builds the env of
any registered id with the keywords ``gym.make`` takes; then, as in gymnax,

- ``obs, state = env.reset(key, params)``;
- ``obs, state, reward, done, info = env.step(key, state, action, params)``, which resets an env
  whose episode ended (``done``: terminated or truncated, both also in ``info``) from a new key;
  ``env.step_env`` and ``env.reset_env`` are the steps without that.

Both are jitted; ``jax.vmap(env.step, in_axes=(0, 0, 0, None))`` steps a batch, and training loops
written for gymnax (PureJaxRL's, rejax's) take the env unchanged. The step follows gymnax 0.0.x's
convention, a 5-tuple, which those loops unpack (gymnax 1.0 added ``truncated`` as a sixth).

- **Precision.** The state is held in JAX's default float: float32, or float64 after
  ``jax.config.update("jax_enable_x64", True)``, under which an episode from the nominal start
  reproduces the NumPy env's under the same actions to 1e-6 relative (``tests/test_core.py``).
- **Random numbers.** They follow JAX's keys, not NumPy's generators, in the core's documented
  order: ``reset`` splits its key in two, one for the scenario (folded with the draw's index for
  every uniform draw of :func:`~backlash_envs.core.draw_scenario`) and one for the observation's noise; ``step``
  splits its key into the step's (its noise) and the reset's. The draws follow the same
  distributions as the NumPy env's, not the same numbers.
- **Not under JAX.** A :class:`~backlash_envs.plants.CustomPlant` (its ``f`` is NumPy code), a
  callable or point-to-point reference are refused in one line; a non-finite action ends the
  episode as diverged (a compiled step cannot raise).

JAX is optional (``pip install "backlash-envs[jax]"``): ``import backlash_envs`` never imports it;
this module does.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, fields
from functools import partial
from types import SimpleNamespace
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

from backlash_envs import core
from backlash_envs.array_ops import ARRAY_NAMES
from backlash_envs.plants import CustomPlant
from backlash_envs.references import CallableReference, PointToPoint
from backlash_envs.registration import registered_kwargs

try:
    import jax
    import jax.numpy as jnp
except ImportError as error:  # pragma: no cover - the [jax] extra is installed where this module is tested
    raise DependencyNotInstalled('the JAX env needs JAX: pip install "backlash-envs[jax]"') from error


def _float() -> Any:
    # JAX's default float now (float64 under jax_enable_x64), read when a program is traced.
    return jnp.zeros(()).dtype


def _full(like: Any, value: Any, dtype: type = float) -> Any:
    kind = {float: _float(), int: jnp.zeros((), int).dtype, bool: jnp.bool_}[dtype]
    return jnp.full(jnp.shape(like), value, dtype=kind)


def _stack(entries: list[Any], dtype: Any = np.float64) -> Any:
    # In the state's float (JAX's default unless x64 is on), whatever ``dtype`` asks: the core casts after.
    return jnp.stack(jnp.broadcast_arrays(*(jnp.asarray(entry, dtype=_float()) for entry in entries)), axis=-1)


#: ``jax.numpy`` with the core's names (:mod:`backlash_envs.array_ops`).
JAX = SimpleNamespace(
    **{name: getattr(jnp, name) for name in ARRAY_NAMES},
    eager=False,
    full=_full,
    component=lambda value: jnp.asarray(value, dtype=_float()),
    stack=_stack,
    copy=lambda value: value,
    spread=lambda value, like: jnp.broadcast_to(value, jnp.shape(like)),
    errstate=contextlib.nullcontext,
)

# States and scenarios are pytrees of their fields; the parameters are static (no leaves,
# compared by identity), so that a jitted step compiles once per env.
jax.tree_util.register_dataclass(core.EnvState, data_fields=[f.name for f in fields(core.EnvState)], meta_fields=[])
jax.tree_util.register_dataclass(core.Scenario, data_fields=[f.name for f in fields(core.Scenario)], meta_fields=[])
jax.tree_util.register_pytree_node(core.EnvParams, lambda params: ((), params), lambda params, _: params)


class KeySampler:
    """NumPy's ``uniform(low, high, size=None)`` on a JAX key, so that the core's draws
    (:func:`~backlash_envs.core.draw_scenario`) run unchanged under JAX: the ``i``-th call draws
    from ``fold_in(key, i)``.

    :param key: the key to draw from.
    """

    def __init__(self, key: Any) -> None:
        self._key, self._calls = key, 0

    def uniform(self, low: Any = 0.0, high: Any = 1.0, size: Any = None) -> Any:
        """Uniform draws on ``[low, high)``, of the shape of ``low`` and ``high`` (or ``size``).

        :param low: lower bound(s).
        :param high: upper bound(s).
        :param size: the shape, if not the bounds'.
        """
        low, high = jnp.asarray(low, dtype=_float()), jnp.asarray(high, dtype=_float())
        shape = jnp.broadcast_shapes(low.shape, high.shape) if size is None else tuple(np.atleast_1d(size))
        key, self._calls = jax.random.fold_in(self._key, self._calls), self._calls + 1
        return jax.random.uniform(key, shape, dtype=_float(), minval=low, maxval=high)


@dataclass(frozen=True)
class Box:
    """A gymnax-style box space: ``low``, ``high``, ``shape``, ``dtype``, ``sample(key)``, ``contains(x)``.

    :param low: lower bounds.
    :param high: upper bounds.
    :param shape: the shape.
    :param dtype: the dtype.
    """

    low: Any
    high: Any
    shape: tuple[int, ...]
    dtype: Any = jnp.float32

    def sample(self, key: Any) -> Any:
        """A uniform draw (finite bounds only).

        :param key: the key.
        """
        return jax.random.uniform(key, self.shape, dtype=self.dtype, minval=self.low, maxval=self.high)

    def contains(self, x: Any) -> Any:
        """Whether ``x`` lies within the bounds.

        :param x: a value of the space's shape.
        """
        return jnp.all((x >= self.low) & (x <= self.high))


class BacklashGymnaxEnv:
    """A backlash env under JAX with gymnax's interface (see the module's docstring).

    :param name: the env's id, or a name of the user's.
    """

    def __init__(self, name: str) -> None:
        self._name = name

    @property
    def name(self) -> str:
        """The env's id."""
        return self._name

    @property
    def num_actions(self) -> int:
        """The action's size, 1."""
        return 1

    def action_space(self, params: core.EnvParams) -> Box:
        """``v`` in ``[-v_max, v_max]``, shape ``(1,)``.

        :param params: the env's parameters.
        """
        return Box(-params.v_max, params.v_max, (1,))

    def observation_space(self, params: core.EnvParams) -> Box:
        """The observation's box (:attr:`~backlash_envs.core.EnvParams.obs_names`).

        :param params: the env's parameters.
        """
        return Box(jnp.asarray(params.obs_low), jnp.asarray(params.obs_high), (len(params.obs_names),))

    @partial(jax.jit, static_argnums=(0,))
    def reset(self, key: Any, params: core.EnvParams) -> tuple[Any, core.EnvState]:
        """A new episode: its scenario drawn from ``key``.

        :param key: a JAX key.
        :param params: the env's parameters.
        """
        return self.reset_env(key, params)

    @partial(jax.jit, static_argnums=(0,))
    def step(self, key: Any, state: core.EnvState, action: Any, params: core.EnvParams) -> tuple[Any, core.EnvState, Any, Any, dict[str, Any]]:
        """One step; an env whose episode ended is reset (from a key split off ``key``), as gymnax does.

        :param key: a JAX key.
        :param state: the state.
        :param action: ``v``, shape ``(1,)`` or ``()``.
        :param params: the env's parameters.
        """
        key_step, key_reset = jax.random.split(key)
        obs_step, state_step, reward, done, info = self.step_env(key_step, state, action, params)
        obs_reset, state_reset = self.reset_env(key_reset, params)
        state = jax.tree.map(lambda fresh, going: jnp.where(done, fresh, going), state_reset, state_step)
        return jnp.where(done, obs_reset, obs_step), state, reward, done, info

    def reset_env(self, key: Any, params: core.EnvParams) -> tuple[Any, core.EnvState]:
        """:meth:`reset`, not jitted on its own.

        :param key: a JAX key.
        :param params: the env's parameters.
        """
        key_scenario, key_noise = jax.random.split(key)
        scenario = core.draw_scenario(params, KeySampler(key_scenario), JAX)
        state = core.start(params, scenario, jnp.zeros((), dtype=_float()), JAX)
        return core.observe(params, state, _noise(key_noise, params), JAX)

    def step_env(self, key: Any, state: core.EnvState, action: Any, params: core.EnvParams) -> tuple[Any, core.EnvState, Any, Any, dict[str, Any]]:
        """One step without the reset.

        :param key: a JAX key (the observation's noise).
        :param state: the state.
        :param action: ``v``, shape ``(1,)`` or ``()``.
        :param params: the env's parameters.
        """
        v = jnp.clip(jnp.reshape(jnp.asarray(action, dtype=_float()), ()), -params.v_max, params.v_max)
        state, reward, terminated, truncated = core.advance(params, state, v, JAX)
        obs, state = core.observe(params, state, _noise(key, params), JAX)
        info = {**core.info(params, state, JAX), "terminated": terminated, "truncated": truncated, "discount": 1.0 - terminated}
        return obs, state, reward, terminated | truncated, info


def make(env_id: str, **kwargs: Any) -> tuple[BacklashGymnaxEnv, core.EnvParams]:
    """The env of a registered id, with ``gym.make``'s keywords, under JAX: ``(env, params)``.

    :param env_id: one of :data:`~backlash_envs.registration.ALL_ENV_IDS`.
    :param kwargs: the env's keywords (they override the id's).
    :raises ValueError: on an unknown id or keyword, or a part JAX cannot run (a NumPy plant or reference).
    """
    params = core.make_params(**{**registered_kwargs(env_id), **kwargs})
    if isinstance(params.plant, CustomPlant):
        raise ValueError("plant: a CustomPlant's f is NumPy code, which the JAX env cannot trace; use the NumPy envs (gym.make) for it")
    if isinstance(params.nominal_reference, (CallableReference, PointToPoint)):
        raise ValueError(
            f"reference: {type(params.nominal_reference).__name__} is NumPy code, which the JAX env cannot trace; use 'sine' or 'sum_of_sines', or the NumPy envs"
        )
    return BacklashGymnaxEnv(env_id), params


def _noise(key: Any, params: core.EnvParams) -> list[Any] | None:
    if params.observation_noise == 0.0:
        return None
    return list(jax.random.normal(key, (params.plant.n,), dtype=_float()))
