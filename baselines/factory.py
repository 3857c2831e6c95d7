"""``make_policy(name, env, **overrides)``: every baseline by name, with its preset for the env's task."""

from __future__ import annotations

import dataclasses
import difflib
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from backlash_envs.checks import check_choice
from backlash_envs.plants import TwoMassDrive
from backlash_envs.registration import ALL_ENV_IDS, task_id
from baselines import presets
from baselines.adaptive_nmpc import AdaptiveNMPC
from baselines.cascade import Cascade
from baselines.classical import PID, Zero
from baselines.constants import (
    AdaptiveNMPCConstants,
    CascadeConstants,
    NMPCConstants,
    OracleConstants,
    PIDConstants,
    SchemeIAWConstants,
    SchemeIConstants,
    SchemeIIAWConstants,
    SchemeIIConstants,
)
from baselines.delay_predictor import DelayPredictor
from baselines.drive_mpc import DriveAdaptiveNMPC, DriveNMPC
from baselines.fuzzy_backstepping import Uncompensated
from baselines.nmpc import NMPC
from baselines.oracle import Oracle
from baselines.policy import BaselinePolicy, EnvFacts, unwrapped_env
from baselines.scheme1 import SchemeI
from baselines.scheme1_aw import SchemeIAW
from baselines.scheme2 import SchemeII
from baselines.scheme2_aw import SchemeIIAW

#: name -> (class, presets by task (its base id), the constants used for an env of no task).
BASELINES: dict[str, tuple[Callable[..., BaselinePolicy], dict[str, Any], Any]] = {
    "scheme1": (SchemeI, presets.SCHEME_I, SchemeIConstants()),
    "scheme2": (SchemeII, presets.SCHEME_II, SchemeIIConstants()),
    "scheme1_aw": (SchemeIAW, presets.SCHEME_I_AW, SchemeIAWConstants()),
    "scheme2_aw": (SchemeIIAW, presets.SCHEME_II_AW, SchemeIIAWConstants()),
    "pid": (PID, presets.PID_GAINS, PIDConstants()),
    "uncompensated": (Uncompensated, presets.SCHEME_I, SchemeIConstants()),
    "zero": (Zero, {}, None),
    "oracle": (Oracle, presets.ORACLE, OracleConstants()),
    "nmpc": (NMPC, presets.NMPC, NMPCConstants()),
    "adaptive_nmpc": (AdaptiveNMPC, presets.ADAPTIVE_NMPC, AdaptiveNMPCConstants()),
    "cascade": (Cascade, presets.CASCADE, CascadeConstants()),
    "cascade_gap": (Cascade, presets.CASCADE_GAP, CascadeConstants(gap_inverse=True)),
}

#: Baselines that read the env's hidden state (marked privileged in every table).
PRIVILEGED = ("oracle",)

#: The controllers told the loop's input delay: ``<name>_told`` is ``<name>`` built with
#: ``delay=`` the env's ``input_delay`` (behind a model predictor when it is not 0). The benchmark
#: scores them on the splits with a delay, beside the untold rows. PID has none: it barely notices
#: two periods of delay, and the predictor buys it nothing (``tests/test_nmpc.py``).
TOLD = {"nmpc_told": "nmpc", "scheme1_aw_told": "scheme1_aw"}

#: Baselines that need an optional extra, and the module it installs.
OPTIONAL = {"nmpc": "casadi", "nmpc_told": "casadi", "adaptive_nmpc": "casadi"}

#: Baselines built on the env's nominal model (its plant class and parameters, its nominal backlash).
MODEL_BASED = ("nmpc", "adaptive_nmpc")

#: Baselines tuned from the env's nominal plant alone (a two-mass drive's inertias, shaft and gap).
PLANT_BASED = ("cascade", "cascade_gap")

#: Baselines written for the paper's plant form, the backlash at the plant's input (eq. 2) and every
#: state measured, and so refused on a plant with its play inside (:class:`~backlash_envs.plants.TwoMassDrive`):
#: the paper's schemes and their saturation-aware versions, the oracle (its model and inverse are the
#: actuator's), and the PID (its derivative is ``x_2``, the output's rate). The MPCs have a drive's own
#: model (:data:`DRIVE_CLASSES`); the told controllers are refused there too.
INPUT_BACKLASH_ONLY = ("scheme1", "scheme2", "scheme1_aw", "scheme2_aw", "uncompensated", "oracle", "pid")

#: The model-based baselines' classes on a plant with its play inside (the MPCs on the drive's model,
#: the load inferred across the gap: :mod:`baselines.drive_mpc`).
DRIVE_CLASSES: dict[str, Callable[..., BaselinePolicy]] = {"nmpc": DriveNMPC, "adaptive_nmpc": DriveAdaptiveNMPC}

POLICY_NAMES = (*BASELINES, *TOLD)

