# OptiSight — two commands do all set-up on a fresh Debian/Ubuntu machine:
#   make demo   creates .venv, installs, runs the default episodes, prints where outputs are
#   make test   creates .venv, installs with test extras (torch pinned first), runs pytest
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
PIP := $(BIN)/python -m pip
TORCH_PINS := torch==2.14.1 torchvision==0.29.1
SYS_PKGS := libegl1 libgl1-mesa-dri
OUT ?= outputs/demo
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-habitat lint typecheck sysdeps clean

sysdeps:
	@if ! dpkg -s $(SYS_PKGS) >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    echo "installing $(SYS_PKGS) for headless rendering"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(SYS_PKGS); \
	  else \
	    echo "Headless rendering needs system packages. Run:"; \
	    echo "  sudo apt-get update && sudo apt-get install -y $(SYS_PKGS)"; \
	    exit 1; \
	  fi; \
	fi

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

$(VENV)/.core: pyproject.toml | $(BIN)/python
	$(PIP) install -q -e .
	@touch $@

$(VENV)/.test: pyproject.toml | $(BIN)/python
	$(PIP) install -q $(TORCH_PINS)
	$(PIP) install -q -e '.[dev,server,ray,habitat]'
	@touch $@ $(VENV)/.core

demo: sysdeps $(VENV)/.core
	$(BIN)/optisight demo --out $(OUT)

test: sysdeps $(VENV)/.test
	$(BIN)/python -m pytest $(PYTEST_ARGS)

# Habitat-Sim tests, in a process of their own (MuJoCo cannot render once a Habitat simulator
# existed in a process). Not part of `make test`. HABITAT_PYTHON: a Python that imports
# habitat_sim and has OptiSight installed, e.g. a conda env's (docs/habitat.md).
HABITAT_PYTHON ?= python
test-habitat:
	@$(HABITAT_PYTHON) -c 'import habitat_sim' 2>/dev/null || { \
	  echo "HABITAT_PYTHON=$(HABITAT_PYTHON) cannot import habitat_sim; install it (docs/habitat.md)"; \
	  echo "and run: make test-habitat HABITAT_PYTHON=/path/to/env/bin/python"; exit 1; }
	$(HABITAT_PYTHON) -m pytest -m habitat tests/unit/sim/habitat $(PYTEST_ARGS)

lint: $(VENV)/.test
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/lint-imports

typecheck: $(VENV)/.test
	$(BIN)/mypy

clean:
	rm -rf $(VENV) outputs .pytest_cache .mypy_cache .ruff_cache
