"""``ampc``: an approximate MPC, learned by imitating ``nmpc`` with DAgger (Ross et al., AISTATS 2011).

The learned policy is ``nmpc`` with its planner replaced by a network: the same estimator of the
actuator's output ``u_hat`` (the nominal backlash followed through the commands given) and of the
input disturbance ``d`` (offset-free), the same inverse of the nominal backlash from the planned
output to the command ``v``; where ``nmpc`` solves its horizon's least squares each period, the
network maps ``(x, y_r, y_r', ..., y_r^(n), u_hat, d)`` to the plan's first output ``u_d``. So it
knows what ``nmpc`` knows, the nominal model, and no more; it is told the commands in flight
through ``u_hat``, which a feed-forward agent on one observation cannot see.

Training (:func:`train`): round 0 rolls ``nmpc`` out on the ``Randomized`` task and records, each
period, the features and the planner's first output; each later round rolls the current network
out (a share ``beta`` of the rows' periods left to the teacher), with ``nmpc`` shadowing it on the
same states (its estimator fed the commands actually given), and adds those labels; the network is
fitted again on everything gathered. Every round's network is scored on the validation list and
the best one is kept, as the other agents' model selection does. No out-of-distribution split is
used anywhere.

A model folder holds ``network.npz`` (the weights, the features' and output's scaling) and
``metadata.json``; :func:`load` makes the policy for any env of the task.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.rl.model_files import METADATA_FILE, NETWORK_FILE, current_commit, json_ready
from backlash_envs.actuator import backlash_update, inverse_command
from backlash_envs.array_ops import SCALAR
from backlash_envs.integrators import rk4_hold
from backlash_envs.registration import randomized_id
from baselines.nmpc import NMPC
from baselines.policy import ONE_ROW, EnvFacts

#: The family's name, wherever a policy is named.
NAME = "ampc"


#: What the network reads: ``estimates`` (the default: the estimated output and input disturbance)
#: or ``observation`` (``v_prev`` instead, the observation alone; an ablation).
INPUTS = ("estimates", "observation")
#: What it gives: ``plan`` (the default: the planned output, through nmpc's inverse) or ``command``
#: (``v`` itself, as an agent on one observation gives it; an ablation).
OUTPUTS = ("plan", "command")


def features(obs: dict[str, Any], x: np.ndarray, u: np.ndarray, d: np.ndarray, n: int, inputs: str = "estimates") -> np.ndarray:
    """The network's inputs, ``(rows, F)``: the tracking errors ``x1 - y_r`` (and ``x2 - y_r'`` for
    ``n >= 2``), the states, the reference's derivatives, then the estimated output and the input
    disturbance (``inputs="estimates"``: ``F = 2 n + 5``) or the last command ``v_prev``
    (``"observation"``: ``F = 2 n + 4``).

    :param obs: the observation's entries by name (floats or arrays over the rows).
    :param x: the states, ``(n, rows)``.
    :param u: the estimated actuator output, ``(rows,)``.
    :param d: the input disturbance, ``(rows,)``.
    :param n: the plant's order.
    :param inputs: one of :data:`INPUTS`.
    """
    rows = x.shape[1]

    def entry(name: str) -> np.ndarray:
        return np.broadcast_to(np.asarray(obs[name], dtype=np.float64), (rows,))

    reference = [entry("yr")] + [entry(f"yr_d{k}") for k in range(1, n + 1)]
    errors = [x[0] - reference[0], x[1] - reference[1]] if n >= 2 else [x[0] - reference[0]]
    tail = [u, d] if inputs == "estimates" else [entry("v_prev")]
    return np.stack([*errors, *x, *reference, *tail], axis=1)


class Network:
    """A multilayer perceptron in NumPy, ``tanh`` between its layers: scaled inputs in, ``u_d - u_hat``
    (or ``v``, with ``output="command"``) out, rescaled.

    :param weights: per layer ``(inputs, outputs)``.
    :param biases: per layer ``(outputs,)``.
    :param mean: the features' mean.
    :param scale: the features' standard deviation.
    :param out_scale: the output's scale.
    :param inputs: what it reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    :param dt: the control period it was trained at, s.
    """

    def __init__(
        self,
        weights: list[np.ndarray],
        biases: list[np.ndarray],
        mean: np.ndarray,
        scale: np.ndarray,
        out_scale: float,
        inputs: str = "estimates",
        output: str = "plan",
        dt: float = 0.01,
    ) -> None:
        self.weights = [np.asarray(w, dtype=np.float64) for w in weights]
        self.biases = [np.asarray(b, dtype=np.float64) for b in biases]
        self.mean, self.scale, self.out_scale = np.asarray(mean, dtype=np.float64), np.asarray(scale, dtype=np.float64), float(out_scale)
        self.inputs, self.output, self.dt = inputs, output, float(dt)
        # :meth:`one`'s buffers, made at its first call.
        self._first: np.ndarray = np.zeros(0)
        self._layers: list[tuple[np.ndarray, np.ndarray, np.ndarray, bool]] | None = None

    def __call__(self, inputs: np.ndarray) -> np.ndarray:
        """The outputs ``(rows,)`` of the features ``(rows, F)``."""
        h = (inputs - self.mean) / self.scale
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w + b
            if i < last:
                h = np.tanh(h)
        return h[:, 0] * self.out_scale

    def one(self, inputs: np.ndarray) -> float:
        """The output for one row of features ``(F,)``, as a float (:meth:`__call__` on a row), into
        buffers of its own: on one row, NumPy's allocations cost more than the arithmetic."""
        if self._layers is None:
            last = len(self.weights) - 1
            self._first = np.empty(self.mean.shape)
            self._layers = [(w, b, np.empty(w.shape[1]), i < last) for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True))]
        h = np.divide(np.subtract(inputs, self.mean, out=self._first), self.scale, out=self._first)
        for w, b, buffer, hidden in self._layers:
            h = np.add(np.dot(h, w, out=buffer), b, out=buffer)
            if hidden:
                np.tanh(h, out=h)
        return float(h[0]) * self.out_scale

    def save(self, path: Path) -> None:
        """Write the network to ``path`` (``.npz``)."""
        arrays: dict[str, Any] = {f"w{i}": w for i, w in enumerate(self.weights)} | {f"b{i}": b for i, b in enumerate(self.biases)}
        arrays |= {"inputs": np.array(self.inputs), "output": np.array(self.output), "dt": np.array(self.dt)}
        np.savez(path, mean=self.mean, scale=self.scale, out_scale=np.array(self.out_scale), **arrays)

    @classmethod
    def read(cls, path: Path) -> Network:
        """The network written to ``path`` by :meth:`save`."""
        with np.load(path) as data:
            layers = sum(1 for key in data.files if key.startswith("w"))
            return cls(
                [data[f"w{i}"] for i in range(layers)],
                [data[f"b{i}"] for i in range(layers)],
                data["mean"],
                data["scale"],
                float(data["out_scale"]),
                str(data["inputs"]),
                str(data["output"]),
                float(data["dt"]),
            )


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
        self._command = np.zeros(0)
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
        # One observation, on floats: nmpc's estimator, the network and nmpc's inverse, the same
        # steps as the batched path (NMPC.control) without its arrays, which cost more than the work.
        n, dt, b = self.facts.n, self.facts.dt, self.backlash
        u, v_prev, d = state["u"][0], state["v"][0], state["d"][0]
        if state["primed"][0] > 0.0:
            d = d + self.constants.d_gain * (x[-1] - state["x_pred"][-1]) / (self.plant.input_gain * dt)
        errors = [x[0] - reference[0], x[1] - reference[1]] if n >= 2 else [x[0] - reference[0]]
        tail = [u, d] if self.network.inputs == "estimates" else [v_obs]
        out = self.network.one(np.array([*errors, *x, *reference, *tail]))
        if self.network.output == "command":
            v = min(max(out, -self.facts.v_max), self.facts.v_max)
        else:
            u_d = min(max(u + out, self.u_low), self.u_high)
            bound = self.facts.v_max
            v = min(max(inverse_command(u_d, u, v_prev, b.m_l, b.m_r, b.b_l, b.b_r, self.constants.deadband, SCALAR), -bound), bound)
            state["plan"][0] = u_d
        u_next = backlash_update(u, v, b.m_l, b.m_r, b.b_l, b.b_r, SCALAR)
        state["u"][0], state["v"][0], state["d"][0], state["primed"][0] = u_next, v, d, 1.0
        state["x_pred"][:] = rk4_hold(self.plant, x, u_next + d, dt, self.substeps, SCALAR)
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

    def invert(self, u_d: np.ndarray, u: np.ndarray, v_prev: np.ndarray) -> np.ndarray:
        if self.network.output == "command":
            return np.clip(self._command, -self.facts.v_max, self.facts.v_max)
        return super().invert(u_d, u, v_prev)


