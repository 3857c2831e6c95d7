"""CAPS's temporal smoothness term for SAC: it smooths the actor, and trains and loads as SAC does."""

import numpy as np
import pytest
import torch
import yaml

from agents.common.config import load_config
from agents.common.loading import load_agent
from agents.methods.smoothing import SmoothSAC
from agents.training.train import make_training_env, model_class_of, train

ARM_RANDOMIZED = "backlash_envs/RobotArmRandomized-v1"
TINY = {
    "n_envs": 2,
    "n_timesteps": 600,
    "policy": "MlpPolicy",
    "normalize": True,
    "learning_starts": 100,
    "buffer_size": 2000,
    "batch_size": 64,
    "policy_kwargs": "dict(net_arch=[16])",
    "validation_interval": 600,
    "validation_scenarios": 2,
}


def _trained(tmp_path, name, smoothness, **extra):
    path = tmp_path / f"{name}.yml"
    path.write_text(yaml.safe_dump({ARM_RANDOMIZED: {**TINY, "smoothness": smoothness, **extra}}))
    config = load_config("sac", ARM_RANDOMIZED, path)
    model_class, kwargs = model_class_of("sac", config)
    model = model_class(config.policy, make_training_env(config, 0), seed=0, device="cpu", **kwargs)
    model.learn(600)
    return model


def test_the_smoothness_term_smooths_the_actor(tmp_path):
    plain, smooth = _trained(tmp_path, "plain", 0.0), _trained(tmp_path, "smooth", 50.0)
    assert isinstance(smooth, SmoothSAC) and smooth.residual_scale is None
    # The same transitions for both actors (each normalises them with its own statistics).
    data = plain.replay_buffer.sample(512)
    with torch.no_grad():
        changes = [model.input_change(data).item() for model in (plain, smooth)]
    assert changes[1] < 0.5 * changes[0]


def test_a_residual_agents_change_counts_its_bases_input(tmp_path):
    model = _trained(tmp_path, "residual", 1.0, residual="scheme1_aw")
    assert model.residual_scale == 10.0
    data = model.replay_buffer.sample(256)
    with torch.no_grad():
        actor_only = (
            (
                model.actor(model._normalised(data.next_observations), deterministic=True)
                - model.actor(model._normalised(data.observations), deterministic=True)
            )
            .abs()
            .mean()
        )
        base_only = ((data.next_observations[:, -1] - data.observations[:, -1]) / 10.0).abs().mean()
        total = model.input_change(data)
    assert abs(actor_only - base_only) - 1e-6 <= total <= actor_only + base_only + 1e-6
    assert total.item() != pytest.approx(actor_only.item())


@pytest.mark.slow
def test_a_smooth_residual_agent_trains_ships_and_loads(tmp_path):
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({ARM_RANDOMIZED: {**TINY, "residual": "scheme1_aw", "smoothness": 5.0}}))
    metadata = train("sac", ARM_RANDOMIZED, tmp_path / "m", progress=False, hyperparams=path)
    assert np.isfinite(metadata["evaluation"]["rmse_ss"])
    assert load_agent(tmp_path / "m").agent.model.smoothness == 5.0


def test_smoothness_is_checked(tmp_path):
    path = tmp_path / "bad.yml"
    path.write_text(yaml.safe_dump({ARM_RANDOMIZED: {**TINY, "smoothness": 1.0}}))
    with pytest.raises(ValueError, match="smoothness is a SAC option"):
        model_class_of("td3", load_config("td3", ARM_RANDOMIZED, path))
    config = load_config("sac", ARM_RANDOMIZED, path)
    with pytest.raises(ValueError, match="smoothness must be >= 0"):
        SmoothSAC("MlpPolicy", make_training_env(config, 0), smoothness=-1.0)
