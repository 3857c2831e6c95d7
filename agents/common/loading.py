"""Load any model folder written by ``backlash train``: a plain agent, a residual one with its base, or an
imitation agent (``ampc``, :mod:`agents.imitation`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.common.agent_policy import AgentPolicy
from agents.common.model_files import NETWORK_FILE
from agents.methods.residual import with_base


def load_agent(folder: str | Path) -> Any:
    """The agent of ``folder`` answering ``predict`` on the env's plain observations.

    A residual agent (``metadata["base"]``) comes with its base policy inside, built for the task,
    and returns the total ``v``; ``reset()`` and ``episode_start`` reset the base's state.

    :param folder: a model folder.
    :raises FileNotFoundError: naming a missing file.
    :raises ValueError: naming a file that cannot be read.
    """
    if (Path(folder) / NETWORK_FILE).is_file():
        from agents.imitation.policy import load_ampc

        return load_ampc(folder)
    agent = AgentPolicy.load(folder)
    return agent if agent.metadata.get("base") is None else with_base(agent, agent.metadata)