class Shadowed(NMPC):
    """``nmpc`` as DAgger's teacher: each period it plans, records ``(features, its label)`` (its first
    planned output less ``u_hat``, or its command ``v`` with ``output="command"``) and then applies the
    learner's output on the rows not left to it (each row's period is the teacher's with probability
    ``beta``), so that its estimator follows the commands actually given.

    :param learner: the current network, or ``None`` (the teacher acts everywhere).
    :param beta: the share of periods the teacher acts in.
    :param rng: the generator of the mixture's draws.
    :param inputs: what the network reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    """

    def __init__(
        self,
        *args: Any,
        learner: Network | None,
        beta: float,
        rng: np.random.Generator,
        inputs: str = "estimates",
        output: str = "plan",
        **kwargs: Any,
    ) -> None:
        self.learner, self.beta, self.rng, self.kind = learner, beta, rng, (inputs, output)
        self.inputs: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        # This period's teacher output, the rows it acts in, and the learner's outputs (``None`` without one).
        self._first, self._teacher = np.zeros(0), np.zeros(0, dtype=bool)
        self._mine: np.ndarray | None = None
        super().__init__(*args, **kwargs)

    def required_entries(self) -> list[str]:
        return super().required_entries() + (["v_prev"] if self.kind[0] == "observation" else [])

    def planned(
        self, obs: dict[str, Any], x: np.ndarray, u: np.ndarray, d: np.ndarray, plan: np.ndarray, primed: np.ndarray, model: Any
    ) -> np.ndarray:
        try:
            plan = super().planned(obs, x, u, d, plan, primed, model)
        except np.linalg.LinAlgError:  # a singular step somewhere in the batch: row by row, no label where it fails
            plan = np.column_stack([self._row_plan(obs, x, u, d, plan, primed, model, i) for i in range(x.shape[1])])
        inputs = features(obs, x, u, d, self.facts.n, self.kind[0])
        self.inputs.append(inputs.astype(np.float32))
        self._first = plan[0].copy()
        self._teacher = np.ones(x.shape[1], dtype=bool) if self.learner is None else (self.rng.random(x.shape[1]) < self.beta) & np.isfinite(plan[0])
        self._mine = None if self.learner is None else self.learner(inputs)
        if self.kind[1] == "plan":
            self.labels.append((plan[0] - u).astype(np.float32))
            if self._mine is not None:
                plan = plan.copy()
                plan[0] = np.where(self._teacher, plan[0], np.clip(u + self._mine, self.u_low, self.u_high))
        return np.where(np.isfinite(plan), plan, u)

    def invert(self, u_d: np.ndarray, u: np.ndarray, v_prev: np.ndarray) -> np.ndarray:
        v = super().invert(u_d, u, v_prev)
        if self.kind[1] == "command":  # the teacher's command is the label; the learner's is applied where it acts
            self.labels.append(np.where(np.isfinite(self._first), v, np.nan).astype(np.float32))
            if self._mine is not None:
                v = np.where(self._teacher, v, np.clip(self._mine, -self.facts.v_max, self.facts.v_max))
        return v

    def _row_plan(
        self, obs: dict[str, Any], x: np.ndarray, u: np.ndarray, d: np.ndarray, plan: np.ndarray, primed: np.ndarray, model: Any, i: int
    ) -> np.ndarray:
        # Row ``i``'s plan alone, or the shifted last plan with a first output of NaN (no label) where its step is singular.
        row = slice(i, i + 1)
        entries = {name: np.atleast_1d(value)[row] if np.ndim(value) else value for name, value in obs.items()}
        try:
            return super().planned(entries, x[:, row], u[row], d[row], plan[:, row], primed[row], tuple(m[:, row] for m in model))[:, 0]
        except np.linalg.LinAlgError:
            return np.concatenate([[np.nan], plan[2:, i], plan[-1:, i]])


