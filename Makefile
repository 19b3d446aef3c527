# The two commands of the README: `make demo` and `make test`.
# Every target bootstraps .venv from pyproject.toml when it is missing or older.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: demo test test-fast bench lint clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,dev,distributed]"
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

# Every test, on two workers: a module's tests stay on one worker unless they are
# marked with an xdist_group (the long modules are split that way to balance them).
test: $(STAMP)
	$(PYC)
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

# The inner loop: every test but those marked slow (under a minute on two cores).
test-fast: $(STAMP)
	$(PYC)
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup -m "not slow"

bench: $(STAMP)
	$(PYC)
	$(BIN)/python -m benchmarks

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
