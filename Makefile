# Quick start: `make run` (the app on the bundled sample) and `make test` (the whole suite).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
FLIGHT ?= sample_flights/sample.csv
# Small-matrix BLAS threading is slower than one thread for this work (see README).
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: run test lint bench clean

$(BIN)/viz-app: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

run: $(BIN)/viz-app
	$(BIN)/viz-app --flight $(FLIGHT)

# ruff's formatter is not part of lint: the code keeps its aligned continuation lines, which
# `ruff format` would rewrite in most files (README, "Development").
lint: $(BIN)/viz-app
	$(BIN)/ruff check core viz_app tests benchmarks scripts
	$(BIN)/mypy --strict core
	$(BIN)/mypy viz_app

test: lint
	$(BIN)/python -m pytest

bench: $(BIN)/viz-app
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info
