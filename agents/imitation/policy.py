"""``ampc``'s policy: ``nmpc`` with its planner replaced by the network (:class:`ApproximateMPC`), built for an env (:func:`make_ampc`) or loaded from a model folder (:func:`load_ampc`), and what completes a trained folder (:func:`choose_deadband`, :func:`record_fingerprint`)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.model_files import METADATA_FILE, NETWORK_FILE, current_commit, json_ready
from agents.imitation.network import Network, feature_list, features
from backlash_envs.actuator import backlash_update
from backlash_envs.array_ops import SCALAR
from baselines.nmpc import NMPC
from baselines.policy import ONE_ROW, EnvFacts

#: The family's name, wherever a policy is named.
NAME = "ampc"


class ApproximateMPC(NMPC):
    """``nmpc`` with its planner a network (module docstring): ``nmpc``'s constructor, and the network.

    :param facts: the env's facts.
    :param constants: ``nmpc``'s constants (its estimator gain and the inverse's deadband are used).
    :param plant: the nominal plant.
    :param backlash: the nominal backlash.
    :param substeps: the env's RK4 steps per period.
    :param x_limit: unused (the network was trained on plans that keep the states within it).
    :param network: the planner.
    """

    def __init__(
        self, facts: EnvFacts, constants: Any, plant: Any, backlash: Any, substeps: int = 1, x_limit: float = math.inf, *, network: Network
    ) -> None:
        self.network = network
        self._command: Any = np.zeros(0)  # the network's last commands (a float on the one-observation path)
        super().__init__(facts, constants, plant, backlash, substeps, x_limit)
        names = facts.obs_names
        #: Where the states, the reference's derivatives and ``v_prev`` sit in an observation (-1: absent).
        self._positions = (
            [names.index(f"x{i + 1}") for i in range(facts.n)],
            [names.index("yr")] + [names.index(f"yr_d{k}") for k in range(1, facts.n + 1)],
            names.index("v_prev") if "v_prev" in names else -1,
        )
        self._shape = (len(names),)

    def required_entries(self) -> list[str]:
        return super().required_entries() + (["v_prev"] if self.network.inputs == "observation" else [])

    def initial_state(self) -> dict[str, list[float]]:
        return {**super().initial_state(), "plan": [0.0]}

    def control(self, obs: dict[str, Any], state: Any, xp: Any) -> Any:
        if xp is np:
            return super().control(obs, state, xp)
        n = self.facts.n
        reference = [obs["yr"]] + [obs[f"yr_d{k}"] for k in range(1, n + 1)]
        return self._control_one([obs[f"x{i + 1}"] for i in range(n)], reference, obs.get("v_prev", 0.0), state)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, None]:
        # One observation in a hand-written loop, once its row is set up: the base class's steps
        # (the checks, a new episode of the followed env, the bound, the action's units) without
        # its dictionary of entries; anything else, and every error, goes through the base class.
        if episode_start is None and self._layout == (True, 1) and isinstance(observation, np.ndarray) and observation.shape == self._shape:
            values = observation.tolist()
            if all(map(math.isfinite, values)):
                if self._episode_env is not None and self._restarted_rows(True, 1) is not None:
                    self._reset_rows(ONE_ROW, True)
                x, reference, v_prev = self._positions
                v = self._control_one([values[i] for i in x], [values[i] for i in reference], values[v_prev] if v_prev >= 0 else 0.0, self._state)
                if not math.isfinite(v):
                    raise FloatingPointError(f"{type(self).__name__} computed a non-finite input v = {v}")
                bound = self.facts.v_max
                action = np.array([min(max(v, -bound), bound)], dtype=np.float32)
                return (action if self._action_gain is None else self._scaled(action)), None
        return super().predict(observation, state, episode_start, deterministic)

    def _control_one(self, x: list[float], reference: list[float], v_obs: float, state: Any) -> float:
        # One observation, on floats: NMPC.control's steps, nmpc's own estimator, inverse and
        # prediction over the float namespace, without the arrays, which cost more than the work.
        b = self.backlash
        u, v_prev = state["u"][0], state["v"][0]
        d, _, estimate = self.estimate(x, state.__getitem__, state["primed"][0] > 0.0, SCALAR)
        out = self.network.one(np.array(feature_list(x, reference, u, d, v_obs, self.network.inputs)))
        self._command = out
        u_d = min(max(u + out, self.u_low), self.u_high)
        v = self.invert(u_d, u, v_prev, SCALAR)
        u_next = backlash_update(u, v, b.m_l, b.m_r, b.b_l, b.b_r, SCALAR)
        if self.network.output == "plan":
            state["plan"][0] = u_d
        updates = {"u": [u_next], "v": [v], "primed": [1.0], **self.estimator_state(x, u_next, d, estimate, SCALAR)}
        for key, components in updates.items():
            state[key][:] = components
        return float(v)

    def planner(self, x_limit: float) -> Any:
        return None

    def planned(
        self, obs: dict[str, Any], x: np.ndarray, u: np.ndarray, d: np.ndarray, plan: np.ndarray, primed: np.ndarray, model: Any
    ) -> np.ndarray:
        out = self.network(features(obs, x, u, d, self.facts.n, self.network.inputs))
        if self.network.output == "command":
            self._command = out
            return u[None, :]
        return np.clip(u + out, self.u_low, self.u_high)[None, :]

    def invert(self, u_d: Any, u: Any, v_prev: Any, xp: Any = np) -> Any:
        if self.network.output == "command":
            return xp.clip(self._command, -self.facts.v_max, self.facts.v_max)
        return super().invert(u_d, u, v_prev, xp)


def make_ampc(env: Any, network: Network, deadband: float = 0.0) -> ApproximateMPC:
    """The learned policy for ``env`` (any env of the network's task: single, batched, SB3 ``VecEnv``).

    :param env: the env it will act on.
    :param network: the trained planner.
    :param deadband: the inverse's deadband (``nmpc``'s constant): the change of the planned output
        below which the command is held in the gap (:func:`choose_deadband`).
    """
    from baselines.factory import _single_env, nominal_model, preset_constants
    from baselines.presets import mpc_at_period

    facts = EnvFacts.of(env)
    if not math.isclose(facts.dt, network.dt, rel_tol=1e-9):
        raise ValueError(f"dt: this ampc network was trained at dt = {network.dt} s and acts only at that period, got an env of dt = {facts.dt}")
    constants = dataclasses.replace(mpc_at_period(preset_constants("nmpc", facts.task), facts.dt, set()), deadband=float(deadband))
    policy = ApproximateMPC(facts, constants, *nominal_model(env), x_limit=float(_single_env(env).x_limit), network=network)
    policy.follow_episodes(env)
    return policy


class LoadedApproximateMPC:
    """A trained ``ampc`` as :func:`agents.load_pretrained` gives it: built for each env it meets (the
    policy of :func:`make_ampc` on the env's batch size), with SB3's ``predict``.

    :param network: the planner.
    :param task: the task's base id.
    :param metadata: the run's metadata.
    """

    def __init__(self, network: Network, task: str, metadata: dict[str, Any]) -> None:
        self.network, self.task, self.metadata = network, task, metadata
        self._policies: dict[int, ApproximateMPC] = {}

    def for_env(self, env: Any) -> ApproximateMPC:
        """The policy for ``env``."""
        return make_ampc(env, self.network, self.metadata.get("deadband", 0.0))

    def _policy(self, rows: int) -> ApproximateMPC:
        if rows not in self._policies:
            import gymnasium as gym

            env = gym.make(self.task) if rows == 0 else gym.make_vec(self.task, num_envs=rows, vectorization_mode="vector_entry_point")
            policy = make_ampc(env, self.network, self.metadata.get("deadband", 0.0))
            policy.follow_episodes(None)
            self._policies[rows] = policy
        return self._policies[rows]

    def reset(self) -> None:
        """Start every row afresh."""
        for policy in self._policies.values():
            policy.reset()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """The command for an observation ``(obs_dim,)`` or a batch ``(N, obs_dim)`` of the task's env."""
        obs = np.asarray(observation)
        return self._policy(0 if obs.ndim == 1 else obs.shape[0]).predict(obs, episode_start=episode_start)


def load_ampc(folder: str | Path) -> LoadedApproximateMPC:
    """The ``ampc`` model folder ``folder`` (written by :func:`train_ampc`).

    :param folder: the folder.
    :raises FileNotFoundError: if it holds no network.
    """
    folder = Path(folder)
    if not (folder / NETWORK_FILE).is_file():
        raise FileNotFoundError(f"{folder} holds no {NETWORK_FILE}: not an ampc model folder (written by backlash train --algo ampc)")
    metadata = json.loads((folder / METADATA_FILE).read_text())
    return LoadedApproximateMPC(Network.read(folder / NETWORK_FILE), metadata["task"], metadata)


#: The inverse's deadbands :func:`choose_deadband` tries, smallest first (units of the actuator's output).
DEADBANDS = (0.0, 0.02, 0.05, 0.1, 0.2)


#: Its rule: the smallest deadband whose validation median tv_rate is at most this multiple of
#: ``scheme1_aw``'s on the validation list (below the 1.5 of the target of a policy that holds
#: everywhere, since another list's figures differ from the validation list's).
ACTIVITY_MARGIN = 1.4


def choose_deadband(folder: str | Path) -> dict[str, Any]:
    """Choose the inverse's deadband of a trained ``ampc`` on the validation list, by a rule fixed
    before any other list was scored: the smallest of :data:`DEADBANDS` that diverges on no
    validation scenario and whose median tv_rate is at most :data:`ACTIVITY_MARGIN` times
    ``scheme1_aw``'s there (a deadband holds ``v`` in the gap while the planned output moves less
    than it, which trades a little accuracy for less chattering); the largest if none does. Writes
    ``deadband`` and every candidate's figures (``deadband_choice``) into the metadata.

    :param folder: a model folder of :func:`train_ampc`.
    :return: the metadata written.
    """
    import gymnasium as gym

    from agents.training.model_selection import score_policies, score_policy
    from baselines import make_policy

    folder = Path(folder)
    metadata = json.loads((folder / METADATA_FILE).read_text())
    task, network = metadata["task"], Network.read(folder / NETWORK_FILE)
    reference = score_policy(make_policy("scheme1_aw", gym.make_vec(task, num_envs=1, vectorization_mode="vector_entry_point")), task)
    candidates = [LoadedApproximateMPC(network, task, {"deadband": band}) for band in DEADBANDS]
    figures = score_policies(candidates, task)
    bound = ACTIVITY_MARGIN * reference["tv_rate_median"]
    chosen = next((band for band, f in zip(DEADBANDS, figures) if f["diverged_rate"] == 0.0 and f["tv_rate_median"] <= bound), DEADBANDS[-1])
    metadata["deadband"] = chosen
    metadata["deadband_choice"] = {
        "rule": f"smallest deadband with no divergence and validation tv_rate <= {ACTIVITY_MARGIN} x scheme1_aw's",
        "scheme1_aw": {key: float(value) for key, value in reference.items()},
        "candidates": [{"deadband": band, **{key: float(value) for key, value in f.items()}} for band, f in zip(DEADBANDS, figures)],
    }
    (folder / METADATA_FILE).write_text(json.dumps(metadata, indent=1) + "\n")
    return metadata


def record_fingerprint(folder: str | Path, commit: str | None = None) -> dict[str, Any]:
    """Complete a model folder's metadata with what every shipped agent carries: the benchmark's
    fields (``env_kwargs``, ``selected`` on the validation list, the commit and the versions), the
    selected network's paper-scenario metrics and their rounding band, and its probe
    (:mod:`agents.common.fingerprint`, as SB3's runs record them). Idempotent: the fields are derived
    from the folder's network and its rounds, nothing else.

    :param folder: a folder with ``network.npz`` and the metadata of :func:`train_ampc`.
    :param commit: the commit the network was trained at (default: the metadata's, else this checkout's).
    :return: the metadata written.
    """
    import platform

    import gymnasium as gym

    import backlash_envs
    from agents.common.fingerprint import make_probe, paper_episode, rounding_band, write_probe

    folder = Path(folder)
    metadata = json.loads((folder / METADATA_FILE).read_text())
    policy = load_ampc(folder)
    observations, metrics = paper_episode(policy, metadata["task"])
    versions = {
        "python": platform.python_version(),
        "backlash_envs": backlash_envs.__version__,
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
    }
    metadata |= {
        "env_kwargs": {},
        "selected": {"split": "validation", "round": metadata["selected_round"], **metadata["validation"]},
        "commit": commit or metadata.get("commit") or current_commit(),
        "versions": versions,
        "evaluation": {"scenario": "paper", "env_id": metadata["task"], "seed": 0, **metrics},
        "evaluation_band": rounding_band(policy, metadata["task"]),
    }
    write_probe(folder, make_probe(policy, observations))
    metadata = json_ready(metadata)  # JSON has no NaN: an undefined metric is null
    (folder / METADATA_FILE).write_text(json.dumps(metadata, indent=1) + "\n")
    return metadata
