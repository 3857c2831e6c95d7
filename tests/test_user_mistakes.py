"""Every mistake a new user makes building an env is answered in one line that names the thing and the fix
(the command line's and the policies' are in tests/test_command_mistakes.py)."""

import gymnasium as gym
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.plants import CustomPlant
from backlash_envs.tracking_env import BacklashTrackingEnv, check_keywords
from backlash_envs.vector_env import BacklashTrackingVectorEnv

EX1, ARM = "backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1"


def one_line(error):
    message = str(error.value)
    assert "\n" not in message
    return message


def test_an_unknown_env_keyword_names_itself_and_the_nearest_one():
    for make in (lambda: gym.make(EX1, dtt=0.01), lambda: BacklashTrackingEnv(dtt=0.01), lambda: BacklashTrackingVectorEnv(2, dtt=0.01)):
        with pytest.raises(ValueError) as caught:
            make()
        assert one_line(caught) == (
            "unknown keyword 'dtt'; did you mean 'dt'? (the env takes plant, backlash, reference, dt, substeps, duration, v_max, "
            "x_limit, x0, observation_noise, observe_u, history, input_delay, disturbance, quantization, backlash_drift, friction, "
            "reward, randomize, plant_uncertainty, render_mode; plant 'example1' takes c_1, c_2, c_3, c_4, c_5, input_gain)"
        )


def test_a_plant_keyword_typo_suggests_the_plant_parameter():
    with pytest.raises(ValueError) as caught:
        gym.make(ARM, JJ=2.0)
    assert one_line(caught).startswith("unknown keyword 'JJ'; did you mean 'J'?") and "plant 'robot_arm' takes J, D, M, l, g)" in str(caught.value)
    with pytest.raises(ValueError, match=r"^unknown keyword 'zzz' \(the env takes plant, .*; plant 'robot_arm' takes J, D, M, l, g\)$"):
        gym.make(ARM, zzz=1.0)
    # The arm's keywords are the plant's: they still work, on the motor-driven arm too.
    assert gym.make(ARM, J=2.0).unwrapped.plant.J == 2.0
    assert gym.make("backlash_envs/MotorArm-v1", L=0.5).unwrapped.plant.L == 0.5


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
