# Local hooks only: they run the tools pinned in environment.lock from the project's venv, so
# `pre-commit run --all-files` needs no network and gives the same answer as CI.
#   .venv/bin/pre-commit install      # once per clone
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (the whole package, see [tool.mypy] in pyproject.toml)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        types: [python]
      - id: fast-tests
        name: pytest, fast tier
        entry: .venv/bin/pytest -q -m "not slow" -p no:cacheprovider
        language: system
        pass_filenames: false
        stages: [pre-push]
