"""Wall time of the main job, ``backlash compare`` at its defaults (every policy on every task, the
test split, one worker process per core), beside the same jobs in one process (``--workers 1``)
and Pendulum-v1's step rate, both measured in the same run: the first ratio is the speed-up of the
workers; the time is also given at Pendulum-v1 = 60,000 steps/s (scaled by the mean of its rates
just before and just after the compare), the rate the wall-time targets hold at.

Run: ``python benchmarks/compare_time.py`` (about twice the compare's time; ``--skip-serial`` for
the default run alone; ``--splits all --skip-serial`` for the full matrix, ``--keep DIR`` to keep
its folder). Targets: the default compare within 120 s on 2 cores, the full matrix within 15 minutes.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from env_step_rate import step_rate

#: The developers' quiet-day reference of Pendulum-v1's step rate (the README's wall-time targets).
REFERENCE_RATE = 60_000

BACKLASH = Path(sys.executable).parent / "backlash"


def compare_seconds(*extra: str, keep: str | None = None) -> float:
    """Wall time of ``backlash compare --out NEW`` with ``extra`` arguments, in a new process.

    :param extra: further arguments.
    :param keep: the folder to write (kept); ``None``: a temporary one.
    """
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([str(BACKLASH), "compare", "--out", keep or str(Path(folder) / "out"), *extra], check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--skip-serial", action="store_true", help="time the default compare only")
    parser.add_argument("--splits", nargs="+", help="the compare's splits (all: the full matrix); default: its own (test)")
    parser.add_argument("--keep", help="write the compare's folder here (kept), not to a temporary one")
    args = parser.parse_args()
    extra = ["--splits", *args.splits] if args.splits else []
    before = step_rate("Pendulum-v1", 20000)
    default = compare_seconds(*extra, keep=args.keep)
    after = step_rate("Pendulum-v1", 20000)
    rate = (before + after) / 2.0
    target = "900 s: the full matrix" if args.splits else "120 s"
    print(f"backlash compare {' '.join(extra) or '(defaults: every policy, every task, the test split)'}: {default:.0f} s here")
    print(
        f"Pendulum-v1 in the same run: {before:,.0f} steps/s before it, {after:,.0f} after; at {REFERENCE_RATE:,} steps/s: {default * rate / REFERENCE_RATE:.0f} s (target <= {target} on 2 cores)"
    )
    if not args.skip_serial:
        serial = compare_seconds("--workers", "1", *extra)
        print(f"the same with --workers 1: {serial:.0f} s; the default takes {default / serial:.2f}x its time")


if __name__ == "__main__":
    main()
