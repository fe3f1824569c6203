# Quick start: `make demo` (main job) and `make test`. Both create .venv/ when missing.
VENV := .venv
PY := $(VENV)/bin/python
OUT ?= runs/demo
BACKEND ?= mujoco
GOAL ?= 0.5 0.2 0.5
LANDMARK ?= 1 1 0.5

# What ruff lints and formats; mypy's files are pyproject.toml's [tool.mypy] files.
LINT_PATHS := src test bench scripts setup.py

.PHONY: setup demo test bench results lint format clean

setup:
	@bash scripts/setup_venv.sh

# The main job: the node suite walks the simulated NAO to a goal while it looks at the landmark.
demo: setup
	@$(VENV)/bin/wpg demo --backend $(BACKEND) --goal $(GOAL) --landmark $(LANDMARK) --out $(OUT)

test: setup
	@$(PY) -m pytest

results: setup
	@$(PY) scripts/results.py

bench: setup
	@for b in bench/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

# ruff check, ruff format --check and mypy, each run; fails when any fails.
lint: setup
	@rc=0; \
	echo "== ruff check"; $(VENV)/bin/ruff check $(LINT_PATHS) || rc=1; \
	echo "== ruff format --check"; $(VENV)/bin/ruff format --check $(LINT_PATHS) || rc=1; \
	echo "== mypy"; $(VENV)/bin/mypy || rc=1; \
	exit $$rc

# Rewrites files: the safe autofixes (import order, pyupgrade), then the formatter.
format: setup
	$(VENV)/bin/ruff check --fix $(LINT_PATHS)
	$(VENV)/bin/ruff format $(LINT_PATHS)

clean:
	rm -rf runs .pytest_cache .ruff_cache .mypy_cache build
