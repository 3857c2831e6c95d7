"""Reference controllers: Lai et al.'s Schemes I and II, and classical baselines, as SB3-style policies."""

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
