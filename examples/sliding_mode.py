"""A controller of one's own, scored on the benchmark: a sliding-mode law behind a fixed backlash inverse.

Score it:  backlash score examples/sliding_mode.py:make_policy

An order-2 law (its surface holds e and e' only): on the order-3 motor-driven arm it tracks poorly,
behind pid (docs/your_controller.md says what a law for that task would take).
"""

import numpy as np

from backlash_envs.smooth_inverse import smooth_inverse


class SlidingMode:
    """``u_d = yr'' - lam e' - k tanh(s / phi)`` on ``s = e' + lam e``, then the paper's smooth inverse
    (8) of the env's *nominal* backlash gives ``v`` (the true backlash of a scenario differs from it).

    :param env: the env it acts on, single or native batched; it reads only what a designer knows.
    """

    def __init__(self, env, lam=10.0, k=40.0, phi=0.2, kappa=5.0):  # tuned on 20 validation scenarios
        base = env.unwrapped
        self.names, self.dt, self.v_max = list(base.obs_names), base.dt, base.v_max
        self.backlash, self.gains = base.nominal_backlash, (lam, k, phi, kappa)
        self.u_prev = None

    def reset(self):
        self.u_prev = None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.atleast_2d(observation)
        x2, yr_d1, yr_d2, e = (obs[:, self.names.index(name)] for name in ("x2", "yr_d1", "yr_d2", "e"))
        lam, k, phi, kappa = self.gains
        e_rate = x2 - yr_d1  # x1' - yr' less the plant's unknown f_1
        u_d = yr_d2 - lam * e_rate - k * np.tanh((e_rate + lam * e) / phi)
        if self.u_prev is None or self.u_prev.shape != u_d.shape:
            self.u_prev = u_d.copy()
        if episode_start is not None:  # a new episode in some rows: no rate to take there yet
            self.u_prev = np.where(np.asarray(episode_start, dtype=bool), u_d, self.u_prev)
        rate = (u_d - self.u_prev) / self.dt
        self.u_prev = u_d
        v = np.clip(smooth_inverse(u_d, rate, self.backlash, kappa), -self.v_max, self.v_max)
        action = v[:, None].astype(np.float32)
        return (action if np.ndim(observation) == 2 else action[0]), state


def make_policy(env):
    """The factory ``backlash score`` calls with the env the policy will act on."""
    return SlidingMode(env)


if __name__ == "__main__":
    import gymnasium as gym

    import backlash_envs  # noqa: F401  (registers the env ids)
    from backlash_envs.rollout import run_episode

    env = gym.make("backlash_envs/Example1-v1")
    print(run_episode(env, make_policy(env), seed=0)[1])
