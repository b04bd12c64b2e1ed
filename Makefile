# The two commands of the README are `make lab` and `make test`; each creates the
# local environment (.venv) when it is missing or older than pyproject.toml.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.rlviz-installed
JOBS ?= auto
# The explorer listens on this address only; pass another to share it, e.g.
# `make explorer EXPLORER_IP=0.0.0.0` (it keeps its token).
EXPLORER_IP ?= 127.0.0.1
EXPLORER_PORT ?= 8866
SITE_DIR ?= build/site

.PHONY: lab test test-fast bench lessons clean explorer site test-browser test-portability

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "rlviz needs Python 3.11 or newer (found $$($(PYTHON) --version))"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

## Set up, then open JupyterLab on lessons/ (token authentication, localhost only).
lab: $(STAMP)
	$(BIN)/jupyter lab --ServerApp.ip=127.0.0.1 --ServerApp.root_dir=lessons $(if $(filter 0,$(shell id -u)),--allow-root,)

## Set up, then run every test: unit, property, doctests and all lessons under nbval.
test: $(STAMP)
	$(BIN)/python -m pytest -n $(JOBS) --dist loadfile --nbval-lax --nbval-current-env \
		--doctest-modules rlviz tests lessons

## The quick loop: the library's tests and doctests, without the lessons, the browser
## and the tests marked slow (`make test` runs them all); without nbval, which only the
## lessons need (it takes seconds to load in every process); 25 examples per property
## test instead of 100 (the "quick" profile in conftest.py).
test-fast: $(STAMP)
	HYPOTHESIS_PROFILE=quick $(BIN)/python -m pytest -n $(JOBS) --dist loadfile --doctest-modules -m "not slow" \
		-p no:nbval --ignore=tests/browser rlviz tests

## The lessons and the claim tests under other CPUs' BLAS kernels and numpy SIMD levels, one
## setting after another, then a table of what passed where (about 5 min a setting; not part
## of make test or CI, which keep the machine's own settings).
test-portability: $(STAMP)
	$(BIN)/python tests/portability.py $(if $(ONLY),--only $(ONLY),)

## Benchmarks: each case printed as a ratio against its baseline, measured in one run.
bench: $(STAMP)
	$(BIN)/python -m benchmarks

## Re-execute every lesson in place from a clean kernel (outputs committed), then keep each
## figure once, as a PNG (no widget state, no HTML copy): see rlviz/lean_notebooks.py.
lessons: $(STAMP)
	$(BIN)/jupyter nbconvert --to notebook --execute --inplace \
		--ExecutePreprocessor.timeout=600 lessons/[0-9]*.ipynb
	$(BIN)/python -m rlviz.lean_notebooks lessons/[0-9]*.ipynb

## The learner explorer (Voila) at http://127.0.0.1:8866 (with a token), localhost only by default.
explorer: $(STAMP)
	$(BIN)/voila apps/explorer.ipynb --Voila.ip=$(EXPLORER_IP) --port=$(EXPLORER_PORT) --token

## A static HTML site of the executed lessons, with self-playing animations, in $(SITE_DIR)/.
site: $(STAMP)
	$(BIN)/python -m rlviz.site --lessons lessons --out $(SITE_DIR)

## The real-browser tests alone (headless Chromium; `make test` runs them too).
test-browser: $(STAMP)
	$(BIN)/python -m pytest -n $(JOBS) --dist loadfile tests/browser

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
