"""The env's step, written once: pure functions over an array namespace, under every front end.

The single env (:class:`~backlash_envs.tracking_env.BacklashTrackingEnv`), the batched env
(:class:`~backlash_envs.vector_env.BacklashTrackingVectorEnv`) and the JAX env
(:mod:`backlash_envs.gymnax`) each hold an :class:`EnvState` and call these functions, as gymnax's
``step_env`` and EnvPool's one C++ step serve their front ends; none of them keeps another inside.

- :class:`EnvParams` (:func:`make_params`): everything the keywords fix, checked once.
- :func:`draw_scenario`: an episode's random draws, in one documented order.
- :func:`episode_plant`: the plant an episode integrates (its drawn coefficients, its friction).
- :func:`start`: the state at ``t = 0`` of a scenario.
- :func:`advance`: one control period: the history, the delay, the wear, the backlash, the load,
  RK4 and the divergence check, the reward, termination and truncation.
- :func:`observe`: the observation of a state: noise, quantisation, layout and clip.
- :func:`info` and :func:`privileged_state`: what the step reports, and what only the oracle reads.

A state's components are Python floats (``xp = SCALAR``: one env, whose arithmetic on floats is
faster than NumPy's on one-element arrays), NumPy arrays over the batch (``xp = NUMPY``) or JAX
arrays (one env under ``vmap``); :mod:`backlash_envs.array_ops` lists what each namespace offers.

The order of the random draws, from the generator the front end passes (NumPy's ``Generator``, or
a JAX key split once per draw): at each reset, with ``randomize``, ``m_l, m_r, b_l, b_r``, the ``n``
initial states, then the reference's parameters in its family's order
(:meth:`~backlash_envs.randomization.DomainRandomization.draw`), then the plant's coefficients that
have ranges, in the plant's order; then the load's parameters in its kind's order; then the wear
rate; then the friction's parameters that have ranges. With ``observation_noise``, every
observation then draws ``n`` standard normals, one per state.

An episode's plant (:func:`episode_plant`) is the nominal one (``params.plant``, the keywords') with
the scenario's drawn coefficients and its load friction: what the env integrates, and what no
non-privileged policy is told.
"""

from __future__ import annotations

import difflib
import inspect
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from operator import attrgetter
from typing import TYPE_CHECKING, Any

import numpy as np

from backlash_envs.actuator import AsymmetricBacklash, backlash_update
from backlash_envs.array_ops import FLOAT_ERRORS
from backlash_envs.checks import check_finite, check_int_at_least, check_positive, check_vector
from backlash_envs.integrators import integrate
from backlash_envs.plants import PLANTS, StrictFeedbackPlant, make_plant
from backlash_envs.randomization import PLANT_UNCERTAINTY, DomainRandomization
from backlash_envs.references import Reference, make_reference
from backlash_envs.rewards import Reward, make_reward
from backlash_envs.variants.delay import InputDelay
from backlash_envs.variants.disturbance import LoadDisturbance
from backlash_envs.variants.friction import FrictionalPlant, LoadFriction
from backlash_envs.variants.quantization import check_quantization, quantize
from backlash_envs.variants.wear import BacklashWear


