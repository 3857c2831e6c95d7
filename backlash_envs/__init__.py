"""Gymnasium envs of strict-feedback plants behind an asymmetric backlash actuator (Lai et al. 2016).

``import backlash_envs`` registers ``backlash_envs/Example1-v1`` and ``backlash_envs/RobotArm-v1``
(the paper's scenarios), ``backlash_envs/MotorArm-v1`` (the arm with its motor's armature, order 3)
and their randomised training ids ``backlash_envs/<Name>Randomized-v1``, and the v0 ids of each
(v0's reward and exact plant, for earlier results: :mod:`backlash_envs.registration`).
"""

from backlash_envs.actuator import AsymmetricBacklash, backlash_update
from backlash_envs.plants import CustomPlant, Example1, MotorArm, RobotArm, StrictFeedbackPlant
from backlash_envs.references import CallableReference, Reference, Sine, SumOfSines
from backlash_envs.registration import ALL_ENV_IDS, ENV_IDS, PAPER_SCENARIOS, RANDOMIZED_IDS, register_envs
from backlash_envs.rewards import LogTrackingReward, TrackingReward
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
    "MotorArm",
    "RobotArm",
    "Sine",
    "StrictFeedbackPlant",
    "SumOfSines",
    "LogTrackingReward",
    "TrackingReward",
    "TrajectoryRecorder",
    "backlash_update",
    "register_envs",
]
