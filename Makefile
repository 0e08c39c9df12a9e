# Every target that needs Python creates .venv on first use, so a fresh clone
# needs nothing but python3 and pip reaching the package registry.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_DEV := $(VENV)/.installed-dev

.PHONY: run test bench lint clean docs

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(STAMP_DEV): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@ $(STAMP_RUN)

run: $(STAMP_RUN)
	$(BIN)/nurbs run configs/jobs/ffsr_demo.yaml -o out/ffsr_demo

test: $(STAMP_DEV)
	$(BIN)/python -m pytest

bench: $(STAMP_DEV)
	$(BIN)/python benchmarks/bench.py

lint: $(STAMP_DEV)
	$(BIN)/ruff check nurbscli tests benchmarks docs
	$(BIN)/ruff format --check nurbscli tests benchmarks docs

docs: $(STAMP_RUN)
	$(BIN)/python docs/make_docs.py

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache .hypothesis benchmarks/results
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
