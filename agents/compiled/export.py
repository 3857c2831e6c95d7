"""The SB3 (torch) model a compiled run ships: the same algorithm, spaces and networks, with the
run's weights copied in, so that ``model.zip`` is the file every other path writes and reads
(:mod:`agents.common.model_files`), and the normaliser's statistics as ``normalization.json``.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from agents.compiled.common import CLIP, EPSILON, Stats


class TorchModel:
    """An SB3 model of ``algo`` for ``env_id``'s spaces, whose weights :meth:`load` replaces.

    :param algo: ``sac``, ``td3`` or ``ppo``.
    :param env_id: the env trained on.
    :param env_kwargs: its keywords (they shape the observation).
    :param algo_kwargs: the run's SB3 keywords (``policy_kwargs``, ``gamma``, ``learning_rate``, ``use_sde``, ...).
    """

    def __init__(self, algo: str, env_id: str, env_kwargs: dict[str, Any], algo_kwargs: dict[str, Any]) -> None:
        import copy

        import gymnasium as gym
        from gymnasium.wrappers import RescaleAction
        from stable_baselines3.common.vec_env import DummyVecEnv

        from agents.common.agent_policy import algorithm_class

        venv = DummyVecEnv([lambda: RescaleAction(gym.make(env_id, **env_kwargs), np.float32(-1.0), np.float32(1.0))])
        # What shapes the networks and what the file records; the buffers' sizes are not needed.
        kept = ("policy_kwargs", "gamma", "learning_rate") + (("use_sde", "sde_sample_freq") if algo == "ppo" else ())
        kwargs = copy.deepcopy({key: value for key, value in algo_kwargs.items() if key in kept})
        kwargs |= {"n_steps": 64, "batch_size": 64} if algo == "ppo" else {"buffer_size": 1}
        self.algo = algo
        self.model = algorithm_class(algo)("MlpPolicy", venv, device="cpu", verbose=0, **kwargs)

    def load(self, params: dict[str, Any], num_timesteps: int) -> Any:
        """Copy a run's networks in (one seed's, as NumPy or JAX arrays) and return the SB3 model.

        :param params: SAC's ``actor``, ``critics``, ``targets``, ``log_ent``; TD3's ``actor``,
            ``actor_target``, ``critics``, ``targets``; or PPO's ``pi``, ``mean``, ``log_std``, ``vf``, ``value``.
        :param num_timesteps: the env steps trained.
        :raises ValueError: if a layer's shape does not fit.
        """
        import torch

        policy = self.model.policy
        with torch.no_grad():
            if self.algo in ("sac", "td3"):
                for online, target, layers, target_layers in zip(
                    policy.critic.q_networks, policy.critic_target.q_networks, params["critics"], params["targets"]
                ):
                    _copy(_linears(online), layers)
                    _copy(_linears(target), target_layers)
            if self.algo == "td3":
                _copy(_linears(policy.actor.mu), params["actor"])
                _copy(_linears(policy.actor_target.mu), params["actor_target"])
            elif self.algo == "sac":
                actor = params["actor"]
                _copy(_linears(policy.actor.latent_pi) + [policy.actor.mu, policy.actor.log_std], [*actor["body"], actor["mu"], actor["log_std"]])
                self.model.log_ent_coef.copy_(torch.as_tensor(np.array(params["log_ent"], dtype=np.float32)).reshape(self.model.log_ent_coef.shape))
            else:
                _copy(_linears(policy.mlp_extractor.policy_net) + [policy.action_net], [*params["pi"], params["mean"]])
                _copy(_linears(policy.mlp_extractor.value_net) + [policy.value_net], [*params["vf"], params["value"]])
                log_std = np.array(params["log_std"], dtype=np.float32)
                if log_std.shape != tuple(policy.log_std.shape):
                    raise ValueError(f"log_std {log_std.shape} does not fit the torch policy's {tuple(policy.log_std.shape)}")
                policy.log_std.copy_(torch.as_tensor(log_std))
        self.model.num_timesteps = int(num_timesteps)
        return self.model


def normalizer(stats: Stats, normalizes: bool) -> Any:
    """What :func:`~agents.common.model_files.write_normalization` and the validation read of a
    ``VecNormalize``, for one seed's statistics.

    :param stats: the observation statistics (their shape is the observation's).
    :param normalizes: whether the run normalises observations (else the identity, ``norm_obs=False``).
    """
    rms = SimpleNamespace(mean=np.asarray(stats.mean, dtype=np.float64), var=np.asarray(stats.var, dtype=np.float64), count=float(stats.count))
    space = SimpleNamespace(shape=rms.mean.shape)
    if not normalizes:
        return SimpleNamespace(norm_obs=False, observation_space=space)
    return SimpleNamespace(norm_obs=True, obs_rms=rms, clip_obs=CLIP, epsilon=EPSILON, observation_space=space)


def _linears(sequential: Any) -> list[Any]:
    import torch

    return [module for module in sequential if isinstance(module, torch.nn.Linear)]


def _copy(linears: list[Any], layers: list[dict[str, Any]]) -> None:
    # The JAX kernel is (in, out), torch's weight (out, in).
    import torch

    if len(linears) != len(layers):
        raise ValueError(f"the run has {len(layers)} dense layers, the torch network {len(linears)}: not the same architecture")
    for index, (linear, layer) in enumerate(zip(linears, layers)):
        kernel, bias = np.array(layer["kernel"], dtype=np.float32), np.array(layer["bias"], dtype=np.float32)
        if kernel.T.shape != tuple(linear.weight.shape):
            raise ValueError(f"layer {index}: kernel {kernel.shape} does not fit torch weight {tuple(linear.weight.shape)}")
        linear.weight.copy_(torch.as_tensor(np.ascontiguousarray(kernel.T)))
        linear.bias.copy_(torch.as_tensor(bias))
