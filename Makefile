# One command sets up and runs the study (make repro), one the tests (make test); `make help`
# lists the others. The virtual environment is built once from the pinned lock files; later runs
# reuse it.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
UI_STAMP := $(VENV)/.installed-ui
# Stage commands call `cdr`: put the environment's scripts first on PATH.
export PATH := $(abspath $(BIN)):$(PATH)

.PHONY: help setup system-deps repro test lint format ui lab dashboard plots golden clean-venv

setup: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)

# JupyterLab and optuna-dashboard, pinned in a lock of their own; requirements.lock constrains
# the install, so none of its pins moves. `make test` needs them too (tests/test_ui.py).
$(UI_STAMP): $(STAMP) requirements-ui.lock
	$(BIN)/python -m pip install --quiet -c requirements.lock -r requirements-ui.lock
	touch $(UI_STAMP)

repro: $(STAMP)
	dvc repro

# The tuning test starts a real PostgreSQL server on loopback: install it where it is missing.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
system-deps:
	@command -v initdb >/dev/null 2>&1 || ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || { \
	  echo "Installing PostgreSQL (for the multi-worker tuning test)"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq postgresql >/dev/null; }

test: $(STAMP) $(UI_STAMP) system-deps
	$(BIN)/pytest -n 2 --dist loadfile --durations=15

# The golden protocol (docs/refactoring.md): prove that the commits since BASE keep every
# output (the tiny pipeline and one real stage of each kind, rerun here for both), then record
# the stages they made stale with dvc commit. Refuses to record when any output differs.
golden: $(STAMP)
	@test -n "$(BASE)" || { echo "usage: make golden BASE=<the commit before the change>"; exit 2; }
	$(BIN)/python tools/golden.py record $(BASE)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

ui: $(STAMP)
	$(BIN)/mlflow ui --backend-store-uri sqlite:///mlflow.db --default-artifact-root ./mlartifacts

LAB_PORT ?= 8888
# Jupyter refuses to run as root unless told: containers often are root.
ALLOW_ROOT := $(shell [ "$$(id -u)" = 0 ] && echo --allow-root)
lab: $(UI_STAMP)
	$(BIN)/jupyter lab --no-browser --ServerApp.ip=127.0.0.1 --ServerApp.port=$(LAB_PORT) \
	  --ServerApp.port_retries=0 --ServerApp.root_dir=notebooks $(ALLOW_ROOT)

# The tuning studies: optuna.db where `cdr tune` (the tune stage) wrote one here; on a fresh
# clone, which reuses the committed tuning, the committed trials rebuilt by tools/tuning_db.py.
DASHBOARD_PORT ?= 8080
COMMITTED_DB := optuna-committed.db
DASHBOARD_DB := $(if $(wildcard optuna.db),optuna.db,$(COMMITTED_DB))
dashboard: $(UI_STAMP) $(DASHBOARD_DB)
	$(BIN)/optuna-dashboard --host 127.0.0.1 --port $(DASHBOARD_PORT) sqlite:///$(DASHBOARD_DB)

$(COMMITTED_DB): tools/tuning_db.py params.yaml dvc.lock $(wildcard reports/metrics/tune/*.json) \
  | $(STAMP)
	$(BIN)/python tools/tuning_db.py --out $@

# dvc.yaml's top-level plots in dvc_plots/index.html, readable offline (the template inlines
# vega). Without these targets, `dvc plots show` adds the train stages' per-file plots.
PLOTS ?= training_curves validation_curves
PLOTS_OUT ?= dvc_plots
plots: $(STAMP)
	$(BIN)/dvc plots show --html-template .dvc/plots/offline.html -o $(PLOTS_OUT) $(PLOTS)

clean-venv:
	rm -rf $(VENV)

help:
	@echo "make setup      the virtual environment .venv from requirements.lock"
	@echo "make repro      the whole study (dvc repro)"
	@echo "make test       the test suite (pytest, 2 workers)"
	@echo "make lint       ruff check and format check; make format to apply them"
	@echo "make ui         MLflow UI on sqlite:///mlflow.db, http://127.0.0.1:5000"
	@echo "make lab        JupyterLab on notebooks/, http://127.0.0.1:$(LAB_PORT) (LAB_PORT=...)"
	@echo "make dashboard  optuna-dashboard on the tuning studies, http://127.0.0.1:$(DASHBOARD_PORT)"
	@echo "make plots      the training curves in dvc_plots/index.html (offline)"
	@echo "make golden BASE=<rev>  prove a refactoring keeps every output, then dvc commit"
	@echo "make clean-venv remove .venv"
