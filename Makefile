# Quick start: `make reproduce` (the paper's four cases) and `make test` (the test suite);
# `make test` runs ruff and mypy (the type check) before the tests; `make docs` builds the
# documentation site into site/, `make lint` runs ruff and mypy alone.
# Each target sets up its own virtual environment in .venv.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: reproduce test docs lint benchmark step-latency compare clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@ $(VENV)/.installed

reproduce: $(VENV)/.installed
	$(BIN)/fotsm reproduce

compare: $(VENV)/.installed
	for case in 1 2 3 4; do \
		$(BIN)/fotsm compare --case $$case --out results/compare && \
		$(BIN)/fotsm compare --case $$case --disturbance-sweep --out results/compare || exit 1; \
	done
	$(BIN)/fotsm compare --case 2 --plant mismatch-2nd-order --out results/compare
	$(BIN)/fotsm compare --case 4 --plant mismatch-3rd-order --out results/compare

test: $(VENV)/.installed-test
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy
	$(BIN)/python -m pytest -q -n auto --dist loadfile

# Strict: a broken link or reference, a missing page or a docstring mkdocstrings cannot render fails.
docs: $(VENV)/.installed-test
	NO_MKDOCS_2_WARNING=1 $(BIN)/python -m mkdocs build --strict --site-dir site

lint: $(VENV)/.installed-test
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy

benchmark: $(VENV)/.installed
	$(BIN)/python benchmarks/engine.py

$(VENV)/.installed-bench: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[bench]'
	touch $@ $(VENV)/.installed

step-latency: $(VENV)/.installed-bench
	$(BIN)/python benchmarks/step_latency.py

clean:
	rm -rf $(VENV) results site .pytest_cache .hypothesis
