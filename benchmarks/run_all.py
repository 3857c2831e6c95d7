"""Run every benchmark script and write their output as one markdown block (for the README).

Run: ``python benchmarks/run_all.py --out benchmarks.md``.
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import sys
from pathlib import Path

SCRIPTS = ("env_step_rate.py", "policy_cost.py", "training_throughput.py", "vector_env_rate.py", "startup_time.py")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", required=True, help="markdown file to write")
    args = parser.parse_args()
    here = Path(__file__).parent
    lines = [
        f"Measured by `python benchmarks/run_all.py` on {platform.machine()}, {platform.python_version()}, "
        "2 CPU cores; each ratio's reference is measured in the same run.",
        "",
        "```",
    ]
    for script in SCRIPTS:
        result = subprocess.run([sys.executable, script], cwd=here, capture_output=True, text=True, check=True)
        lines += [f"$ python benchmarks/{script}", *result.stdout.strip().splitlines(), ""]
    lines[-1] = "```"
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
