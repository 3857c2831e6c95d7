"""Gymnasium envs of strict-feedback plants behind an asymmetric backlash actuator (Lai et al. 2016).

``import backlash_envs`` registers ``backlash_envs/Example1-v0`` and ``backlash_envs/RobotArm-v0``
(the paper's scenarios) and their randomised training ids ``backlash_envs/Example1Randomized-v0``
and ``backlash_envs/RobotArmRandomized-v0``.
"""

from backlash_envs.actuator import AsymmetricBacklash, backlash_update
from backlash_envs.plants import CustomPlant, Example1, RobotArm, StrictFeedbackPlant
from backlash_envs.references import CallableReference, Reference, Sine, SumOfSines
from backlash_envs.registration import ALL_ENV_IDS, ENV_IDS, PAPER_SCENARIOS, RANDOMIZED_IDS, register_envs
from backlash_envs.rewards import TrackingReward
from backlash_envs.tracking_env import BacklashTrackingEnv
from backlash_envs.wrappers import TrajectoryRecorder

__version__ = "0.1.0"

register_envs()

__all__ = [
    "ALL_ENV_IDS",
    "ENV_IDS",
    "RANDOMIZED_IDS",
    "PAPER_SCENARIOS",
    "AsymmetricBacklash",
    "BacklashTrackingEnv",
    "CallableReference",
    "CustomPlant",
    "Example1",
    "Reference",
    "RobotArm",
    "Sine",
    "StrictFeedbackPlant",
    "SumOfSines",
    "TrackingReward",
    "TrajectoryRecorder",
    "backlash_update",
    "register_envs",
]
