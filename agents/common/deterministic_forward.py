"""The deterministic action of an SB3 MLP policy as a chain of plain tensor operations.

SB3's ``policy._predict(obs, deterministic=True)`` calls a dozen modules and builds an action
distribution every step only to take its mode; on the benchmark's batches that costs more than the
env's step. The chain here runs the same layers in the same order on the same tensors (``F.linear``
with the layers' own weights, the same activations, SAC's ``tanh`` of the mean), so its actions equal
SB3's bit for bit (tests/test_deterministic_forward.py). A policy it does not know (a recurrent one,
gSDE on SAC, another features extractor or layer type) gets ``None``: its caller then asks SB3.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any


def deterministic_forward(policy: Any) -> Callable[[Any], Any] | None:
    """A function from a batch of (normalised) observations to the deterministic actions of
    ``policy``, equal to ``policy._predict(obs, deterministic=True)``; ``None`` if ``policy`` is not
    an MLP policy of SAC, TD3 or PPO made of the layers this module knows.

    :param policy: an SB3 policy (``model.policy``).
    """
    chain = _actor_chain(policy)
    steps = None if chain is None else _chain_steps(chain)
    if steps is None:
        return None

    def forward(observation: Any) -> Any:
        x = observation.float()  # SB3's preprocess_obs of a Box observation
        for step in steps:
            x = step(x)
        return x

    return forward


def recurrent_deterministic_forward(policy: Any) -> Callable[[Any, Any, Any], tuple[Any, Any]] | None:
    """For sb3-contrib's recurrent PPO policy: a function ``(observations, states, starts) ->
    (actions, states)``, one step of ``policy.predict(obs, state, episode_start, deterministic=True)``
    with the LSTM's states kept as tensors between steps (``None`` at the start): the same LSTM call
    (the policy's own ``_process_sequence``), then the actor's layers as for :func:`deterministic_forward`;
    ``None`` for any other policy.

    :param policy: an SB3 policy (``model.policy``).
    """
    import torch
    from gymnasium import spaces
    from stable_baselines3.common.distributions import DiagGaussianDistribution, StateDependentNoiseDistribution

    if not hasattr(policy, "lstm_actor") or not isinstance(policy.observation_space, spaces.Box) or policy.squash_output:
        return None
    if not isinstance(policy.action_dist, (DiagGaussianDistribution, StateDependentNoiseDistribution)):
        return None
    features, actor = _chain_steps([policy.pi_features_extractor]), _chain_steps([policy.mlp_extractor.policy_net, policy.action_net])
    if features is None or actor is None:
        return None
    shape = policy.lstm_hidden_state_shape

    def forward(observation: Any, states: Any, starts: Any) -> tuple[Any, Any]:
        x = observation.float()
        for step in features:
            x = step(x)
        if states is None:  # predict's zeros, one column per row
            zeros = torch.zeros((shape[0], x.shape[0], shape[2]), dtype=torch.float32)
            states = (zeros, zeros.clone())
        latent, states = policy._process_sequence(x, states, starts.float(), policy.lstm_actor)
        for step in actor:
            latent = step(latent)
        return latent, states

    return forward


def _actor_chain(policy: Any) -> list[Any] | None:
    import torch
    from gymnasium import spaces
    from stable_baselines3.common.distributions import DiagGaussianDistribution, StateDependentNoiseDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.sac.policies import SACPolicy
    from stable_baselines3.td3.policies import TD3Policy

    if not isinstance(policy.observation_space, spaces.Box):
        return None
    if isinstance(policy, SACPolicy):
        actor = policy.actor
        # The mode of SAC's squashed Gaussian is tanh of its mean (gSDE's is not handled here).
        return None if actor.use_sde else [actor.features_extractor, actor.latent_pi, actor.mu, torch.nn.Tanh()]
    if isinstance(policy, TD3Policy):
        return [policy.actor.features_extractor, policy.actor.mu]
    if type(policy) is ActorCriticPolicy and not policy.squash_output:
        # The mode of PPO's Gaussian (plain or gSDE, unsquashed) is its mean: action_net of the actor's latent.
        if not isinstance(policy.action_dist, (DiagGaussianDistribution, StateDependentNoiseDistribution)):
            return None
        return [policy.pi_features_extractor, policy.mlp_extractor.policy_net, policy.action_net]
    return None


def _chain_steps(modules: Any) -> list[Callable[[Any], Any]] | None:
    # The steps of modules applied one after another; None if one of them is not known.
    steps: list[Callable[[Any], Any]] = []
    for module in modules:
        flat = _steps(module)
        if flat is None:
            return None
        steps += flat
    return steps


def _steps(module: Any) -> list[Callable[[Any], Any]] | None:
    import torch
    import torch.nn.functional as F
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if isinstance(module, FlattenExtractor):
        module = module.flatten
    if isinstance(module, torch.nn.Sequential):
        return _chain_steps(module)
    if isinstance(module, torch.nn.Linear):
        return [partial(F.linear, weight=module.weight, bias=module.bias)]
    if isinstance(module, torch.nn.ReLU):
        return [F.relu]
    if isinstance(module, torch.nn.Tanh):
        return [torch.tanh]
    if isinstance(module, torch.nn.Flatten):
        return [partial(torch.flatten, start_dim=module.start_dim, end_dim=module.end_dim)]
    return None
