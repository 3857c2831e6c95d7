import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from agents import load_pretrained
from agents.config import ALGOS
from agents.pretrained import available_pretrained
from backlash_envs.registration import ENV_IDS
from backlash_envs.rollout import run_episode


def test_every_agent_is_shipped():
    assert {(algo, env_id) for algo, env_id, _ in available_pretrained()} == {(a, e) for a in ALGOS for e in ENV_IDS}


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_shipped_agent_reproduces_its_recorded_metrics(algo, env_id):
    policy = load_pretrained(algo, env_id)
    metadata = policy.metadata
    assert metadata["algo"] == algo and metadata["env_id"] == env_id
    assert metadata["command"].startswith("backlash train") and metadata["commit"] != "unknown"
    _, metrics = run_episode(gym.make(env_id), policy, seed=0)
    for key, recorded in metadata["evaluation"].items():
        if key in metrics:
            if recorded is None:
                assert not np.isfinite(metrics[key])
            else:
                assert metrics[key] == pytest.approx(recorded, rel=1e-3, abs=1e-6), key


def test_unknown_pretrained_names():
    with pytest.raises(ValueError, match="ppo, sac, td3"):
        load_pretrained("a2c", ENV_IDS[0])
    with pytest.raises(ValueError, match="env id"):
        load_pretrained("ppo", "Pendulum-v1")
