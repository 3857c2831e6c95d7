"""Stable-Baselines3 on the native batched env: an SB3 ``VecEnv`` over a Gymnasium vector env.

SB3 takes its own ``VecEnv`` (reset in the same step, ``terminal_observation`` in the infos, a
list of infos); the adapter runs the batched env in Gymnasium's ``SameStep`` autoreset mode and
translates. Actions arrive in [-1, 1] and are scaled to ``[-v_max, v_max]``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from backlash_envs.registration import registered_kwargs


class NativeVecEnv(VecEnv):
    """An SB3 ``VecEnv`` backed by :class:`~backlash_envs.vector_env.BacklashTrackingVectorEnv`.

    :param env_id: a registered env id.
    :param num_envs: the batch size.
    :param env_kwargs: the env's keywords.
    :param wrap: a function that wraps the batched env (e.g. the residual task), or ``None``.
    """

    def __init__(self, env_id: str, num_envs: int, env_kwargs: dict[str, Any] | None = None, wrap: Any = None) -> None:
        kwargs = {**registered_kwargs(env_id), **(env_kwargs or {})}
        self.venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", autoreset_mode="SameStep", **kwargs)
        if wrap is not None:
            self.venv = wrap(self.venv)
        single_action_space = self.venv.single_action_space
        if not isinstance(single_action_space, spaces.Box):
            raise TypeError(f"{env_id} must have a Box action space, got {single_action_space}")
        self._scale = float(single_action_space.high[0])
        action_space = spaces.Box(-1.0, 1.0, shape=self.venv.single_action_space.shape, dtype=np.float32)
        super().__init__(num_envs, self.venv.single_observation_space, action_space)
        self._actions = np.zeros((num_envs, 1), dtype=np.float64)

    def reset(self) -> np.ndarray:
        seeds = [s for s in self._seeds if s is not None]
        seed = seeds if len(seeds) == self.num_envs else None
        # VectorEnv.reset is typed ``int | None``; the backlash batched env takes one seed per env.
        obs, _ = self.venv.reset(seed=seed)  # type: ignore[arg-type]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, terminated, truncated, info = self.venv.step(np.clip(self._actions, -1.0, 1.0) * self._scale)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["diverged"] = bool(terminated[i])
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        # Every env of the batch shares the batched env's parameters; "unwrapped" is the batched env.
        value = self.venv.unwrapped if attr_name == "unwrapped" else getattr(self.venv.unwrapped, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"the batched env's attributes are shared by every env; cannot set {attr_name!r} per env")

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        method = getattr(self.venv.unwrapped, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
