"""Temporal action smoothness for SAC: the regulariser of CAPS (Mysore et al., "Regularizing Action
Policies for Smooth Control with Reinforcement Learning", ICRA 2021), on the input the env receives.

A deterministic actor can jump between neighbouring states, and the critic, which learns the cost
of a jump only through the reward, rarely teaches it otherwise. After each of SAC's gradient steps
on its usual losses, :class:`SmoothSAC` takes one more on::

    smoothness * mean |dv(s, s') / bound|,   dv = v(s') - v(s),

over transitions ``(s, s')`` drawn from the replay buffer, where ``v`` is the input the current
actor's mean action gives the env: ``v_max * a`` for a plain agent, and ``v_base + scale * a`` for
a residual one (``v_base`` is the last entry of its observation, :mod:`agents.methods.residual`), so that
the residual is drawn to smooth its base's jumps rather than to add its own. ``bound`` is
``v_max`` or ``scale``, so that ``smoothness`` weighs the actor's own units.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3 import SAC

from backlash_envs.checks import check_finite


class SmoothSAC(SAC):
    """SAC with CAPS's temporal smoothness term on the env's input.

    :param args: SAC's.
    :param smoothness: the term's weight, >= 0 (0: SAC exactly).
    :param residual_scale: the residual correction's bound, or ``None`` for a plain agent.
    :param kwargs: SAC's.
    """

    def __init__(self, *args: Any, smoothness: float = 0.0, residual_scale: float | None = None, **kwargs: Any) -> None:
        self.smoothness = check_finite("smoothness", smoothness)
        if self.smoothness < 0.0:
            raise ValueError(f"smoothness must be >= 0, got {smoothness!r}")
        self.residual_scale = residual_scale
        super().__init__(*args, **kwargs)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        super().train(gradient_steps, batch_size)
        if self.smoothness == 0.0:
            return
        losses = []
        for _ in range(gradient_steps):
            loss = self.smoothness * self.input_change(self.replay_buffer.sample(batch_size))  # type: ignore[union-attr]
            self.actor.optimizer.zero_grad()
            loss.backward()
            self.actor.optimizer.step()
            losses.append(loss.item())
        self.logger.record("train/smoothness_loss", float(np.mean(losses)))

    def input_change(self, data: Any) -> torch.Tensor:
        """``mean |dv / bound|`` over replay samples (raw observations), differentiable in the actor.

        :param data: a replay buffer's sample, drawn without normalisation.
        """
        raw, raw_next = data.observations, data.next_observations
        mean = self.actor(self._normalised(raw), deterministic=True)
        mean_next = self.actor(self._normalised(raw_next), deterministic=True)
        change = mean_next - mean
        if self.residual_scale is not None:
            change = change + (raw_next[:, -1:] - raw[:, -1:]) / self.residual_scale
        return change.abs().mean()

    def _normalised(self, observations: torch.Tensor) -> torch.Tensor:
        normalizer = self._vec_normalize_env
        if normalizer is None:
            return observations
        scaled = normalizer.normalize_obs(observations.cpu().numpy())
        return torch.as_tensor(scaled, dtype=torch.float32, device=observations.device)
