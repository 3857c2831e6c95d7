import gymnasium as gym
import pytest
import torch

import backlash_envs  # noqa: F401
from agents import load_pretrained
from agents.common.config import AGENT_NAMES, RESIDUAL_AGENTS
from agents.common.fingerprint import BAND_METRICS, PROBE_RTOL, agent_band, paper_episode, probe_error, read_probe, within_band
from agents.common.loading import load_agent
from agents.common.pretrained import available_pretrained, pretrained_folder, shipped_seeds, trained_version
from agents.experiments import memory_ablation
from agents.training.model_selection import observation_kwargs
from backlash_envs.registration import ENV_IDS, SCENARIOS, randomized_id, versioned

SHIPPED = [(algo, env_id, seed) for algo, env_id, seed, _ in available_pretrained()]


def test_agents_are_shipped_for_both_tasks_and_each_trained_on_the_distribution():
    assert {env_id for _, env_id, _ in SHIPPED} == set(SCENARIOS)
    for algo, env_id, seed in SHIPPED:
        metadata = load_pretrained(algo, env_id, seed).metadata
        # Trained on the task's Randomized id: v0's, until v1's agents are trained (agents.common.pretrained).
        assert metadata["env_id"] == randomized_id(versioned(env_id, trained_version(algo, env_id))) and metadata["seed"] == seed
        # The benchmark's task: at most an observation keyword (the residual SAC sees a history).
        assert set(metadata["env_kwargs"]) <= {"history"} and metadata["selected"]["split"] == "validation"


@pytest.mark.parametrize(("algo", "env_id", "seed"), SHIPPED)
def test_shipped_network_reproduces_its_probe(algo, env_id, seed):
    # A forward pass differs across CPUs by a few float32 ulps (about 1e-7): the probe is tight.
    policy = load_pretrained(algo, env_id, seed)
    assert probe_error(policy, read_probe(pretrained_folder(algo, env_id, seed))) <= PROBE_RTOL


@pytest.mark.parametrize(("algo", "env_id", "seed"), SHIPPED)
@pytest.mark.slow
def test_shipped_agent_closed_loop_stays_in_its_rounding_band(algo, env_id, seed):
    # The closed loop amplifies those ulps: each metric is checked against the spread of 16 episodes
    # whose actions were perturbed by 1e-6 relative at training time (agents.common.fingerprint).
    policy = load_pretrained(algo, env_id, seed)
    metadata = policy.metadata
    assert metadata["algo"] == RESIDUAL_AGENTS.get(algo, algo) and metadata["commit"] != "unknown"
    assert metadata["command"].startswith("backlash train") and ("--residual" in metadata["command"]) == (algo in RESIDUAL_AGENTS)
    assert metadata.get("base") == ("scheme1_aw" if algo in RESIDUAL_AGENTS else None)
    _, metrics = paper_episode(policy, env_id)
    assert metrics["diverged"] == metadata["evaluation"]["diverged"]
    band = agent_band(metadata)
    outside = {name: (metrics[name], band[name]) for name in BAND_METRICS if not within_band(metrics[name], band[name])}
    assert not outside


def test_the_checks_catch_a_corrupted_or_swapped_model():
    (algo, env_id, seed), *others = SHIPPED
    folder = pretrained_folder(algo, env_id, seed)
    probe, band = read_probe(folder), agent_band(load_pretrained(algo, env_id, seed).metadata)
    corrupted = load_pretrained(algo, env_id, seed)
    generator = torch.Generator().manual_seed(0)
    with torch.no_grad():
        for parameter in corrupted.model.policy.parameters():
            parameter.mul_(1.0 + 1e-3 * torch.randn(parameter.shape, generator=generator))
    assert probe_error(corrupted, probe) > 10 * PROBE_RTOL
    swapped_keys = [other for other in others if other[:2] == (algo, env_id)]
    assert swapped_keys
    caught_by_band = []
    for swapped_key in swapped_keys:
        swapped = load_pretrained(*swapped_key)
        assert probe_error(swapped, probe) > 10 * PROBE_RTOL  # the probe tells every other seed apart
        _, metrics = paper_episode(swapped, env_id)
        caught_by_band.append(not all(within_band(metrics[name], band[name]) for name in BAND_METRICS))
    # The band is the coarse check (two seeds may track the paper's scenario alike): it catches some.
    assert any(caught_by_band)


def test_within_band_widens_by_half_the_width_and_two_percent():
    assert within_band(1.0, [1.0, 1.0]) and within_band(1.019, [1.0, 1.0]) and not within_band(1.03, [1.0, 1.0])
    assert within_band(1.62, [1.0, 1.4]) and within_band(0.78, [1.0, 1.4]) and not within_band(0.76, [1.0, 1.4])
    assert within_band(float("nan"), [None, None]) and not within_band(0.1, [None, None])


