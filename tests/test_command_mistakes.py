"""Every mistake a new user makes naming a policy, a file or an env on the command line is answered
in one line that names the thing and the fix; nothing unshipped is advertised."""

import re
from pathlib import Path

import gymnasium as gym
import pytest

import backlash_envs  # noqa: F401
from baselines import make_policy

ROOT = Path(__file__).resolve().parent.parent
EX1 = "backlash_envs/Example1-v1"


def one_line(error):
    message = str(error.value)
    assert "\n" not in message
    return message


def test_a_learned_agent_given_to_make_policy_points_to_load_pretrained():
    with pytest.raises(ValueError) as caught:
        make_policy("sac", gym.make(EX1))
    assert one_line(caught).endswith("(a learned agent such as sac or ppo is loaded with agents.load_pretrained('sac', env_id, seed=0))")
    assert "baselines: scheme1, scheme2, " in str(caught.value)


def test_a_file_without_its_factory_says_so(tmp_path):
    from agents.evaluation.policies import spec_kind

    with pytest.raises(ValueError) as caught:
        spec_kind("mine.py")
    assert one_line(caught) == "policy 'mine.py': a file needs the name of its factory after a colon, e.g. mine.py:make_policy"


def test_a_user_file_that_does_not_import_is_one_line_with_its_file_and_line(tmp_path):
    from agents.evaluation.policies import resolve_factory

    broken = tmp_path / "broken.py"
    broken.write_text("import numpy as np\n\ndef make_policy(env)\n    return None\n")
    with pytest.raises(ValueError) as caught:
        resolve_factory(f"{broken}:make_policy")
    assert re.fullmatch(rf"policy file {re.escape(str(broken))}:3: SyntaxError: .*", one_line(caught))
    failing = tmp_path / "failing.py"
    failing.write_text("import math\n\nSCALE = math.sqrt(-1)\n")
    with pytest.raises(ValueError) as caught:
        resolve_factory(f"{failing}:make_policy")
    assert one_line(caught) == f"policy file {failing}:3: ValueError: math domain error"
    # Fixed, the same file loads (a failed import is not cached).
    failing.write_text("def make_policy(env):\n    return None\n")
    assert resolve_factory(f"{failing}:make_policy")(None) is None


def test_short_env_ids_work_on_the_command_line(capsys):
    from agents import cli
    from agents.common.names import full_env_id

    assert full_env_id("Example1-v1") == EX1 and full_env_id(EX1) == EX1 and full_env_id("mypkg/Plant-v1") == "mypkg/Plant-v1"
    assert cli.main(["evaluate", "--envs", "Example1-v1", "--policies", "zero", "--scenarios", "0", "--workers", "1"]) == 0
    assert "zero" in capsys.readouterr().out


def test_nothing_unshipped_is_advertised():
    from agents.common.names import AGENT_NAMES, SUPERVISED_AGENTS
    from agents.common.pretrained import available_pretrained

    shipped = {algo for algo, *_ in available_pretrained()} | set(SUPERVISED_AGENTS)
    tables = [ROOT / "README.md", ROOT / "docs" / "policies" / "index.md"]
    for name in set(AGENT_NAMES) - shipped:
        for path in tables:
            rows = [line for line in path.read_text().splitlines() if line.startswith("|") and f"`{name}`" in line]
            assert not rows, (path.name, name, rows)
