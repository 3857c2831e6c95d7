"""Wall time of the README's test command, beside Pendulum-v1's step rate measured before and after
it in the same run, and the time normalised to Pendulum-v1 at 60,000 steps/s (the developers'
quiet-day reference): the time a machine of that speed would take, scaled by the mean of the two
rates.

Run: ``python benchmarks/suite_time.py`` (``-- ARGS`` adds pytest arguments, ``--durations=30``
say). Target (issue 39): the test command within 600 s at 60,000 steps/s.
"""

from __future__ import annotations

import argparse
import importlib.util
import shlex
import subprocess
import sys
import time
from pathlib import Path

from env_step_rate import step_rate

ROOT = Path(__file__).resolve().parent.parent
REFERENCE_RATE = 60_000


def readme_test_command() -> list[str]:
    """The README's test command (its set-up line of role ``test``, as ``.ci/run`` reads it), as argv."""
    spec = importlib.util.spec_from_file_location("readme_setup", ROOT / ".ci" / "readme_setup.py")
    assert spec is not None and spec.loader is not None
    readme_setup = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(readme_setup)
    return shlex.split(readme_setup.setup_commands(readme_setup.README.read_text())["test"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("pytest_args", nargs="*", help="further pytest arguments (after --)")
    args = parser.parse_args()
    command = [sys.executable, *readme_test_command()[1:], *args.pytest_args]
    before = step_rate("Pendulum-v1", 20000)
    start = time.perf_counter()
    status = subprocess.run(command, cwd=ROOT).returncode
    seconds = time.perf_counter() - start
    after = step_rate("Pendulum-v1", 20000)
    rate = (before + after) / 2
    print(f"$ {shlex.join(['python', *command[1:]])}  (exit {status})")
    print(f"test command: {seconds:.0f} s; Pendulum-v1 {before:,.0f} steps/s before, {after:,.0f} after")
    print(f"normalised to Pendulum-v1 at {REFERENCE_RATE:,} steps/s: {seconds * rate / REFERENCE_RATE:.0f} s (target <= 600 s)")
    sys.exit(status)


if __name__ == "__main__":
    main()
