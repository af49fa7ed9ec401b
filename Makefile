# make demo : set up and run the main job     make test : set up and pass the tests
# make bench: the long measurements (not part of make test)
# make mutate: mutation testing of the modules that hold the rules (report: docs/mutation.md)
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
KERNELS := $(VENV)/.kernels-compiled
NATIVE  := $(VENV)/.native-compiled
export MUJOCO_GL ?= egl

.PHONY: all setup sysdeps demo test lint typecheck pytest bench mutate clean

all: test

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(STAMP): pyproject.toml constraints.txt Makefile | $(BIN)/python
	$(BIN)/pip install -q -c constraints.txt -e '.[test,ray,gym]'
	touch $(STAMP)

# The numba kernels compiled ahead of time (iaco_dwa/aot.py): no command pays numba's import and first call.
# Without them (no C compiler) every command still runs, on numba's JIT, with the same results.
$(KERNELS): $(STAMP) iaco_dwa/aot.py iaco_dwa/_kernels.py iaco_dwa/_map_kernels.py iaco_dwa/_clear_kernels.py iaco_dwa/_dwa_kernels.py iaco_dwa/_sight_kernels.py iaco_dwa/colony/walk.py
	@if $(BIN)/python -m iaco_dwa.aot; then touch $(KERNELS); \
	else echo "warning: could not compile the kernels ahead of time (numba's JIT compiles them instead)"; fi

# The native control callback in C (sim/_native.c, built by sim/native_c.py: cc -O2 -ffp-contract=off against
# the MuJoCo wheel's headers): a physics tick imports no numba. Without it numba's cfunc of the same code runs.
$(NATIVE): $(STAMP) sim/_native.c sim/native_c.py
	@if $(BIN)/python -m sim.native_c; then touch $(NATIVE); \
	else echo "warning: could not compile sim/_native.c (the physics tick runs numba's cfunc instead)"; fi

setup: sysdeps $(STAMP) $(KERNELS) $(NATIVE)

# Offscreen GL: EGL (Mesa, on the CPU) by default, OSMesa when asked. Installed where we can (root + apt);
# without them the simulator still runs, only video is unavailable.
sysdeps:
	@if command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
	  missing=""; \
	  for p in libegl1 libgl1-mesa-dri libosmesa6; do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	  if [ -n "$$missing" ]; then \
	    echo "installing system libraries:$$missing"; \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null) \
	      || echo "warning: could not install$$missing (video may be unavailable)"; \
	  fi; \
	fi

demo: setup
	$(BIN)/iaco-dwa demo

lint: $(STAMP)
	$(BIN)/ruff check --output-format concise iaco_dwa sim experiments tests
	$(BIN)/ruff format --check iaco_dwa sim experiments tests

typecheck: $(STAMP)
	$(BIN)/mypy

pytest: $(STAMP)
	$(BIN)/pytest -n 2 -q

test: setup lint typecheck pytest

bench: setup
	$(BIN)/python -m experiments.bench
	$(BIN)/pytest -n 2 -q --hypothesis-profile=thorough

MUTATE_STAMP := $(VENV)/.mutate-installed
$(MUTATE_STAMP): pyproject.toml | $(STAMP)
	$(BIN)/pip install -q -c constraints.txt -e '.[test,ray,mutate]'
	touch $(MUTATE_STAMP)

# MUTATE_ARGS: e.g. "fuzzy barn" (groups), "--workers 1", "--named-only"
mutate: setup $(MUTATE_STAMP)
	$(BIN)/python -m experiments.mutation $(MUTATE_ARGS)

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis iaco_dwa/_aot_kernels*.so sim/_native*.so
