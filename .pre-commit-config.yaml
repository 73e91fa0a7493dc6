# pre-commit install: the checks the tests also run (tests/test_style.py, tests/test_architecture.py)
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.8
    hooks:
      - id: ruff
      - id: ruff-format
        files: ^socialzoo/(sim|envs|networks)/
  - repo: local
    hooks:
      - id: import-layers
        name: import layers (import-linter)
        entry: lint-imports --no-cache
        language: system
        pass_filenames: false
        types: [python]
