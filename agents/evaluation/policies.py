"""Policies by name, wherever the benchmark names one: a baseline, an algo with shipped agents, a
model folder written by ``backlash train``, a factory of one's own (``package.module:factory`` or
``path/to/file.py:factory``), or a name published by an installed package under the entry-point
group ``backlash_envs.policies``.

A factory is called as ``factory(env)`` with the env the policy will act on (the single env, or the
native batched env of a suite) and returns an object with SB3's ``predict`` (and ``reset`` if it has
state). The benchmark runs a factory's policy inside :class:`GuardedPolicy`, so that a factory that
raises, or a policy that returns the wrong shape or NaN, fails its own episodes with the reason and
nobody else's.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.config import AGENT_NAMES, SUPERVISED_AGENTS
from agents.common.loading import load_agent
from agents.common.pretrained import load_pretrained, shipped_agents
from baselines import POLICY_NAMES, make_policy

#: The entry-point group under which installed packages publish policy factories.
ENTRY_POINT_GROUP = "backlash_envs.policies"

#: A policy as the Python API takes it: a name (see the module's docstring) or a factory.
PolicySpec = str | Callable[[Any], Any]


def published_policies() -> dict[str, Any]:
    """The entry points of :data:`ENTRY_POINT_GROUP` by name (loaded only when used)."""
    return {point.name: point for point in entry_points(group=ENTRY_POINT_GROUP)}


def spec_name(spec: PolicySpec) -> str:
    """The name a policy's rows carry: the string as given, or ``module:qualname`` of a factory.

    :param spec: a policy name or a factory.
    """
    if isinstance(spec, str):
        return spec
    module = getattr(spec, "__module__", None) or "?"
    script = getattr(sys.modules["__main__"], "__file__", None)
    if module == "__main__" and script:
        module = Path(script).name  # a script's factory: named by its file
    return f"{module}:{getattr(spec, '__qualname__', type(spec).__name__)}"


def spec_kind(spec: PolicySpec) -> str:
    """What ``spec`` names: ``baseline``, ``shipped`` (an algo with shipped agents), ``folder``,
    ``factory`` (a callable, ``module:attr``, ``file.py:attr`` or a published name).

    :param spec: a policy name or a factory.
    :raises ValueError: listing what is accepted when ``spec`` is none of these.
    """
    if callable(spec):
        return "factory"
    if not isinstance(spec, str):
        raise ValueError(f"a policy must be a name or a factory (a callable), got {spec!r}")
    if spec in POLICY_NAMES:
        return "baseline"
    if spec in AGENT_NAMES or spec in SUPERVISED_AGENTS:
        return "shipped"
    if ":" in spec or spec in published_policies():
        return "factory"
    if Path(spec).is_dir():
        return "folder"
    if spec.endswith(".py"):
        raise ValueError(f"policy {spec!r}: a file needs the name of its factory after a colon, e.g. {spec}:make_policy")
    published = ", ".join(published_policies()) or "none installed"
    raise ValueError(
        f"unknown policy {spec!r}; valid: {', '.join(POLICY_NAMES + shipped_agents())}, a model folder written by backlash train, "
        f"package.module:factory, path/to/file.py:factory, or a name of the entry-point group {ENTRY_POINT_GROUP} ({published})"
    )


def resolve_factory(spec: PolicySpec) -> Callable[[Any], Any]:
    """The factory ``spec`` names.

    :param spec: a callable, ``package.module:attr``, ``path/to/file.py:attr``, or a published name.
    :raises ValueError: naming the module, file or attribute that cannot be found.
    """
    if callable(spec):
        return spec
    if ":" not in spec:
        return published_policies()[spec].load()
    where, _, attr = spec.rpartition(":")
    if not where or not attr:
        raise ValueError(f"policy {spec!r}: expected package.module:factory or path/to/file.py:factory")
    module = _load_file(Path(where)) if where.endswith(".py") else _import(where, spec)
    try:
        factory = getattr(module, attr)
    except AttributeError:
        raise ValueError(f"policy {spec!r}: {where} has no attribute {attr!r}") from None
    if not callable(factory):
        raise ValueError(f"policy {spec!r}: {attr} is not callable")
    return factory


def _import(name: str, spec: str) -> Any:
    try:
        return importlib.import_module(name)
    except ImportError as error:
        raise ValueError(f"policy {spec!r}: cannot import {name} ({error})") from None


def _load_file(path: Path) -> Any:
    if not path.is_file():
        raise ValueError(f"policy file {str(path)!r} does not exist")
    # One module per file, named after its resolved path, so that a file loads once per process.
    name = "backlash_user_policy_" + "".join(char if char.isalnum() else "_" for char in str(path.resolve()))
    if name in sys.modules:
        return sys.modules[name]
    loader = importlib.util.spec_from_file_location(name, path)
    assert loader is not None and loader.loader is not None
    module = importlib.util.module_from_spec(loader)
    sys.modules[name] = module
    try:
        loader.loader.exec_module(module)
    except Exception as error:
        del sys.modules[name]
        raise ValueError(f"policy file {_where_it_failed(path, error)}: {type(error).__name__}: {error}") from None
    except BaseException:
        del sys.modules[name]
        raise
    return module


def _where_it_failed(path: Path, error: Exception) -> str:
    # ``file:line`` of the user's file where importing it failed: the syntax error's line, or the
    # last frame of the traceback that lies in the file.
    if isinstance(error, SyntaxError) and error.lineno is not None:
        return f"{path}:{error.lineno}"
    import traceback

    lines = [frame.lineno for frame in traceback.extract_tb(error.__traceback__) if Path(frame.filename).resolve() == path.resolve()]
    return f"{path}:{lines[-1]}" if lines else str(path)


def check_policy(spec: PolicySpec) -> PolicySpec:
    """Return ``spec`` if it names a policy (a factory is resolved, so that a typo fails early).

    :param spec: a policy name or a factory.
    :raises ValueError: naming what is wrong otherwise.
    """
    if spec_kind(spec) == "factory":
        resolve_factory(spec)
    return spec


def build_policy(spec: PolicySpec, envs: Any, env_id: str, seed: int | None) -> Any:
    """The policy ``spec`` names, for ``envs``: a baseline built for it, a shipped agent, a model
    folder's agent, or a factory's policy inside :class:`GuardedPolicy`.

    :param spec: a policy name or a factory.
    :param envs: the env it will act on (unused by agents, which carry their own observation layout).
    :param env_id: the task.
    :param seed: the agent's training seed.
    """
    kind = spec_kind(spec)
    if kind == "baseline":
        return make_policy(str(spec), envs)
    if kind == "shipped":
        return load_pretrained(str(spec), env_id, 0 if seed is None else seed)
    if kind == "folder":
        return load_agent(str(spec))
    return GuardedPolicy.build(spec, envs)


class GuardedPolicy:
    """A user's policy as the benchmark runs it: whatever goes wrong ends that policy's episodes as
    failed, with the reason, in :func:`backlash_envs.rollout.run_batch`'s ``failed`` protocol.

    - the factory raised: every episode fails at its first step;
    - ``predict`` raised, or returned an action of the wrong shape: every running episode fails;
    - ``predict`` returned NaN or inf for some envs: those episodes fail.

    The env receives 0 where an episode failed.

    :param policy: the user's policy, or ``None`` if its factory failed.
    :param num_envs: the batch size.
    :param reason: why the factory failed.
    """

    def __init__(self, policy: Any, num_envs: int, reason: str = "") -> None:
        self.policy = policy
        self.failed = np.zeros(num_envs, dtype=bool)
        self.failure_reasons: dict[int, str] = {}
        self._reason = reason

    @classmethod
    def build(cls, spec: PolicySpec, envs: Any) -> GuardedPolicy:
        """Call the factory of ``spec`` on ``envs``; a failure is kept as the reason, not raised.

        :param spec: a factory or its name.
        :param envs: the env the policy will act on.
        """
        num_envs = getattr(envs, "num_envs", 1)
        try:
            policy = resolve_factory(spec)(envs)
        except Exception as error:
            return cls(None, num_envs, f"the factory raised {type(error).__name__}: {error}")
        if not callable(getattr(policy, "predict", None)):
            return cls(None, num_envs, f"the factory returned {type(policy).__name__}, which has no predict method")
        return cls(policy, num_envs)

    def reset(self) -> None:
        """Clear the failures and reset the user's policy, if it has a ``reset``."""
        self.failed[:] = False
        self.failure_reasons.clear()
        if self.policy is not None and hasattr(self.policy, "reset"):
            self.policy.reset()

    def _fail(self, rows: np.ndarray, reason: str) -> None:
        for i in np.flatnonzero(rows & ~self.failed):
            self.failure_reasons[int(i)] = reason
        self.failed |= rows

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The user's action where it is a finite number per env, 0 where the policy failed.

        :param observation: a batch of observations, ``(N, obs_dim)``.
        :param state: the recurrent state.
        :param episode_start: which envs start an episode.
        :param deterministic: passed on.
        """
        size = len(self.failed)
        everyone = np.ones(size, dtype=bool)
        if self.policy is None:
            self._fail(everyone, self._reason)
            return np.zeros((size, 1)), state
        try:
            action, state = self.policy.predict(observation, state=state, episode_start=episode_start, deterministic=deterministic)
            action = np.asarray(action, dtype=np.float64)
        except Exception as error:
            self._fail(everyone, f"predict raised {type(error).__name__}: {error}")
            return np.zeros((size, 1)), state
        if action.shape not in ((size, 1), (size,)):
            self._fail(everyone, f"predict returned an action of shape {action.shape}, expected ({size}, 1)")
            return np.zeros((size, 1)), state
        action = action.reshape(size, 1)
        self._fail(~np.isfinite(action[:, 0]), "predict returned a non-finite action")
        guarded = np.where(self.failed[:, None], 0.0, action)
        return (guarded[0] if np.ndim(observation) == 1 else guarded), state


class StackedPolicy:
    """Policies side by side on one batch: rows ``k * rows`` to ``(k + 1) * rows - 1`` are policy ``k``'s,
    each asked on exactly its rows (as it would be on a batch of its own).

    Policies that run a baseline inside them every step (residual agents, supervised agents) and
    share its make (their ``base_key``) share one copy of it over all the rows: each policy's
    ``before_base`` says what its base is asked on, the one base answers for every row at once, and
    each policy's ``after_base`` finishes its own rows. A baseline keeps its state row by row, so
    each row's actions are those of the policy's own base.

    :param policies: anything with SB3's ``predict`` on a batch (and ``reset`` if it has state).
    :param rows: each policy's rows.
    """

    def __init__(self, policies: list[Any], rows: int) -> None:
        self.policies, self.rows = list(policies), rows
        keys = {getattr(policy, "base_key", None) for policy in self.policies}
        self.shared_base = self.policies[0].base if len(keys) == 1 and None not in keys else None

    def reset(self) -> None:
        """Reset every policy that has state."""
        for policy in self.policies:
            if hasattr(policy, "reset"):
                policy.reset()

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Each policy's actions on its rows, stacked in row order.

        :param observation: ``(len(policies) * rows, obs_dim)``.
        :param state: unused (each policy keeps its own).
        :param episode_start: per-row flags, passed to each policy for its rows.
        :param deterministic: passed on.
        """
        parts = [slice(k * self.rows, (k + 1) * self.rows) for k in range(len(self.policies))]
        starts = [None if episode_start is None else np.asarray(episode_start)[part] for part in parts]
        if self.shared_base is None:
            actions = [
                policy.predict(observation[part], episode_start=start, deterministic=deterministic)[0]
                for policy, part, start in zip(self.policies, parts, starts)
            ]
            return np.concatenate(actions, axis=0), None
        halves = [policy.before_base(observation[part], start) for policy, part, start in zip(self.policies, parts, starts)]
        flags = [half[1] for half in halves]
        base_starts = (
            None
            if all(flag is None for flag in flags)
            else np.concatenate([np.zeros(self.rows, dtype=bool) if flag is None else np.asarray(flag, dtype=bool).reshape(-1) for flag in flags])
        )
        base_actions, _ = self.shared_base.predict(np.concatenate([half[0] for half in halves], axis=0), episode_start=base_starts)
        actions = [policy.after_base(half[2], base_actions[part], deterministic) for policy, half, part in zip(self.policies, halves, parts)]
        return np.concatenate(actions, axis=0), None
