"""The native batched env: ``N`` backlash envs stepped together with NumPy over the env axis.

A thin shell over :mod:`backlash_envs.core`, as the single env is: it holds one
:class:`~backlash_envs.core.EnvState` of arrays over the batch, gives each env its own generator
and adds Gymnasium's vector API and autoreset. ``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` returns it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import fields, replace
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from backlash_envs import core
from backlash_envs.array_ops import NUMPY, SCALAR
from backlash_envs.core import EnvState, ParamsView, Scenario
from backlash_envs.plants import StrictFeedbackPlant
from backlash_envs.references import Reference

#: The keywords that set an env's distribution and not its step (:meth:`BacklashTrackingVectorEnv.mixed`).
RANGE_KEYWORDS = ("randomize", "plant_uncertainty")
#: The variants a part of a mixed batch may have off, each keyword with its value when off.
SWITCHED_KEYWORDS = {"disturbance": None, "backlash_drift": 0.0, "friction": None}


class BacklashTrackingVectorEnv(ParamsView, VectorEnv):
    """``num_envs`` copies of :class:`~backlash_envs.tracking_env.BacklashTrackingEnv`, batched.

    Same keywords as the single env. Env ``i`` draws its random numbers (randomisation, noise) from
    its own generator, seeded ``seed + i`` as ``SyncVectorEnv`` seeds its envs, so the batch equals
    ``N`` single envs. Autoreset follows Gymnasium's default ``NEXT_STEP`` mode (the step after an
    episode's end resets that env and returns reward 0); ``autoreset_mode="SameStep"`` resets in the
    same step and reports ``info["final_obs"]`` and ``info["final_info"]``. ``info`` holds arrays:
    ``t, x (N, n), u, v, yr, e, diverged``.

    :param num_envs: the batch size, >= 1.
    :param autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default) or ``SAME_STEP``, or their values.
    :param kwargs: the single env's keywords.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, **kwargs: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if kwargs.pop("render_mode", None) is not None:
            raise ValueError("render_mode must be None for the batched env; render a single env instead")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode must be NextStep or SameStep")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        #: The env's parameters (:class:`~backlash_envs.core.EnvParams`), shared by every env of the batch.
        self.params = params = core.make_params(**kwargs)
        self.num_envs = int(num_envs)
        #: The observation's entry names.
        self.obs_names = list(params.obs_names)
        self.single_observation_space = spaces.Box(params.obs_low, params.obs_high)
        self.single_action_space = spaces.Box(-params.action_high, params.action_high)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._rngs = [seeding.np_random()[0] for _ in range(self.num_envs)]
        self._zero = np.zeros(self.num_envs)
        #: The batch's :class:`~backlash_envs.core.EnvState`, replaced (never changed) by each reset and step.
        self.state = core.start(params, _stack([core.nominal_scenario(params)] * self.num_envs), self._zero, NUMPY)
        self._pending_reset = np.full(self.num_envs, False)
        # A mixed batch's (:meth:`mixed`): each env's distribution, and what a row holds where its part
        # draws nothing (:func:`_neutral`); ``None``: every env draws from ``params``.
        self._mixed: tuple[list[core.EnvParams], Scenario] | None = None

    @classmethod
    def mixed(
        cls, parts: Sequence[tuple[Mapping[str, Any], int]], autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP
    ) -> BacklashTrackingVectorEnv:
        """One batch of envs that draw their episodes from different distributions of one env: the
        first ``count`` envs from the first part's keywords, the next from the second's, and so on;
        each env is then the env of its part's keywords, seeded as its row of this batch (several
        test distributions scored in one batch: ``backlash compare``). The parts' keywords may differ
        in their ranges (``randomize``, ``plant_uncertainty``) and in a variant that some parts have
        and the others have off (``disturbance``, ``backlash_drift``, ``friction``: one setting among
        the parts that have it): the batch steps with every variant any part has, and a part without
        one holds its neutral values, a load of amplitude 0, a wear rate of 0, a friction of 0, as a
        part that draws no plant coefficients (``plant_uncertainty=0``) holds the nominal ones. Each
        such term then adds an exact zero to its env's step.

        :param parts: ``(keywords, count)`` per part, in row order; counts >= 1.
        :param autoreset_mode: as for the constructor.
        :raises ValueError: if the parts differ in another keyword or in a variant's setting, a part
            does not randomise, draws other quantities than the others, or a count is not an integer >= 1.
        """
        if not parts:
            raise ValueError("parts must hold at least one (keywords, count) pair")
        for keywords, count in parts:
            if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
                raise ValueError(f"parts: each count must be an integer >= 1, got {count!r}")
            if not keywords.get("randomize"):
                raise ValueError("parts: every part must randomise (randomize=True or its ranges)")
        base = _union([dict(keywords) for keywords, _ in parts])
        made = [core.make_params(**keywords) for keywords, _ in parts]
        # The batch's draws have the shape of the first part's that draws plant coefficients, if any does.
        widest = max(range(len(parts)), key=lambda k: (bool(core.nominal_scenario(made[k]).plant), -k))
        env = cls(
            sum(int(count) for _, count in parts),
            autoreset_mode,
            **{**base, **{key: parts[widest][0][key] for key in RANGE_KEYWORDS if key in parts[widest][0]}},
        )
        nominal = core.nominal_scenario(env.params)
        neutral, shape = _neutral(nominal), _shape(nominal)
        if any(_shape(_filled(core.nominal_scenario(params), neutral)) != shape for params in made):
            raise ValueError("parts: every part must draw the same quantities (the same ranges' keys; the plant's coefficients or none)")
        env._mixed = [params for params, (_, count) in zip(made, parts) for _ in range(int(count))], neutral
        return env

    @property
    def reference(self) -> Reference:
        """The batch's reference (with parameter arrays over the envs when ``randomize`` draws them)."""
        return core.episode_reference(self.params, self.state.scenario)

    @property
    def episode_plant(self) -> StrictFeedbackPlant:
        """The batch's true plant (its drawn coefficients as arrays over the envs, and its friction)."""
        return core.episode_plant(self.params, self.state.scenario)

    @property
    def episode_steps(self) -> np.ndarray:
        """The steps taken in each env's current episode."""
        return self.state.steps.copy()

    def privileged_state(self) -> dict[str, Any]:
        """As the single env's :meth:`~backlash_envs.tracking_env.BacklashTrackingEnv.privileged_state`,
        with arrays over the batch (``x`` as ``n`` arrays, ``backlash`` parameters per env).
        """
        return core.privileged_state(self.params, self.state)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env; ``seed`` is an int (env ``i`` gets ``seed + i``) or one seed per env.

        :param seed: the seed(s).
        :param options: ``{"x0": ...}``: the initial states, one ``(n,)`` for all or ``(N, n)``.
        :raises ValueError: on a wrong number of seeds or an invalid ``x0``.
        """
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, (int, np.integer)) else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} seeds, got {len(seeds)}")
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._reset_envs(np.full(self.num_envs, True))
        if options and "x0" in options:
            rows = np.asarray(options["x0"])
            n = self.params.plant.n
            rows = np.tile(rows, (self.num_envs, 1)) if rows.shape == (n,) else rows
            if rows.shape != (self.num_envs, n):
                raise ValueError(f"x0 must have shape ({n},) or ({self.num_envs}, {n}), got {rows.shape}")
            # This reset's start only: later resets start from the drawn or nominal x0.
            starts = np.array([self.params.check_initial_state(row) for row in rows])
            self.state = core.start(self.params, self.state.scenario, self._zero, NUMPY, x0=starts.T)
        self._pending_reset = np.full(self.num_envs, False)
        return self._observe()

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env with its action; envs whose episode ended at the last step are reset instead.

        :param actions: shape ``(N, 1)`` or ``(N,)``, finite.
        :raises ValueError: on a wrong shape or a non-finite action.
        """
        v = core.read_action(self.params, actions, self.num_envs)
        self.state, reward, terminated, truncated = core.advance(self.params, self.state, v, NUMPY)
        terminated = terminated.copy()  # the state keeps its own flags
        done = terminated | truncated
        if self.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP:
            pending = self._pending_reset
            if pending.any():
                self._reset_envs(pending)
                reward = np.where(pending, 0.0, reward)
                terminated, truncated = terminated & ~pending, truncated & ~pending
                done = done & ~pending
            self._pending_reset = done
            obs, info = self._observe()
            return obs, reward, terminated, truncated, info
        obs, info = self._observe()
        if done.any():
            final_obs = np.full(self.num_envs, None)  # an object array: a filler of None makes one
            for i in np.flatnonzero(done):
                final_obs[i] = obs[i].copy()
            final_info = {**info, "_t": done.copy()}
            self._reset_envs(done)
            obs, info = self._observe()
            info.update(final_obs=final_obs, _final_obs=done.copy(), final_info=final_info, _final_info=done.copy())
        return obs, reward, terminated, truncated, info

    def _observe(self) -> tuple[np.ndarray, dict[str, Any]]:
        noise = None
        if self.params.noisy:
            # Each env's own draws: one standard normal per state, in order.
            noise = list(np.array([rng.standard_normal(self.params.plant.n) for rng in self._rngs]).T)
        obs, self.state = core.observe(self.params, self.state, noise, NUMPY)
        return obs, core.info(self.params, self.state, NUMPY)

    def _reset_envs(self, mask: np.ndarray) -> None:
        # One scenario per resetting env, from its own generator; the others keep theirs.
        rows = np.flatnonzero(mask)
        if self._mixed is None:
            drawn = _stack([core.draw_scenario(self.params, self._rngs[i], SCALAR) for i in rows])
        else:
            draws, neutral = self._mixed
            drawn = _stack([_filled(core.draw_scenario(draws[i], self._rngs[i], SCALAR), neutral) for i in rows])
        scenario = _tree(lambda old, new: _assign(old, rows, new), self.state.scenario, drawn)
        fresh = core.start(self.params, scenario, self._zero, NUMPY)
        kept = {f.name: _tree(lambda a, b: np.where(mask, a, b), getattr(fresh, f.name), getattr(self.state, f.name)) for f in fields(EnvState)[:-1]}
        self.state = EnvState(**{**kept, "scenario": scenario})


