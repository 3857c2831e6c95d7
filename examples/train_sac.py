"""Train SAC with Stable-Baselines3 directly (no ``backlash`` command) on a randomised id, then score it.

    python examples/train_sac.py --timesteps 30000       # about 10 minutes of one core
    backlash score examples/train_sac.py:make_policy --envs backlash_envs/Example1-v1 backlash_envs/RobotArm-v1

The agent trains on ``Example1Randomized-v1`` (the training distribution) only; the card scores it on
the paper's scenario and the held-out test list of the paper's two tasks (on the arm it has never
seen; the third task's observation, of an order-3 plant, has two more entries).
"""

import argparse
from pathlib import Path

import gymnasium as gym
from stable_baselines3 import SAC

import backlash_envs  # noqa: F401  (registers the env ids)
from agents.evaluation.score import score
from backlash_envs.registration import PAPER_ENV_IDS

MODEL = Path("runs/examples/sac_example1.zip")


def make_policy(env):
    """The factory the benchmark calls: the saved model (its ``predict`` takes a batch of observations)."""
    return SAC.load(MODEL, device="cpu")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timesteps", type=int, default=30_000, help="training budget in env steps")
    parser.add_argument("--scenarios", type=int, default=100, help="test scenarios per task for the card")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    env = gym.make("backlash_envs/Example1Randomized-v1")
    model = SAC("MlpPolicy", env, learning_starts=min(1000, args.timesteps // 2), seed=args.seed, device="cpu", verbose=0)
    model.learn(total_timesteps=args.timesteps)
    MODEL.parent.mkdir(parents=True, exist_ok=True)
    model.save(MODEL)
    print(score(make_policy, list(PAPER_ENV_IDS), scenarios=args.scenarios, progress=False))


if __name__ == "__main__":
    main()
