# Two commands: `make replicate` and `make test` (see README.md).
# Both build .venv from environment.lock when it is missing or older than the lock.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
LOCKED := $(VENV)/.inclpv-locked
STAMP  := $(VENV)/.inclpv-installed
CORES  ?= 2
# make test runs in two pytest-xdist workers, one test module each at a time (module fixtures
# built once), in the order tests/conftest.py gives: the modules that need the shared
# pipeline run (started in the background by the first worker) last.
XDIST  := -n $(CORES) --dist loadfile --no-loadscope-reorder

.PHONY: replicate test test-fast test-all test-cluster test-browser lab mutation regression docs lint env lock clean

replicate: $(STAMP)
	$(BIN)/snakemake --cores $(CORES)

# (the slowest tests listed at the end: where the suite's time goes)
test: $(STAMP)
	$(BIN)/python -m pytest $(XDIST) -m "not cluster and not browser and not slow" --durations=15

# The unit tests: no pipeline run, no Snakemake, Sphinx or fresh environment, no design of the
# example systems. Under a minute on 2 cores (benchmarks/pipeline.py --test-fast measures it).
test-fast: $(STAMP)
	$(BIN)/python -m pytest $(XDIST) -m "not pipeline and not integration and not slow and not cluster and not browser"

# make test, then the exhaustive tests marked slow (more whole pipeline runs: from scratch
# twice, killed and resumed, the examples, a diverging scenario; the Sphinx build)
test-all: test
	$(BIN)/python -m pytest -m "slow and not cluster and not browser"

# The sweep through workflow/profiles/slurm on a single-node SLURM cluster that the test
# installs (Debian's slurm-wlm, munge) and starts locally; needs root and apt.
test-cluster: $(STAMP)
	$(BIN)/python -m pytest -m cluster -s

# JupyterLab on 127.0.0.1 in the repository root; notebooks/*.py open as notebooks (jupytext).
lab: $(STAMP)
	workflow/jupyter/lab.sh

# JupyterLab and the documentation site driven by headless Chromium (Debian's chromium,
# installed by the test when missing; root and apt needed): a notebook opened and run, its
# outputs checked; the built docs' index and tutorial rendered; screenshots saved.
test-browser: $(STAMP)
	$(BIN)/python -m pytest -m browser -s

# Apply each named defect of tests/mutation.py to a copy and run the fast tests: none may survive.
mutation: $(STAMP)
	$(BIN)/python tests/mutation.py

# Regenerate tests/data/regression.csv from a fresh run (only when a change explains why numbers move).
regression: $(STAMP)
	$(BIN)/snakemake --cores $(CORES)
	$(BIN)/python -m tests.regression results

# The documentation site (tutorial, how-to, explanation, reference, results): build/docs/index.html.
# Sphinx with numpydoc, which validates the docstrings, and MyST; any warning fails the build
# (a broken internal link, a missing Parameters/Returns/Examples section). The results pages
# include the tables and figures of results/ where a pipeline run made them.
docs: $(STAMP)
	$(BIN)/sphinx-build -W --keep-going -q -b html docs build/docs

# The code's shape: ruff (lint and format), import-linter (the layers of pyproject.toml),
# snakefmt and snakemake --lint on the Snakefile and the rule files (every lint but the
# per-rule conda environment, which the locked .venv replaces: inclpv.workflow.rule_lint).
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports --no-cache
	$(BIN)/snakefmt --check Snakefile workflow
	$(BIN)/python -m inclpv.workflow.rule_lint

env: $(STAMP)

# The locked packages: a new .venv when the lock changes. The package itself (editable) is
# installed anew when pyproject.toml changes, without rebuilding the environment.
$(LOCKED): environment.lock
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r environment.lock
	touch $(LOCKED)

$(STAMP): $(LOCKED) pyproject.toml
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# Regenerate environment.lock from pyproject.toml (needs uv: `pip install uv`).
lock:
	uv pip compile pyproject.toml --all-extras --universal --python-version 3.11 --generate-hashes -o environment.lock

# Everything a pipeline run wrote (results/ but its README), Snakemake's records and the built docs.
clean:
	find results -mindepth 1 -maxdepth 1 ! -name README.md -exec rm -rf {} +
	rm -rf .snakemake build