def _tree(function: Callable[..., Any], *trees: Any) -> Any:
    # ``function`` leaf by leaf over scenarios and their dicts, lists and tuples.
    first = trees[0]
    if isinstance(first, Scenario):
        return Scenario(*(_tree(function, *(getattr(tree, f.name) for tree in trees)) for f in fields(Scenario)))
    if isinstance(first, dict):
        return {key: _tree(function, *(tree[key] for tree in trees)) for key in first}
    if isinstance(first, (list, tuple)):
        return type(first)(_tree(function, *items) for items in zip(*trees))
    return function(*trees)


def rule_keywords(keywords: Mapping[str, Any]) -> dict[str, Any]:
    """The keywords that make an env's step, which every env of a mixed batch shares: all but its
    ranges (:data:`RANGE_KEYWORDS`) and the variants a part may have off (:data:`SWITCHED_KEYWORDS`).

    :param keywords: an env's keywords.
    """
    return {key: value for key, value in keywords.items() if key not in RANGE_KEYWORDS and key not in SWITCHED_KEYWORDS}


def _union(parts: list[dict[str, Any]]) -> dict[str, Any]:
    # The keywords of a mixed batch: the parts' own but for the ranges, with every variant any part has.
    def same(a: Any, b: Any) -> bool:
        return a is b or a == b

    common = rule_keywords(parts[0])
    for keywords in parts:
        others = rule_keywords(keywords)
        if others.keys() != common.keys() or not all(same(others[key], common[key]) for key in common):
            raise ValueError(
                "parts: the keywords may differ in randomize, plant_uncertainty and a variant some parts have off only (one rule steps the batch)"
            )
    for key, off in SWITCHED_KEYWORDS.items():
        settings = [keywords[key] for keywords in parts if key in keywords and not same(keywords[key], off)]
        if any(not same(setting, settings[0]) for setting in settings):
            raise ValueError(f"parts: {key} must be off or one and the same setting in every part, got {settings!r}")
        if settings:
            common[key] = settings[0]
    return common