@dataclass(frozen=True, eq=False)
class EnvParams:
    """What an env's keywords fix, checked once by :func:`make_params`; every front end builds one.
    The spaces' bounds are float32: ``obs_low, obs_high`` per entry, ``action_high = [v_max]``.
    ``noisy`` and ``quantized`` say whether ``observation_noise`` and ``quantization`` are on: the
    switches a rule branches on, so that the numbers themselves may be a JAX program's data.

    Compared and hashed by identity. Under JAX (:mod:`backlash_envs.gymnax`) a pytree whose leaves
    are its numbers and whose structure is the rest. A field with a ``view`` (its docstring) is also an
    env's attribute of its name (:class:`ParamsView`).
    """

    plant: StrictFeedbackPlant = field(metadata={"view": "The nominal plant (the keywords'; an episode's may be drawn: ``episode_plant``)."})
    nominal_backlash: AsymmetricBacklash | None = field(
        metadata={"view": "The nominal actuator (the keywords'); ``None`` for a plant with its play inside (the command is its input)."}
    )
    nominal_reference: Reference = field(metadata={"view": "The nominal reference."})
    dt: float = field(metadata={"view": "The control period, s."})
    substeps: int = field(metadata={"view": "RK4 steps per period."})
    duration: float = field(metadata={"view": "The episode length, s."})
    max_steps: int = field(metadata={"view": "Steps per episode, ``round(duration / dt)``."})
    v_max: float = field(metadata={"view": "The action bound."})
    x_limit: float = field(metadata={"view": "The divergence bound on every state."})
    nominal_x0: np.ndarray = field(metadata={"view": "The nominal initial state."})
    observation_noise: float = field(metadata={"view": "The std of the observed states' noise."})
    observe_u: bool = field(metadata={"view": "Whether ``u`` is observed."})
    history: int = field(metadata={"view": "The observation's lags ``K``."})
    delay: InputDelay = field(metadata={"view": "The input delay (:class:`~backlash_envs.variants.delay.InputDelay`)."})
    disturbance: LoadDisturbance | None = field(
        metadata={"view": "The load (:class:`~backlash_envs.variants.disturbance.LoadDisturbance`), or ``None``."}
    )
    quantization: float = field(metadata={"view": "The encoder's resolution (0: off)."})
    wear: BacklashWear = field(metadata={"view": "The wear (:class:`~backlash_envs.variants.wear.BacklashWear`)."})
    friction: LoadFriction | None = field(
        metadata={"view": "The load friction (:class:`~backlash_envs.variants.friction.LoadFriction`), or ``None``."}
    )
    reward_fn: Reward = field(metadata={"view": "The reward."})
    randomization: DomainRandomization | None = field(metadata={"view": "The scenario ranges, or ``None``."})
    noisy: bool
    quantized: bool
    obs_names: tuple[str, ...]
    obs_low: np.ndarray
    obs_high: np.ndarray
    action_high: np.ndarray

    @property
    def n(self) -> int:
        """The plant's order."""
        return self.plant.n

    def check_initial_state(self, x0: Any) -> np.ndarray:
        """Return ``x0`` as ``n`` finite numbers within ``[-x_limit, x_limit]``.

        :param x0: an initial state (``reset(options={"x0": ...})`` or the ``x0`` keyword).
        :raises ValueError: naming ``x0`` and the accepted range otherwise.
        """
        return _check_initial_state(x0, self.plant.n, self.x_limit)


@dataclass(frozen=True)
class Scenario:
    """One episode's draws (floats, or arrays over the batch).

    :param backlash: ``m_l, m_r, b_l, b_r``.
    :param x0: the initial state, ``(n,)`` (``(n, N)`` over a batch).
    :param reference: the reference's parameters, every one of its family's; empty when none is drawn.
    :param load: the load's parameters (empty without ``disturbance``).
    :param wear_rate: the wear's relative rate per second (0 without ``backlash_drift``).
    :param plant: the plant's drawn coefficients (empty when ``randomize`` draws none): the episode's truth.
    :param friction: the load friction's parameters (empty without ``friction``).
    """

    backlash: dict[str, Any]
    x0: Any
    reference: dict[str, Any]
    load: dict[str, Any]
    wear_rate: Any
    plant: dict[str, Any]
    friction: dict[str, Any]


@dataclass(slots=True)
class EnvState:
    """An env's state between steps (floats, or arrays over the batch). The functions of this module
    return a new one and never change one in place, so a front end may keep earlier states.

    :param x: the plant's state, ``n`` components.
    :param u: the actuator's output.
    :param v: the last applied (clipped) command ``v_prev``.
    :param steps: the steps taken in the episode (the time is ``steps * dt``).
    :param diverged: whether the last step left the state bound.
    :param ref: the reference and its ``n`` derivatives at the current time.
    :param last_e: the error of the last observation (measured, with noise and quantisation); before
        a state's observation (:func:`start`, :func:`advance`), its true error.
    :param lags_e: ``e`` of the ``history`` observations before it, newest first.
    :param lags_v: ``v_prev`` of those observations.
    :param line: the delay line, oldest command first.
    :param scenario: the episode's draws.
    """

    x: list[Any]
    u: Any
    v: Any
    steps: Any
    diverged: Any
    ref: list[Any]
    last_e: Any
    lags_e: tuple[Any, ...]
    lags_v: tuple[Any, ...]
    line: list[Any]
    scenario: Scenario


