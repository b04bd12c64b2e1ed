# The two commands of the README are `make lab` and `make test`; each creates the
# local environment (.venv) when it is missing or older than pyproject.toml.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.rlviz-installed
JOBS ?= auto

.PHONY: lab test test-fast bench lessons clean

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "rlviz needs Python 3.11 or newer (found $$($(PYTHON) --version))"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

## Set up, then open JupyterLab on lessons/ (token authentication, localhost only).
lab: $(STAMP)
	$(BIN)/jupyter lab --ServerApp.ip=127.0.0.1 --notebook-dir=lessons

## Set up, then run every test: unit, property, doctests and all lessons under nbval.
test: $(STAMP)
	$(BIN)/python -m pytest -n $(JOBS) --dist loadfile --nbval-lax --nbval-current-env \
		--doctest-modules rlviz tests lessons

## The library's tests only (no lessons).
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n $(JOBS) --dist loadfile --doctest-modules rlviz tests

## Benchmarks: each case printed as a ratio against its baseline, measured in one run.
bench: $(STAMP)
	$(BIN)/python -m benchmarks

## Re-execute every lesson in place from a clean kernel (outputs committed).
lessons: $(STAMP)
	$(BIN)/jupyter nbconvert --to notebook --execute --inplace \
		--ExecutePreprocessor.timeout=600 lessons/[0-9]*.ipynb

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
