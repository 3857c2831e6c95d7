# The same checks as CI (.ci/run): ruff's linter and formatter, configured in pyproject.toml.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
      - id: ruff-format
        args: [--check]