def test_unknown_pretrained_names_and_seeds():
    with pytest.raises(ValueError, match="ppo, sac, td3"):
        load_pretrained("a2c", ENV_IDS[0])
    with pytest.raises(ValueError, match=r"^unknown agent 'residual_sca'; did you mean 'residual_sac'\? \(shipped: "):
        load_pretrained("residual_sca", ENV_IDS[0])
    # Listed only where shipped: residual_td3 has settings to train, no shipped agent.
    with pytest.raises(ValueError) as listed:
        load_pretrained("a2c", ENV_IDS[0])
    assert "residual_sac" in str(listed.value) and "residual_td3" not in str(listed.value)
    with pytest.raises(
        FileNotFoundError, match=r"^no shipped residual_td3 agent for backlash_envs/Example1-v1 \(residual_td3 is not shipped for any task; "
    ):
        load_pretrained("residual_td3", "Example1-v1")
    with pytest.raises(FileNotFoundError, match=r"\(ppo_lstm is shipped for backlash_envs/Example1-v1, backlash_envs/RobotArm-v1 only; "):
        load_pretrained("ppo_lstm", "MotorArm-v1")
    with pytest.raises(ValueError, match="env id"):
        load_pretrained("ppo", "Pendulum-v1")
    with pytest.raises(FileNotFoundError, match="seed 99"):
        load_pretrained(SHIPPED[0][0], SHIPPED[0][1], 99)


def test_the_short_id_the_command_line_takes_loads_the_same_agent():
    algo, env_id, seed = SHIPPED[0][:3]
    short = env_id.split("/")[-1]
    assert load_pretrained(algo, short, seed).metadata == load_pretrained(algo, env_id, seed).metadata


def test_randomized_id_finds_the_same_agent_and_it_runs_on_a_fresh_env():
    algo, env_id, seed = SHIPPED[0]
    assert shipped_seeds(algo, env_id.replace("-v1", "Randomized-v1")) == shipped_seeds(algo, env_id)
    policy = load_pretrained(algo, env_id.replace("-v1", "Randomized-v1"), seed)
    obs, _ = gym.make(env_id).reset(seed=3)
    action, _ = policy.predict(obs)
    assert action.shape == (1,) and abs(float(action[0])) <= 50.0
    assert {algo for algo, _, _ in SHIPPED} <= set(AGENT_NAMES)


MEMORY = [
    (variant, env_id, seed, folder)
    for variant, (where, _) in memory_ablation.VARIANTS.items()
    if where == "memory"
    for env_id in ENV_IDS
    for seed, folder in memory_ablation.variant_folders(variant, env_id).items()
]


@pytest.mark.parametrize(("variant", "env_id", "seed", "folder"), MEMORY)
@pytest.mark.slow
def test_memory_ablation_agents_reproduce_their_probe_and_band(variant, env_id, seed, folder):
    policy = load_agent(folder)
    metadata = policy.metadata
    assert metadata["env_id"] == env_id.replace("-v1", "Randomized-v1") and metadata["seed"] == seed and metadata["algo"] == "ppo"
    if variant == "ppo":  # the memoryless reference: 0.1.0's shipped PPO, trained with ppo.yml of then
        assert not metadata["env_kwargs"] and metadata["n_envs"] == 8
    else:
        assert metadata["env_kwargs"] and f"memory/{variant}.yml" in metadata["command"]
    assert probe_error(policy, read_probe(folder)) <= PROBE_RTOL
    _, metrics = paper_episode(policy, env_id, observation_kwargs(metadata["env_kwargs"]))
    assert metrics["diverged"] == metadata["evaluation"]["diverged"]
    band = agent_band(metadata)
    assert not {name: metrics[name] for name in BAND_METRICS if not within_band(metrics[name], band[name])}


def test_the_band_holds_the_unperturbed_episode():
    metadata = {
        "evaluation": {"rmse_ss": 0.9, "tv_rate": 5.0, "rmse": float("nan")},
        "evaluation_band": {"rmse_ss": [1.0, 1.2], "tv_rate": [4.0, 6.0], "rmse": [None, None]},
    }
    band = agent_band(metadata)
    assert band == {"rmse_ss": [0.9, 1.2], "tv_rate": [4.0, 6.0], "rmse": [None, None]}
    assert within_band(0.9, band["rmse_ss"]) and not within_band(0.9, metadata["evaluation_band"]["rmse_ss"][:1] * 2)
