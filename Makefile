# Quick start: `make run` (the app on the bundled sample) and `make test` (the whole suite).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
FLIGHT ?= sample_flights/sample.csv
# Small-matrix BLAS threading is slower than one thread for this work (docs/development.md).
export OPENBLAS_NUM_THREADS ?= 1

LOCK   := requirements/locked.txt
# What `make lock` resolves: the app, its `reproduce`, `test`, `lock` and `docs` extras, and the
# build backend, each with the hashes of its files (docs/getting-started.md, "Install").
EXTRAS := --extra reproduce --extra parts --extra test --extra lock --extra docs

.PHONY: run test test-cpu lint bench docs clean lock

# The venv holds exactly the versions of the lock (pip refuses a file whose hash is not in it);
# the project itself goes in editable, without fetching its build backend again.
$(BIN)/viz-app: pyproject.toml $(LOCK)
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	touch $@

# Upgrade every locked version on purpose, then rebuild the venv from the new lock. Commit the
# new lock on its own, after `make test` passed on it.
lock: $(BIN)/viz-app
	$(BIN)/pip-compile --quiet --upgrade --generate-hashes --allow-unsafe --strip-extras \
	    --no-emit-index-url --no-emit-find-links --all-build-deps $(EXTRAS) \
	    --output-file $(LOCK) pyproject.toml
	$(MAKE) $(BIN)/viz-app

run: $(BIN)/viz-app
	$(BIN)/viz-app --flight $(FLIGHT)

# ruff's formatter is not part of lint: the code keeps its aligned continuation lines, which
# `ruff format` would rewrite in most files (docs/development.md, "Tests").
lint: $(BIN)/viz-app
	$(BIN)/ruff check core viz_app reproduce tests benchmarks scripts docs/hooks
	$(BIN)/mypy --strict core
	$(BIN)/mypy viz_app reproduce

# Two pytest-xdist workers, one a core: the browser tests in order on one worker, sharing one
# Chromium, while the other takes the rest module by module (tests/conftest.py says how).
# TEST_WORKERS=0 runs the suite in this one process, as before.
TEST_WORKERS ?= 2
test: lint
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder

# The tests that state a particle-filter outcome (a mass, a coverage, a collapse, a lesson's
# claim), rerun with another CPU's arithmetic: numpy's kernels above the x86-64-v2 baseline
# off and numba compiling for a generic CPU. Each claim is a property over seeds, so it must
# hold here too (docs/development.md, "Tests").
CPU_TESTS ?= -m montecarlo
test-cpu: $(BIN)/viz-app
	NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4" NUMBA_CPU_NAME=generic \
	    $(BIN)/python -m pytest -p no:cacheprovider $(CPU_TESTS)

bench: $(BIN)/viz-app
	$(BIN)/python benchmarks/run_all.py

# The documentation site from docs/ (mkdocs.yml): strict, so a broken link or a missing page
# fails the build. The CLI reference and the limits table are generated from the code.
docs: $(BIN)/viz-app
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

clean:
	rm -rf $(VENV) build site *.egg-info