def _neutral(nominal: Scenario) -> Scenario:
    # The values a row holds for what its part does not draw: the nominal plant, no load, no friction.
    load = {**nominal.load, "amplitude": 0.0} if nominal.load else {}
    friction = {**nominal.friction, **dict.fromkeys(("coulomb", "static", "viscous"), 0.0)} if nominal.friction else {}
    return replace(nominal, load=load, friction=friction)


def _filled(scenario: Scenario, neutral: Scenario) -> Scenario:
    # ``scenario`` with the neutral values of what it does not draw and the batch's envs do.
    missing = {name: getattr(neutral, name) for name in ("plant", "load", "friction") if not getattr(scenario, name) and getattr(neutral, name)}
    return replace(scenario, **missing) if missing else scenario


def _shape(scenario: Scenario) -> Any:
    # What a scenario holds, without its values: each dict's keys, each array's shape.
    return _tree(np.shape, scenario)


def _stack(scenarios: list[Scenario]) -> Scenario:
    # Scenarios over the batch: each value's envs along its last axis (x0 becomes (n, N)).
    return _tree(lambda *values: np.stack(values, axis=-1), *scenarios)


def _assign(old: np.ndarray, rows: np.ndarray, new: np.ndarray) -> np.ndarray:
    out = old.copy()
    out[..., rows] = new
    return out
