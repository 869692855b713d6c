# cable-yaw: every target installs what it needs into .venv first (a fresh clone needs nothing else).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install test slurm-test tables figures sweep lint format bench clean clean-cache mutants

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q -n 2

# a small sweep through hydra/launcher=slurm, checked and resumed, on the Slurm cluster that answers
# `sinfo` or else on a private single-node one (as root: installs slurmctld/slurmd/munge if missing,
# starts the daemons, stops them afterwards); see tests/slurm/slurm_test.sh
slurm-test: $(STAMP)
	VENV=$(VENV) tests/slurm/slurm_test.sh

tables: $(STAMP)
	$(VENV)/bin/cable-yaw tables

figures: $(STAMP)
	$(VENV)/bin/cable-yaw figures

# a small gain sweep (18 runs on 2 cores) and its report
sweep: $(STAMP)
	rm -rf outputs/multirun/make_sweep
	$(VENV)/bin/cable-yaw run -m +experiment=gain_robustness_small hydra/launcher=joblib \
		hydra.sweep.dir=outputs/multirun/make_sweep
	$(VENV)/bin/cable-yaw sweep-report outputs/multirun/make_sweep

lint: $(STAMP)
	$(PY) -m ruff check cable_yaw hydra_plugins tests benchmarks experiments tools
	$(PY) -m ruff format --check cable_yaw hydra_plugins tests benchmarks experiments tools

format: $(STAMP)
	$(PY) -m ruff format cable_yaw hydra_plugins tests benchmarks experiments tools
	$(PY) -m ruff check --fix cable_yaw hydra_plugins tests benchmarks experiments tools

bench: $(STAMP)
	$(PY) benchmarks/bench_plant.py
	$(PY) benchmarks/bench_closed_loop.py
	$(PY) benchmarks/bench_effects.py
	$(PY) benchmarks/bench_sweep.py
	$(PY) benchmarks/bench_stability.py
	$(PY) benchmarks/bench_compile.py

# drop numba's compiled-code caches (in-tree __pycache__; a NUMBA_CACHE_DIR is the user's own).
# Never needed for correctness: every cached kernel is stamped with a hash of all kernel
# sources (cable_yaw/_jit.py), so an edit to any of them recompiles its callers by itself.
clean-cache:
	find cable_yaw -name __pycache__ -type d -prune -exec rm -rf {} +

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache .hypothesis
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

# mutation check of the control-law pinning tests: each curated one-line mutant of control/ (and
# the allocation) is applied in a temporary copy of the tree; exits non-zero if any survives
mutants: $(STAMP)
	$(PY) tests/mutants/run_mutants.py