#: What each baseline is told of the plant it controls, beyond the observation: every table's "knows" column.
KNOWLEDGE = {
    "scheme1": "the observation, the nominal slopes",
    "scheme2": "the observation",
    "scheme1_aw": "the observation, the nominal slopes",
    "scheme2_aw": "the observation",
    "pid": "the observation",
    "uncompensated": "the observation",
    "zero": "nothing",
    "oracle": "the true hidden state and plant",
    "nmpc": "the nominal model",
    "adaptive_nmpc": "the nominal model, adapted",
    "nmpc_told": "the nominal model, the delay",
    "scheme1_aw_told": "the nominal model, the delay",
    "cascade": "the nominal plant",
    "cascade_gap": "the nominal plant and gap",
}


def applies(name: str, plant: Any) -> bool:
    """Whether baseline ``name`` can steer ``plant``: the controllers of the backlash at the input
    (:data:`INPUT_BACKLASH_ONLY`) a plant with it, the cascade (:data:`PLANT_BASED`) a two-mass drive,
    the others any plant.

    :param name: one of :data:`POLICY_NAMES`.
    :param plant: a plant, or its class.
    """
    base = TOLD.get(check_policy_name(name), name)
    if base in INPUT_BACKLASH_ONLY or name in TOLD:  # a told controller's predictor models the input's backlash
        return bool(plant.input_backlash)
    if base in PLANT_BASED:
        return isinstance(plant, TwoMassDrive) or (isinstance(plant, type) and issubclass(plant, TwoMassDrive))
    return True


def knows(name: str) -> str:
    """What policy ``name`` is told of the plant (:data:`KNOWLEDGE`); a learned agent knows the
    observation (and trained on the randomised task's ids).

    :param name: a baseline's or an agent's name.
    """
    return KNOWLEDGE.get(name, "the observation")


class ToldDelayWarning(UserWarning):
    """A controller told a loop delay that is not its env's ``input_delay``."""


class GenericPresetWarning(UserWarning):
    """A baseline built for an env of no known task: it runs with the generic constants."""


def preset_constants(name: str, task: str | None) -> Any:
    """The preset constants of baseline ``name`` for ``task`` (the generic ones if it has none).

    :param name: a baseline name.
    :param task: a task's base id (:func:`~baselines.policy.task_of`; a ``Randomized`` id or another
        version's stands for its task), or ``None``.
    """
    _, by_task, generic = BASELINES[TOLD.get(check_policy_name(name), name)]
    if task is None:
        return generic
    return by_task.get(task_id(task) if task in ALL_ENV_IDS else task, generic)


