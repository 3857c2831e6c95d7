"""Stable-Baselines3 agents on the backlash envs, the comparison of every policy, and the ``backlash`` command.

``AgentPolicy``, ``load_pretrained`` (a shipped agent by name) and ``load_agent`` (any model folder
written by ``backlash train``) are imported when first used (PEP 562): the command line's
start-up imports only what its command needs.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from agents.common.agent_policy import AgentPolicy
    from agents.common.loading import load_agent
    from agents.common.pretrained import load_pretrained

_HOMES = {"AgentPolicy": "agents.common.agent_policy", "load_pretrained": "agents.common.pretrained", "load_agent": "agents.common.loading"}

__all__ = ["AgentPolicy", "load_agent", "load_pretrained"]


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module 'agents' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOMES[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
