# swarmscale: the two commands of the README, and a few helpers.
#   make paper   regenerate the paper (creates .venv from environment.lock when missing)
#   make test    run the test suite (same setup), on both cores
#   make test-fast  unit tests only, the inner loop
#   make test-serial  the whole suite in one process (no xdist), as a check
#   make schema  rewrite the config JSON Schema from the config dataclasses
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-from-lock
CORES ?= 2
# pytest-xdist: one worker per core; the shared smoke run is built once, in the
# background, beside them (tests/conftest.py). PYTEST_XDIST= runs in one process.
PYTEST_XDIST ?= -n $(CORES)

.PHONY: paper test test-fast test-serial rulegraph smoke lint lock bench clean-results venv test-slurm test-slurm-quick schema

venv: $(STAMP)

# Exact pins, no dependency resolution at install time (--no-deps): what the lock
# lists is what gets installed, and torch==2.13.0+cpu can only come from the
# on-disk CPU wheel, never a CUDA build.
$(STAMP): environment.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --no-deps -r environment.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	@touch $@

paper: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --workflow-profile workflow/profiles/default
	$(BIN)/snakemake --cores $(CORES) --workflow-profile workflow/profiles/default --report results/report.html

# The whole suite; the slowest 25 tests close the output.
test: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_XDIST) --durations=25

# The inner loop: unit tests only (no DAG runs, no inductor compiles).
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_XDIST) -m "not e2e and not slow"

# The same suite in one process: the fixtures must not depend on xdist.
test-serial: $(STAMP)
	$(BIN)/python -m pytest -q -p no:xdist --durations=25

smoke: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --configfile config/smoke.yaml --directory . 
	$(BIN)/snakemake --cores $(CORES) --configfile config/smoke.yaml --report results/report.html

# The README's rule graph (Mermaid), redrawn from the Snakefile.
rulegraph: $(STAMP)
	@$(BIN)/snakemake --rulegraph mermaid-js --cores 1 | grep -v -e '^ *style ' -e '^---' -e '^title'

lint: $(STAMP)
	$(BIN)/ruff check .

# The config JSON Schema is written from the dataclasses of src/swarmscale/config.py
# (run after adding or changing a config field; tests/test_config.py checks it).
schema: $(STAMP)
	$(BIN)/python -c "from swarmscale.config import write_schema; write_schema('src/swarmscale/schemas/config.schema.yaml')"

bench: $(STAMP)
	$(BIN)/swarmscale bench train
	$(BIN)/swarmscale bench eval
	$(BIN)/swarmscale bench cost

# Slurm path end to end on a one-node Slurm cluster on this host (needs root;
# installs slurm-wlm + munge with apt-get when missing): local run vs Slurm run
# vs scancel of a train job + rerun, tables compared value by value.
test-slurm: $(STAMP)
	scripts/slurm/test-slurm.sh $(SLURM_ARGS)

# The CI-sized variant: only results/tables/{train,eval}.parquet, no separate clean Slurm run.
# SLURM_ARGS="--reference DIR" compares with an earlier local smoke run (what .ci/run does).
test-slurm-quick: $(STAMP)
	scripts/slurm/test-slurm.sh --quick $(SLURM_ARGS)

lock:
	scripts/lock.sh

clean-results:
	rm -rf results .snakemake
