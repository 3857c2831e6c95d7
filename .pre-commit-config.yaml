# The same checks as CI (.ci/run): ruff's linter and formatter and mypy, configured in pyproject.toml.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
      - id: ruff-format
        args: [--check]
  - repo: local
    hooks:
      # mypy from the project's environment (pip install -e ".[test]"), so it sees the same
      # packages and stubs as CI; it checks the files configured in pyproject.toml.
      - id: mypy
        name: mypy
        entry: mypy
        language: system
        types: [python]
        pass_filenames: false
