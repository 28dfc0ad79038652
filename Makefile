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
	$(BIN)/ruff check src tests benchmarks studies
	$(BIN)/mypy
	$(BIN)/mypy benchmarks/*.py studies/*.py  # the benchmark and study scripts, as scripts (they import each other by path)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir $(VENV)/site  # the docs site, warnings as errors
	MUJOCO_GL=egl $(BIN)/python -m pytest -q -n 2 --dist loadgroup  # loadgroup: tests/test_ray.py shares one Ray

# The viewer's tests run under a virtual X display (tests/viz/test_watch.py, skipped without it),
# the report's in a real headless browser (tests/viz/test_report.py): Debian's xvfb and chromium,
# installed here when missing and possible (root with apt-get, as CI runs).
xvfb:
	@for need in Xvfb:xvfb chromium:chromium; do \
	  tool=$${need%%:*}; package=$${need#*:}; \
	  if ! command -v $$tool >/dev/null 2>&1; then \
	    if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	      echo "installing $$package (Debian) for the viewer's and the report's tests"; \
	      apt-get install -y -q $$package >/dev/null 2>&1 || { apt-get update -q >/dev/null && apt-get install -y -q $$package >/dev/null; } \
	        || echo "could not install $$package: its tests will be skipped"; \
	    else echo "$$tool not found: its tests will be skipped (install Debian's $$package)"; fi; \
	  fi; \
	done

# The quick figures (a few minutes in all); the hour-long ones (fullrun.py, outcome.py, species.py,
# progress.py) are run by hand with the commands in the README's table.
BENCH_QUICK := "contest.py --brain --steps 20000" "contest.py --pairs 4 --repeat 1" "evolve.py --quick" \
	"honesty.py --creatures 10 --pairs 10" "honesty.py --contacts --timestep 0.003 --pairs 10 --repeat 1"

bench: $(STAMP_RUN)
	@for b in $(BENCH_QUICK); do echo "== benchmarks/$$b"; MUJOCO_GL=egl $(BIN)/python benchmarks/$$b || exit 1; done

clean:
	rm -rf $(VENV)
