"""Reference controllers: Lai et al.'s Schemes I and II, and classical baselines, as SB3-style policies."""

from baselines.constants import PIDConstants, SchemeIConstants, SchemeIIConstants
from baselines.factory import POLICY_NAMES, make_policy
from baselines.policy import BaselinePolicy

__all__ = ["POLICY_NAMES", "BaselinePolicy", "PIDConstants", "SchemeIConstants", "SchemeIIConstants", "make_policy"]
