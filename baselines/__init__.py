"""Reference controllers: Lai et al.'s Schemes I and II, and classical baselines, as SB3-style policies.

The names below are imported when first used (PEP 562), so that importing a light submodule
(:mod:`baselines.experiments.arguments`) does not import every controller.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from baselines.constants import (
        OracleConstants,
        PIDConstants,
        SchemeIAWConstants,
        SchemeIConstants,
        SchemeIIAWConstants,
        SchemeIIConstants,
    )
    from baselines.factory import POLICY_NAMES, PRIVILEGED, make_policy
    from baselines.policy import BaselinePolicy

#: Each public name -> the module that defines it.
_HOMES = {
    "POLICY_NAMES": "baselines.factory",
    "PRIVILEGED": "baselines.factory",
    "make_policy": "baselines.factory",
    "BaselinePolicy": "baselines.policy",
    **{
        name: "baselines.constants"
        for name in ("OracleConstants", "PIDConstants", "SchemeIAWConstants", "SchemeIConstants", "SchemeIIAWConstants", "SchemeIIConstants")
    },
}

__all__ = [
    "POLICY_NAMES",
    "PRIVILEGED",
    "BaselinePolicy",
    "OracleConstants",
    "PIDConstants",
    "SchemeIAWConstants",
    "SchemeIConstants",
    "SchemeIIAWConstants",
    "SchemeIIConstants",
    "make_policy",
]


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module 'baselines' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOMES[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
