"""The native batched env: ``N`` backlash envs stepped together with NumPy over the env axis.

It calls the very functions the single env calls (``backlash_update``, ``rk4_hold``, the plant's
``derivatives``, the reference, the reward), on arrays instead of floats. ``gym.make_vec(id,
num_envs=N, vectorization_mode="vector_entry_point")`` returns it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from backlash_envs.actuator import backlash_update
from backlash_envs.integrators import rk4_hold
from backlash_envs.randomization import DomainRandomization
from backlash_envs.tracking_env import BacklashTrackingEnv
from backlash_envs.variants.quantization import quantize
from backlash_envs.variants.wear import BacklashWear

BACKLASH_KEYS = ("m_l", "m_r", "b_l", "b_r")


class BacklashTrackingVectorEnv(VectorEnv):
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
        if kwargs.get("render_mode") is not None:
            raise ValueError("render_mode must be None for the batched env; render a single env instead")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode must be NextStep or SameStep")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.template = BacklashTrackingEnv(**kwargs)
        self.num_envs = int(num_envs)
        self.obs_names = self.template.obs_names
        self.single_observation_space = self.template.observation_space
        self.single_action_space = self.template.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._rngs = [seeding.np_random()[0] for _ in range(self.num_envs)]
        n, size = self.template.plant.n, self.num_envs
        self._x = [np.zeros(size) for _ in range(n)]
        self._u, self._v = np.zeros(size), np.zeros(size)
        self._steps = np.zeros(size, dtype=np.int64)
        self._diverged = np.zeros(size, dtype=bool)
        self._pending_reset = np.zeros(size, dtype=bool)
        lags = self.template.history
        self._last_e = np.zeros(size)
        self._lags_e, self._lags_v = np.zeros((lags, size)), np.zeros((lags, size))
        nominal = self.template.nominal_backlash.as_dict()
        self._backlash = {key: np.full(size, nominal[key]) for key in BACKLASH_KEYS}
        self._x0 = np.tile(self.template.nominal_x0[:, None], (1, size))
        self.reference = self.template.nominal_reference
        self._reference_params: dict[str, np.ndarray] = {}
        randomization = self.template.randomization
        if randomization is not None and randomization.reference:
            # One reference per env; resets write its parameter arrays in place.
            self._reference_params = {key: np.full(size, value, dtype=np.float64) for key, value in self.reference.params().items()}
            self.reference = self.reference.with_params(**self._reference_params)
        # The variants' state, per env: commands on their way, the load's parameters, the wear rate.
        template = self.template
        self._line = template.delay.start(size)
        self._load = {} if template.disturbance is None else {key: np.zeros(size) for key in template.disturbance.spec}
        self._wear_rate = np.zeros(size)

    # Facts the baselines read, as on the single env.
    @property
    def plant(self) -> Any:
        """The plant (shared by every env of the batch)."""
        return self.template.plant

    @property
    def dt(self) -> float:
        """The control period, s."""
        return self.template.dt

    @property
    def v_max(self) -> float:
        """The action bound."""
        return self.template.v_max

    @property
    def nominal_backlash(self) -> Any:
        """The nominal actuator."""
        return self.template.nominal_backlash

    def privileged_state(self) -> dict[str, Any]:
        """As the single env's :meth:`~backlash_envs.tracking_env.BacklashTrackingEnv.privileged_state`,
        with arrays over the batch (``x`` as ``n`` arrays, ``backlash`` parameters per env).
        """
        return {"x": list(self._x), "u": self._u, "t": self._time(), "backlash": self._backlash, "reference": self.reference}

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
        self._reset_envs(np.ones(self.num_envs, dtype=bool))
        if options and "x0" in options:
            rows = np.asarray(options["x0"])  # each row is checked as the single env checks it
            n = self.template.plant.n
            rows = np.tile(rows, (self.num_envs, 1)) if rows.shape == (n,) else rows
            if rows.shape != (self.num_envs, n):
                raise ValueError(f"x0 must have shape ({n},) or ({self.num_envs}, {n}), got {rows.shape}")
            # This reset's start only, as on the single env: later resets start from the drawn or nominal x0.
            starts = np.array([self.template.check_initial_state(row) for row in rows])
            for component, start in zip(self._x, starts.T):
                component[:] = start
            self._start_history(np.ones(self.num_envs, dtype=bool))
        self._pending_reset[:] = False
        reference = self.reference.derivatives(self._time(), self.template.plant.n, np)
        return self._observe(reference), self._info(reference)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env with its action; envs whose episode ended at the last step are reset instead.

        :param actions: shape ``(N, 1)`` or ``(N,)``, finite.
        :raises ValueError: on a wrong shape or a non-finite action.
        """
        v = self._read_actions(actions)
        if self.template.history:
            self._lags_e = np.concatenate([self._last_e[None], self._lags_e[:-1]])
            self._lags_v = np.concatenate([self._v[None], self._lags_v[:-1]])
        template, n, b = self.template, self.template.plant.n, self._backlash
        v_in, self._line = template.delay.push(self._line, v)
        time = self._time()
        b_l, b_r = b["b_l"], b["b_r"]
        if template.wear.active:
            growth = BacklashWear.growth(self._wear_rate, time)
            b_l, b_r = b_l * growth, b_r * growth
        u = backlash_update(self._u, v_in, b["m_l"], b["m_r"], b_l, b_r)
        held = u if template.disturbance is None else u + template.disturbance.value(time, self._load, np) / template.plant.input_gain
        with np.errstate(all="ignore"):
            x = rk4_hold(template.plant, self._x, held, template.dt, template.substeps, np)
            limit = template.x_limit
            inside = np.ones(self.num_envs, dtype=bool)
            for component in x:
                inside &= (component >= -limit) & (component <= limit)
        diverged = ~inside
        self._steps += 1
        reference = self.reference.derivatives(self._time(), n, np)
        reward = template.reward_fn(x[0] - reference[0], v - self._v, template.dt, np)
        reward = np.where(diverged, 0.0, reward)
        rows = np.flatnonzero(diverged)
        for component in x if rows.size else ():
            # NaN to +x_limit as on the single env; +-inf to +-the largest float, then clipped to the bound.
            component[rows] = np.clip(np.nan_to_num(component[rows], nan=limit), -limit, limit)
        self._x, self._u, self._v, self._diverged = x, u, v, diverged
        terminated = diverged.copy()
        truncated = (self._steps >= template.max_steps) & ~diverged
        done = terminated | truncated
        if self.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP:
            return self._next_step_autoreset(reference, reward, terminated, truncated, done)
        return self._same_step_autoreset(reference, reward, terminated, truncated, done)

    def _next_step_autoreset(
        self, reference: list[Any], reward: np.ndarray, terminated: np.ndarray, truncated: np.ndarray, done: np.ndarray
    ) -> tuple:
        pending = self._pending_reset
        if pending.any():
            self._reset_envs(pending)
            reference = self.reference.derivatives(self._time(), self.template.plant.n, np)
            reward = np.where(pending, 0.0, reward)
            terminated, truncated = terminated & ~pending, truncated & ~pending
            done = done & ~pending
        self._pending_reset = done
        return self._observe(reference), reward, terminated, truncated, self._info(reference)

    def _same_step_autoreset(
        self, reference: list[Any], reward: np.ndarray, terminated: np.ndarray, truncated: np.ndarray, done: np.ndarray
    ) -> tuple:
        obs, info = self._observe(reference), self._info(reference)
        if done.any():
            final_obs = np.full(self.num_envs, None)  # an object array: a filler of None makes one
            for i in np.flatnonzero(done):
                final_obs[i] = obs[i].copy()
            final_info = {**info, "_t": done.copy()}
            self._reset_envs(done)
            reference = self.reference.derivatives(self._time(), self.template.plant.n, np)
            obs, info = self._observe(reference), self._info(reference)
            info.update(final_obs=final_obs, _final_obs=done.copy(), final_info=final_info, _final_info=done.copy())
        return obs, reward, terminated, truncated, info

    def _reset_envs(self, mask: np.ndarray) -> None:
        # One draw per resetting env from its own generator, in the single env's order.
        randomization = self.template.randomization
        for i in np.flatnonzero(mask):
            self._draw_scenario(randomization, int(i))
        for entry in self._line:
            entry[mask] = 0.0
        for component, start in zip(self._x, self._x0):
            component[mask] = start[mask]
        self._u[mask] = 0.0
        self._v[mask] = 0.0
        self._steps[mask] = 0
        self._diverged[mask] = False
        self._start_history(mask)

    def _draw_scenario(self, randomization: DomainRandomization | None, i: int) -> None:
        # The single env's draws, in its order, from env i's generator.
        rng, template = self._rngs[i], self.template
        if randomization is not None:
            backlash, x0, params = randomization.draw(rng)
            for key in BACKLASH_KEYS:
                self._backlash[key][i] = backlash[key]
            self._x0[:, i] = x0
            for key, value in params.items():
                self._reference_params[key][i] = value
        if template.disturbance is not None:
            for key, value in template.disturbance.draw(rng).items():
                self._load[key][i] = value
        if template.wear.active:
            self._wear_rate[i] = template.wear.draw(rng)

    def _start_history(self, mask: np.ndarray) -> None:
        # As the single env: the history begins filled with the initial error and v = 0.
        if self.template.history:
            start_error = self._x[0] - self.reference.derivatives(self._time(), 0, np)[0]
            self._lags_e[:, mask] = start_error[mask]
            self._lags_v[:, mask] = 0.0

    def _time(self) -> np.ndarray:
        return self._steps * self.template.dt

    def _read_actions(self, actions: Any) -> np.ndarray:
        try:
            array = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise ValueError(f"actions must be finite numbers of shape ({self.num_envs}, 1), got {actions!r}") from error
        if array.shape not in ((self.num_envs, 1), (self.num_envs,)):
            raise ValueError(f"actions must have shape ({self.num_envs}, 1), got shape {array.shape}")
        if not np.isfinite(array).all():
            raise ValueError("actions must be finite")
        return np.clip(array.reshape(self.num_envs), -self.template.v_max, self.template.v_max)

    def _observe(self, reference: list[Any]) -> np.ndarray:
        template, n = self.template, self.template.plant.n
        x = self._x
        noise = template.observation_noise
        if noise > 0.0:
            draws = np.array([rng.standard_normal(n) for rng in self._rngs]).T
            x = [component + noise * draw for component, draw in zip(x, draws)]
        if template.quantization > 0.0:
            x = [quantize(component, template.quantization, np) for component in x]
        self._last_e = x[0] - reference[0]
        columns = [*x, *reference, self._last_e, self._v, *self._lags_e, *self._lags_v] + ([self._u] if template.observe_u else [])
        obs = np.empty((self.num_envs, len(columns)))  # float64, cast to float32 at the end
        for j, column in enumerate(columns):
            obs[:, j] = column
        if noise > 0.0 or template.quantization > 0.0 or self._diverged.any():
            np.clip(np.nan_to_num(obs), template.observation_space.low, template.observation_space.high, out=obs)
        return obs.astype(np.float32)

    def _info(self, reference: list[Any]) -> dict[str, Any]:
        return {
            "t": self._time(),
            "x": np.stack(self._x, axis=1),
            "u": self._u.copy(),
            "v": self._v.copy(),
            "yr": np.zeros(self.num_envs) + reference[0],  # one per env, whether y_r is shared or per env
            "e": self._x[0] - reference[0],
            "diverged": self._diverged.copy(),
        }
