"""The memory ablation: its variants train with the shipped PPO's settings and are scored like compare."""

import dataclasses
import math

import pytest
import yaml

from agents.common.config import load_config
from agents.evaluation.tables import format_cell
from agents.experiments import memory_ablation
from agents.training.train import train
from backlash_envs.registration import RANDOMIZED_IDS, versioned

ENV = "backlash_envs/RobotArmRandomized-v0"


@pytest.mark.parametrize("variant", [name for name, (where, _) in memory_ablation.VARIANTS.items() if where == "memory" and name != "ppo"])
@pytest.mark.parametrize("env_id", [versioned(env_id, "v0") for env_id in RANDOMIZED_IDS])
def test_each_variant_is_the_shipped_ppo_but_for_what_it_sees(variant, env_id):
    # The variants train with 0.1.0's PPO settings (8 envs of 1024-step rollouts), as their memoryless
    # reference did (agents/pretrained/memory/ppo-<task>: 0.1.0's shipped PPO).
    shipped = load_config("ppo", env_id)
    shipped = dataclasses.replace(shipped, n_envs=8, algo_kwargs={**shipped.algo_kwargs, "n_steps": 1024})
    config = load_config("ppo", env_id, memory_ablation.HYPERPARAMS_DIR / f"{variant}.yml")
    differing = {field.name for field in dataclasses.fields(config) if getattr(config, field.name) != getattr(shipped, field.name)}
    # algo_kwargs holds objects (the action noise, the policy's classes) compared by identity: compare their reprs.
    if repr(config.algo_kwargs) == repr(shipped.algo_kwargs):
        differing.discard("algo_kwargs")
    assert differing == {"env_kwargs"}
    assert set(config.env_kwargs) <= {"history", "observe_u"}


def test_the_memoryless_reference_trained_as_the_variants_did():
    import json

    for env_id in ("backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0"):
        folders = memory_ablation.variant_folders("ppo", env_id)
        assert sorted(folders) == [0, 1, 2, 3, 4]
        for folder in folders.values():
            metadata = json.loads((folder / "metadata.json").read_text())
            assert metadata["n_envs"] == 8 and metadata["algo"] == "ppo" and "history" not in metadata["env_kwargs"]


def test_unknown_variant_and_missing_agents_are_clear_errors(monkeypatch, tmp_path):
    with pytest.raises(ValueError, match="ppo_history8"):
        memory_ablation.variant_folders("ppo_history9", ENV)
    monkeypatch.setattr(memory_ablation, "MEMORY_DIR", tmp_path)
    assert memory_ablation.variant_folders("ppo_history8", ENV) == {}
    monkeypatch.setattr(memory_ablation, "shipped_seeds", lambda variant, env_id: [])
    assert memory_ablation.trained_variants(ENV) == [] and "backlash_envs/RobotArm-v0" not in memory_ablation.ablation_tasks()
    with pytest.raises(ValueError, match="no ppo agent for backlash_envs/RobotArm-v0"):
        memory_ablation.evaluate_variants(["backlash_envs/RobotArm-v0"], 2, progress=False)


@pytest.mark.slow
def test_variants_are_scored_on_the_test_suite_with_ratios_to_the_memoryless_agent(monkeypatch, tmp_path):
    tiny = {"policy": "MlpPolicy", "n_envs": 2, "n_timesteps": 128, "n_steps": 64, "batch_size": 64, "n_epochs": 1, "validation_scenarios": 2}
    folders = {}
    for variant, env_kwargs in (("ppo", {}), ("ppo_history8", {"history": 3})):
        path = tmp_path / f"{variant}.yml"
        path.write_text(yaml.safe_dump({ENV: {**tiny, "env_kwargs": env_kwargs}}))
        for seed in (0,):
            folders[(variant, seed)] = tmp_path / variant / f"seed{seed}"
            train("ppo", ENV, folders[(variant, seed)], seed=seed, progress=False, hyperparams=path, command="test")
    monkeypatch.setattr(memory_ablation, "VARIANTS", {"ppo": ("shipped", "now"), "ppo_history8": ("memory", "the past")})
    monkeypatch.setattr(memory_ablation, "variant_folders", lambda variant, env_id: {0: folders[(variant, 0)]})
    rows = memory_ablation.evaluate_variants(["backlash_envs/RobotArm-v0"], 3, progress=False)
    assert len(rows) == 2 * (1 + 3) and sum(row["split"] == "test" for row in rows) == 2 * 3
    assert {(row["policy"], row["seed"]) for row in rows} == {("ppo", 0), ("ppo_history8", 0)}
    summary = memory_ablation.ablation_summary(rows)
    reference, history = summary
    assert reference["policy"] == "ppo" and reference["ratio"] == 1.0 and reference["seeds"] == 1 and reference["episodes"] == 3
    # The tiny agents may lose tracking on most episodes: where the reference's IQM is inf, the ratio
    # and its interval are undefined (NaN); otherwise the ratio lies within its interval.
    if math.isinf(reference["rmse_ss_iqm"]):
        assert all(math.isnan(history[key]) for key in ("ratio", "ratio_lo", "ratio_hi"))
    else:
        assert history["ratio"] == pytest.approx(history["rmse_ss_iqm"] / reference["rmse_ss_iqm"])
        assert history["ratio_lo"] <= history["ratio"] <= history["ratio_hi"]
    table = memory_ablation.memory_ablation_table(summary, 3)
    assert "| RobotArm-v0 | ppo_history8 | the past | 1 | 3 |" in table and "| RobotArm-v0 | ppo | now | 1 | 3 |" in table
    assert "| 1 (the reference) |" in table and f"| {format_cell(history['ratio'], '.2f')} [" in table
    assert memory_ablation.main(["--out", str(tmp_path / "ablation"), "--envs", "backlash_envs/RobotArm-v0", "--scenarios", "3"]) == 0
    assert (tmp_path / "ablation" / "memory_ablation.md").read_text() == table
    assert "ratio" in (tmp_path / "ablation" / "memory_ablation.csv").read_text().splitlines()[0]
    monkeypatch.setattr(memory_ablation, "VARIANTS", {**memory_ablation.VARIANTS, "ppo_lstm": ("shipped", "an LSTM")})
    assert "Not trained on RobotArm-v0 yet: ppo_lstm." in memory_ablation.memory_ablation_table(summary, 3)


def test_the_command_needs_a_task_with_the_reference_and_a_variant(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(memory_ablation, "ablation_tasks", lambda: [])
    with pytest.raises(SystemExit) as exit_info:
        memory_ablation.main(["--out", str(tmp_path / "none")])
    assert exit_info.value.code == 2 and "memoryless ppo" in capsys.readouterr().err and not (tmp_path / "none").exists()
