"""The plain-tensor deterministic actions equal SB3's bit for bit, and policies it does not know
are left to SB3."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO, SAC, TD3

from agents.common.deterministic_forward import deterministic_forward, recurrent_deterministic_forward
from agents.common.pretrained import load_pretrained

ARM = "backlash_envs/RobotArm-v1"


def observations(policy, rows):
    size = policy.observation_space.shape[0]
    return torch.as_tensor(np.random.default_rng(rows).normal(0.0, 3.0, size=(rows, size)).astype(np.float32))


def assert_equals_sb3(policy):
    forward = deterministic_forward(policy)
    assert forward is not None
    policy.set_training_mode(False)
    for rows in (1, 7, 256):
        obs = observations(policy, rows)
        with torch.no_grad():
            assert torch.equal(forward(obs), policy._predict(obs, deterministic=True))


@pytest.mark.parametrize(
    "make",
    [
        lambda env: SAC("MlpPolicy", env, policy_kwargs={"net_arch": [32, 16]}, seed=1),
        lambda env: TD3("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, seed=2),
        lambda env: PPO("MlpPolicy", env, seed=3),
        lambda env: PPO("MlpPolicy", env, use_sde=True, policy_kwargs={"log_std_init": -2, "net_arch": {"pi": [16, 16], "vf": [8]}}, seed=4),
        lambda env: PPO("MlpPolicy", env, policy_kwargs={"activation_fn": torch.nn.ReLU, "share_features_extractor": False}, seed=5),
    ],
    ids=["sac", "td3", "ppo", "ppo-gsde", "ppo-relu-separate-extractors"],
)
def test_new_models_act_as_sb3_does(make):
    model = make(gym.make(ARM))
    # Weights off their initial values, so that no layer is an accidental identity.
    with torch.no_grad():
        for parameter in model.policy.parameters():
            parameter.add_(0.1 * torch.randn_like(parameter))
    assert_equals_sb3(model.policy)


@pytest.mark.parametrize("algo", ["sac", "ppo", "td3"])
def test_shipped_agents_act_as_sb3_does(algo):
    assert_equals_sb3(load_pretrained(algo, ARM, seed=0).model.policy)


def steps_equal_sb3(policy, rows=6, steps=40):
    # Step by step from zero states, with episode starts now and then on some rows: the same actions
    # (after predict's clip) and the same LSTM states as sb3-contrib's predict.
    forward = recurrent_deterministic_forward(policy)
    assert forward is not None
    rng = np.random.default_rng(0)
    ours = theirs = None
    for step in range(steps):
        obs = rng.normal(0.0, 2.0, size=(rows, policy.observation_space.shape[0])).astype(np.float32)
        starts = np.ones(rows, dtype=bool) if step == 0 else rng.random(rows) < 0.2
        expected, theirs = policy.predict(obs, state=theirs, episode_start=starts, deterministic=True)
        with torch.no_grad():
            actions, ours = forward(torch.as_tensor(obs), ours, torch.as_tensor(starts))
        low, high = policy.action_space.low, policy.action_space.high
        assert np.array_equal(np.clip(actions.numpy(), low, high), expected)
        assert all(np.array_equal(mine.numpy(), sb3) for mine, sb3 in zip(ours, theirs))


def test_recurrent_steps_equal_sb3_contrib():
    model = RecurrentPPO("MlpLstmPolicy", gym.make(ARM), policy_kwargs={"lstm_hidden_size": 16, "net_arch": [8]}, seed=6)
    with torch.no_grad():
        for parameter in model.policy.parameters():
            parameter.add_(0.1 * torch.randn_like(parameter))
    model.policy.set_training_mode(False)
    steps_equal_sb3(model.policy)
    steps_equal_sb3(load_pretrained("ppo_lstm", ARM, seed=0).model.policy)


def test_policies_it_does_not_know_are_left_to_sb3():
    env = gym.make(ARM)
    assert deterministic_forward(RecurrentPPO("MlpLstmPolicy", env, seed=0).policy) is None
    assert recurrent_deterministic_forward(PPO("MlpPolicy", env, seed=0).policy) is None
    assert deterministic_forward(SAC("MlpPolicy", env, use_sde=True, seed=0).policy) is None
    assert deterministic_forward(PPO("MlpPolicy", env, policy_kwargs={"activation_fn": torch.nn.ELU}, seed=0).policy) is None
