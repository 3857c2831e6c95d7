"""``make_policy(name, env, **overrides)``: every baseline by name, with its preset for the env."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from backlash_envs.validation import check_choice
from baselines import presets
from baselines.classical import PID, Zero
from baselines.constants import OracleConstants, PIDConstants, SchemeIAWConstants, SchemeIConstants, SchemeIIAWConstants, SchemeIIConstants
from baselines.fuzzy_backstepping import Uncompensated
from baselines.oracle import Oracle
from baselines.policy import BaselinePolicy, EnvFacts, unwrapped_env
from baselines.scheme1 import SchemeI
from baselines.scheme1_aw import SchemeIAW
from baselines.scheme2 import SchemeII
from baselines.scheme2_aw import SchemeIIAW

#: name -> (class, presets by env id, the constants used for an env without a preset).
BASELINES: dict[str, tuple[Callable[..., BaselinePolicy], dict[str, Any], Any]] = {
    "scheme1": (SchemeI, presets.SCHEME_I, SchemeIConstants()),
    "scheme2": (SchemeII, presets.SCHEME_II, SchemeIIConstants()),
    "scheme1_aw": (SchemeIAW, presets.SCHEME_I_AW, SchemeIAWConstants()),
    "scheme2_aw": (SchemeIIAW, presets.SCHEME_II_AW, SchemeIIAWConstants()),
    "pid": (PID, presets.PID_GAINS, PIDConstants()),
    "uncompensated": (Uncompensated, presets.SCHEME_I, SchemeIConstants()),
    "zero": (Zero, {}, None),
    "oracle": (Oracle, presets.ORACLE, OracleConstants()),
}

#: Baselines that read the env's hidden state (marked privileged in every table).
PRIVILEGED = ("oracle",)

POLICY_NAMES = tuple(BASELINES)


def preset_constants(name: str, env_id: str | None) -> Any:
    """The preset constants of baseline ``name`` for ``env_id`` (the generic ones if it has none).

    :param name: a baseline name.
    :param env_id: the env id, or ``None``.
    """
    _, by_env, generic = BASELINES[check_policy_name(name)]
    return generic if env_id is None else by_env.get(env_id, generic)


def make_policy(name: str, env: Any, **overrides: Any) -> BaselinePolicy:
    """Build baseline ``name`` for ``env`` from its preset, with constants overridden by keyword.

    :param name: one of :data:`POLICY_NAMES`.
    :param env: the env (or SB3 VecEnv) the policy will act on.
    :param overrides: constants to replace (``memberships=5`` for five memberships per input).
    :raises ValueError: on an unknown name or constant, or an invalid value.
    """
    cls, _, _ = BASELINES[check_policy_name(name)]
    facts = EnvFacts.of(env)
    constants = preset_constants(name, facts.env_id)
    if constants is None:
        if overrides:
            raise ValueError(f"policy {name!r} takes no constants, got {sorted(overrides)}")
        return cls(facts)
    valid = [item.name for item in dataclasses.fields(constants)]
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise ValueError(f"unknown constants {unknown} for policy {name!r}; valid: {valid}")
    constants = dataclasses.replace(constants, **overrides)
    if name in PRIVILEGED:
        return cls(facts, constants, _privileged_source(env))
    return cls(facts, constants)


def _privileged_source(env: Any) -> Any:
    source = unwrapped_env(env)
    batch = getattr(env, "num_envs", 1)
    if getattr(source, "num_envs", 1) != batch:
        raise ValueError(
            f"the oracle reads one backlash env, or the native batched env, not {batch} separate envs; use gym.make_vec(..., vectorization_mode='vector_entry_point')"
        )
    return source


def check_policy_name(name: str) -> str:
    """Return ``name`` if it is a baseline.

    :param name: the name to check.
    :raises ValueError: listing the valid names otherwise.
    """
    return check_choice("policy", name, POLICY_NAMES)
