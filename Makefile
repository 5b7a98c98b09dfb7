# parksuite: `make run` sets up and runs the main job; `make test` sets up and runs the tests.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# cache the suite's bytecode (__pycache__, ignored by git) even where the environment says not
# to: every command, worker and test process would compile the package from source again, and
# pytest rewrite every test module's asserts again (collection 13.7 s against 7.8 s cached;
# `make test-fast` 61-74 s against 51-57 s, on this 2-core machine)
export PYTHONDONTWRITEBYTECODE :=

.PHONY: run test test-fast mutate bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet -e '.[dev,bench,cluster]'
	touch $(STAMP)

run: $(STAMP)
	mkdir -p results
	$(BIN)/parksuite validate --out results

# two pytest-xdist workers, each test file on one of them (its module fixtures run once)
test: $(STAMP)
	$(BIN)/ruff check .
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python -m pytest -n 2 --dist loadfile --no-loadscope-reorder

# the quick lane to run while working (well under a minute): everything not marked slow
test-fast: $(STAMP)
	$(BIN)/ruff check .
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python -m pytest -q -m "not slow" -n 2 --dist loadfile --no-loadscope-reorder

# mutation testing of the numerical core (tests/mutate.py; about 30 min on 2 cores; not part of
# `make test`): the score per module, the survivors, less those argued in
# tests/mutation_equivalent.toml
mutate: $(STAMP)
	$(BIN)/pip install --quiet -e '.[mutate]'
	rm -rf mutants
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python tests/mutate.py

# every benchmark; their reports, with the date and the CPU, go to docs/benchmarks.md
bench: $(STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python benchmarks/write_page.py

clean:
	rm -rf $(VENV) results mutants
