"""PPO without Stable-Baselines3: a CleanRL-style single-file loop on the native batched env.

    python examples/cleanrl_ppo.py --timesteps 200000        # a few minutes of one core
    backlash score examples/cleanrl_ppo.py:make_policy --envs Example1-v1

It shows what a library other than SB3 needs from the package: ``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` (the native batched env, NumPy over the env axis, with
Gymnasium's autoreset), actions scaled from [-1, 1] to ``[-v_max, v_max]`` by the agent itself (what
``gymnasium.wrappers.RescaleAction`` does for a single env), and the benchmark's reward as it is.
The agent trains on ``Example1Randomized-v1`` only; the saved network is a state dict (data, no pickle).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import backlash_envs  # noqa: F401  (registers the env ids)

ENV_ID = "backlash_envs/Example1Randomized-v1"
MODEL = Path("runs/examples/cleanrl_ppo_example1.pt")


class Agent(nn.Module):
    """A Gaussian policy and a value function, 64x64 tanh MLPs, on normalised observations."""

    def __init__(self, obs_dim: int) -> None:
        super().__init__()
        self.critic = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, 1))
        self.actor = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, 1))
        self.log_std = nn.Parameter(torch.full((1,), -1.0))
        self.register_buffer("obs_mean", torch.zeros(obs_dim))
        self.register_buffer("obs_std", torch.ones(obs_dim))

    def normalise(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.clamp((obs - self.obs_mean) / self.obs_std, -10.0, 10.0)

    def dist(self, obs: torch.Tensor) -> torch.distributions.Normal:
        return torch.distributions.Normal(self.actor(self.normalise(obs)), self.log_std.exp())

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(self.normalise(obs)).squeeze(-1)


class Policy:
    """The trained agent as a benchmark policy: SB3's ``predict`` on raw observations, ``v`` out."""

    def __init__(self, agent: Agent, v_max: float) -> None:
        self.agent, self.v_max = agent, v_max

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = torch.as_tensor(np.asarray(observation, dtype=np.float32))
        with torch.no_grad():
            mean = self.agent.actor(self.agent.normalise(obs))
        return (torch.clamp(mean, -1.0, 1.0).numpy() * self.v_max).astype(np.float32), None


def make_policy(env):
    """The factory the benchmark calls (``backlash score examples/cleanrl_ppo.py:make_policy``)."""
    agent = Agent(env.single_observation_space.shape[0] if hasattr(env, "single_observation_space") else env.observation_space.shape[0])
    agent.load_state_dict(torch.load(MODEL, weights_only=True))
    return Policy(agent, float(env.unwrapped.v_max))


def train(timesteps: int, num_envs: int = 16, steps: int = 256, seed: int = 0, out: Path = MODEL) -> dict[str, float]:
    """Train, save the state dict to ``out`` and return the last rollout's mean reward per step.

    :param timesteps: env steps in all.
    :param num_envs: envs stepped together.
    :param steps: steps per env and rollout.
    :param seed: the seed of the envs and the networks.
    :param out: where the state dict goes.
    """
    torch.manual_seed(seed)
    envs = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point")
    v_max = float(envs.unwrapped.v_max)
    obs_dim = envs.single_observation_space.shape[0]
    agent = Agent(obs_dim)
    optimizer = torch.optim.Adam(agent.parameters(), lr=3e-4, eps=1e-5)
    obs, _ = envs.reset(seed=seed)
    # Observation statistics from a first look at the distribution (fixed after: CleanRL keeps a running one).
    agent.obs_mean.copy_(torch.as_tensor(obs.mean(axis=0)))
    agent.obs_std.copy_(torch.as_tensor(obs.std(axis=0) + 1.0))
    gamma, lam, clip, epochs, minibatches = 0.99, 0.95, 0.2, 4, 4
    buffers = {
        name: torch.zeros((steps, num_envs) + shape)
        for name, shape in (("obs", (obs_dim,)), ("act", (1,)), ("logp", ()), ("rew", ()), ("done", ()), ("val", ()))
    }
    done = torch.zeros(num_envs)
    last_reward = 0.0
    for _ in range(max(1, timesteps // (steps * num_envs))):
        for k in range(steps):
            o = torch.as_tensor(obs)
            with torch.no_grad():
                dist = agent.dist(o)
                action = dist.sample()
                buffers["val"][k] = agent.value(o)
            buffers["obs"][k], buffers["act"][k], buffers["logp"][k], buffers["done"][k] = o, action, dist.log_prob(action).sum(-1), done
            obs, reward, terminated, truncated, _ = envs.step((torch.clamp(action, -1.0, 1.0).numpy() * v_max).astype(np.float32))
            buffers["rew"][k] = torch.as_tensor(reward, dtype=torch.float32)
            done = torch.as_tensor(terminated | truncated, dtype=torch.float32)
        last_reward = float(buffers["rew"].mean())
        with torch.no_grad():  # generalised advantage estimation
            advantages, gae = torch.zeros_like(buffers["rew"]), torch.zeros(num_envs)
            next_value, next_done = agent.value(torch.as_tensor(obs)), done
            for k in reversed(range(steps)):
                alive = 1.0 - next_done
                delta = buffers["rew"][k] + gamma * next_value * alive - buffers["val"][k]
                gae = delta + gamma * lam * alive * gae
                advantages[k], next_value, next_done = gae, buffers["val"][k], buffers["done"][k]
            returns = advantages + buffers["val"]
        flat = {name: tensor.reshape((steps * num_envs,) + tensor.shape[2:]) for name, tensor in buffers.items()}
        flat_adv, flat_ret = advantages.reshape(-1), returns.reshape(-1)
        for _ in range(epochs):
            for batch in torch.randperm(steps * num_envs).chunk(minibatches):
                dist = agent.dist(flat["obs"][batch])
                ratio = (dist.log_prob(flat["act"][batch]).sum(-1) - flat["logp"][batch]).exp()
                adv = (flat_adv[batch] - flat_adv[batch].mean()) / (flat_adv[batch].std() + 1e-8)
                policy_loss = -torch.min(ratio * adv, torch.clamp(ratio, 1 - clip, 1 + clip) * adv).mean()
                value_loss = 0.5 * (agent.value(flat["obs"][batch]) - flat_ret[batch]).pow(2).mean()
                optimizer.zero_grad()
                (policy_loss + 0.5 * value_loss).backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                optimizer.step()
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(agent.state_dict(), out)
    return {"mean_reward_per_step": last_reward}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timesteps", type=int, default=200_000, help="training budget in env steps")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(train(args.timesteps, seed=args.seed))


if __name__ == "__main__":
    main()
