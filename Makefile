# delaycomp — set-up, run, test, bench, figures.
# Every target that needs Python creates .venv when missing and installs from constraints.txt,
# so `make run` and `make test` work on a fresh machine.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed-stamp
DC      := $(BIN)/delaycomp
# FAST=1 renders figures with shorter runs / fewer samples (CI).
FAST    ?= 0
FASTFLAG := $(if $(filter 1,$(FAST)),--fast,)

MAIN_SCENARIO := configs/fig6_8.yaml
FIGURES := fig5_3 fig6_6 fig6_7 fig6_8

.PHONY: setup run test bench figures report lint clean $(FIGURES)

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[dask,dev]'
	touch $(STAMP)

setup: $(STAMP)

run: setup
	$(DC) run $(MAIN_SCENARIO)

test: setup
	$(BIN)/python -m pytest

bench: setup
	$(BIN)/python bench/bench_kernel.py

$(FIGURES): setup
	$(DC) run configs/$@.yaml $(FASTFLAG)

figures: $(FIGURES)

report: setup
	$(DC) report

lint: setup
	$(BIN)/ruff check delaycomp tests bench

clean:
	rm -rf results/*/ .pytest_cache
