# `pre-commit install` once (pre-commit is in requirements-dev.txt): every commit then runs the
# same checks as CI's first step, `make lint` (ruff with the rules of ruff.toml, then mypy with
# setup.cfg's settings), from the project's .venv.
repos:
  - repo: local
    hooks:
      - id: make-lint
        name: make lint (ruff + mypy, as .ci/run)
        entry: make lint
        language: system
        pass_filenames: false
        types: [python]