class ParamsView:
    """The fields of a front end's ``params`` (:class:`EnvParams`) that the keywords fix, as its own
    attributes (``env.dt``, ``env.plant``, ...), as users and controllers read them on the single and
    the batched env alike: one read-only property per field with a ``view`` entry, documented there."""

    params: EnvParams

    if TYPE_CHECKING:  # the properties are made below, from EnvParams' fields: typed as Any to a checker

        def __getattr__(self, name: str) -> Any: ...


for _field in fields(EnvParams):
    if "view" in _field.metadata:
        setattr(ParamsView, _field.name, property(attrgetter(f"params.{_field.name}"), doc=_field.metadata["view"]))
del _field


def make_params(
    plant: str | StrictFeedbackPlant = "example1",
    backlash: AsymmetricBacklash | Mapping[str, float] | None = None,
    reference: Any = None,
    dt: float = 0.01,
    substeps: int = 1,
    duration: float = 20.0,
    v_max: float = 50.0,
    x_limit: float = 10.0,
    x0: Any = None,
    observation_noise: float = 0.0,
    observe_u: bool = False,
    history: int = 0,
    input_delay: int = 0,
    disturbance: str | Mapping[str, Any] | None = None,
    quantization: float = 0.0,
    backlash_drift: float | tuple[float, float] = 0.0,
    friction: Mapping[str, Any] | None = None,
    reward: Reward | Mapping[str, float] | None = None,
    randomize: bool | Mapping[str, Any] | None = None,
    plant_uncertainty: float = PLANT_UNCERTAINTY,
    **plant_params: float,
) -> EnvParams:
    """Check the env's keywords (the single env's, :class:`~backlash_envs.tracking_env.BacklashTrackingEnv`,
    documents each) and return them as :class:`EnvParams`.

    :raises ValueError: naming the parameter and its accepted range; an unknown keyword names the nearest valid one.
    """
    check_keywords(plant, plant_params)
    plant = make_plant(plant, **plant_params)
    n = plant.n
    if not plant.input_backlash:
        for name, value, off in (("backlash", backlash, None), ("backlash_drift", backlash_drift, 0.0)):
            if value != off:
                raise ValueError(f"{name} must be {off} for {type(plant).__name__}: its play is inside the plant (gap_l, gap_r), not at its input")
    nominal_backlash = None if not plant.input_backlash else AsymmetricBacklash() if backlash is None else AsymmetricBacklash.from_spec(backlash)
    nominal_reference = make_reference(reference, n)
    dt = check_positive("dt", dt)
    substeps = check_int_at_least("substeps", substeps, 1)
    duration = check_positive("duration", duration)
    v_max_checked = check_positive("v_max", v_max)
    limit = check_positive("x_limit", x_limit)
    if limit > 1e30:
        raise ValueError(f"x_limit must be in (0, 1e30] (observations are float32), got {x_limit!r}")
    nominal_x0 = _check_initial_state(plant.default_x0() if x0 is None else x0, n, limit)
    noise = check_finite("observation_noise", observation_noise)
    if noise < 0.0:
        raise ValueError(f"observation_noise must be >= 0, got {observation_noise!r}")
    lags = check_int_at_least("history", history, 0)
    delay = InputDelay(input_delay)
    load = None if disturbance is None else LoadDisturbance(disturbance)
    q = check_quantization(quantization)
    wear = BacklashWear(backlash_drift)
    reward_fn = make_reward(reward)
    uncertainty = check_finite("plant_uncertainty", plant_uncertainty)
    if not 0.0 <= uncertainty <= 0.5:
        raise ValueError(f"plant_uncertainty must be in [0, 0.5], got {plant_uncertainty!r}")
    randomization = None if not randomize else DomainRandomization(randomize, nominal_backlash, nominal_x0, nominal_reference, plant, uncertainty)
    load_friction = None if friction is None else LoadFriction(friction, plant.TYPICAL_INPUT)
    if load_friction is not None:
        drawn = [] if randomization is None else [{key: end} for key, bounds in randomization.plant.items() for end in bounds]
        gain = max(abs(float(plant.with_coefficients(**values).load_gain)) for values in [{}, *drawn])
        load_friction.check_stiffness(gain, dt / substeps)
    v_bound = math.inf if nominal_backlash is None else nominal_backlash.v_bound if randomization is None else randomization.v_bound()
    if v_max_checked > v_bound:
        raise ValueError(f"v_max must be in (0, |v*|] = (0, {v_bound:.6g}] (Assumption 1 for every backlash allowed), got {v_max!r}")
    names = observation_names(n, lags, bool(observe_u), plant.observed())
    high = np.full(len(names), np.inf, dtype=np.float32)
    high[: len(plant.observed())] = limit
    for name in ["v_prev"] + [f"v_lag{j}" for j in range(1, lags + 1)]:
        high[names.index(name)] = v_max_checked
    return EnvParams(
        plant=plant,
        nominal_backlash=nominal_backlash,
        nominal_reference=nominal_reference,
        dt=dt,
        substeps=substeps,
        duration=duration,
        max_steps=max(1, int(round(duration / dt))),
        v_max=v_max_checked,
        x_limit=limit,
        nominal_x0=nominal_x0,
        observation_noise=noise,
        observe_u=bool(observe_u),
        history=lags,
        delay=delay,
        disturbance=load,
        quantization=q,
        wear=wear,
        friction=load_friction,
        reward_fn=reward_fn,
        randomization=randomization,
        noisy=noise != 0.0,
        quantized=q > 0.0,
        obs_names=tuple(names),
        obs_low=-high,
        obs_high=high,
        action_high=np.full(1, v_max_checked, dtype=np.float32),
    )


