"""Read the README's set-up commands: ``tests/test_ci_setup.py`` checks that ``.ci/run`` runs exactly them.

The README's "Set-up" section holds bash blocks whose lines end in a comment naming their role:
``# install ...``, ``# the main job ...``, ``# the tests ...``, then the checks ``# the slow checks ...``, ``# the lint``,
``# the type check``, ``# the docs``, ``# the RL Zoo test`` and ``# the mutation test``. Usage: ``python .ci/readme_setup.py ROLE``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"

#: role -> the comment that starts the line's trailing remark in the README.
ROLES = {
    "install": "# install",
    "main": "# the main job",
    "test": "# the tests",
    "slow": "# the slow checks",
    "lint": "# the lint",
    "types": "# the type check",
    "docs": "# the docs",
    "zoo": "# the RL Zoo test",
    "mutation": "# the mutation test",
}

#: The roles CI runs, in this order (the main job is the user's, not CI's).
CI_ROLES = ("install", "test", "slow", "lint", "types", "docs", "zoo", "mutation")


def setup_commands(text: str) -> dict[str, str]:
    """Every role's command from the README's bash blocks.

    :param text: the README.
    :raises ValueError: if a role has no line, or more than one.
    """
    lines = [line for block in re.findall(r"```bash\n(.*?)```", text, re.S) for line in block.splitlines()]
    commands = {}
    for role, remark in ROLES.items():
        found = [line.split(remark)[0].strip() for line in lines if remark in line]
        if len(found) != 1:
            raise ValueError(f"README must have exactly one bash line ending in {remark!r}, found {len(found)}")
        commands[role] = found[0]
    return commands


if __name__ == "__main__":
    role = sys.argv[1] if len(sys.argv) == 2 else ""
    if role not in ROLES:
        raise SystemExit(f"usage: python .ci/readme_setup.py {'|'.join(ROLES)}")
    print(setup_commands(README.read_text())[role])
