"""Hyperparameters from ``agents/hyperparams/<algo>.yml`` (RL Zoo's format, keyed by env id)."""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.common.backends import BACKENDS, Backend, check_backend
from agents.common.names import AGENT_NAMES as AGENT_NAMES  # re-exported: the names live where nothing is imported
from agents.common.names import ALGOS as ALGOS
from agents.common.names import RESIDUAL_AGENTS as RESIDUAL_AGENTS
from agents.common.names import SUPERVISED_AGENTS as SUPERVISED_AGENTS
from agents.methods.residual import DEFAULT_SCALE
from backlash_envs.checks import check_choice, check_positive
from backlash_envs.registration import ALL_ENV_IDS

HYPERPARAMS_DIR = Path(__file__).resolve().parents[1] / "hyperparams"

#: The training library of an algorithm whose settings name none (a file's ``backend`` key, or
#: ``--backend``, chooses otherwise): SAC trains on SBX (JAX, :mod:`agents.training.sbx_backend`), a
#: residual agent and everything else on SB3. The files stay RL Zoo's, which knows no ``backend``.
DEFAULT_BACKENDS = {"sac": "sbx"}

#: Keys of RL Zoo's format that describe the run rather than the algorithm.
RUN_KEYS = {
    "n_envs",
    "n_timesteps",
    "policy",
    "normalize",
    "env_wrapper",
    "env_kwargs",
    "noise_type",
    "noise_std",
    "validation_interval",
    "validation_scenarios",
    "validation_tv_bound",
    "residual",
    "residual_scale",
    "backend",
}


@dataclass(frozen=True)
class TrainingConfig:
    """One algorithm's settings for one env.

    :param algo: ``ppo``, ``sac`` or ``td3``.
    :param env_id: the env.
    :param n_envs: parallel envs.
    :param n_timesteps: the default budget.
    :param policy: SB3's policy name.
    :param normalize: ``VecNormalize`` keywords.
    :param env_kwargs: keywords for ``gym.make``.
    :param algo_kwargs: keywords for the algorithm's constructor.
    :param validation_interval: env steps between validation points (``None``: a tenth of the budget, at least 2048).
    :param validation_scenarios: validation scenarios per point (``None``: the whole list).
    :param validation_tv_bound: the model kept is the most accurate validation point whose median
        tv_rate (1/s) is within this bound, a point past it only if none is (``None``: no bound).
    :param residual: the base policy of a residual agent (:mod:`agents.methods.residual`), or ``None``.
    :param residual_scale: the residual correction's bound.
    :param backend: the training path, ``sb3`` (torch), ``sbx`` (JAX updates; :mod:`agents.training.sbx_backend`)
        or ``jax`` (the compiled loop; :mod:`agents.compiled`).
    """

    algo: str
    env_id: str
    n_envs: int
    n_timesteps: int
    policy: str
    normalize: dict[str, Any] | None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    validation_interval: int | None = None
    validation_scenarios: int | None = None
    validation_tv_bound: float | None = None
    residual: str | None = None
    residual_scale: float = DEFAULT_SCALE
    backend: str = "sb3"

    @property
    def path(self) -> Backend:
        """The training path of :attr:`backend` (:data:`~agents.common.backends.BACKENDS`)."""
        return BACKENDS[self.backend]


def check_agent_name(name: str) -> str:
    """Return ``name`` if it is one of :data:`AGENT_NAMES` (an algo or a residual agent).

    :param name: the name to check.
    :raises ValueError: listing the valid ones otherwise.
    """
    return check_choice("agent", name, AGENT_NAMES)


def check_algo(algo: str) -> str:
    """Return ``algo`` if it is one of :data:`ALGOS`.

    :param algo: the name to check.
    :raises ValueError: listing the valid ones otherwise.
    """
    return check_choice("algo", algo, ALGOS)


