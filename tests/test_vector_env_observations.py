"""The batched env's observations and info against single envs: the space's bounds under noise and
quantisation, and what a reset without a seed gives (every layout option across staggered episode
ends is ``tests/test_core.py``'s property)."""

import gymnasium as gym
import numpy as np
import pytest

from backlash_envs.plants import CustomPlant
from backlash_envs.references import Reference
from backlash_envs.tracking_env import BacklashTrackingEnv
from backlash_envs.vector_env import BacklashTrackingVectorEnv


def paired(num_envs, **kwargs):
    batched = BacklashTrackingVectorEnv(num_envs=num_envs, **kwargs)
    singles = gym.vector.SyncVectorEnv([lambda: BacklashTrackingEnv(**kwargs)] * num_envs)
    return batched, singles


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("variant", [{"observation_noise": 0.5}, {"quantization": 0.6}])
def test_observations_at_the_bound_stay_in_the_space_as_on_single_envs(variant, side):
    # At rest on x = +-x_limit: noise of 0.5 and rounding to 0.6 (1.0 -> 1.2) both reach past the bound.
    kwargs = {"plant": CustomPlant(1, lambda x: 0.0 * x), "x_limit": 1.0, "x0": [side], "duration": 0.1, **variant}
    batched, singles = paired(3, **kwargs)
    obs_b, _ = batched.reset(seed=2)
    obs_s, _ = singles.reset(seed=2)
    clipped = 0
    for _ in range(5):
        assert batched.observation_space.contains(obs_b)
        np.testing.assert_allclose(obs_b, obs_s, rtol=1e-6)
        clipped += int(np.sum(obs_b[:, 0] == side))
        obs_b, *_ = batched.step(np.zeros((3, 1)))
        obs_s, *_ = singles.step(np.zeros((3, 1)))
    assert clipped >= 3


def test_a_reset_without_a_seed_draws_a_scenario_per_env_and_flags_no_divergence():
    env = BacklashTrackingVectorEnv(num_envs=3, randomize=True)
    obs, info = env.reset()  # each env's own unseeded generator
    assert env.observation_space.contains(obs) and len({tuple(row) for row in obs[:, :2]}) == 3
    assert info["diverged"].dtype == bool and not info["diverged"].any()


class IntegerSine(Reference):
    """A user's reference family that keeps its amplitude as given (here an int): ``a sin t``."""

    RANDOMIZABLE = ("amplitude",)
    DEFAULT_RANGES = {"amplitude": (0.5, 1.5)}

    def __init__(self, amplitude=1):
        self.amplitude = amplitude

    def derivatives(self, t, order, xp=np):
        sin, cos = xp.sin(t), xp.cos(t)
        return [self.amplitude * (sin, cos, -sin, -cos)[k % 4] for k in range(order + 1)]


def test_a_users_reference_family_with_integer_parameters_is_drawn_per_env_as_single_envs_draw_it():
    batched, singles = paired(3, reference=IntegerSine(), randomize=True, duration=0.2)
    batched.reset(seed=4)
    singles.reset(seed=4)
    for _ in range(10):
        *_, info_b = batched.step(np.zeros((3, 1)))
        *_, info_s = singles.step(np.zeros((3, 1)))
        np.testing.assert_allclose(info_b["yr"], info_s["yr"], rtol=1e-12)
    assert len(set(np.round(info_b["yr"], 9))) == 3  # three drawn amplitudes, none truncated to an integer
