# Two entry points: `make run` (the main job, headless) and `make test`. Both set up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup run test lint bench clean

setup: $(VENV)/.installed

# torch first, pinned: 2.13.0 is the CPU build on this kind of machine's disk; left to the
# resolver, a torch range could fetch a multi-GB CUDA build instead.
$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e ".[dev,ray,real]"
	touch $@

run: setup
	$(BIN)/simgesture run quadrotor_waypoints --out runs/quadrotor_waypoints

test: setup
	$(BIN)/ruff check .
	$(BIN)/python -m pytest

bench: setup
	$(BIN)/simgesture bench envs
	$(BIN)/simgesture bench synth
	$(BIN)/simgesture bench recognizer
	$(BIN)/simgesture bench mission
	$(BIN)/simgesture bench study

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache
