"""The Gymnasium env: a strict-feedback plant driven through an asymmetric backlash actuator."""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from backlash_envs.actuator import AsymmetricBacklash, backlash_update
from backlash_envs.array_ops import FLOAT_ERRORS, SCALAR
from backlash_envs.integrators import rk4_hold
from backlash_envs.plants import PLANTS, StrictFeedbackPlant, make_plant
from backlash_envs.randomization import DomainRandomization
from backlash_envs.references import make_reference
from backlash_envs.rewards import TrackingReward
from backlash_envs.validation import check_finite, check_int_at_least, check_positive, check_vector
from backlash_envs.variants.delay import InputDelay
from backlash_envs.variants.disturbance import LoadDisturbance
from backlash_envs.variants.quantization import check_quantization, quantize
from backlash_envs.variants.wear import BacklashWear


class BacklashTrackingEnv(gym.Env[np.ndarray, np.ndarray]):
    """
    ## Description

    Output tracking for a strict-feedback plant (Lai et al. 2016, eq. 1) whose input passes through
    an asymmetric backlash (eq. 2). The agent sets the actuator input ``v``; the plant receives
    ``u = B(v)``, which stays put while ``v`` crosses the gap between the two lines. The goal is
    ``y = x_1`` following a reference ``y_r``. ``backlash_envs/Example1-v0`` is the paper's
    Example 1 (56); ``backlash_envs/RobotArm-v0`` its single-link arm (58);
    ``backlash_envs/MotorArm-v0`` that arm with its motor's armature (order 3, not in the paper).

    Each step: the action is clipped to ``[-v_max, v_max]``; the backlash updates once,
    ``u_k = min(max(u_{k-1}, m_r (v_k - b_r)), m_l (v_k - b_l))``; ``u_k`` is held while the plant is
    integrated over ``[t_k, t_k + dt]`` by ``substeps`` RK4 steps.

    ## Action Space

    | Num | Action                 | Min      | Max     |
    |-----|------------------------|----------|---------|
    | 0   | actuator input ``v``   | -v_max   | v_max   |

    ## Observation Space

    A float32 vector; ``env.unwrapped.obs_names`` names its entries (``n`` states):

    | Entries                  | Observation                                      | Min      | Max     |
    |--------------------------|--------------------------------------------------|----------|---------|
    | ``x1 .. xn``             | plant state                                      | -x_limit | x_limit |
    | ``yr, yr_d1 .. yr_dn``   | reference and its derivatives                    | -inf     | inf     |
    | ``e``                    | tracking error ``x1 - yr``                       | -inf     | inf     |
    | ``v_prev``               | the last applied (clipped) action                | -v_max   | v_max   |
    | ``e_lag1 .. e_lagK``     | ``e`` of the K observations before (``history``) | -inf     | inf     |
    | ``v_lag1 .. v_lagK``     | ``v_prev`` of those observations (``history``)   | -v_max   | v_max   |
    | ``u`` (``observe_u``)    | actuator output, only with ``observe_u=True``    | -inf     | inf     |

    ## Rewards

    ``r = 1 / (1 + (e / error_scale)^2) * (1 - chatter_weight * min(|v_k - v_{k-1}| / (dt chatter_scale), 1))``
    (:class:`backlash_envs.rewards.TrackingReward`), defaults ``error_scale = 0.02``,
    ``chatter_weight = 0.5``, ``chatter_scale = 1000`` (units of ``v`` per second): the benchmark's
    reward, the one every shipped agent trains on. It lies in [0, 1] every step and a diverged step
    pays 0, so ending an episode early never pays better than staying alive and tracking badly. The
    tracking factor is 0.8 at ``|e| = 0.01`` and 0.5 at 0.02, so it still has a slope in the band
    where the paper's controllers sit; the chatter factor costs bang-bang control at ``+-v_max`` half
    of every step, a smooth tracker of the sine 1 to 2.5 %, and one jump across the gap 35 % of that
    step.

    ## Starting State

    ``x = x0`` (the paper's: ``(0.5, 0.4)`` for Example 1, ``(0.3, 0.1)`` for the arm; ``(0.3, 0.1, 0)``
    for the motor-driven arm, at rest current), ``u = 0``, ``v = 0``, ``t = 0``; with ``randomize``, backlash, ``x0`` and sine reference drawn from their
    ranges with the env's generator. ``reset(options={"x0": x})`` starts from ``x`` instead.

    ## Episode End

    Truncation at ``t = duration``, after ``round(duration / dt)`` steps: the env's ``spec.max_episode_steps``
    (set from the env's own ``dt`` and ``duration``, also when they are passed to ``gym.make``, so that
    ``TimeLimit``-based wrappers such as ``TimeAwareObservation`` and RL Zoo's time feature read it). Termination when a state leaves ``[-x_limit, x_limit]`` or turns
    non-finite: ``info["diverged"] = True``, the observation is clipped finite, the reward is 0.

    ## Arguments

    ``gym.make("backlash_envs/Example1-v0", dt=1e-3, duration=40.0)``; every keyword:

    | keyword             | default                      | meaning |
    |---------------------|------------------------------|---------|
    | ``plant``           | ``"example1"`` / ``"robot_arm"`` / ``"motor_arm"`` | a name or a :class:`~backlash_envs.plants.StrictFeedbackPlant` (e.g. ``CustomPlant(n, f)``) |
    | ``J, D, M, l, g``   | 1, 2, 2, 1, 9.8              | the arm's parameters (``plant="robot_arm"`` or ``"motor_arm"``) |
    | ``K_t, K_b, L, R``  | 1, 1, 1, 1                   | the armature's (``plant="motor_arm"`` only) |
    | ``backlash``        | the paper's                  | mapping ``m_l, m_r, b_l, b_r`` or an :class:`~backlash_envs.actuator.AsymmetricBacklash` |
    | ``reference``       | ``sin t``                    | ``"sine"``, ``"sum_of_sines"``, ``"point_to_point"`` (positioning moves with dwell), a mapping with ``kind`` and parameters, a :class:`~backlash_envs.references.Reference`, or a callable ``t -> (y_r, ..., y_r^(n))`` |
    | ``dt``              | 0.01                         | control period, s (> 0) |
    | ``substeps``        | 1                            | RK4 steps per period (>= 1) |
    | ``duration``        | 20.0                         | episode length, s (> 0) |
    | ``v_max``           | 50.0                         | action bound, ``0 < v_max <= abs(v*)`` (Assumption 1) |
    | ``x_limit``         | 10.0                         | divergence bound on every state, in (0, 1e30] |
    | ``x0``              | the paper's                  | initial state, ``n`` finite numbers |
    | ``observation_noise`` | 0.0                        | std of Gaussian noise on the observed states |
    | ``observe_u``       | False                        | append the actuator output ``u`` (the full-state upper bound) |
    | ``history``         | 0                            | ``K >= 0``: append ``e`` and ``v_prev`` of the last K observations |
    | ``input_delay``     | 0                            | ``d >= 0``: the command reaches the actuator ``d`` control periods late (``v_prev`` stays the command given) |
    | ``disturbance``     | None                         | a load on the last state equation: ``"step"``, ``"sine"`` or ``{"kind": ..., "amplitude": ..., "onset": ...}`` / ``{..., "frequency": ..., "phase": ...}`` (:mod:`~backlash_envs.variants.disturbance`) |
    | ``quantization``    | 0.0                          | ``q >= 0``: the measured states rounded to multiples of ``q`` (an encoder), after ``observation_noise`` |
    | ``backlash_drift``  | 0.0                          | ``r >= 0``: wear, the intercepts growing as ``B (1 + r t)``; controllers keep the nominal inverse |
    | ``reward``          | the defaults above           | mapping of ``error_scale, chatter_weight, chatter_scale`` or a :class:`~backlash_envs.rewards.TrackingReward` |
    | ``randomize``       | None                         | ``True`` (slopes ``m_r/m_l`` in [0.95, 1.10], intercepts x0.75..x1.5, ``x0`` +-0.5, sine amplitude 0.5..1.5, frequency 0.5..1.5 rad/s, any phase) or a mapping of ranges, absolute ``(low, high)`` or relative ``("scale" / "shift", low, high)`` (:class:`~backlash_envs.randomization.DomainRandomization`); with another reference family, its own parameters' ranges |
    | ``render_mode``     | None                         | ``"rgb_array"``: y and y_r, e, v and u, and the u-v loop |

    Invalid values raise ``ValueError`` naming the parameter and its accepted range; an unknown
    keyword names itself and the nearest valid one, and a ``backlash`` mapping gives all four keys. The variants
    (``input_delay``, ``disturbance``, ``quantization``, ``backlash_drift``) are off by default; their
    numeric parameters (the load's, the drift rate) are numbers or ``(low, high)`` ranges drawn at
    every reset, after the randomisation's draws; the out-of-distribution splits of
    :mod:`backlash_envs.suites` use them.

    ## Version History

    * v0: initial version (its reward defaults were set to the benchmark's, 0.02 / 0.5 / 1000, and
      the ``Randomized`` ids added, before the first release). Unreleased additions that change no
      existing id's behaviour: the variants ``input_delay``, ``disturbance``, ``quantization``,
      ``backlash_drift``, the ``point_to_point`` reference, relative randomisation ranges, and
      ``spec.max_episode_steps``.
    """

    observation_space: spaces.Box
    action_space: spaces.Box

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    _spec: gym.envs.registration.EnvSpec | None = None

    def __init__(
        self,
        plant: str | StrictFeedbackPlant = "example1",
        backlash: AsymmetricBacklash | Mapping[str, float] | None = None,
        reference: Any = None,
        dt: float = 0.01,
        substeps: int = 1,
        duration: float = 20.0,
        v_max: float = 50.0,
        x_limit: float = 10.0,
        x0: Any = None,
        observation_noise: float = 0.0,
        observe_u: bool = False,
        history: int = 0,
        input_delay: int = 0,
        disturbance: str | Mapping[str, Any] | None = None,
        quantization: float = 0.0,
        backlash_drift: float | tuple[float, float] = 0.0,
        reward: TrackingReward | Mapping[str, float] | None = None,
        randomize: bool | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        **plant_params: float,
    ) -> None:
        check_keywords(plant, plant_params)
        self.plant = make_plant(plant, **plant_params)
        n = self.plant.n
        self.nominal_backlash = AsymmetricBacklash() if backlash is None else AsymmetricBacklash.from_spec(backlash)
        self.nominal_reference = make_reference(reference, n)
        self.dt = check_positive("dt", dt)
        self.substeps = check_int_at_least("substeps", substeps, 1)
        self.duration = check_positive("duration", duration)
        self.max_steps = max(1, int(round(self.duration / self.dt)))
        self.v_max = check_positive("v_max", v_max)
        self.x_limit = check_positive("x_limit", x_limit)
        if self.x_limit > 1e30:
            raise ValueError(f"x_limit must be in (0, 1e30] (observations are float32), got {x_limit!r}")
        self.nominal_x0 = self.check_initial_state(self.plant.default_x0() if x0 is None else x0)
        self.observation_noise = check_finite("observation_noise", observation_noise)
        if self.observation_noise < 0.0:
            raise ValueError(f"observation_noise must be >= 0, got {observation_noise!r}")
        self.observe_u = bool(observe_u)
        self.history = check_int_at_least("history", history, 0)
        self.delay = InputDelay(input_delay)
        self.disturbance = None if disturbance is None else LoadDisturbance(disturbance)
        self.quantization = check_quantization(quantization)
        self.wear = BacklashWear(backlash_drift)
        self.reward_fn = TrackingReward.from_spec(reward)
        self.randomization = None if not randomize else DomainRandomization(randomize, self.nominal_backlash, self.nominal_x0, self.nominal_reference)
        v_bound = self.nominal_backlash.v_bound if self.randomization is None else self.randomization.v_bound()
        if self.v_max > v_bound:
            raise ValueError(f"v_max must be in (0, |v*|] = (0, {v_bound:.6g}] (Assumption 1 for every backlash allowed), got {v_max!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode

        lags = range(1, self.history + 1)
        self.obs_names = (
            [f"x{i + 1}" for i in range(n)]
            + ["yr"]
            + [f"yr_d{k}" for k in range(1, n + 1)]
            + ["e", "v_prev"]
            + [f"e_lag{j}" for j in lags]
            + [f"v_lag{j}" for j in lags]
        ) + (["u"] if self.observe_u else [])
        high = np.full(len(self.obs_names), np.inf, dtype=np.float32)
        high[:n] = self.x_limit
        for name in ["v_prev"] + [f"v_lag{j}" for j in lags]:
            high[self.obs_names.index(name)] = self.v_max
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-self.v_max, self.v_max, shape=(1,), dtype=np.float32)

        self.backlash, self.reference = self.nominal_backlash, self.nominal_reference
        self._x: list[float] = [float(value) for value in self.nominal_x0]
        self._u = self._v = self._t = 0.0
        self._steps = 0
        self._diverged = False
        self._history: dict[str, list[float]] = {}
        # The last observation's e, and the history entries: e and v_prev of the observations before it.
        self._last_e = 0.0
        self._lags_e: list[float] = [0.0] * self.history
        self._lags_v: list[float] = [0.0] * self.history
        # The variants' state: commands on their way, this episode's load and wear rate.
        self._line: list[Any] = self.delay.start()
        self._load: dict[str, Any] = {}
        self._wear_rate = 0.0

    @property
    def spec(self) -> gym.envs.registration.EnvSpec | None:
        """The spec ``gym.make`` made the env from, with ``max_episode_steps = round(duration / dt)``."""
        return self._spec

    @spec.setter
    def spec(self, value: gym.envs.registration.EnvSpec | None) -> None:
        # gym.make sets a spec without an episode limit (the registry has none, since the limit
        # follows dt and duration); the env knows its own.
        self._spec = None if value is None else dataclasses.replace(value, max_episode_steps=self.max_steps)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        x0 = self.nominal_x0
        self.backlash, self.reference = self.nominal_backlash, self.nominal_reference
        if self.randomization is not None:
            backlash, x0, params = self.randomization.draw(self.np_random)
            self.backlash = AsymmetricBacklash(**{key: float(value) for key, value in backlash.items()})
            if params:
                self.reference = self.nominal_reference.with_params(**{key: float(value) for key, value in params.items()})
        # The variants draw after the randomisation, in this order, as the batched env does.
        self._load = {} if self.disturbance is None else self.disturbance.draw(self.np_random)
        self._wear_rate = self.wear.draw(self.np_random) if self.wear.active else 0.0
        self._line = self.delay.start()
        if options and "x0" in options:
            x0 = self.check_initial_state(options["x0"])
        self._x = [float(value) for value in x0]
        self._u = self._v = self._t = 0.0
        self._steps = 0
        self._diverged = False
        reference = self.reference.derivatives(0.0, self.plant.n, SCALAR)
        # No past before the start: the history begins filled with the initial error and v = 0.
        self._lags_e, self._lags_v = [self._x[0] - reference[0]] * self.history, [0.0] * self.history
        if self.render_mode is not None:
            self._history = {key: [] for key in ("t", "y", "yr", "v", "u")}
        return self._observe(reference), self._info(reference)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        v = self._read_action(action)
        if self.history:
            self._lags_e = [self._last_e] + self._lags_e[:-1]
            self._lags_v = [self._v] + self._lags_v[:-1]
        v_in, self._line = self.delay.push(self._line, v) if self.delay.periods else (v, self._line)
        backlash = self.backlash
        b_l, b_r = backlash.b_l, backlash.b_r
        if self._wear_rate:
            growth = BacklashWear.growth(self._wear_rate, self._t)
            b_l, b_r = b_l * growth, b_r * growth
        u = backlash_update(self._u, v_in, backlash.m_l, backlash.m_r, b_l, b_r, SCALAR)
        # The load enters the last equation beside g u: the plant integrates u + d / g.
        held = u if self.disturbance is None else u + self.disturbance.value(self._t, self._load, SCALAR) / self.plant.input_gain
        try:
            x = rk4_hold(self.plant, self._x, held, self.dt, self.substeps, SCALAR)
            limit = self.x_limit
            # NaN fails both comparisons, so a non-finite state counts as diverged too.
            diverged = not all(-limit <= value <= limit for value in x)
        except FLOAT_ERRORS:
            x, diverged = [math.nan] * self.plant.n, True
        self._steps += 1
        self._t = self._steps * self.dt
        reference = self.reference.derivatives(self._t, self.plant.n, SCALAR)
        reward = 0.0 if diverged else float(self.reward_fn(x[0] - reference[0], v - self._v, self.dt, SCALAR))
        if diverged:
            # Clipped into the observation space; NaN becomes +x_limit, as in the batched env.
            x = [self.x_limit if math.isnan(value) else min(max(value, -self.x_limit), self.x_limit) for value in x]
        self._x, self._u, self._v, self._diverged = x, u, v, diverged
        truncated = self._steps >= self.max_steps and not diverged
        return self._observe(reference), reward, diverged, truncated, self._info(reference)

    def check_initial_state(self, x0: Any) -> np.ndarray:
        """Return ``x0`` as ``n`` finite numbers within ``[-x_limit, x_limit]``.

        :param x0: an initial state (``reset(options={"x0": ...})`` or the ``x0`` keyword).
        :raises ValueError: naming ``x0`` and the accepted range otherwise.
        """
        x0 = check_vector("x0", x0, self.plant.n)
        if np.any(np.abs(x0) > self.x_limit):
            raise ValueError(f"x0 must lie within [-x_limit, x_limit] = [-{self.x_limit}, {self.x_limit}], got {x0}")
        return x0

    def privileged_state(self) -> dict[str, Any]:
        """What only a privileged controller may read (none of it is in the observation by default):
        the true state ``x``, the actuator's output ``u``, the time ``t``, this episode's backlash
        parameters and its reference.
        """
        return {"x": list(self._x), "u": self._u, "t": self._t, "backlash": self.backlash.as_dict(), "reference": self.reference}

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to the env")
            return None
        from backlash_envs.rendering import render_episode

        return render_episode(self._history, self.backlash, self.v_max)

    def _read_action(self, action: Any) -> float:
        if type(action) is np.ndarray and action.shape == (1,):
            v = float(action[0])
            if math.isfinite(v):
                return min(max(v, -self.v_max), self.v_max)
        try:
            array = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise ValueError(f"action must be a finite number of shape (1,), got {action!r}") from error
        if array.shape not in ((1,), ()):
            raise ValueError(f"action must have shape (1,), got shape {array.shape}")
        v = float(array.reshape(-1)[0])
        if not math.isfinite(v):
            raise ValueError(f"action must be finite, got {v!r}")
        return min(max(v, -self.v_max), self.v_max)

    def _observe(self, reference: list[float]) -> np.ndarray:
        x = self._x
        noise = self.observation_noise
        if noise > 0.0:
            x = [value + noise * self.np_random.standard_normal() for value in x]
        if self.quantization > 0.0:
            x = [quantize(value, self.quantization, SCALAR) for value in x]
        self._last_e = x[0] - reference[0]
        entries = [*x, *reference, self._last_e, self._v, *self._lags_e, *self._lags_v]
        if self.observe_u:
            entries.append(self._u)
        if self._diverged or noise > 0.0 or self.quantization > 0.0:
            obs = np.clip(np.nan_to_num(np.array(entries)), self.observation_space.low, self.observation_space.high).astype(np.float32)
        else:
            obs = np.array(entries, dtype=np.float32)
        if self.render_mode is not None:
            for key, value in zip(("t", "y", "yr", "v", "u"), (self._t, x[0], reference[0], self._v, self._u)):
                self._history[key].append(value)
        return obs

    def _info(self, reference: list[float]) -> dict[str, Any]:
        return {
            "t": self._t,
            "x": np.array(self._x),
            "u": self._u,
            "v": self._v,
            "yr": reference[0],
            "e": self._x[0] - reference[0],
            "diverged": self._diverged,
        }


