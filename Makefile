# The two commands of the README: `make run` and `make test`. Each creates .venv if missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_TEST := $(VENV)/.installed-test

.PHONY: run test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	touch $@

$(STAMP_TEST): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e ".[test,ray]"
	touch $@ $(STAMP_RUN)

run: $(STAMP_RUN)
	MUJOCO_GL=egl $(BIN)/bestiary evolve

test: $(STAMP_TEST)
	MUJOCO_GL=egl $(BIN)/python -m pytest -q -n 2 --dist loadgroup  # loadgroup: tests/test_ray.py shares one Ray

bench: $(STAMP_RUN)
	for b in benchmarks/*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV)
