# Two entry points: `make run` (the main job, headless) and `make test`. Both set up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup run test lint bench results clean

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
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest

bench: setup
	$(BIN)/simgesture bench envs
	$(BIN)/simgesture bench synth
	$(BIN)/simgesture bench recognizer
	$(BIN)/simgesture bench mission
	$(BIN)/simgesture bench study
	$(BIN)/simgesture bench enrolment

# The study's tables on a synthetic dataset shaped like the study's (docs/results.md). Each run
# is its own target, on one thread, so `make -j2 results` runs two at a time. The defaults are
# what docs/results.md reports: a shorter one-cycle schedule, four of the 24 LOSO folds (two for
# attention) and three of the ablation's rows.
# `make -j2 results RESULTS_EPOCHS=40 LOSO_FOLDS= LOSO_ATTENTION_FOLDS= ABLATION=all`
# runs the whole set at the default schedule: never run; estimated from the per-fold times of
# docs/results.md at about 35 core-hours, about 18 h on 2 cores.
RESULTS_DATA ?= data/synth-6x4
RESULTS ?= runs/results
RESULTS_EPOCHS ?= 12
LOSO_FOLDS ?= P01_S1,P02_S2,P03_S3,P04_S4
LOSO_ATTENTION_FOLDS ?= P01_S1,P02_S2
ABLATION ?= CAP+ACC+GYRO+QUAT ACC+GYRO+QUAT CAP
ALL_COMBINATIONS := CAP+ACC+GYRO+QUAT CAP+ACC+GYRO CAP+ACC+QUAT ACC+GYRO+QUAT ACC+QUAT \
	ACC+GYRO CAP+QUAT CAP+ACC CAP ACC GYRO
COMBINATIONS := $(if $(filter all,$(ABLATION)),$(ALL_COMBINATIONS),$(ABLATION))
ONE_THREAD := OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
TRAIN := $(ONE_THREAD) $(BIN)/simgesture train $(RESULTS_DATA) --epochs $(RESULTS_EPOCHS)
loso_folds = $(if $(filter attention,$(1)),$(LOSO_ATTENTION_FOLDS),$(LOSO_FOLDS))
loso = --split loso $(if $(call loso_folds,$(1)),--folds $(call loso_folds,$(1)))
ABLATE := $(ONE_THREAD) $(BIN)/simgesture ablate $(RESULTS_DATA) --split lopo --fusion llr \
	--epochs $(RESULTS_EPOCHS) --out $(RESULTS)/ablation
TABLE_RUNS := lopo-llr lopo-attention loso-llr loso-attention lopo-baseline loso-baseline

results: setup $(RESULTS)/ablation/assembled $(TABLE_RUNS:%=$(RESULTS)/%/metrics.json)
	$(BIN)/simgesture results-table $(TABLE_RUNS:%=$(RESULTS)/%) | tee $(RESULTS)/table.md
	cat $(RESULTS)/ablation/ablation.md

$(RESULTS_DATA)/dataset.toml: | setup
	$(BIN)/simgesture synth --out $(RESULTS_DATA) --participants 6 --sessions 4 --seed 0

$(RESULTS)/lopo-%/metrics.json: $(RESULTS_DATA)/dataset.toml
	$(TRAIN) --split lopo $(if $(filter baseline,$*),--config baseline,--fusion $*) \
		--out $(RESULTS)/lopo-$*

$(RESULTS)/loso-%/metrics.json: $(RESULTS_DATA)/dataset.toml
	$(TRAIN) $(call loso,$*) $(if $(filter baseline,$*),--config baseline,--fusion $*) \
		--out $(RESULTS)/loso-$*

# The ablation's every-sensor rows are the LOPO runs themselves (read back, not trained again).
$(RESULTS)/ablation/CAP+ACC+GYRO+QUAT/metrics.json: $(RESULTS)/lopo-llr/metrics.json
	mkdir -p $(RESULTS)/ablation
	ln -sfn ../lopo-llr $(RESULTS)/ablation/CAP+ACC+GYRO+QUAT

$(RESULTS)/ablation/baseline-CAP+ACC+GYRO+QUAT/metrics.json: $(RESULTS)/lopo-baseline/metrics.json
	mkdir -p $(RESULTS)/ablation
	ln -sfn ../lopo-baseline $(RESULTS)/ablation/baseline-CAP+ACC+GYRO+QUAT

$(RESULTS)/ablation/%/metrics.json: $(RESULTS_DATA)/dataset.toml
	$(ABLATE) --combinations $* --no-baseline

# Each row's run writes a table of its own rows; this last run reads them all back and writes
# the whole table (ablation.md), then stamps it.
$(RESULTS)/ablation/assembled: $(COMBINATIONS:%=$(RESULTS)/ablation/%/metrics.json) \
		$(RESULTS)/ablation/baseline-CAP+ACC+GYRO+QUAT/metrics.json
	$(ABLATE) --combinations $(subst $(eval) ,$(comma),$(COMBINATIONS))
	touch $@

comma := ,

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache
