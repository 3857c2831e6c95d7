"""``make_policy``'s refusals: a typo of a baseline's name is answered with that baseline."""

import gymnasium as gym
import pytest

import backlash_envs  # noqa: F401
from baselines import make_policy


@pytest.mark.parametrize(("typo", "meant"), [("schem1_aw", "scheme1_aw"), ("scheme1aw", "scheme1_aw"), ("pdi", "pid"), ("nmcp", "nmpc")])
def test_a_typo_of_a_baselines_name_gets_a_did_you_mean_and_no_learned_agent_hint(typo, meant):
    with pytest.raises(ValueError) as caught:
        make_policy(typo, gym.make("backlash_envs/Example1-v0"))
    message = str(caught.value)
    assert message.startswith(f"unknown policy {typo!r}; did you mean {meant!r}? (baselines: scheme1, ")
    assert "load_pretrained" not in message and "\n" not in message
