# parksuite: `make run` sets up and runs the main job; `make test` sets up and runs the tests.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet -e '.[dev,bench,cluster]'
	touch $(STAMP)

run: $(STAMP)
	mkdir -p results
	$(BIN)/parksuite validate --out results

test: $(STAMP)
	$(BIN)/ruff check .
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_planner.py
	$(BIN)/python benchmarks/bench_mpc.py
	$(BIN)/python benchmarks/bench_mujoco.py
	$(BIN)/python benchmarks/bench_errors.py
	$(BIN)/python benchmarks/bench_campaign.py
	$(BIN)/python benchmarks/bench_search.py

clean:
	rm -rf $(VENV) results
