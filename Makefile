# psr-workbench: `make run` builds everything on the default config, `make test` runs the tests,
# `make help` lists the targets. They bootstrap .venv with the pinned versions in
# constraints.txt on first use.

PYTHON ?= $(shell command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
CORES ?= 2
export PATH := $(abspath $(BIN)):$(PATH)
# the local profile: rerun-incomplete resumes a killed run (plain `snakemake` finds it beside
# workflow/Snakefile)
SNAKEMAKE := $(BIN)/snakemake --workflow-profile workflow/profiles/default --cores $(CORES)
# make report REPORT=results/report.zip for a large sweep (figures as files beside the page)
REPORT ?= results/report.html
# make run TARGETS="arcube inhand": only those targets (default: rule all)
TARGETS ?=
# token authentication stays on: open the URL with ?token=... that jupyter prints
LAB_FLAGS := --no-browser --ServerApp.root_dir=workflow/notebooks $(if $(filter 0,$(shell id -u)),--allow-root)

# the tests that need neither Drake, nor a workflow run, nor a server: the unit tier,
# tests/unit, less its few marked tests (tests/conftest.py keeps the markers honest)
FAST := not drake and not workflow and not notebooks and not cluster and not lab and not slurm

.PHONY: help install run test test-fast report lab bench lint clean
.DEFAULT_GOAL := help

help: ## list the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-z-]+:.*## / {printf "  make %-10s %s\n", $$1, $$2}' \
		$(firstword $(MAKEFILE_LIST))

install: $(STAMP) ## create .venv with the pinned versions (constraints.txt)

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[workflow,sim,lab,dev,cluster]"
	touch $(STAMP)

run: install ## every experiment, table, figure and benchmark (TARGETS=arcube: one experiment)
	$(SNAKEMAKE) $(TARGETS)

test: install ## every tier: tests/unit, tests/sim (Drake), tests/workflow (PYTEST_ARGS=...)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

test-fast: install ## the unit tier without Drake, workflow runs or servers
	$(BIN)/python -m pytest tests/unit -m "$(FAST)" $(PYTEST_ARGS)

report: install ## everything, then the Snakemake report (REPORT=results/report.html)
	$(SNAKEMAKE)
	$(SNAKEMAKE) --report $(REPORT)

lab: install ## JupyterLab on workflow/notebooks/ (token authentication)
	$(BIN)/jupyter lab $(LAB_FLAGS)

bench: install ## the performance benchmarks (results/bench/)
	$(SNAKEMAKE) bench

lint: install ## ruff, mypy, snakefmt --check, snakemake --lint
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	$(BIN)/snakefmt --check .
	$(BIN)/snakemake --lint

clean: ## remove every output: all of results/ but results/README.md
	find results -mindepth 1 -maxdepth 1 ! -name README.md -exec rm -rf {} +
