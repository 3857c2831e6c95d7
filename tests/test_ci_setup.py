"""CI runs the README's own set-up lines: the two cannot drift apart."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_ci_runs_the_readme_lines_in_order(load_repo_module):
    setup = load_repo_module(".ci/readme_setup.py")
    commands = setup.setup_commands((ROOT / "README.md").read_text())
    assert commands["install"] == 'pip install torch==2.13.0 && pip install -e ".[test]"'
    assert commands["test"] == 'python -m pytest -q --cov -n auto --dist loadfile -m "not slow"'
    # The slow checks are the rest of the suite (together the two runs leave out no test), and the
    # coverage floor holds over both runs.
    assert commands["slow"] == "python -m pytest -q --cov --cov-append --cov-fail-under=95 -n auto --dist loadfile -m slow"
    assert commands["types"] == "mypy"
    assert "[docs]" in commands["docs"] and "sphinx -W" in commands["docs"]
    assert commands["main"].startswith("backlash compare")
    assert "[zoo]" in commands["zoo"] and "pytest" in commands["zoo"]
    assert commands["lint"] == "ruff check . && ruff format --check ."
    assert "[mutation]" in commands["mutation"] and ".ci/mutation.py --ci" in commands["mutation"]
    ci_lines = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line and not line.startswith("#")]
    # CI runs exactly the README's lines, in the README's order, after making its venv.
    count = len(setup.CI_ROLES)
    assert ci_lines[-count:] == [commands[role] for role in setup.CI_ROLES]
    assert not any("pip install" in line for line in ci_lines[:-count])


def test_readme_setup_rejects_a_missing_or_doubled_role(load_repo_module):
    setup = load_repo_module(".ci/readme_setup.py")
    with pytest.raises(ValueError, match="# the main job', found 0"):
        setup.setup_commands("```bash\npip install x   # install\n```\n")
    doubled = "```bash\na  # install\nb  # install\nc  # the main job\nd  # the tests\nf  # the lint\ng  # the type check\nh  # the docs\ne  # the RL Zoo test\nm  # the mutation test\n```\n"
    with pytest.raises(ValueError, match="found 2"):
        setup.setup_commands(doubled)
