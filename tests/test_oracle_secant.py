"""The oracle's solve for the actuator output: exactly two secant steps from ``u_{k-1}`` and
``u_{k-1} + 1`` on the model (its docstring), checked where the surface is far from affine in ``u``."""

import math
import warnings

import numpy as np

from backlash_envs.array_ops import SCALAR
from backlash_envs.integrators import rk4_hold
from backlash_envs.plants import CustomPlant
from backlash_envs.tracking_env import BacklashTrackingEnv
from baselines import make_policy


def _secant_input(policy, env):
    # The law of Oracle.control written out: the target surface, two secant steps, the exact inverse.
    truth = env.privileged_state()
    c, dt, plant = policy.constants, policy.facts.dt, env.plant
    now = truth["reference"].derivatives(truth["t"], 1, SCALAR)
    ahead = truth["reference"].derivatives(truth["t"] + dt, 1, SCALAR)
    target = math.exp(-c.c * dt) * policy._surface(plant, truth["x"], now, SCALAR)

    def miss(u):
        return policy._surface(plant, rk4_hold(plant, truth["x"], u, dt, env.substeps, SCALAR), ahead, SCALAR) - target

    u_a, u_b = truth["u"], truth["u"] + 1.0
    f_a, f_b = miss(u_a), miss(u_b)
    for _ in range(2):
        u_c = u_b - f_b / ((f_b - f_a) / (u_b - u_a))
        u_a, f_a, u_b, f_b = u_b, f_b, u_c, miss(u_c)
    return policy._inverse(u_b, truth["u"], env.state.v, truth["backlash"], SCALAR)


def test_the_oracle_takes_two_secant_steps_from_the_last_output_and_one_above():
    # x_2' = u - 4 x_2^3 at dt = 0.05: one RK4 step makes x_2(k+1), and so s, strongly nonlinear in u.
    plant = CustomPlant(2, lambda x: np.stack([np.zeros_like(x[0]), -4.0 * x[1] ** 3]))
    env = BacklashTrackingEnv(plant=plant, dt=0.05, duration=2.0, x0=(0.8, -1.5), v_max=20.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the generic constants, for a plant of no task
        policy = make_policy("oracle", env)
    obs, _ = env.reset(seed=0)
    for _ in range(10):
        expected = float(np.clip(_secant_input(policy, env), -20.0, 20.0))
        action, _ = policy.predict(obs)
        assert float(action[0]) == np.float32(expected)
        obs, *_ = env.step(action)
