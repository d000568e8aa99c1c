PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-test
STAMP_RUN := $(VENV)/.installed

.PHONY: report test lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q -e .
	touch $@

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q -e '.[test]'
	touch $@ $(STAMP_RUN)

report: $(STAMP_RUN)
	$(BIN)/staticdyn report --out reports/default
	@echo "report: $(CURDIR)/reports/default/index.html"

# A missing OpenSim fails the tests that need it here (and in CI, which runs this); plain
# pytest skips them.
test: $(STAMP)
	STATICDYN_REQUIRE_OPENSIM=1 $(BIN)/python -m pytest -q --durations=20

lint: $(STAMP)
	$(BIN)/ruff check staticdyn tests scripts benchmarks setup.py

clean:
	rm -rf $(VENV) reports/default