def unwrap_tracking_env(env: gym.Env) -> BacklashTrackingEnv:
    """The :class:`BacklashTrackingEnv` under ``env``'s wrappers.

    :param env: a backlash env, wrapped or not.
    :raises TypeError: if ``env`` is not one.
    """
    inner = env.unwrapped
    if not isinstance(inner, BacklashTrackingEnv):
        raise TypeError(f"env must be a backlash_envs env (a BacklashTrackingEnv under its wrappers), got {type(inner).__name__}")
    return inner


def check_keywords(plant: Any, params: Mapping[str, Any]) -> None:
    """Refuse a keyword that is neither the env's nor its named plant's, suggesting the nearest valid one.

    :param plant: the env's ``plant`` argument (a name of :data:`~backlash_envs.plants.PLANTS`, or an
        instance, which takes no keywords).
    :param params: the keywords left over for the plant.
    :raises ValueError: naming the first unknown keyword, the nearest valid one and every accepted one.
    """
    if not params or (isinstance(plant, str) and plant not in PLANTS):
        return  # an unknown plant name is make_plant's error
    accepted = [] if not isinstance(plant, str) else [name for name in inspect.signature(PLANTS[plant]).parameters]
    unknown = [name for name in params if name not in accepted]
    if not unknown:
        return
    env_keywords = [name for name in inspect.signature(BacklashTrackingEnv).parameters if name != "plant_params"]
    near = difflib.get_close_matches(unknown[0], env_keywords + accepted, n=1)
    owner = f"plant {plant!r}" if isinstance(plant, str) else "a plant instance"
    raise ValueError(
        f"unknown keyword {unknown[0]!r}"
        + (f"; did you mean {near[0]!r}?" if near else "")
        + f" (the env takes {', '.join(env_keywords)}; {owner} takes {', '.join(accepted) or 'none'})"
    )
