"""The arguments every simulation command shares, in a module that imports nothing heavy (the
``backlash`` command line builds its parser from it before any simulation is imported)."""

from __future__ import annotations

import argparse


def add_run_arguments(parser: argparse.ArgumentParser, out_help: str) -> None:
    """The arguments every simulation command shares: ``--out``, ``--dt``, ``--duration``, ``--force``.

    :param parser: the command's parser.
    :param out_help: what ``--out`` receives.
    """
    parser.add_argument("--out", required=True, help=f"{out_help} (must be new or empty)")
    parser.add_argument("--dt", type=float, default=1e-3, help="control period, s (default 1e-3)")
    parser.add_argument("--duration", type=float, default=40.0, help="episode length, s (default 40)")
    parser.add_argument("--force", action="store_true", help="write into a non-empty --out")