def make_policy(name: str, env: Any, **overrides: Any) -> BaselinePolicy:
    """Build baseline ``name`` for ``env`` from the preset of the env's task, with constants
    overridden by keyword.

    The task is the env's plant (:func:`~baselines.policy.task_of`), so every way of making an env of
    a task gets its preset: the base or ``Randomized`` id, ``gym.make`` with keywords, ``make_vec``,
    the native batched env, an SB3 ``VecEnv``, ``BacklashTrackingEnv(plant=...)``. An env of a
    plant of no task (a user's) gets the generic constants, with a :class:`GenericPresetWarning`.
    The policy answers in the env's action space: ``v`` on the env, ``v / v_max`` on one that scales
    actions from [-1, 1] (the SB3 adapter, ``RescaleAction``); and it starts a row afresh when the
    env starts a new episode there (:meth:`~baselines.policy.BaselinePolicy.follow_episodes`).

    :param name: one of :data:`POLICY_NAMES`.
    :param env: the env (or SB3 VecEnv) the policy will act on.
    :param overrides: constants to replace (``memberships=5`` for five memberships per input), and
        ``delay=k``: the loop's input delay in periods, which the controller is told; it then runs
        behind a model predictor (:class:`~baselines.delay_predictor.DelayPredictor`).
    :raises ValueError: on an unknown name or constant, or an invalid value.
    """
    if check_policy_name(name) in TOLD:
        if "delay" in overrides:
            raise ValueError(f"delay: {name!r} is told the env's own input_delay; pass delay= to {TOLD[name]!r} instead")
        return make_policy(TOLD[name], env, delay=_single_env(env).delay.periods, **overrides)
    plant = _single_env(env).plant
    if not applies(name, plant):
        raise ValueError(
            f"policy {name!r} is written for the backlash at the plant's input (eq. 2) and every state measured; {type(plant).__name__} has its play inside (use cascade or cascade_gap)"
            if name in INPUT_BACKLASH_ONLY
            else f"policy {name!r} steers a two-mass drive's motor (TwoMassDrive), not a {type(plant).__name__}"
        )
    told = "delay" in overrides
    delay = overrides.pop("delay", 0)
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
        raise ValueError(f"delay must be an integer >= 0 (control periods; 0: no predictor), got {delay!r}")
    if delay and not plant.input_backlash:
        raise ValueError(f"delay: the predictor models the backlash at the plant's input; {type(plant).__name__} has its play inside")
    actual = _single_env(env).delay.periods
    if told and delay != actual:
        warnings.warn(
            f"make_policy({name!r}, delay={delay}): the env's input_delay is {actual} periods, so the controller acts on a wrong "
            f"prediction; pass delay={actual}" + (f", or use {name}_told" if f"{name}_told" in TOLD else ""),
            ToldDelayWarning,
            stacklevel=2,
        )
    if delay:
        if name in ("zero", *PRIVILEGED):
            raise ValueError(
                f"delay: policy {name!r} takes no delay (it needs no prediction); delay= is for {', '.join(n for n in BASELINES if n not in ('zero', *PRIVILEGED))}"
            )
        inner = make_policy(name, env, **overrides)
        policy: BaselinePolicy = DelayPredictor(inner, int(delay), *nominal_model(env))
        policy.follow_episodes(env)
        return policy
    cls, _, generic = BASELINES[check_policy_name(name)]
    facts = EnvFacts.of(env)
    constants = preset_constants(name, facts.task)
    if facts.task is None and generic is not None:
        warnings.warn(
            f"make_policy({name!r}): the env's plant ({type(unwrapped_env(env).plant).__name__}) is of no known task, so the generic "
            f"{type(generic).__name__}() constants are used; pass yours as keywords, e.g. make_policy({name!r}, env, k=(...))",
            GenericPresetWarning,
            stacklevel=2,
        )
    if constants is None:
        if overrides:
            raise ValueError(f"policy {name!r} takes no constants, got {sorted(overrides)}")
        policy = cls(facts)
        policy.follow_episodes(env)
        return policy
    valid = [item.name for item in dataclasses.fields(constants)]
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise ValueError(f"unknown constants {unknown} for policy {name!r}; valid: {valid}")
    constants = dataclasses.replace(constants, **overrides)
    if name in MODEL_BASED:
        constants = presets.mpc_at_period(constants, facts.dt, set(overrides))
    if name in PRIVILEGED:
        policy = cls(facts, constants, _privileged_source(env))
    elif name in MODEL_BASED and not plant.input_backlash:
        policy = DRIVE_CLASSES[name](facts, constants, plant, x_limit=float(_single_env(env).x_limit))
    elif name in MODEL_BASED:
        policy = cls(facts, constants, *nominal_model(env), x_limit=float(_single_env(env).x_limit))
    elif name in PLANT_BASED:
        policy = cls(facts, constants, _single_env(env).plant)
    else:
        policy = cls(facts, constants)
    policy.follow_episodes(env)
    return policy


def nominal_model(env: Any) -> tuple[Any, Any, int]:
    """What a model-based controller may know of ``env``: its nominal plant (the keywords' class and
    coefficients; an episode's true plant may be drawn off them, ``randomize``, or carry a friction,
    which no controller but the oracle is told), its nominal backlash and its RK4 substeps.

    :param env: the env (or SB3 VecEnv) the policy will act on.
    """
    single = _single_env(env)
    return single.plant, single.nominal_backlash, int(single.substeps)


def _single_env(env: Any) -> Any:
    # The backlash env behind ``env`` (a single or the batched env: both hold the same parameters).
    return unwrapped_env(env)


def _privileged_source(env: Any) -> Any:
    source = unwrapped_env(env)
    batch = getattr(env, "num_envs", 1)
    if getattr(source, "num_envs", 1) != batch:
        raise ValueError(
            f"the oracle reads one backlash env, or the native batched env, not {batch} separate envs; use gym.make_vec(..., vectorization_mode='vector_entry_point')"
        )
    return source


def is_available(name: str) -> bool:
    """Whether baseline ``name`` can be built here (the extra it needs, :data:`OPTIONAL`, is installed).

    :param name: a baseline name.
    """
    import importlib.util

    return name not in OPTIONAL or importlib.util.find_spec(OPTIONAL[name]) is not None


def check_policy_name(name: str) -> str:
    """Return ``name`` if it is a baseline.

    :param name: the name to check.
    :raises ValueError: listing the valid names otherwise.
    """
    if name not in POLICY_NAMES and isinstance(name, str):
        # A name in other case (PID) is that baseline; else a typo's nearest name.
        near = [known for known in POLICY_NAMES if known.lower() == name.lower()] or difflib.get_close_matches(name, POLICY_NAMES, n=1)
        if near:  # a typo of a baseline's name: the baseline, not a learned agent
            raise ValueError(f"unknown policy {name!r}; did you mean {near[0]!r}? (baselines: {', '.join(POLICY_NAMES)})")
        raise ValueError(
            f"unknown policy {name!r}; baselines: {', '.join(POLICY_NAMES)} "
            f"(a learned agent such as sac or ppo is loaded with agents.load_pretrained({name!r}, env_id, seed=0))"
        )
    return check_choice("policy", name, POLICY_NAMES)
