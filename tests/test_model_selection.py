"""Model selection's scores: several policies side by side in one batched env score as each alone."""

import gymnasium as gym

import backlash_envs  # noqa: F401
from agents.rl.model_selection import score_policies, score_policy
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
