"""Model selection: several policies side by side in one batched env score as each alone; the
model kept is the most accurate point within the tv bound."""

import gymnasium as gym
import pytest
import yaml

import backlash_envs  # noqa: F401
from agents.training.model_selection import score_policies, score_policy
from agents.training.validation_callback import Validation
from baselines import make_policy

ENV = "backlash_envs/RobotArmRandomized-v1"


def test_policies_side_by_side_score_as_each_alone():
    env = gym.make("backlash_envs/RobotArm-v1")
    # A stateful controller (its adaptive state per row) beside a stateless one, and a repeat of the first.
    policies = [make_policy("scheme1_aw", env), make_policy("pid", env), make_policy("scheme1_aw", env)]
    together = score_policies(policies, ENV, count=3)
    alone = [score_policy(make_policy(name, env), ENV, count=3) for name in ("scheme1_aw", "pid")]
    assert together == [alone[0], alone[1], alone[0]]
    assert together[0] != together[1]


class _Saved:
    # A model whose export records which point was saved last.
    def __init__(self, name, log):
        self.name, self.log = name, log

    def save(self, path):
        self.log.append(self.name)


@pytest.mark.parametrize("bound", [None, 300.0])
def test_the_kept_model_is_the_most_accurate_within_the_tv_bound(tmp_path, bound):
    log = []
    validation = Validation(ENV, None, 1000, tmp_path / "run" / "best", export=lambda model: model, tv_bound=bound)
    (tmp_path / "run").mkdir()
    points = [  # (rmse_ss IQM, diverged rate, median tv_rate)
        ("smooth", 8e-4, 0.0, 77.0),
        ("edge", 6e-4, 0.0, 300.0),
        ("chatter", 2e-4, 0.0, 621.0),
        ("diverging", 1e-4, 0.1, 50.0),
        ("nan_tv", 1e-5, 0.0, float("nan")),
    ]
    for step, (name, rmse, diverged, tv) in enumerate(points):
        validation.record(_Saved(name, log), None, 1000 * (step + 1), {"rmse_ss_iqm": rmse, "diverged_rate": diverged, "tv_rate_median": tv})
    # A point of unknown activity is past any bound; without one, the most accurate point that never diverged is kept.
    assert log[-1] == ("nan_tv" if bound is None else "edge")
    assert validation.best["timesteps"] == (5000 if bound is None else 2000)
    assert [row["timesteps"] for row in validation.curve] == [1000, 2000, 3000, 4000, 5000]


def test_the_tv_bound_of_a_hyperparameter_file_is_a_positive_number(tmp_path):
    from agents.common.config import load_config

    path = tmp_path / "ppo.yml"
    for value, ok in [(250, True), (0, False), ("250", False), (True, False), (float("inf"), False)]:
        path.write_text(yaml.safe_dump({ENV: {"n_timesteps": 1000, "validation_tv_bound": value}}))
        if ok:
            assert load_config("ppo", ENV, path).validation_tv_bound == 250.0
        else:
            with pytest.raises(ValueError, match="validation_tv_bound must be a number of 1/s in"):
                load_config("ppo", ENV, path)
