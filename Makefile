# Every target that needs Python creates .venv on first use, so a fresh clone
# needs nothing but python3 and pip reaching the package registry.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_DEV := $(VENV)/.installed-dev
# The floor environment: a second venv with exactly the lowest dependency versions
# that pyproject.toml declares (.ci/floor-requirements.txt), made anew on every run.
FLOOR_VENV := .venv-floor
FLOOR_BIN := $(FLOOR_VENV)/bin

.PHONY: run test floor bench lint clean docs fuzz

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

# The floors, checked: install the pins (wheels only), the project without its
# dependencies, then smoke-test the CLI and run the tests marked `floor`.
floor:
	rm -rf $(FLOOR_VENV)
	$(PYTHON) -m venv $(FLOOR_VENV)
	$(FLOOR_BIN)/python -m pip install --quiet --upgrade pip
	$(FLOOR_BIN)/python -m pip install --quiet --only-binary=:all: -r .ci/floor-requirements.txt 'pytest>=8' 'hypothesis>=6.100'
	$(FLOOR_BIN)/python -m pip install --quiet --no-deps .
	$(FLOOR_BIN)/python -m pip check
	$(FLOOR_BIN)/python -m pip list --format=freeze | grep -iE '^(numpy|scipy|typer|click|pyyaml|matplotlib|rich|nurbscli)=='
	$(FLOOR_BIN)/nurbs --version
	$(FLOOR_BIN)/nurbs --help >/dev/null
	tmp=$$(mktemp -d) && trap 'rm -rf "$$tmp"' EXIT && \
	  $(FLOOR_BIN)/nurbs run configs/jobs/ffsr_demo.yaml -o "$$tmp/ffsr_demo" && \
	  test -s "$$tmp/ffsr_demo/setpoints.csv" && test -s "$$tmp/ffsr_demo/summary.json" && \
	  test -s "$$tmp/ffsr_demo/plots/path.png"
	$(FLOOR_BIN)/python -m pytest -m floor

bench: $(STAMP_DEV)
	$(BIN)/python benchmarks/bench.py

lint: $(STAMP_DEV)
	$(BIN)/ruff check nurbscli tests benchmarks docs
	$(BIN)/ruff format --check nurbscli tests benchmarks docs

docs: $(STAMP_RUN)
	$(BIN)/python docs/make_docs.py

clean:
	rm -rf $(VENV) $(FLOOR_VENV) out .pytest_cache .ruff_cache .hypothesis benchmarks/results
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

# The whole fuzz corpus (tests/fuzz/, issue 15): every case, not only the CI subset
# that `make test` runs.
fuzz: $(STAMP_DEV)
	$(BIN)/python -m pytest tests/test_fuzz.py --fuzz-all