def load_config(
    algo: str,
    env_id: str,
    path: str | Path | None = None,
    residual: str | None = None,
    residual_scale: float | None = None,
    backend: str | None = None,
) -> TrainingConfig:
    """Read the settings of ``algo`` for ``env_id``.

    :param algo: ``ppo``, ``sac`` or ``td3``.
    :param env_id: a registered env id (base or randomised).
    :param path: a YAML file to read instead of ``agents/hyperparams/<algo>.yml``
        (``residual_<algo>.yml`` for a residual agent).
    :param residual: train a residual agent on top of this baseline (overrides the file's ``residual``).
    :param residual_scale: the residual correction's bound (overrides the file's ``residual_scale``).
    :param backend: the training library (overrides the file's ``backend``; default
        :data:`DEFAULT_BACKENDS`' for a plain agent, else ``sb3``).
    :raises ValueError: on an unknown algo, env id, base or backend, an env id the file has no entry
        for, or a backend that cannot train these settings.
    """
    check_algo(algo)
    check_choice("env id", env_id, ALL_ENV_IDS)
    if path is None:
        residual_file = HYPERPARAMS_DIR / f"residual_{algo}.yml"
        path = residual_file if residual is not None and residual_file.is_file() else HYPERPARAMS_DIR / f"{algo}.yml"
    path = Path(path)
    entries = yaml.safe_load(path.read_text())
    if env_id not in entries:
        raise ValueError(f"{path} has no entry for {env_id!r}; it has: {', '.join(entries)}")
    entry = dict(entries[env_id])
    normalize = entry.get("normalize", False)
    if isinstance(normalize, str):
        normalize = ast.literal_eval(normalize)
    normalize = {} if normalize is True else (normalize or None)
    algo_kwargs = {key: value for key, value in entry.items() if key not in RUN_KEYS}
    if "policy_kwargs" in algo_kwargs and isinstance(algo_kwargs["policy_kwargs"], str):
        algo_kwargs["policy_kwargs"] = _policy_kwargs(algo_kwargs["policy_kwargs"])
    if entry.get("noise_type") == "normal":
        from stable_baselines3.common.noise import NormalActionNoise

        algo_kwargs["action_noise"] = NormalActionNoise(np.zeros(1), float(entry["noise_std"]) * np.ones(1))
    base = residual if residual is not None else entry.get("residual")
    if base is not None:
        from baselines.factory import PRIVILEGED, check_policy_name

        if check_policy_name(base) in PRIVILEGED:
            raise ValueError(f"residual base {base!r} reads the env's hidden state; choose a controller that reads only its observation")
        scale = residual_scale if residual_scale is not None else entry.get("residual_scale", DEFAULT_SCALE)
        entry["residual"], entry["residual_scale"] = base, check_positive("residual_scale", scale)

    default = DEFAULT_BACKENDS.get(algo, "sb3") if base is None and "smoothness" not in algo_kwargs else "sb3"
    chosen = check_backend(backend if backend is not None else entry.get("backend", default), algo, algo_kwargs)
    if chosen == "jax" and base is not None:
        raise ValueError(f"backend jax trains plain agents, not a residual one (on {base}); use --backend sb3")
    return TrainingConfig(
        algo=algo,
        env_id=env_id,
        n_envs=int(entry.get("n_envs", 1)),
        n_timesteps=int(entry["n_timesteps"]),
        policy=entry.get("policy", "MlpPolicy"),
        normalize=normalize,
        env_kwargs=dict(entry.get("env_kwargs", {})),
        algo_kwargs=algo_kwargs,
        validation_interval=None if entry.get("validation_interval") is None else int(entry["validation_interval"]),
        validation_scenarios=None if entry.get("validation_scenarios") is None else int(entry["validation_scenarios"]),
        validation_tv_bound=_tv_bound(entry.get("validation_tv_bound")),
        residual=entry.get("residual"),
        residual_scale=float(entry.get("residual_scale", DEFAULT_SCALE)),
        backend=chosen,
    )


def _tv_bound(value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < float(value) < math.inf:
        raise ValueError(f"validation_tv_bound must be a number of 1/s in (0, inf) or absent, got {value!r}")
    return float(value)


def _policy_kwargs(text: str) -> dict[str, Any]:
    # RL Zoo writes policy_kwargs as a Python expression such as "dict(net_arch=[64, 64])".
    tree = ast.parse(text, mode="eval").body
    if not (isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id == "dict" and not tree.args):
        raise ValueError(f"policy_kwargs must be a dict(...) of literals, got {text!r}")
    kwargs: dict[str, Any] = {}
    for keyword in tree.keywords:
        if keyword.arg is None:
            raise ValueError(f"policy_kwargs must name every entry (no **), got {text!r}")
        kwargs[keyword.arg] = _literal(keyword.value)
    return kwargs


def _literal(node: ast.AST) -> Any:
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
        return {keyword.arg: _literal(keyword.value) for keyword in node.keywords}
    return ast.literal_eval(node)
