"""Start-up: ``backlash --help`` against ``python -c "import torch"``, whole processes timed in the
same run (median of several, alternating), and their ratio (target: at most 0.15).

Run: ``python benchmarks/startup_time.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


def seconds(argv: list[str]) -> float:
    """Wall time of one process, s.

    :param argv: the command.
    """
    start = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed runs of each (default 7)")
    args = parser.parse_args()
    backlash = shutil.which("backlash") or str(Path(sys.executable).parent / "backlash")
    commands = {
        "python -c 'import torch'": [sys.executable, "-c", "import torch"],
        "backlash --help": [backlash, "--help"],
        "backlash list": [backlash, "list"],
        "python -c pass": [sys.executable, "-c", "pass"],
    }
    for argv in commands.values():
        seconds(argv)  # warm the file cache
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(args.repeats):
        for name, argv in commands.items():
            times[name].append(seconds(argv))
    median = {name: statistics.median(values) for name, values in times.items()}
    torch = median["python -c 'import torch'"]
    for name, value in median.items():
        print(f"{name}: {value:.3f} s" + ("" if name.startswith("python -c 'import torch'") else f" = {value / torch:.3f}x import torch"))


if __name__ == "__main__":
    main()
