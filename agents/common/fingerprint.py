"""What a trained agent's folder records so that any machine can check it is the same agent.

Two checks, one sharp and one loose, because they stand on different ground:

- **The probe** (``probe.json``): a fixed set of observations from the agent's own episode on the
  paper's scenario and the actions the network gave them when it was saved. A forward pass is a
  few float32 matrix products, so another CPU's kernels change an action by a few ulps: the probe
  reproduces to :data:`PROBE_RTOL` anywhere, and a corrupted or swapped network leaves it at once.
- **The rounding band** (``metadata["evaluation_band"]``): the paper-scenario metrics of
  :data:`BAND_RUNS` episodes whose actions were multiplied by ``1 + ROUNDING * N(0, 1)``, a
  perturbation of the size by which two machines' kernels differ (one batch of the native batched
  env, one perturbation per row). A closed loop that chatters
  amplifies such a perturbation into a visible change of ``rmse_ss`` or ``tv_rate`` (measured:
  up to 16 % and 26 % on the first shipped agents); the band is that spread together with the
  unperturbed episode (:func:`agent_band`: the perturbed runs alone may all fall on one side of it,
  measured on a PPO arm agent whose nominal rmse_ss lay 7 % below all 16), and :func:`within_band`
  widens it by half its width and 2 % for the tails 16 runs do not show.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from backlash_envs.rollout import run_batch, run_episode

PROBE_FILE = "probe.json"
#: Observations kept for the probe, spread evenly over the paper-scenario episode.
PROBE_SIZE = 50
#: Relative tolerance of the probe's actions (float32 rounding across machines is about 1e-7).
PROBE_RTOL = 1e-4
#: Relative size of the action perturbation that stands for another machine's rounding.
ROUNDING = 1e-6
#: Perturbed episodes behind the band.
BAND_RUNS = 16
#: The metrics the band covers: the error's and the input's (the flags are compared exactly; the
#: reward is the version's, and the paper's scenario is every version's).
BAND_METRICS = ("rmse", "rmse_ss", "max_abs_ss", "iae", "itae", "tv_rate", "peak_v")


class RoundingNoise:
    """A policy whose actions are multiplied by ``1 + rel * N(0, 1)``: another machine's rounding.

    :param policy: the policy to perturb.
    :param rng: the generator of the perturbations.
    :param rel: the relative size.
    """

    def __init__(self, policy: Any, rng: np.random.Generator, rel: float = ROUNDING) -> None:
        self.policy, self.rng, self.rel = policy, rng, rel

    def reset(self) -> None:
        """Reset the wrapped policy."""
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The wrapped policy's action, perturbed.

        :param observation: the observation(s).
        :param state: passed on.
        :param episode_start: passed on.
        :param deterministic: passed on.
        """
        action, state = self.policy.predict(observation, state=state, episode_start=episode_start, deterministic=deterministic)
        noise = 1.0 + self.rel * self.rng.standard_normal(np.shape(action))
        return (np.asarray(action, dtype=np.float64) * noise).astype(np.float32), state


def paper_episode(policy: Any, env_id: str, env_kwargs: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, float]]:
    """Run ``policy`` on the paper's scenario of ``env_id`` (reset seed 0).

    :param policy: anything answering SB3's ``predict``.
    :param env_id: a registered env id.
    :param env_kwargs: observation keywords of the policy (``history``, ``observe_u``).
    :return: the observations the policy saw and the episode's metrics.
    """
    trajectory, metrics = run_episode(gym.make(env_id, **(env_kwargs or {})), policy, seed=0)
    return trajectory["obs"][:-1], metrics