def observation_names(n: int, history: int, observe_u: bool, measured: tuple[int, ...] | None = None) -> list[str]:
    """The observation's entries: the measured states, reference and derivatives, ``e``, ``v_prev``, the history, ``u``.

    :param n: the plant's order.
    :param history: the lags ``K``.
    :param observe_u: whether ``u`` is appended.
    :param measured: the measured states' indices (every state if ``None``).
    """
    lags = range(1, history + 1)
    return (
        [f"x{i + 1}" for i in (range(n) if measured is None else measured)]
        + ["yr"]
        + [f"yr_d{k}" for k in range(1, n + 1)]
        + ["e", "v_prev"]
        + [f"e_lag{j}" for j in lags]
        + [f"v_lag{j}" for j in lags]
        + (["u"] if observe_u else [])
    )


def draw_scenario(params: EnvParams, rng: Any, xp: Any) -> Scenario:
    """An episode's draws, in the module's documented order; nominal values where nothing is drawn.

    :param params: the env's parameters.
    :param rng: anything with NumPy's ``uniform(low, high, size=None)``: the env's ``Generator``, or a
        JAX key's sampler (:mod:`backlash_envs.gymnax`).
    :param xp: the namespace the values are held in (``component``).
    """
    backlash: Mapping[str, Any] = _backlash_values(params)
    x0: Any = params.nominal_x0
    reference: Mapping[str, Any] = {}
    plant: Mapping[str, Any] = {}
    if params.randomization is not None:
        backlash, x0, reference = params.randomization.draw(rng)
        plant = params.randomization.draw_plant(rng)
    load = {} if params.disturbance is None else params.disturbance.draw(rng)
    wear_rate = params.wear.draw(rng)  # without wear, its spec is the number 0.0: nothing is drawn
    friction = {} if params.friction is None else params.friction.draw(rng)
    as_value = xp.component
    return Scenario(
        backlash={key: as_value(value) for key, value in backlash.items()},
        x0=x0,
        reference={key: as_value(value) for key, value in reference.items()},
        load={key: as_value(value) for key, value in load.items()},
        wear_rate=as_value(wear_rate),
        plant={key: as_value(value) for key, value in plant.items()},
        friction={key: as_value(value) for key, value in friction.items()},
    )


def nominal_scenario(params: EnvParams) -> Scenario:
    """The scenario of the nominal keywords, shaped as a draw (:func:`draw_scenario`) but with nothing
    drawn (a range's low end): an env's scenario before its first reset.

    :param params: the env's parameters.
    """
    randomization, load = params.randomization, params.disturbance
    reference = params.nominal_reference.params() if randomization is not None and randomization.reference else {}
    loads = {} if load is None else {key: value[0] if isinstance(value, tuple) else value for key, value in load.spec.items()}
    coefficients = params.plant.coefficients()
    plant = {} if randomization is None else {key: coefficients[key] for key in randomization.plant}
    friction = {} if params.friction is None else params.friction.nominal()
    reference_values = {k: float(v) for k, v in reference.items()}
    return Scenario(_backlash_values(params), params.nominal_x0, reference_values, loads, 0.0, plant, friction)


def _backlash_values(params: EnvParams) -> dict[str, float]:
    # The nominal actuator's four parameters, none for a plant with its play inside.
    return {} if params.nominal_backlash is None else params.nominal_backlash.as_dict()


