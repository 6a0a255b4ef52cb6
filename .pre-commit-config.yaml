# The checks of `make lint`, before each commit: `pre-commit install` once (pip install
# pre-commit). Local hooks run the project's own .venv tools, so nothing is fetched at commit
# time; the versions are those requirements/locked.txt installs in the venv.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: mypy-core
        name: mypy --strict core
        entry: .venv/bin/mypy --strict core
        language: system
        types: [python]
        files: ^core/
        pass_filenames: false
      - id: mypy-app
        name: mypy viz_app
        entry: .venv/bin/mypy viz_app
        language: system
        types: [python]
        files: ^(core|viz_app)/
        pass_filenames: false