def make_teacher(
    envs: Any, learner: Network | None, beta: float, rng: np.random.Generator, inputs: str = "estimates", output: str = "plan"
) -> Shadowed:
    """DAgger's teacher for ``envs``: ``nmpc`` with its preset, shadowing ``learner`` (:class:`Shadowed`).

    :param envs: the env it acts on.
    :param learner: the current network, or ``None``.
    :param beta: the teacher's share of the periods.
    :param rng: the mixture's generator.
    :param inputs: what the network reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    """
    from baselines.factory import _single_env, nominal_model, preset_constants

    facts = EnvFacts.of(envs)
    constants = preset_constants("nmpc", facts.task)
    teacher = Shadowed(
        facts,
        constants,
        *nominal_model(envs),
        x_limit=float(_single_env(envs).x_limit),
        learner=learner,
        beta=beta,
        rng=rng,
        inputs=inputs,
        output=output,
    )
    teacher.follow_episodes(envs)
    return teacher


def make(env: Any, network: Network, deadband: float = 0.0) -> ApproximateMPC:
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
    policy of :func:`make` on the env's batch size), with SB3's ``predict``.

    :param network: the planner.
    :param task: the task's base id.
    :param metadata: the run's metadata.
    """

    def __init__(self, network: Network, task: str, metadata: dict[str, Any]) -> None:
        self.network, self.task, self.metadata = network, task, metadata
        self._policies: dict[int, ApproximateMPC] = {}

    def for_env(self, env: Any) -> ApproximateMPC:
        """The policy for ``env``."""
        return make(env, self.network, self.metadata.get("deadband", 0.0))

    def _policy(self, rows: int) -> ApproximateMPC:
        if rows not in self._policies:
            import gymnasium as gym

            env = gym.make(self.task) if rows == 0 else gym.make_vec(self.task, num_envs=rows, vectorization_mode="vector_entry_point")
            policy = make(env, self.network, self.metadata.get("deadband", 0.0))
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


def load(folder: str | Path) -> LoadedApproximateMPC:
    """The ``ampc`` model folder ``folder`` (written by :func:`train`).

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

    :param folder: a model folder of :func:`train`.
    :return: the metadata written.
    """
    import gymnasium as gym

    from agents.rl.model_selection import score_policies, score_policy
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
    (:mod:`agents.rl.fingerprint`, as SB3's runs record them). Idempotent: the fields are derived
    from the folder's network and its rounds, nothing else.

    :param folder: a folder with ``network.npz`` and the metadata of :func:`train`.
    :param commit: the commit the network was trained at (default: the metadata's, else this checkout's).
    :return: the metadata written.
    """
    import platform

    import gymnasium as gym

    import backlash_envs
    from agents.rl.fingerprint import make_probe, paper_episode, rounding_band, write_probe

    folder = Path(folder)
    metadata = json.loads((folder / METADATA_FILE).read_text())
    policy = load(folder)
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