def episode_reference(params: EnvParams, scenario: Scenario) -> Reference:
    """The episode's reference: the nominal one with the scenario's parameters.

    :param params: the env's parameters.
    :param scenario: the episode's draws.
    """
    if not scenario.reference:
        return params.nominal_reference
    built = scenario.__dict__.get("_reference")
    if built is None:
        # Built once per scenario (a scenario is never changed), so every step and reader shares it.
        built = params.nominal_reference.with_params(**scenario.reference)
        object.__setattr__(scenario, "_reference", built)
    return built


def episode_plant(params: EnvParams, scenario: Scenario) -> StrictFeedbackPlant:
    """The plant the episode integrates: the nominal one with the scenario's drawn coefficients and
    its load friction (the nominal plant itself when the scenario has neither).

    :param params: the env's parameters.
    :param scenario: the episode's draws.
    """
    if not scenario.plant and not scenario.friction:
        return params.plant
    built = scenario.__dict__.get("_plant")
    if built is None:
        # Built once per scenario, as its reference is.
        built = params.plant.with_coefficients(**scenario.plant) if scenario.plant else params.plant
        if scenario.friction:
            built = FrictionalPlant(built, scenario.friction)
        object.__setattr__(scenario, "_plant", built)
    return built


def start(params: EnvParams, scenario: Scenario, zero: Any, xp: Any, x0: Any = None) -> EnvState:
    """The state at ``t = 0``: ``x = x0``, the actuator and the delay line at rest; the history
    filled with the initial error and ``v = 0`` (there is no past before the start).

    :param params: the env's parameters.
    :param scenario: the episode's draws.
    :param zero: a float zero of the state's shape (``0.0``, or zeros over the batch).
    :param xp: the array namespace.
    :param x0: an initial state in place of the scenario's (``reset(options={"x0": ...})``), ``n`` components.
    """
    start_x = scenario.x0 if x0 is None else x0
    x = [xp.component(start_x[i]) for i in range(params.plant.n)]
    ref = episode_reference(params, scenario).derivatives(zero, params.plant.n, xp)  # at t = 0
    error = x[params.plant.sensed] - ref[0]
    return EnvState(
        x=x,
        u=zero,
        v=zero,
        steps=xp.full(zero, 0, int),
        diverged=xp.full(zero, False, bool),
        ref=ref,
        last_e=error,
        lags_e=(error,) * params.history,
        lags_v=(zero,) * params.history,
        line=params.delay.start(zero),
        scenario=scenario,
    )


def advance(params: EnvParams, state: EnvState, v: Any, xp: Any) -> tuple[EnvState, Any, Any, Any]:
    """One control period under the clipped command ``v``.

    The history shifts in the last observation's ``e`` and ``v_prev``; ``v`` enters the delay line
    and the command due leaves it; the wear grows the intercepts to ``B (1 + r t)``; the backlash
    updates once (2); the load joins ``u`` in the last equation as ``u + d / g``; RK4 integrates the
    plant over the period with that input held. A state that leaves ``[-x_limit, x_limit]`` or turns
    non-finite ends the episode (terminated), pays 0 and is clipped to the bound (NaN to
    ``+x_limit``); the episode is truncated after ``max_steps`` steps unless it ended so.

    :param params: the env's parameters.
    :param state: the state before the step.
    :param v: the command, already in ``[-v_max, v_max]`` (:func:`read_action`).
    :param xp: the array namespace.
    :return: the new state, the reward, terminated and truncated.
    """
    scenario, limit, dt = state.scenario, params.x_limit, params.dt
    plant = episode_plant(params, scenario)
    lags_e, lags_v, v_in, line = state.lags_e, state.lags_v, v, state.line
    if params.history:
        lags_e, lags_v = (state.last_e, *lags_e[:-1]), (state.v, *lags_v[:-1])
    if params.delay.periods:
        v_in, line = params.delay.push(line, v)
    t = state.steps * dt
    backlash = scenario.backlash
    if params.nominal_backlash is None:  # the play is inside the plant: the command is its input
        u = v_in
    else:
        b_l, b_r = backlash["b_l"], backlash["b_r"]
        if params.wear.active:
            growth = BacklashWear.growth(scenario.wear_rate, t)
            b_l, b_r = b_l * growth, b_r * growth
        u = backlash_update(state.u, v_in, backlash["m_l"], backlash["m_r"], b_l, b_r, xp)
    held = u if params.disturbance is None else u + params.disturbance.value(t, scenario.load, xp) / plant.input_gain
    try:
        x = xp.quietly(integrate)(plant, state.x, held, dt, params.substeps, xp)
    except FLOAT_ERRORS:  # only floats raise: NumPy and JAX give inf or nan, caught by the bound below
        x = [np.nan] * plant.n
    if not xp.eager:  # JAX's namespace alone has a settle (on concrete values it would be the identity)
        x = xp.settle(x, state.steps)
    # NaN fails both comparisons, so a non-finite state counts as diverged too.
    inside = True
    for component in x:
        inside = inside & (component >= -limit) & (component <= limit)
    diverged = xp.logical_not(inside)
    steps = state.steps + 1
    ref = episode_reference(params, scenario).derivatives(steps * dt, plant.n, xp)
    reward = xp.where(diverged, 0.0, params.reward_fn(x[0] - ref[0], v - state.v, dt, xp))
    if not xp.eager or xp.any(diverged):  # the identity on a state inside the bound, so JAX applies it always
        x = [xp.clip(xp.nan_to_num(c, nan=limit), -limit, limit) for c in x]
    truncated = (steps >= params.max_steps) & xp.logical_not(diverged)  # a Python bool on one env, whatever the plant's floats
    # The true error, until observe puts the measured one in its place (where noise or the encoder make them differ).
    new = EnvState(x, u, v, steps, diverged, ref, x[plant.sensed] - ref[0], lags_e, lags_v, line, scenario)
    return new, reward, diverged, truncated


