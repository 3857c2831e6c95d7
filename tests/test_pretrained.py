import gymnasium as gym
import pytest
import torch

import backlash_envs  # noqa: F401
from agents import load_pretrained
from agents.config import ALGOS
from agents.fingerprint import BAND_METRICS, PROBE_RTOL, paper_episode, probe_error, read_probe, within_band
from agents.pretrained import available_pretrained, pretrained_folder
from backlash_envs.registration import ENV_IDS

SHIPPED = [(algo, env_id) for algo in ALGOS for env_id in ENV_IDS]


def test_every_agent_is_shipped():
    assert {(algo, env_id) for algo, env_id, _ in available_pretrained()} == set(SHIPPED)


@pytest.mark.parametrize(("algo", "env_id"), SHIPPED)
def test_shipped_network_reproduces_its_probe(algo, env_id):
    # A forward pass differs across CPUs by a few float32 ulps (about 1e-7): the probe is tight.
    policy = load_pretrained(algo, env_id)
    assert probe_error(policy, read_probe(pretrained_folder(algo, env_id))) <= PROBE_RTOL


@pytest.mark.parametrize(("algo", "env_id"), SHIPPED)
def test_shipped_agent_closed_loop_stays_in_its_rounding_band(algo, env_id):
    # The closed loop amplifies those ulps: each metric is checked against the spread of 16 episodes
    # whose actions were perturbed by 1e-6 relative at training time (agents.fingerprint).
    policy = load_pretrained(algo, env_id)
    metadata = policy.metadata
    assert metadata["algo"] == algo and metadata["env_id"] == env_id
    assert metadata["command"].startswith("backlash train") and metadata["commit"] != "unknown"
    _, metrics = paper_episode(policy, env_id)
    assert metrics["diverged"] == metadata["evaluation"]["diverged"]
    outside = {name: (metrics[name], metadata["evaluation_band"][name]) for name in BAND_METRICS if not within_band(metrics[name], metadata["evaluation_band"][name])}
    assert not outside


def test_the_checks_catch_a_corrupted_or_swapped_model():
    algo, env_id = "sac", ENV_IDS[1]
    probe, band = read_probe(pretrained_folder(algo, env_id)), load_pretrained(algo, env_id).metadata["evaluation_band"]
    corrupted = load_pretrained(algo, env_id)
    generator = torch.Generator().manual_seed(0)
    with torch.no_grad():
        for parameter in corrupted.model.policy.parameters():
            parameter.mul_(1.0 + 1e-3 * torch.randn(parameter.shape, generator=generator))
    assert probe_error(corrupted, probe) > 10 * PROBE_RTOL
    swapped = load_pretrained("td3", env_id)
    assert probe_error(swapped, probe) > 10 * PROBE_RTOL
    _, metrics = paper_episode(swapped, env_id)
    assert not all(within_band(metrics[name], band[name]) for name in BAND_METRICS)


def test_within_band_widens_by_half_the_width_and_two_percent():
    assert within_band(1.0, [1.0, 1.0]) and within_band(1.019, [1.0, 1.0]) and not within_band(1.03, [1.0, 1.0])
    assert within_band(1.62, [1.0, 1.4]) and within_band(0.78, [1.0, 1.4]) and not within_band(0.76, [1.0, 1.4])
    assert within_band(float("nan"), [None, None]) and not within_band(0.1, [None, None])


def test_unknown_pretrained_names():
    with pytest.raises(ValueError, match="ppo, sac, td3"):
        load_pretrained("a2c", ENV_IDS[0])
    with pytest.raises(ValueError, match="env id"):
        load_pretrained("ppo", "Pendulum-v1")


def test_pretrained_agent_runs_on_a_fresh_env():
    policy = load_pretrained("ppo", ENV_IDS[0])
    obs, _ = gym.make(ENV_IDS[0]).reset(seed=3)
    action, _ = policy.predict(obs)
    assert action.shape == (1,) and abs(float(action[0])) <= 50.0
