# The commands of the README: `make demo`, `make test` and `make docs`.
# Every target bootstraps .venv from pyproject.toml when it is missing or older.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: demo test test-fast docs bench lint clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,dev,distributed,docs]"
	touch $(STAMP)

DEMO    := whole_arm_ellipse
# Byte-compile the package before running it: where PYTHONDONTWRITEBYTECODE is set,
# every process (the CLI, each pool worker, each test's subprocess) would otherwise
# compile the sources again (0.6 s of a run's 1.4 s start-up); up-to-date files are skipped.
PYC     := $(BIN)/python -m compileall -q codesign

demo: $(STAMP)
	$(PYC)
	$(BIN)/python -m codesign.app.demo
	rm -f results/$(DEMO).h5
	$(BIN)/codesign run studies/$(DEMO).toml
	$(BIN)/codesign show results/$(DEMO).h5
	$(BIN)/codesign plot results/$(DEMO).h5 --out results/$(DEMO)_figures
	$(BIN)/python -m codesign.app.demo --publish results/$(DEMO)_figures results/figures
	$(BIN)/codesign report results/$(DEMO).h5 --out results/$(DEMO)_report.html
	@echo "results: results/$(DEMO).h5 (layout: results/README.md), figures: results/$(DEMO)_figures/"
	@echo "report: results/$(DEMO)_report.html"

# pytest keeps its assertion-rewritten test modules in tests/__pycache__; where
# PYTHONDONTWRITEBYTECODE is set it would rewrite all of them in each worker on every
# run (about 5 s of each worker's collection), so the tests run with it unset.
# --no-loadscope-reorder keeps tests/conftest.py's order of the groups (longest first)
# instead of xdist's (most tests first, which handed the one-test long groups out last).
PYTEST  := PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -q -n 2 --dist loadgroup \
           --no-loadscope-reorder

# Every test, on two workers: a module's tests stay on one worker unless they are
# marked with an xdist_group (the long modules are split that way to balance them).
test: $(STAMP)
	$(PYC)
	$(PYTEST)

# The inner loop: every test but those marked slow (under a minute on two cores).
test-fast: $(STAMP)
	$(PYC)
	$(PYTEST) -m "not slow"

# The documentation site (docs/, examples/ run by sphinx-gallery) in docs/_build/html;
# every warning is an error. Offline: nothing is fetched while building or viewing.
# The stamp marks a complete build: tests/test_docs.py reuses the site while it is newer
# than every source, and builds it itself otherwise.
docs: $(STAMP)
	$(PYC)
	rm -f docs/_build/html/.complete
	$(BIN)/sphinx-build -W --keep-going -b html docs docs/_build/html
	touch docs/_build/html/.complete
	@echo "documentation: docs/_build/html/index.html"

bench: $(STAMP)
	$(PYC)
	$(BIN)/python -m benchmarks

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache docs/_build docs/auto_examples docs/reference/generated