def observe(params: EnvParams, state: EnvState, noise: Any, xp: Any) -> tuple[np.ndarray, EnvState]:
    """The float32 observation of ``state`` (:attr:`EnvParams.obs_names`), and the state with its
    measured error kept for the history.

    The measured states are ``x + observation_noise * noise``, then rounded to the encoder's
    resolution; the observation is clipped into its space (finite) where noise or quantisation may
    have put it outside (a diverged state is already clipped to the bound by :func:`advance`).

    :param params: the env's parameters.
    :param state: the state.
    :param noise: ``n`` standard normal draws (components) with ``observation_noise``, ``None`` without.
    :param xp: the array namespace.
    """
    x = state.x
    sigma, q = params.observation_noise, params.quantization
    if noise is not None:
        x = [component + sigma * draw for component, draw in zip(x, noise)]
    if params.quantized:
        x = [quantize(component, q, xp) for component in x]
    exact = not params.noisy and not params.quantized
    if exact:  # the measured error is the true one, which the state holds (start and advance put it there)
        e, kept = state.last_e, state
    else:
        e = x[params.plant.sensed] - state.ref[0]
        kept = EnvState(state.x, state.u, state.v, state.steps, state.diverged, state.ref, e, state.lags_e, state.lags_v, state.line, state.scenario)
    measured = x if not params.plant.measured else [x[i] for i in params.plant.measured]
    entries = [*measured, *state.ref, e, state.v, *state.lags_e, *state.lags_v]
    if params.observe_u:
        entries.append(state.u)
    if xp.eager and exact:
        # Nothing can have left the space (a diverged state was clipped by the step): no clip.
        return xp.stack(entries, np.float32), kept
    # A diverged state was clipped by the step; noise and the encoder's rounding may still cross the bound.
    obs = xp.clip(xp.nan_to_num(xp.stack(entries)), params.obs_low, params.obs_high)
    return obs.astype(np.float32), kept


def info(params: EnvParams, state: EnvState, xp: Any) -> dict[str, Any]:
    """The step's ``info``: ``t, x, u, v, yr, e`` (the true error) and ``diverged``; arrays over a batch.

    :param params: the env's parameters.
    :param state: the state.
    :param xp: the array namespace.
    """
    y_r = state.ref[0]
    if xp.floats:  # one env's floats: no caller can change them, so each is handed out as it is
        u, v, yr, diverged = state.u, state.v, y_r, state.diverged
    else:  # arrays: copies, y_r one per env whether it is shared or per env
        u, v, yr, diverged = xp.copy(state.u), xp.copy(state.v), xp.spread(y_r, state.u), xp.copy(state.diverged)
    return {"t": state.steps * params.dt, "x": xp.stack(state.x), "u": u, "v": v, "yr": yr, "e": state.x[0] - y_r, "diverged": diverged}


