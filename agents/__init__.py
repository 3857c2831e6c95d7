"""Stable-Baselines3 agents on the backlash envs, the comparison of every policy, and the ``backlash`` command."""

from agents.rl.agent_policy import AgentPolicy
from agents.rl.pretrained import load_pretrained

__all__ = ["AgentPolicy", "load_pretrained"]
