# OptiSight — two commands do all set-up on a fresh Debian/Ubuntu machine:
#   make demo   creates .venv, installs, runs the default episodes, prints where outputs are
#   make test   creates .venv, installs with test extras (torch pinned first), runs pytest
#   (make test-fast skips the tests marked slow; make lint also checks ruff format)
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
PIP := $(BIN)/python -m pip
TORCH_PINS := torch==2.14.1 torchvision==0.29.1
SYS_PKGS := libegl1 libgl1-mesa-dri
TEST_SYS_PKGS := chromium
OUT ?= outputs/demo
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: demo test test-fast test-habitat lint typecheck sysdeps test-sysdeps clean

# $(call need_pkgs,PACKAGES,WHY): install Debian packages as root, else print the command
define need_pkgs
	@if ! dpkg -s $(1) >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    echo "installing $(1) for $(2)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(1); \
	  else \
	    echo "$(2) needs system packages. Run:"; \
	    echo "  sudo apt-get update && sudo apt-get install -y $(1)"; \
	    exit 1; \
	  fi; \
	fi
endef

sysdeps:
	$(call need_pkgs,$(SYS_PKGS),headless rendering)

# chromium: the system browser the HTML-report test drives through Playwright
test-sysdeps: sysdeps
	$(call need_pkgs,$(TEST_SYS_PKGS),the browser test of the HTML report)

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

$(VENV)/.core: pyproject.toml | $(BIN)/python
	$(PIP) install -q -e .
	@touch $@

$(VENV)/.test: pyproject.toml | $(BIN)/python
	$(PIP) install -q $(TORCH_PINS)
	$(PIP) install -q -e '.[dev,server,ray,habitat,video,gym,viz]'
	@touch $@ $(VENV)/.core

demo: sysdeps $(VENV)/.core
	$(BIN)/optisight demo --out $(OUT)

test: test-sysdeps $(VENV)/.test
	$(BIN)/python -m pytest $(PYTEST_ARGS)

# Leaves out the tests marked slow (listed in tests/slow_tests.txt: measured over ~10 s).
test-fast: sysdeps $(VENV)/.test
	$(BIN)/python -m pytest -m "not slow" $(PYTEST_ARGS)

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
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/lint-imports

typecheck: $(VENV)/.test
	$(BIN)/mypy

clean:
	rm -rf $(VENV) outputs .pytest_cache .mypy_cache .ruff_cache