def fit(data: np.ndarray, labels: np.ndarray, seed: int, hidden: tuple[int, ...], epochs: int, start: Network | None = None, **kinds: Any) -> Network:
    """A network fitted to ``labels`` by Adam on the mean squared error (torch, then NumPy weights).

    :param data: the features, ``(samples, F)``.
    :param labels: ``u_d - u_hat`` (or ``v``), ``(samples,)``.
    :param seed: torch's seed.
    :param hidden: the hidden layers' widths.
    :param epochs: passes over the data.
    :param start: the weights to start from (the last round's), or ``None``.
    :param kinds: :class:`Network`'s ``inputs``, ``output`` and ``dt``.
    """
    import torch

    from agents.rl.agent_policy import one_torch_thread

    with one_torch_thread():
        return _fit(torch, data, labels, seed, hidden, epochs, start, kinds)


def _fit(
    torch: Any, inputs: np.ndarray, labels: np.ndarray, seed: int, hidden: tuple[int, ...], epochs: int, start: Network | None, kinds: dict[str, Any]
) -> Network:
    torch.manual_seed(seed)
    mean, scale = (start.mean, start.scale) if start is not None else (inputs.mean(axis=0), inputs.std(axis=0) + 1e-6)
    out_scale = start.out_scale if start is not None else float(labels.std() + 1e-9)
    sizes = [inputs.shape[1], *hidden, 1]
    layers: list[Any] = []
    for i in range(len(sizes) - 1):
        layers.append(torch.nn.Linear(sizes[i], sizes[i + 1], dtype=torch.float64))
        if i < len(sizes) - 2:
            layers.append(torch.nn.Tanh())
    model = torch.nn.Sequential(*layers)
    if start is not None:
        with torch.no_grad():
            for layer, w, b in zip(model[::2], start.weights, start.biases, strict=True):
                layer.weight.copy_(torch.as_tensor(w.T))
                layer.bias.copy_(torch.as_tensor(b))
    x = torch.as_tensor((inputs - mean) / scale, dtype=torch.float64)
    y = torch.as_tensor(labels / out_scale, dtype=torch.float64)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=epochs)
    batch = 2048
    generator = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=generator)
        for k in range(0, len(x), batch):
            index = order[k : k + batch]
            loss = torch.mean((model(x[index])[:, 0] - y[index]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        schedule.step()
    linear = list(model[::2])
    weights = [layer.weight.detach().numpy().T.copy() for layer in linear]
    return Network(weights, [layer.bias.detach().numpy().copy() for layer in linear], mean, scale, out_scale, **kinds)


def gather(
    env_id: str, seeds: list[int], learner: Network | None, beta: float, rng: np.random.Generator, inputs: str = "estimates", output: str = "plan"
) -> tuple[np.ndarray, np.ndarray, float]:
    """One round's data: ``nmpc`` shadowing the learner (or acting alone) on one episode per seed of
    the ``Randomized`` task.

    :param env_id: the task's base id.
    :param seeds: reset seeds (training seeds, below ``2**31``).
    :param learner: the current network, or ``None``.
    :param beta: the teacher's share of the periods.
    :param rng: the mixture's generator.
    :param inputs: what the network reads (:data:`INPUTS`).
    :param output: what it gives (:data:`OUTPUTS`).
    :return: features, labels, and the share of episodes that diverged.
    """
    import gymnasium as gym

    from backlash_envs.rollout import run_batch

    envs = gym.make_vec(randomized_id(env_id), num_envs=len(seeds), vectorization_mode="vector_entry_point")
    teacher = make_teacher(envs, learner, beta, rng, inputs, output)
    trajectory, _ = run_batch(envs, teacher, seeds)
    steps = trajectory["length"]
    data, labels = np.stack(teacher.inputs), np.stack(teacher.labels)  # (T, rows, F), (T, rows)
    alive = np.arange(len(data))[:, None] < (steps[None, :] - 1)  # the periods of each row's own episode
    alive &= np.isfinite(labels)  # a period whose plan failed has no label
    return data[alive], labels[alive], float(trajectory["diverged"].mean())


#: The settings :func:`train` takes from ``agents/hyperparams/ampc.yml``, per task.
SETTINGS = ("rounds", "episodes", "beta", "hidden", "epochs", "inputs", "output")


def check_settings(rounds: int, episodes: int, beta: float, hidden: tuple[int, ...], epochs: int, inputs: str, output: str) -> None:
    """Refuse a training setting out of its range, in one line that names it.

    :raises ValueError: naming the setting and its range.
    """
    for name, value, low in (("rounds", rounds, 0), ("episodes", episodes, 1), ("epochs", epochs, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if isinstance(beta, bool) or not isinstance(beta, (int, float)) or not 0.0 <= beta <= 1.0:
        raise ValueError(f"beta must be a number in [0, 1] (the teacher's share of the periods), got {beta!r}")
    if not hidden or any(isinstance(width, bool) or not isinstance(width, (int, np.integer)) or width < 1 for width in hidden):
        raise ValueError(f"hidden must list one or more layer widths, each an integer >= 1, got {list(hidden)!r}")
    if inputs not in INPUTS:
        raise ValueError(f"inputs must be one of {', '.join(INPUTS)}, got {inputs!r}")
    if output not in OUTPUTS:
        raise ValueError(f"output must be one of {', '.join(OUTPUTS)}, got {output!r}")


def task_settings(env_id: str, path: str | Path | None = None) -> dict[str, Any]:
    """The training settings of ``env_id``'s task from ``agents/hyperparams/ampc.yml`` (or ``path``).

    :param env_id: a task's base or ``Randomized`` id.
    :param path: a YAML file of one's own, of the same layout.
    :raises ValueError: if the file does not set the task up, or names an unknown setting.
    """
    import yaml

    from agents.rl.config import HYPERPARAMS_DIR
    from backlash_envs.registration import base_env_id

    source = Path(path) if path is not None else HYPERPARAMS_DIR / f"{NAME}.yml"
    task = base_env_id(env_id)
    settings = (yaml.safe_load(source.read_text()) or {}).get(task)
    if settings is None:
        raise ValueError(f"{source} sets no {NAME} up for {task}")
    unknown = sorted(set(settings) - set(SETTINGS))
    if unknown:
        raise ValueError(f"{source}: unknown {NAME} settings {unknown} for {task}; valid: {list(SETTINGS)}")
    return {**settings, "hidden": tuple(settings["hidden"])} if isinstance(settings.get("hidden"), list) else dict(settings)


def train_grid(
    env_id: str, seeds: list[int], out: str | Path, hyperparams: str | Path | None = None, command: str | None = None
) -> list[dict[str, Any]]:
    """``backlash train --algo ampc``: one run per seed into ``out/seed<k>``; a seed whose folder holds
    a network already is skipped.

    :param env_id: a task's base or ``Randomized`` id.
    :param seeds: the training seeds.
    :param out: the grid's folder.
    :param hyperparams: a settings file of one's own (default ``agents/hyperparams/ampc.yml``).
    :param command: the command line, kept in each run's metadata.
    :return: per seed ``seed``, ``out``, ``skipped`` and ``wall_time_s``.
    """
    from backlash_envs.suites import check_training_seed

    settings = task_settings(env_id, hyperparams)
    results = []
    for seed in seeds:
        check_training_seed(seed)
    for seed in seeds:
        folder = Path(out) / f"seed{seed}"
        if (folder / NETWORK_FILE).is_file():
            results.append({"seed": seed, "out": str(folder), "skipped": True, "wall_time_s": 0.0})
            continue
        begun = time.perf_counter()
        train(env_id, seed, folder, **settings, command=command)
        results.append({"seed": seed, "out": str(folder), "skipped": False, "wall_time_s": round(time.perf_counter() - begun, 1)})
    return results


def train(
    env_id: str,
    seed: int,
    out: str | Path,
    rounds: int = 4,
    episodes: int = 64,
    beta: float = 0.5,
    hidden: tuple[int, ...] = (128, 128),
    epochs: int = 30,
    validation_count: int | None = None,
    log: Any = print,
    command: str | None = None,
    inputs: str = "estimates",
    output: str = "plan",
) -> dict[str, Any]:
    """Train one ``ampc`` by DAgger (module docstring) and write its model folder to ``out``.

    :param env_id: a task's base or ``Randomized`` id.
    :param seed: the training seed (its episodes' reset seeds and the networks' initialisation).
    :param out: the model folder.
    :param rounds: DAgger rounds after the teacher's own (round 0).
    :param episodes: episodes gathered per round.
    :param beta: the teacher's share of the periods in the learner's rounds.
    :param hidden: the hidden layers' widths.
    :param epochs: passes over the data per round.
    :param validation_count: validation scenarios per round (default: the whole list).
    :param log: where each round's line goes.
    :param command: the command line, kept in the metadata.
    :param inputs: what the network reads (:data:`INPUTS`; ``observation``: an ablation).
    :param output: what it gives (:data:`OUTPUTS`; ``command``: an ablation).
    :return: the metadata written (the rounds' validation figures included).
    :raises ValueError: on a setting out of its range.
    """
    import gymnasium as gym

    from agents.rl.model_selection import score_policy
    from backlash_envs.registration import base_env_id
    from backlash_envs.suites import TRAINING_SEED_LIMIT, check_training_seed

    task = base_env_id(env_id)
    seed = check_training_seed(seed)
    check_settings(rounds, episodes, beta, hidden, epochs, inputs, output)
    dt = EnvFacts.of(gym.make(task)).dt
    rng = np.random.default_rng([seed, 0x41AC])
    out = Path(out)
    partial = out.with_name(out.name + ".partial")
    partial.mkdir(parents=True, exist_ok=True)
    data, labels, network, curve, best = None, None, None, [], None
    begun = time.perf_counter()
    for round_ in range(rounds + 1):
        seeds = [int(s) for s in rng.integers(0, TRAINING_SEED_LIMIT, size=episodes)]
        clock = [time.perf_counter()]
        new_inputs, new_labels, diverged = gather(task, seeds, network, 1.0 if network is None else beta, rng, inputs, output)
        data = new_inputs if data is None else np.concatenate([data, new_inputs])
        labels = new_labels if labels is None else np.concatenate([labels, new_labels])
        clock.append(time.perf_counter())
        network = fit(
            data.astype(np.float64), labels.astype(np.float64), seed * 100 + round_, hidden, epochs, network, inputs=inputs, output=output, dt=dt
        )
        clock.append(time.perf_counter())
        figures = score_policy(LoadedApproximateMPC(network, task, {}), task, validation_count)
        clock.append(time.perf_counter())
        gathering, fitting, scoring = np.diff(clock)
        point = {"round": round_, "samples": len(labels), "gather_diverged": diverged, **figures, "seconds": clock[-1] - begun}
        curve.append(point)
        log(
            f"ampc {task} seed {seed} round {round_}: {len(labels):,} samples, validation rmse_ss IQM {figures['rmse_ss_iqm']:.3g}, "
            f"diverged {figures['diverged_rate']:.2f}; gather {gathering:.0f} s, fit {fitting:.0f} s, score {scoring:.0f} s"
        )
        if best is None or (figures["diverged_rate"], figures["rmse_ss_iqm"]) < (best[1]["diverged_rate"], best[1]["rmse_ss_iqm"]):
            best = (network, figures, round_)
    assert best is not None
    best[0].save(partial / NETWORK_FILE)
    metadata = {
        "algo": NAME,
        "task": task,
        "env_id": randomized_id(task),  # what it trained on, whichever id it was given
        "seed": seed,
        "teacher": "nmpc",
        "command": command,
        "wall_time_s": round(time.perf_counter() - begun, 1),
        "settings": {
            "rounds": rounds,
            "episodes": episodes,
            "beta": beta,
            "hidden": list(hidden),
            "epochs": epochs,
            "inputs": inputs,
            "output": output,
        },
        "selected_round": best[2],
        "validation": best[1],
        "curve": curve,
    }
    (partial / METADATA_FILE).write_text(json.dumps(metadata, indent=1) + "\n")
    choose_deadband(partial)
    metadata = record_fingerprint(partial)
    if out.exists():
        import shutil

        shutil.rmtree(out)
    partial.rename(out)  # the folder appears whole, or not at all
    return metadata