def privileged_state(params: EnvParams, state: EnvState) -> dict[str, Any]:
    """What only a privileged controller may read (none of it is in the observation by default):
    the true state ``x``, the actuator's output ``u``, the time ``t``, the episode's backlash
    parameters, its reference, its plant's coefficients and its load friction's parameters.

    :param params: the env's parameters.
    :param state: the state.
    """
    return {
        "x": list(state.x),
        "u": state.u,
        "t": state.steps * params.dt,
        "backlash": dict(state.scenario.backlash),
        "reference": episode_reference(params, state.scenario),
        "plant": {**params.plant.coefficients(), **state.scenario.plant},
        "friction": dict(state.scenario.friction),
    }


#: The action dtypes of read_action's hot path (item() gives a Python float of them).
_FLOATS = frozenset(np.dtype(name) for name in ("float16", "float32", "float64"))


def read_action(params: EnvParams, action: Any, size: int | None = None) -> Any:
    """The command ``v`` of an action, clipped to ``[-v_max, v_max]``: a float for one env, an array
    of ``size`` for a batch.

    :param params: the env's parameters.
    :param action: shape ``(1,)`` (or a number) for one env; ``(size, 1)`` or ``(size,)`` for a batch; finite.
    :param size: the batch size, ``None`` for one env.
    :raises ValueError: on a wrong shape or a non-finite action.
    """
    bound = params.v_max
    single = size is None
    if single and type(action) is np.ndarray and action.shape == (1,) and action.dtype in _FLOATS:
        v = action.item()
        if math.isfinite(v):  # the hot path of a single env: min(max(v, -bound), bound), written out
            return -bound if v < -bound else bound if v > bound else v
    # One env: "action", shape (1,) or a number; a batch: "actions", shape (size, 1) or (size,).
    what, shown, shapes = ("action", "(1,)", ((1,), ())) if single else ("actions", f"({size}, 1)", ((size, 1), (size,)))
    try:
        array = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as error:
        numbers = "a finite number" if single else "finite numbers"
        raise ValueError(f"{what} must be {numbers} of shape {shown}, got {action!r}") from error
    if array.shape not in shapes:
        raise ValueError(f"{what} must have shape {shown}, got shape {array.shape}")
    values = array.reshape(-1)
    if not np.isfinite(values).all():
        raise ValueError(f"{what} must be finite" + (f", got {float(values[0])!r}" if single else ""))
    return min(max(float(values[0]), -bound), bound) if single else np.clip(values, -bound, bound)


def check_keywords(plant: Any, params: Mapping[str, Any]) -> None:
    """Refuse a keyword that is neither the env's nor its named plant's, suggesting the nearest valid one.

    :param plant: the env's ``plant`` argument (a name of :data:`~backlash_envs.plants.PLANTS`, or an
        instance, which takes no keywords).
    :param params: the keywords left over for the plant.
    :raises ValueError: naming the first unknown keyword, the nearest valid one and every accepted one.
    """
    if not params or (isinstance(plant, str) and plant not in PLANTS):
        return  # an unknown plant name is make_plant's error
    accepted = [] if not isinstance(plant, str) else [name for name in inspect.signature(PLANTS[plant]).parameters]
    unknown = [name for name in params if name not in accepted]
    if not unknown:
        return
    env_keywords = [*ENV_KEYWORDS, "render_mode"]
    near = difflib.get_close_matches(unknown[0], env_keywords + accepted, n=1)
    owner = f"plant {plant!r}" if isinstance(plant, str) else "a plant instance"
    raise ValueError(
        f"unknown keyword {unknown[0]!r}"
        + (f"; did you mean {near[0]!r}?" if near else "")
        + f" (the env takes {', '.join(env_keywords)}; {owner} takes {', '.join(accepted) or 'none'})"
    )


#: The env's own keywords (the plant's come on top), in the order the docs give them.
ENV_KEYWORDS = tuple(name for name in inspect.signature(make_params).parameters if name != "plant_params")


def _check_initial_state(x0: Any, n: int, limit: float) -> np.ndarray:
    x0 = check_vector("x0", x0, n)
    if np.any(np.abs(x0) > limit):
        raise ValueError(f"x0 must lie within [-x_limit, x_limit] = [-{limit}, {limit}], got {x0}")
    return x0
