"""A plant and a reference of one's own, behind the asymmetric backlash, driven by the baselines.

The plant: a mass on a hardening (Duffing) spring with viscous friction, in the strict-feedback form
(1) of Lai et al. (``x1' = x2``, ``x2' = -c x2 - k x1 - k3 x1^3 + u``). The reference: a smooth
point-to-point move, out and back, with its exact derivatives (the schemes need ``y_r'`` and ``y_r''``).

Run it:  python examples/custom_plant.py
"""

import numpy as np

from backlash_envs import BacklashTrackingEnv
from backlash_envs.plants import CustomPlant
from backlash_envs.rollout import run_episode
from baselines import make_policy


def duffing(x, c=0.5, k=1.0, k3=0.5):
    """``(f_1, f_2)`` for ``x`` of shape ``(2,)`` or ``(2, N)`` (the batched env)."""
    return np.stack([np.zeros_like(x[1]), -c * x[1] - k * x[0] - k3 * x[0] ** 3])


def move(t, amplitude=1.0, period=10.0):
    """``(y_r, y_r', y_r'')`` of ``y_r = amplitude (1 - cos(2 pi t / period)) / 2``: rest, out, back, rest."""
    w = 2.0 * np.pi / period
    return np.array([0.5 * amplitude * (1.0 - np.cos(w * t)), 0.5 * amplitude * w * np.sin(w * t), 0.5 * amplitude * w * w * np.cos(w * t)])


def make_env(**kwargs):
    """The env: the Duffing plant from rest, the move as reference, the paper's Example 1 backlash."""
    plant = CustomPlant(2, duffing, x0=(0.0, 0.0))
    return BacklashTrackingEnv(plant=plant, reference=move, backlash={"m_l": 1.0, "m_r": 1.05, "b_l": -3.0, "b_r": 4.0}, **kwargs)


if __name__ == "__main__":
    env = make_env()
    for name in ("scheme1_aw", "pid", "uncompensated"):
        _, metrics = run_episode(env, make_policy(name, env), seed=0)
        print(f"{name:14s} rmse_ss={metrics['rmse_ss']:.4f} max_abs_ss={metrics['max_abs_ss']:.4f} diverged={bool(metrics['diverged'])}")
