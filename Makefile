# The two commands of the README: `make run` and `make test`. Each creates .venv if missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_TEST := $(VENV)/.installed-test

.PHONY: run test bench clean xvfb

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

test: $(STAMP_TEST) xvfb
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy
	MUJOCO_GL=egl $(BIN)/python -m pytest -q -n 2 --dist loadgroup  # loadgroup: tests/test_ray.py shares one Ray

# The viewer's tests run under a virtual X display (tests/viz/test_watch.py, skipped without it):
# Debian's xvfb, installed here when missing and possible (root with apt-get, as CI runs).
xvfb:
	@if ! command -v Xvfb >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing xvfb (Debian) for the viewer's tests"; \
	    apt-get install -y -q xvfb >/dev/null 2>&1 || { apt-get update -q >/dev/null && apt-get install -y -q xvfb >/dev/null; }; \
	  else echo "Xvfb not found: the viewer's tests will be skipped (install Debian's xvfb)"; fi; \
	fi

bench: $(STAMP_RUN)
	for b in benchmarks/*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV)
