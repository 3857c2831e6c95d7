"""The ``backlash`` command: list, train, evaluate, compare, reproduce."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.config import ALGOS


def _train(args: argparse.Namespace) -> int:
    import torch

    from agents.training import train

    torch.set_num_threads(args.threads)
    out = args.out or f"runs/{args.algo}-{args.env.split('/')[-1]}-seed{args.seed}"
    metadata = train(
        args.algo, args.env, out, timesteps=args.timesteps, seed=args.seed, tensorboard=args.tensorboard,
        progress=not args.no_progress, hyperparams=args.hyperparams, command="backlash " + " ".join(sys.argv[1:]),
    )
    evaluation = metadata["evaluation"]
    print(f"saved {out}: {metadata['timesteps']} steps in {metadata['wall_time_s']} s; paper scenario: "
          f"rmse_ss={evaluation['rmse_ss']}, max_abs_ss={evaluation['max_abs_ss']}, diverged={evaluation['diverged']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    from backlash_envs.registration import ENV_IDS
    from baselines.simulation import add_run_arguments

    parser = argparse.ArgumentParser(prog="backlash", description="Backlash envs, the paper's controllers and RL agents.")
    commands = parser.add_subparsers(dest="command", required=True)

    commands.add_parser("list", help="env ids, policies and pretrained agents").set_defaults(run=_list)

    train = commands.add_parser("train", help="train an SB3 agent")
    train.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    train.add_argument("--env", required=True, help=f"one of {', '.join(ENV_IDS)}")
    train.add_argument("--timesteps", type=int, help="budget (default: the hyperparameter file's n_timesteps)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--out", help="model folder to create (default runs/<algo>-<env>-seed<seed>)")
    train.add_argument("--tensorboard", help="TensorBoard log folder")
    train.add_argument("--hyperparams", help="YAML file instead of agents/hyperparams/<algo>.yml")
    train.add_argument("--threads", type=int, default=1, help="torch threads (default 1: fastest for small MLPs)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(run=_train)

    evaluate = commands.add_parser("evaluate", help="evaluate policies on the evaluation suite")
    _suite_arguments(evaluate, ENV_IDS)
    evaluate.set_defaults(run=_evaluate)

    compare = commands.add_parser("compare", help="compare every policy on both envs: table, CSV, plot")
    _suite_arguments(compare, ENV_IDS)
    compare.add_argument("--out", default="results", help="folder for results.csv, results.md and the plot (default results)")
    compare.add_argument("--force", action="store_true", help="write into a non-empty --out")
    compare.set_defaults(run=_compare)

    reproduce = commands.add_parser("reproduce", help="the paper's figures with both schemes (python -m baselines.reproduce)")
    add_run_arguments(reproduce, "folder for the figures and tables")
    reproduce.set_defaults(run=_reproduce)
    return parser


def _suite_arguments(parser: argparse.ArgumentParser, env_ids: tuple[str, ...]) -> None:
    from agents.comparison import DEFAULT_EPISODES, POLICIES

    parser.add_argument("--envs", nargs="+", default=list(env_ids), help=f"env ids (default: {' '.join(env_ids)})")
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), help=f"policies (default: {' '.join(POLICIES)}), or model folders")
    parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES, help=f"randomised scenarios besides the paper's (default {DEFAULT_EPISODES})")


def _list(args: argparse.Namespace) -> int:
    from agents.pretrained import available_pretrained
    from backlash_envs.registration import ENV_IDS
    from baselines import POLICY_NAMES

    print("envs:      " + ", ".join(ENV_IDS))
    print("baselines: " + ", ".join(POLICY_NAMES))
    print("agents:    " + ", ".join(ALGOS))
    print("pretrained:")
    for algo, env_id, folder in available_pretrained():
        print(f"  {algo:4s} {env_id:28s} {folder}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from agents.comparison import evaluate_suite, markdown_table, summarize

    print(markdown_table(summarize(evaluate_suite(args.envs, args.policies, args.episodes)), args.episodes))
    return 0


def _compare(args: argparse.Namespace) -> int:
    from agents.comparison import compare

    print(compare(args.envs, args.policies, args.episodes, Path(args.out), args.force))
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from baselines.reproduce import main as reproduce_main

    argv = ["--out", args.out, "--dt", str(args.dt), "--duration", str(args.duration)] + (["--force"] if args.force else [])
    return reproduce_main(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError, FileExistsError) as error:
        parser.exit(2, f"backlash {args.command}: error: {error}\n")


if __name__ == "__main__":
    raise SystemExit(main())
