"""Training that cannot learn says so: a budget with no update is refused with its numbers, and a
selected model that diverges on every validation scenario ends with a warning, printed and recorded."""

import json
import math

import pytest
import yaml

from agents import cli
from agents.training import model_selection
from agents.training.train import train

EX1 = "backlash_envs/Example1Randomized-v1"
TINY_SAC = {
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


def test_an_off_policy_budget_at_or_below_learning_starts_is_refused(tmp_path, capsys):
    # The shipped SAC file starts learning at 5000 steps: 3000 would save a model that never learnt.
    with pytest.raises(SystemExit) as stopped:
        cli.main(["train", "--algo", "sac", "--env", EX1, "--timesteps", "3000", "--out", str(tmp_path / "m"), "--no-progress"])
    assert stopped.value.code == 2
    message = capsys.readouterr().err.strip()
    assert (
        message
        == "backlash train: error: timesteps 3000 is at or below learning_starts 5000: no gradient step would run; give --timesteps above 5000"
    )
    assert not (tmp_path / "m").exists() and not list(tmp_path.iterdir())


def test_an_on_policy_budget_below_one_rollout_is_refused(tmp_path):
    # ppo.yml: n_steps 1024 per env, 8 envs for Example 1.
    with pytest.raises(ValueError, match=r"timesteps 1000 is below one rollout \(n_steps x n_envs = \d+\): no update would run"):
        train("ppo", EX1, tmp_path / "m", timesteps=1000, progress=False)
    assert not list(tmp_path.iterdir())


def test_a_model_that_diverges_everywhere_ends_with_a_warning(tmp_path, monkeypatch, capsys):
    def diverging(policy, env_id, count=None, env_kwargs=None):
        return {"rmse_ss_iqm": math.inf, "diverged_rate": 1.0, "tv_rate_median": math.inf}

    monkeypatch.setattr(model_selection, "score_policy", diverging)
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({EX1: TINY_SAC}))
    metadata = train("sac", EX1, tmp_path / "m", progress=False, hyperparams=path)
    assert metadata["warning"].startswith("the selected model (step 300) diverged on every validation scenario")
    assert json.loads((tmp_path / "m" / "metadata.json").read_text())["warning"] == metadata["warning"]
    assert f"warning: {tmp_path / 'm'}: the selected model" in capsys.readouterr().err


@pytest.mark.slow
def test_a_model_that_tracks_somewhere_has_no_warning(tmp_path):
    path = tmp_path / "sac.yml"
    path.write_text(yaml.safe_dump({EX1: {**TINY_SAC, "residual": "scheme1_aw"}}))
    # A residual agent starts as its base, which tracks: no warning.
    assert "warning" not in train("sac", EX1, tmp_path / "m", progress=False, hyperparams=path)
