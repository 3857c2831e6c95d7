"""The env under JAX, as a gymnax environment: the same core (:mod:`backlash_envs.core`), compiled.

``env, params = backlash_envs.gymnax.make("backlash_envs/Example1-v1", **kwargs)`` builds the env of
any registered id with the keywords ``gym.make`` takes (``params`` is ``env.default_params``); then,
as in gymnax,

- ``obs, state = env.reset(key, params=None)``;
- ``obs, state, reward, done, info = env.step(key, state, action, params=None)``, which resets an
  env whose episode ended (``done``: terminated or truncated, both also in ``info``) from a new key;
  ``env.step_env`` and ``env.reset_env`` are the steps without that.

Both are jitted; ``jax.vmap(env.step, in_axes=(0, 0, 0, None))`` steps a batch, and training loops
written for gymnax (PureJaxRL's, rejax's) take the env unchanged. The step follows gymnax 0.0.x's
convention, a 5-tuple, which those loops unpack (gymnax 1.0 added ``truncated`` as a sixth).

- **Parameters as data.** Every number of :class:`~backlash_envs.core.EnvParams` is a leaf of its
  pytree (the plant's coefficients, the backlash, the reference, the ranges, the reward's weights,
  the variants' parameters, the bounds, the episode's length), so a params object of the same
  structure runs in the same compiled program, and ``jax.vmap(env.step, in_axes=(0, 0, 0, 0))``
  over params stacked by :func:`stack_params` runs one plant and backlash per env (gymnax's and
  CARL's way of randomising a domain). The structure stays in the
  env: the plant's and the reference's families, the counts (substeps, history, delay), the
  observation's layout and the switches (noise, quantisation, wear); params of another structure
  are refused in one line.
- **Autoreset at the step's cost.** ``step`` resets only what ended (:meth:`BacklashGymnaxEnv.reset_where`):
  no draw at a step where no episode ended, under ``vmap`` too.
- **Precision.** The state is held in JAX's default float: float32, or float64 after
  ``jax.config.update("jax_enable_x64", True)``, under which an episode from the nominal start
  reproduces the NumPy env's under the same actions to 1e-6 relative (``tests/test_core.py``).
  In float32 the sine and cosine are Cephes' (:func:`sin`), which vectorise where XLA's do not.
- **Speed.** Two habits of XLA:CPU are worked around, both measured by
  ``benchmarks/vector_env_rate.py``: it recomputes a cheap producer inside each of its consumers
  (the step's whole RK4 inside each bound check, the reward and every column of the observation),
  which the state's division by an unfoldable 1 stops (``settle``), and it recomputes a
  concatenate's operands per element, so the observation is built column by column.
- **Random numbers.** They follow JAX's keys, not NumPy's generators, in the core's documented
  order: ``reset`` splits its key in two, one for the scenario (one ``jax.random.uniform`` of every
  number :func:`~backlash_envs.core.draw_scenario` takes, handed out in its order) and one for the
  observation's noise; ``step`` splits its key into the step's (its noise) and the reset's, each
  half computed only where it is used. The draws follow the same distributions as the NumPy env's,
  not the same numbers.
- **Not under JAX.** A :class:`~backlash_envs.plants.CustomPlant` (its ``f`` is NumPy code), a
  callable or point-to-point reference are refused in one line; a non-finite action ends the
  episode as diverged (a compiled step cannot raise).

JAX is optional (``pip install "backlash-envs[jax]"``): ``import backlash_envs`` never imports it;
this module does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import partial
from types import SimpleNamespace
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

from backlash_envs import core
from backlash_envs.array_ops import ARRAY_NAMES, SCALAR
from backlash_envs.plants import CustomPlant
from backlash_envs.references import CallableReference, PointToPoint
from backlash_envs.registration import registered_kwargs

try:
    import jax
    import jax.numpy as jnp
    from jax.custom_batching import custom_vmap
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
    # Column by column rather than by ``jnp.stack``: XLA:CPU fuses a concatenate with its producers
    # and recomputes them per element, unvectorised, which made reading the observation cost 2.5x
    # the rest of the step (``benchmarks/vector_env_rate.py``); an update of each column does not.
    parts = jnp.broadcast_arrays(*(jnp.asarray(entry, dtype=_float()) for entry in entries))
    stacked = jnp.zeros((*jnp.shape(parts[0]), len(parts)), dtype=_float())
    for index, part in enumerate(parts):
        stacked = stacked.at[..., index].set(part)
    return stacked


# The sine and cosine in float32 by Cephes' ``sinf`` and ``cosf`` (Moshier): the argument reduced
# by multiples of pi/2 in three parts (Cody and Waite), then a polynomial on [-pi/4, pi/4]; within
# 1e-7 of the true value for |x| <= 8192 (``tests/test_gymnax.py``), as XLA's. XLA's own compiles,
# on a CPU without AVX-512, to a loop that does not vectorise inside a fusion: the step's RK4 ran
# at a quarter of the speed it runs at with these (``benchmarks/vector_env_rate.py``). In float64
# (``jax_enable_x64``), the test of the step against the NumPy env's, XLA's own.
_PI_2 = (np.float32(1.5703125), np.float32(4.837512969970703125e-4), np.float32(7.54978995489188216e-8))
_SIN = (np.float32(-1.9515295891e-4), np.float32(8.3321608736e-3), np.float32(-1.6666654611e-1))
_COS = (np.float32(2.443315711809948e-5), np.float32(-1.388731625493765e-3), np.float32(4.166664568298827e-2))


def _quadrant(x: Any, shift: int) -> Any:
    # sin(x + shift pi/2) from the reduced argument's two polynomials and its quadrant.
    turns = jnp.round(x * np.float32(2.0 / np.pi))
    r = x - turns * _PI_2[0] - turns * _PI_2[1] - turns * _PI_2[2]
    z = r * r
    sine = r + r * z * ((_SIN[0] * z + _SIN[1]) * z + _SIN[2])
    cosine = 1.0 - 0.5 * z + z * z * ((_COS[0] * z + _COS[1]) * z + _COS[2])
    quadrant = (turns.astype(jnp.int32) + shift) & 3
    return jnp.where(quadrant == 0, sine, jnp.where(quadrant == 1, cosine, jnp.where(quadrant == 2, -sine, -cosine)))


def sin(x: Any) -> Any:
    """``sin(x)``: Cephes' in float32 (see above), XLA's otherwise.

    :param x: an array.
    """
    x = jnp.asarray(x)
    return _quadrant(x, 0) if x.dtype == jnp.float32 else jnp.sin(x)


def cos(x: Any) -> Any:
    """``cos(x)``: Cephes' in float32 (see above), XLA's otherwise.

    :param x: an array.
    """
    x = jnp.asarray(x)
    return _quadrant(x, 1) if x.dtype == jnp.float32 else jnp.cos(x)


def _settle(values: list[Any], count: Any) -> list[Any]:
    # The state computed once, not once per use: XLA:CPU fuses a cheap producer into each of its
    # consumers and recomputes it there (the step's RK4, all of it, in each of the bound's checks, the
    # reward, the observation's columns: 2.4x the operations), but not a division. So the state is
    # divided by a 1 that XLA cannot fold, ``(count + 1) / (count + 1)`` of the step count (exactly
    # 1 in any float: the division changes no value, inf and NaN included).
    one = jnp.asarray(count + 1, dtype=_float())
    one = one / one
    return [value / one for value in values]


#: ``jax.numpy`` with the core's names (:mod:`backlash_envs.array_ops`).
JAX = SimpleNamespace(
    **({name: getattr(jnp, name) for name in ARRAY_NAMES} | {"sin": sin, "cos": cos}),
    eager=False,
    floats=False,
    full=_full,
    component=lambda value: jnp.asarray(value, dtype=_float()),
    stack=_stack,
    copy=lambda value: value,
    settle=_settle,
    spread=lambda value, like: jnp.broadcast_to(value, jnp.shape(like)),
    quietly=SCALAR.quietly,
    repeat=lambda count, body, carry: jax.lax.fori_loop(0, count, lambda _, value: body(value), carry),
    loop=lambda condition, body, carry: jax.lax.while_loop(lambda value: jnp.any(condition(value)), body, carry),
)

# States and scenarios are pytrees of their fields.
jax.tree_util.register_dataclass(core.EnvState, data_fields=[f.name for f in fields(core.EnvState)], meta_fields=[])
jax.tree_util.register_dataclass(core.Scenario, data_fields=[f.name for f in fields(core.Scenario)], meta_fields=[])

# The parameters are a pytree whose leaves are their numbers, as gymnax's ``EnvParams``: every float
# of every part (the plant's coefficients, the backlash, the reference, the ranges, the reward, the
# variants, the bounds) and the episode's length; a new params object of the same structure runs
# in the same compiled program, and ``jax.vmap`` runs one plant per env. The structure is the rest:
# the parts' classes (the plant's and the reference's families), the counts (substeps, the history,
# the delay's periods, the layout) and the switches a rule branches on (noise, quantisation, wear).
_LEAF = ("leaf",)
#: The counts of :class:`~backlash_envs.core.EnvParams` that are data all the same (gymnax's
#: ``max_steps_in_episode``): no rule loops over them.
_COUNTED = ("max_steps",)
_PARAM_FIELDS = tuple(f.name for f in fields(core.EnvParams))


def _structure(value: Any) -> Any:
    # The static part of one value of the params, recursively; its floats are leaves.
    if isinstance(value, (bool, str, int, np.integer, np.bool_)) or value is None:
        return ("const", value)
    if isinstance(value, (float, np.floating, jax.Array)):
        return _LEAF
    if isinstance(value, np.ndarray):
        return _LEAF if value.dtype.kind == "f" else ("array", value.dtype.str, value.shape, tuple(value.ravel().tolist()))
    if isinstance(value, (tuple, list)):
        return ("sequence", type(value), tuple(_structure(item) for item in value))
    if isinstance(value, dict):
        return ("dict", tuple(value), tuple(_structure(item) for item in value.values()))
    if type(value).__module__.startswith("backlash_envs.") and hasattr(value, "__dict__"):
        attributes = vars(value)
        return ("object", type(value), tuple(attributes), tuple(_structure(item) for item in attributes.values()))
    raise TypeError(f"params: a {type(value).__name__} cannot be part of the JAX env's parameters")


def _gather(structure: Any, value: Any, leaves: list[Any]) -> None:
    # The values at the leaves' places, in order (whatever they are: JAX unflattens placeholders too).
    kind = structure[0]
    if kind == "leaf":
        leaves.append(value)
    elif kind == "sequence":
        for inner, item in zip(structure[2], value):
            _gather(inner, item, leaves)
    elif kind == "dict":
        for key, inner in zip(structure[1], structure[2]):
            _gather(inner, value[key], leaves)
    elif kind == "object":
        attributes = vars(value)
        for name, inner in zip(structure[2], structure[3]):
            _gather(inner, attributes[name], leaves)


def _build(structure: Any, leaves: Any) -> Any:
    kind = structure[0]
    if kind == "leaf":
        return next(leaves)
    if kind == "const":
        return structure[1]
    if kind == "array":
        return np.array(structure[3], dtype=structure[1]).reshape(structure[2])
    if kind == "sequence":
        return structure[1](_build(inner, leaves) for inner in structure[2])
    if kind == "dict":
        return {key: _build(inner, leaves) for key, inner in zip(structure[1], structure[2])}
    built = structure[1].__new__(structure[1])
    built.__dict__.update({name: _build(inner, leaves) for name, inner in zip(structure[2], structure[3])})
    return built


def _flatten_params(params: core.EnvParams) -> tuple[list[Any], Any]:
    tree = params.__dict__.get("_tree")
    if tree is None:  # made by make_params: its structure read once, from the values' types
        children = tuple(_LEAF if name in _COUNTED else _structure(getattr(params, name)) for name in _PARAM_FIELDS)
        tree = ("object", core.EnvParams, _PARAM_FIELDS, children)
        params.__dict__["_tree"] = tree
    leaves: list[Any] = []
    _gather(tree, params, leaves)
    return leaves, tree


def _unflatten_params(tree: Any, leaves: Any) -> core.EnvParams:
    params = _build(tree, iter(leaves))
    params.__dict__["_tree"] = tree
    return params


jax.tree_util.register_pytree_node(core.EnvParams, _flatten_params, _unflatten_params)


class KeySampler:
    """NumPy's ``uniform(low, high, size=None)`` on a JAX key, so that the core's draws
    (:func:`~backlash_envs.core.draw_scenario`) run unchanged under JAX.

    Every number of a reset comes from one ``jax.random.uniform(key, (count,))``, handed out in the
    order of the calls: one PRNG call per reset rather than one per draw (threefry's hash is most
    of a reset's cost).

    :param key: the key to draw from.
    :param count: how many numbers the draws take in all (:func:`draw_count`).
    """

    def __init__(self, key: Any, count: int) -> None:
        self._numbers = jax.random.uniform(key, (count,), dtype=_float())
        self._count, self._taken = count, 0

    def uniform(self, low: Any = 0.0, high: Any = 1.0, size: Any = None) -> Any:
        """Uniform draws on ``[low, high)``, of the shape of ``low`` and ``high`` (or ``size``).

        :param low: lower bound(s).
        :param high: upper bound(s).
        :param size: the shape, if not the bounds'.
        :raises RuntimeError: when the draws take more numbers than counted.
        """
        low, high = jnp.asarray(low, dtype=_float()), jnp.asarray(high, dtype=_float())
        shape = jnp.broadcast_shapes(low.shape, high.shape) if size is None else tuple(np.atleast_1d(size))
        size_of, start = math.prod(shape), self._taken
        if start + size_of > self._count:
            raise RuntimeError(f"the scenario's draws take more than the {self._count} numbers counted")
        self._taken += size_of
        unit = jnp.reshape(self._numbers[start : start + size_of], shape)
        return jnp.maximum(low, low + (high - low) * unit)  # as jax.random.uniform's minval and maxval


class _Counter:
    # A sampler that draws nothing and counts the numbers the draws take.
    def __init__(self) -> None:
        self.count = 0

    def uniform(self, low: Any = 0.0, high: Any = 1.0, size: Any = None) -> Any:
        shape = np.broadcast_shapes(np.shape(low), np.shape(high)) if size is None else tuple(np.atleast_1d(size))
        self.count += math.prod(shape)
        return np.broadcast_to(np.asarray(low, dtype=np.float64), shape)


def draw_count(params: core.EnvParams) -> int:
    """How many uniform numbers a reset's draws take (a fact of the params' structure).

    :param params: the env's parameters.
    """
    counter = _Counter()
    core.draw_scenario(params, counter, SimpleNamespace(component=np.asarray))
    return counter.count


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

    The env object holds what a compiled program takes as fixed: the structure of its parameters
    (the plant's and the reference's families, the counts, the observation's layout, the switches);
    its :attr:`default_params` are the keywords' numbers, and any params of that structure (another
    plant's coefficients, a batch of them) run in the same compiled program.

    :param name: the env's id, or a name of the user's.
    :param params: its parameters (:func:`make`).
    """

    def __init__(self, name: str, params: core.EnvParams) -> None:
        self._name, self._default = name, params
        self._structure: Any = jax.tree.structure(params)
        self._draws = draw_count(params)
        self._renew, self._renew_own = _renewal(self.reset_env)
        # ``step``'s: an env's reset from the second half of its step's key, split only if it resets.
        self._renew_step = _renewal(lambda key, params: self.reset_env(jax.random.split(key)[1], params))[0]

    @property
    def name(self) -> str:
        """The env's id."""
        return self._name

    @property
    def default_params(self) -> core.EnvParams:
        """The parameters of the keywords the env was made with."""
        return self._default

    @property
    def num_actions(self) -> int:
        """The action's size, 1."""
        return 1

    def action_space(self, params: core.EnvParams | None = None) -> Box:
        """``v`` in ``[-v_max, v_max]``, shape ``(1,)``.

        :param params: the env's parameters (:attr:`default_params` if ``None``).
        """
        params = self.checked(params)
        return Box(-params.v_max, params.v_max, (1,))

    def observation_space(self, params: core.EnvParams | None = None) -> Box:
        """The observation's box (:attr:`~backlash_envs.core.EnvParams.obs_names`).

        :param params: the env's parameters (:attr:`default_params` if ``None``).
        """
        params = self.checked(params)
        return Box(jnp.asarray(params.obs_low), jnp.asarray(params.obs_high), (len(params.obs_names),))

    def checked(self, params: core.EnvParams | None) -> core.EnvParams:
        """``params``, or :attr:`default_params` for ``None``.

        :param params: parameters of this env's structure, or ``None``.
        :raises ValueError: on parameters of another structure.
        """
        if params is None:
            return self._default
        if jax.tree.structure(params) != self._structure:
            raise ValueError(
                f"params: not of {self._name}'s structure (its plant's and reference's families, counts, observation layout and "
                "switches); make the env for them with backlash_envs.gymnax.make"
            )
        return params

    @partial(jax.jit, static_argnums=(0,))
    def reset(self, key: Any, params: core.EnvParams | None = None) -> tuple[Any, core.EnvState]:
        """A new episode: its scenario drawn from ``key``.

        :param key: a JAX key.
        :param params: the env's parameters (:attr:`default_params` if ``None``).
        """
        return self.reset_env(key, params)

    @partial(jax.jit, static_argnums=(0,))
    def step(
        self, key: Any, state: core.EnvState, action: Any, params: core.EnvParams | None = None
    ) -> tuple[Any, core.EnvState, Any, Any, dict[str, Any]]:
        """One step; an env whose episode ended is reset (from a key split off ``key``), as gymnax does.
        The reset is computed only when an episode ended, under ``jax.vmap`` too (:meth:`reset_where`).

        :param key: a JAX key.
        :param state: the state.
        :param action: ``v``, shape ``(1,)`` or ``()``.
        :param params: the env's parameters (:attr:`default_params` if ``None``).
        """
        params = self.checked(params)
        # The step's key and the reset's are the two halves of ``key``; each is split off only where
        # it is used (the step's for the noise, the reset's where the episode ended).
        key_step = jax.random.split(key)[0] if params.noisy else key
        obs, state, reward, done, info = self.step_env(key_step, state, action, params)
        obs, state = self._renew_step(done, key, obs, state, params)
        return obs, state, reward, done, info

    def reset_where(self, done: Any, keys: Any, obs: Any, states: core.EnvState, params: core.EnvParams | None = None) -> tuple[Any, core.EnvState]:
        """A batch's observations and states with every env whose episode ended (``done``) reset from
        its own key: :meth:`step`'s autoreset for a loop that steps a batch with ``jax.vmap(step_env)``.

        The reset is computed only when some episode ended (one branch for the whole batch, whatever
        vmaps are around it: over seeds too); where none did, the step costs no draw and no key.

        :param done: the batch's flags, of shape ``B``.
        :param keys: one key per env, shape ``B``; or one key for the batch, shape ``()``, from which
            env ``i`` (its index in the flattened batch) is reset with ``jax.random.fold_in(keys, i)``,
            derived only for the envs that reset (so that a step where few ended hashes few keys).
        :param obs: the observations, ``B + (size,)``.
        :param states: the states, batched over ``B``.
        :param params: parameters shared by the batch (:attr:`default_params` if ``None``), or one
            per env (:func:`stack_params`, stacked over ``B``).
        """
        params = self.checked(params)
        shapes = [jnp.shape(leaf) for leaf in jax.tree.leaves(params)]
        if shapes == [jnp.shape(leaf) for leaf in jax.tree.leaves(self._default)]:
            return self._renew(done, keys, obs, states, params)
        return self._renew_own(done, keys, obs, states, params)  # stacked params, one per env

    def reset_env(self, key: Any, params: core.EnvParams | None = None) -> tuple[Any, core.EnvState]:
        """:meth:`reset`, not jitted on its own.

        :param key: a JAX key.
        :param params: the env's parameters (:attr:`default_params` if ``None``).
        """
        params = self.checked(params)
        key_scenario, key_noise = jax.random.split(key)
        scenario = core.draw_scenario(params, KeySampler(key_scenario, self._draws), JAX)
        state = core.start(params, scenario, jnp.zeros((), dtype=_float()), JAX)
        return core.observe(params, state, _noise(key_noise, params), JAX)

    def step_env(
        self, key: Any, state: core.EnvState, action: Any, params: core.EnvParams | None = None
    ) -> tuple[Any, core.EnvState, Any, Any, dict[str, Any]]:
        """One step without the reset.

        :param key: a JAX key (the observation's noise).
        :param state: the state.
        :param action: ``v``, shape ``(1,)`` or ``()``.
        :param params: the env's parameters (:attr:`default_params` if ``None``).
        :raises ValueError: when traced with an action of another shape.
        """
        params = self.checked(params)
        action = jnp.asarray(action, dtype=_float())
        if action.shape not in ((1,), ()):
            raise ValueError(f"action must have shape (1,) or () for one env, got shape {action.shape}; step a batch under jax.vmap")
        v = jnp.clip(jnp.reshape(action, ()), -params.v_max, params.v_max)
        state, reward, terminated, truncated = core.advance(params, state, v, JAX)
        obs, state = core.observe(params, state, _noise(key, params), JAX)
        info = {**core.info(params, state, JAX), "terminated": terminated, "truncated": truncated, "discount": 1.0 - terminated}
        return obs, state, reward, terminated | truncated, info


