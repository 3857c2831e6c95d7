"""A learned policy runs on the base it was made with: residual agents and the simplex supervisor
record their base's constants, and loading refuses another base by name."""

import dataclasses
import json

import gymnasium as gym
import pytest
import yaml

import backlash_envs  # noqa: F401
from agents import load_pretrained
from agents.common.loading import load_agent
from agents.common.pretrained import available_pretrained
from agents.methods.residual import base_record
from agents.training.train import train
from baselines import make_policy, presets

EX1 = "backlash_envs/Example1-v1"
TINY = {
    "residual": "scheme1_aw",
    "n_envs": 2,
    "n_timesteps": 300,
    "policy": "MlpPolicy",
    "learning_starts": 100,
    "buffer_size": 1000,
    "batch_size": 32,
    "policy_kwargs": "dict(net_arch=[8])",
    "validation_interval": 300,
    "validation_scenarios": 2,
}


def test_base_record_names_the_constants_and_their_digest():
    arm = base_record("scheme1_aw", make_policy("scheme1_aw", gym.make("backlash_envs/RobotArm-v1")))
    assert arm["name"] == "scheme1_aw" and arm["constants"]["k"] == [80.0, 15.0] and len(arm["digest"]) == 16
    other = base_record("scheme1_aw", make_policy("scheme1_aw", gym.make("backlash_envs/RobotArm-v1"), k=(80.0, 16.0)))
    assert other["digest"] != arm["digest"]
    assert base_record("zero", make_policy("zero", gym.make(EX1)))["constants"] is None


def test_a_residual_run_records_its_task_preset_and_loading_refuses_another(tmp_path):
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({"backlash_envs/RobotArmRandomized-v1": TINY}))
    metadata = train("sac", "backlash_envs/RobotArmRandomized-v1", tmp_path / "m", progress=False, hyperparams=path)
    # Trained on the Randomized id, whose training envs now wrap the arm's tuned preset.
    assert metadata["base_constants"] == base_record("scheme1_aw", make_policy("scheme1_aw", gym.make("backlash_envs/RobotArm-v1")))
    assert load_agent(tmp_path / "m").base.constants.k == (80.0, 15.0)
    saved = json.loads((tmp_path / "m" / "metadata.json").read_text())
    saved["base_constants"]["digest"] = "0" * 16
    (tmp_path / "m" / "metadata.json").write_text(json.dumps(saved))
    with pytest.raises(
        ValueError, match=r"was made on base scheme1_aw with constants 0{16}, but scheme1_aw is built here with [0-9a-f]{16}"
    ) as caught:
        load_agent(tmp_path / "m")
    assert "\n" not in str(caught.value)


def test_every_shipped_residual_agent_names_the_base_it_runs_on():
    residual = [(algo, env_id, seed) for algo, env_id, seed, _ in available_pretrained() if algo.startswith("residual_")]
    assert residual
    for algo, env_id, seed in residual:
        agent = load_pretrained(algo, env_id, seed)
        assert agent.metadata["base_constants"] == base_record(agent.metadata["base"], agent.base)
        assert agent.metadata["base_constants"]["constants"] == json.loads(json.dumps(dataclasses.asdict(presets.SCHEME_I_AW[env_id])))


def test_a_changed_preset_makes_loading_fail_in_one_line(monkeypatch):
    monkeypatch.setitem(presets.SCHEME_I_AW, EX1, dataclasses.replace(presets.SCHEME_I_AW[EX1], k=(71.0, 10.0)))
    with pytest.raises(ValueError, match=r"residual agent \(sac, seed 0\) was made on base scheme1_aw"):
        load_pretrained("residual_sac", EX1, 0)
    with pytest.raises(ValueError, match=r"simplex_sac's supervisor for backlash_envs/Example1-v1 .* was made on base scheme1_aw"):
        load_pretrained("simplex_sac", EX1, 0)