def make_probe(policy: Any, observations: np.ndarray, size: int = PROBE_SIZE) -> dict[str, list[list[float]]]:
    """``size`` observations spread over an episode and the policy's actions for them, as one batch.

    :param policy: the agent.
    :param observations: an episode's observations.
    :param size: how many to keep.
    """
    rows = np.array(observations[:: max(1, len(observations) // size)][:size], dtype=np.float32)
    # A fresh state (a residual agent's base), so the probe is a function of the observations alone.
    if hasattr(policy, "reset"):
        policy.reset()
    actions, _ = policy.predict(rows, deterministic=True)
    return {"observations": rows.tolist(), "actions": np.asarray(actions, dtype=np.float32).tolist()}


def probe_error(policy: Any, probe: dict[str, Any]) -> float:
    """The largest deviation of the policy's actions on the probe from the recorded ones, relative
    to ``max(|recorded|, 1)`` (actions near 0 are compared absolutely).

    :param policy: the agent.
    :param probe: as written by :func:`make_probe`.
    """
    recorded = np.array(probe["actions"], dtype=np.float64)
    if hasattr(policy, "reset"):
        policy.reset()
    actions, _ = policy.predict(np.array(probe["observations"], dtype=np.float32), deterministic=True)
    return float(np.max(np.abs(np.asarray(actions, dtype=np.float64) - recorded) / np.maximum(np.abs(recorded), 1.0)))


def rounding_band(
    policy: Any, env_id: str, runs: int = BAND_RUNS, rel: float = ROUNDING, env_kwargs: dict[str, Any] | None = None
) -> dict[str, list[float | None]]:
    """Per metric, ``[low, high]`` over ``runs`` paper-scenario episodes under :class:`RoundingNoise`,
    run as one batch of the native batched env (one perturbation per row).

    :param policy: the agent.
    :param env_id: a registered env id.
    :param runs: perturbed episodes.
    :param rel: the perturbation's relative size.
    :param env_kwargs: observation keywords of the policy (``history``, ``observe_u``).
    :return: the band (``None`` where a metric is undefined, e.g. an episode shorter than ``t_ss``).
    """
    envs = gym.make_vec(env_id, num_envs=runs, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
    _, samples = run_batch(envs, RoundingNoise(policy, np.random.default_rng(0), rel), [0] * runs)
    band: dict[str, list[float | None]] = {}
    for name in BAND_METRICS:
        values = np.array([sample[name] for sample in samples], dtype=np.float64)
        band[name] = [float(values.min()), float(values.max())] if np.all(np.isfinite(values)) else [None, None]
    return band


def agent_band(metadata: dict[str, Any]) -> dict[str, list[float | None]]:
    """An agent's rounding band per metric: the recorded band extended to the unperturbed episode's
    value (``metadata["evaluation"]``), which every machine's run must come near.

    :param metadata: a model folder's metadata (``evaluation`` and ``evaluation_band``).
    """
    band: dict[str, list[float | None]] = {}
    for name, (low, high) in metadata["evaluation_band"].items():
        nominal = metadata["evaluation"].get(name)
        if low is None or high is None or nominal is None or not np.isfinite(nominal):
            band[name] = [low, high]
        else:
            band[name] = [min(low, float(nominal)), max(high, float(nominal))]
    return band


def within_band(value: float, band: list[float | None]) -> bool:
    """Whether ``value`` lies in ``band`` widened by half its width and 2 % of its magnitude.

    :param value: a metric measured now.
    :param band: ``[low, high]`` from :func:`agent_band` (``[None, None]``: the metric must be undefined).
    """
    low, high = band
    if low is None or high is None:
        return not np.isfinite(value)
    margin = 0.5 * (high - low) + 0.02 * max(abs(low), abs(high))
    return bool(low - margin <= value <= high + margin)


def write_probe(folder: str | Path, probe: dict[str, Any]) -> None:
    """Write ``probe.json`` into a model folder.

    :param folder: the model folder.
    :param probe: from :func:`make_probe`.
    """
    Path(folder, PROBE_FILE).write_text(json.dumps(probe))


def read_probe(folder: str | Path) -> dict[str, Any]:
    """Read a model folder's ``probe.json``.

    :param folder: the model folder.
    :raises FileNotFoundError: naming the file if it is missing.
    """
    path = Path(folder, PROBE_FILE)
    if not path.is_file():
        raise FileNotFoundError(f"probe file missing: {path}")
    return json.loads(path.read_text())
