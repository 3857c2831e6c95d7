"""Wall time of the main job, ``backlash compare`` at its defaults (every policy on every task, the
test split, one worker process per core), beside the same jobs in one process (``--workers 1``)
and Pendulum-v1's step rate, both measured in the same run: the first ratio is the speed-up of the
workers, the second says how fast this machine is against the one the README's figures were read
on (Pendulum-v1 at 103,269 steps/s there; the results page's speed figures).

Run: ``python benchmarks/compare_time.py`` (about twice the compare's time; ``--skip-serial`` for
the default run alone). Targets: the default compare within 120 s on 2 cores, the full matrix (`--splits all`) within 15 minutes.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from env_step_rate import step_rate

BACKLASH = Path(sys.executable).parent / "backlash"


def compare_seconds(*extra: str) -> float:
    """Wall time of ``backlash compare --out NEW`` with ``extra`` arguments, in a new process.

    :param extra: further arguments.
    """
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([str(BACKLASH), "compare", "--out", str(Path(folder) / "out"), *extra], check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--skip-serial", action="store_true", help="time the default compare only")
    args = parser.parse_args()
    pendulum = step_rate("Pendulum-v1", 20000)
    default = compare_seconds()
    print(f"backlash compare (defaults: every policy, every task, the test split): {default:.0f} s (target <= 120 s on 2 cores)")
    if not args.skip_serial:
        serial = compare_seconds("--workers", "1")
        print(f"the same with --workers 1: {serial:.0f} s; the default takes {default / serial:.2f}x its time")
    print(f"Pendulum-v1 in the same run: {pendulum:,.0f} steps/s = {pendulum / 103269:.2f}x the README's reference machine")


if __name__ == "__main__":
    main()
