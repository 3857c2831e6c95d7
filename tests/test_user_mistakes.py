"""Every mistake a new user makes is answered in one line that names the thing and the fix."""

import re
from pathlib import Path

import gymnasium as gym
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.plants import CustomPlant
from backlash_envs.tracking_env import BacklashTrackingEnv, check_keywords
from backlash_envs.vector_env import BacklashTrackingVectorEnv
from baselines import make_policy

ROOT = Path(__file__).resolve().parent.parent
EX1, ARM = "backlash_envs/Example1-v0", "backlash_envs/RobotArm-v0"


def one_line(error):
    message = str(error.value)
    assert "\n" not in message
    return message


def test_an_unknown_env_keyword_names_itself_and_the_nearest_one():
    for make in (lambda: gym.make(EX1, dtt=0.01), lambda: BacklashTrackingEnv(dtt=0.01), lambda: BacklashTrackingVectorEnv(2, dtt=0.01)):
        with pytest.raises(ValueError) as caught:
            make()
        message = one_line(caught)
        assert message.startswith("unknown keyword 'dtt'; did you mean 'dt'? (the env takes plant, backlash, reference, dt, ")
        assert message.endswith("; plant 'example1' takes none)")


def test_a_plant_keyword_typo_suggests_the_plant_parameter():
    with pytest.raises(ValueError) as caught:
        gym.make(ARM, JJ=2.0)
    assert one_line(caught).startswith("unknown keyword 'JJ'; did you mean 'J'?") and "plant 'robot_arm' takes J, D, M, l, g)" in str(caught.value)
    with pytest.raises(ValueError, match=r"^unknown keyword 'zzz' \(the env takes plant, .*; plant 'robot_arm' takes J, D, M, l, g\)$"):
        gym.make(ARM, zzz=1.0)
    # The arm's keywords are the plant's: they still work, on the motor-driven arm too.
    assert gym.make(ARM, J=2.0).unwrapped.plant.J == 2.0
    assert gym.make("backlash_envs/MotorArm-v0", L=0.5).unwrapped.plant.L == 0.5


def test_keywords_given_with_a_plant_instance_are_refused_by_name():
    plant = CustomPlant(1, lambda x: -x)
    with pytest.raises(ValueError, match=r"^unknown keyword 'J' \(the env takes plant, .*; a plant instance takes none\)$"):
        BacklashTrackingEnv(plant=plant, J=2.0)
    check_keywords(plant, {})  # nothing given: nothing to refuse
    check_keywords("robot_arm", {"M": 1.0, "g": 9.81})
    with pytest.raises(ValueError, match=r"^unknown plant 'crane'"):
        BacklashTrackingEnv(plant="crane", J=1.0)  # an unknown plant is named as such, not its keyword


def test_a_partial_backlash_mapping_is_refused_naming_what_it_lacks():
    with pytest.raises(ValueError) as caught:
        gym.make(EX1, backlash={"m_l": 1.0})
    assert one_line(caught) == "backlash lacks ['m_r', 'b_l', 'b_r']: a mapping gives all of m_l, m_r, b_l, b_r (or pass an AsymmetricBacklash)"
    with pytest.raises(ValueError, match=r"^backlash lacks \['b_r'\]"):
        AsymmetricBacklash.from_spec({"m_l": 1.0, "m_r": 1.05, "b_l": -3.0})
    assert AsymmetricBacklash.from_spec({"m_l": 1.0, "m_r": 1.05, "b_l": -3.0, "b_r": 4.0}) == AsymmetricBacklash(1.0, 1.05, -3.0, 4.0)


def test_a_learned_agent_given_to_make_policy_points_to_load_pretrained():
    with pytest.raises(ValueError) as caught:
        make_policy("sac", gym.make(EX1))
    assert one_line(caught).endswith("(a learned agent such as sac or ppo is loaded with agents.load_pretrained('sac', env_id, seed=0))")
    assert "baselines: scheme1, scheme2, " in str(caught.value)


def test_a_file_without_its_factory_says_so(tmp_path):
    from agents.benchmark.policies import spec_kind

    with pytest.raises(ValueError) as caught:
        spec_kind("mine.py")
    assert one_line(caught) == "policy 'mine.py': a file needs the name of its factory after a colon, e.g. mine.py:make_policy"


def test_a_user_file_that_does_not_import_is_one_line_with_its_file_and_line(tmp_path):
    from agents.benchmark.policies import resolve_factory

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

    assert cli.env_id("Example1-v0") == EX1 and cli.env_id(EX1) == EX1 and cli.env_id("mypkg/Plant-v0") == "mypkg/Plant-v0"
    assert cli.main(["evaluate", "--envs", "Example1-v0", "--policies", "zero", "--scenarios", "0", "--workers", "1"]) == 0
    assert "zero" in capsys.readouterr().out


def test_nothing_unshipped_is_advertised():
    from agents.rl.names import AGENT_NAMES, SUPERVISED_AGENTS
    from agents.rl.pretrained import available_pretrained

    shipped = {algo for algo, *_ in available_pretrained()} | set(SUPERVISED_AGENTS)
    tables = [ROOT / "README.md", ROOT / "docs" / "policies" / "index.md"]
    for name in set(AGENT_NAMES) - shipped:
        for path in tables:
            rows = [line for line in path.read_text().splitlines() if line.startswith("|") and f"`{name}`" in line]
            assert not rows, (path.name, name, rows)