def _renewal(reset_env: Any) -> Any:
    """The autoreset ``(done, keys, obs, states, params) -> (obs, states)`` of an env's ``reset_env``,
    every argument batched over ``done``'s shape ``B`` (``()`` for one env): two functions, for
    params shared by the batch and for params of each env's own (batched over ``B`` too).

    Only what ended is reset, by one ``lax.switch`` over the whole batch: no reset where no episode
    ended; where a few did (at most :data:`RESET_SHARE` of the batch), the reset of just those,
    gathered and scattered back; where more did (a batch whose episodes all end at the same step),
    the reset of every env, selected where done. Each new episode is the draw of its own key,
    whichever branch runs, as if every env had been reset and kept where done: a pool of pre-drawn
    scenarios or optimistic resets (Craftax's) would tie an episode's draw to other envs' ends.

    Under ``jax.vmap`` a ``switch`` on a batched index turns into a ``select`` that computes every
    branch, so the function carries its own vmap rule: it adds the mapped axis to ``B`` and calls
    itself, so that nested vmaps (envs, then seeds) still meet one branch for all of them.
    """

    def renew(done: Any, keys: Any, obs: Any, states: Any, params: Any, batched: bool) -> Any:
        batch = jnp.shape(done)
        if not batch:
            return jax.lax.cond(done, lambda: reset_env(keys, params), lambda: (obs, states))
        size = math.prod(batch)
        flat, unflat = partial(_fold, batch, (size,)), partial(_fold, (size,), batch)
        going = jax.tree.map(flat, (obs, states))
        params = jax.tree.map(flat, params) if batched else params
        reset = jax.vmap(reset_env, in_axes=(0, 0 if batched else None))
        flags = jnp.reshape(done, (size,))
        share = max(1, int(size * RESET_SHARE))
        # Keys of shape B, one per env; or of a leading part of B (one per batch, or per seed under
        # a vmap over seeds), each env's folded in from its batch's by its index in the batch.
        if not jnp.issubdtype(keys.dtype, jax.dtypes.prng_key):
            keys = jax.random.wrap_key_data(keys)  # raw uint32 keys (jax.random.PRNGKey's)
        own_keys = jnp.ndim(keys) == len(batch)
        keys = jnp.reshape(keys, (-1,))
        within = size // keys.shape[0]

        def keys_of(index: Any) -> Any:
            if own_keys:
                return jnp.take(keys, index, axis=0, mode="clip")
            return jax.vmap(jax.random.fold_in)(jnp.take(keys, index // within, axis=0, mode="clip"), index % within)

        def few() -> Any:
            # The ended envs' indices, the slots left over pointed past the end, where their rows are dropped.
            index = jnp.nonzero(flags, size=share, fill_value=size)[0]
            pick = partial(jnp.take, indices=index, axis=0, mode="clip")
            fresh = reset(keys_of(index), jax.tree.map(pick, params) if batched else params)
            return jax.tree.map(lambda old, new: old.at[index].set(new, mode="drop"), going, fresh)

        def every() -> Any:
            fresh = reset(keys_of(jnp.arange(size)), params)
            return jax.tree.map(lambda old, new: jnp.where(_column(flags, old), new, old), going, fresh)

        ended = jnp.sum(flags, dtype=jnp.int32)
        branch = jnp.where(ended == 0, 0, jnp.where(ended <= share, 1, 2))
        return jax.tree.map(unflat, jax.lax.switch(branch, [lambda: going, few, every]))

    def spread(axis_size: int, args: tuple[Any, ...], in_batched: list[Any]) -> Any:
        # Every unbatched leaf of ``args`` given the mapped axis in front.
        leaves, tree = jax.tree.flatten(args)
        flags = jax.tree.leaves(in_batched)
        return jax.tree.unflatten(tree, [leaf if on else jnp.broadcast_to(leaf, (axis_size, *jnp.shape(leaf))) for leaf, on in zip(leaves, flags)])

    @custom_vmap
    def shared(done: Any, keys: Any, obs: Any, states: Any, params: Any) -> Any:
        # The autoreset of envs that share their params (unbatched leaves).
        return renew(done, keys, obs, states, params, batched=False)

    @custom_vmap
    def own(done: Any, keys: Any, obs: Any, states: Any, params: Any) -> Any:
        # The autoreset of envs with params of their own (batched like ``done``).
        return renew(done, keys, obs, states, params, batched=True)

    @shared.def_vmap
    def shared_rule(axis_size: int, in_batched: list[Any], *args: Any) -> tuple[Any, Any]:
        if any(jax.tree.leaves(in_batched[4])):
            return own_rule(axis_size, in_batched, *args)
        out = shared(*spread(axis_size, args[:4], in_batched[:4]), args[4])
        return out, jax.tree.map(lambda _: True, out)

    @own.def_vmap
    def own_rule(axis_size: int, in_batched: list[Any], *args: Any) -> tuple[Any, Any]:
        out = own(*spread(axis_size, args, in_batched))
        return out, jax.tree.map(lambda _: True, out)

    return shared, own


#: The share of a batch that the autoreset resets by gathering the ended envs; past it, it resets
#: all and keeps the ended ones (:func:`_renewal`).
RESET_SHARE = 1 / 64


def _fold(before: tuple[int, ...], after: tuple[int, ...], leaf: Any) -> Any:
    # A leaf's leading batch axes ``before`` reshaped to ``after``.
    return jnp.reshape(leaf, (*after, *jnp.shape(leaf)[len(before) :]))


def _column(flags: Any, like: Any) -> Any:
    # Per-env flags broadcast against a per-env leaf of any rank.
    return jnp.reshape(flags, jnp.shape(flags) + (1,) * (jnp.ndim(like) - jnp.ndim(flags)))


def make(env_id: str, **kwargs: Any) -> tuple[BacklashGymnaxEnv, core.EnvParams]:
    """The env of a registered id, with ``gym.make``'s keywords, under JAX: ``(env, env.default_params)``.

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
    env = BacklashGymnaxEnv(env_id, params)
    return env, env.default_params


def stack_params(*many: core.EnvParams) -> core.EnvParams:
    """Params of one structure stacked along a new leading axis: one env's each under ``jax.vmap``
    (``jax.vmap(env.step)(keys, states, actions, stack_params(*many))``).

    :param many: params of one env's structure (:func:`make`'s, with other numbers).
    :raises ValueError: on none, or on params of different structures.
    """
    if not many:
        raise ValueError("stack_params needs at least one params object")
    structure: Any = jax.tree.structure(many[0])
    for index, params in enumerate(many[1:], start=1):
        if jax.tree.structure(params) != structure:
            raise ValueError(f"params {index}: not of the structure of params 0 (another plant or reference family, count, layout or switch)")
    return jax.tree.map(lambda *leaves: jnp.stack([jnp.asarray(leaf) for leaf in leaves]), *many)


def _noise(key: Any, params: core.EnvParams) -> list[Any] | None:
    if not params.noisy:
        return None
    return list(jax.random.normal(key, (params.plant.n,), dtype=_float()))
