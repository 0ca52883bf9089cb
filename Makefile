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

MAIN_SCENARIO := configs/fig6_9.yaml
FIGURES := fig5_3 fig5_5 fig5_7 fig5_9 fig5_10 fig5_11 dob_classical fig6_6 fig6_7 fig6_8 \
           fig6_9 fig6_10 fig6_11 sp_baselines fig7_5 fig7_6 online_nmp_dob delay_steps \
           rlswvf
# Monte Carlo sweeps (`delaycomp sweep`): results/<name>/sweep.h5 and <name>_sweep.png
SWEEPS  := fig5_4 fig5_8 maps online_maps delay_estimation_mc

.PHONY: help setup run realtime runs test fuzz bench figures sweeps report lint clean maps_disturbance \
        $(FIGURES) $(SWEEPS)

help:  ## this list
	@echo "make targets (each sets up .venv first when needed):"
	@grep -E '^[a-z_]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/^([a-z_]+):.*## /  \1\t/' | \
	    awk -F'\t' '{printf "  %-18s %s\n", $$1, $$2}' | sed 's/^    /  /'
	@echo "  <figure>           one thesis figure: $(FIGURES)"
	@echo "  <sweep>            one sweep: $(SWEEPS)"

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[dask,dev]'
	touch $(STAMP)

setup: $(STAMP)  ## create .venv and install delaycomp (editable, pinned by constraints.txt)

run: setup  ## the main scenario: configs/fig6_9.yaml (thesis Fig 6.9)
	$(DC) run $(MAIN_SCENARIO)

# SPEED=10 runs it ten times faster than real time
SPEED   ?= 1
realtime: setup  ## fig 6.9's adaptive SP in real time: plant and controller processes over UDP, 60 s at 50 ms
	$(BIN)/python examples/realtime_loop.py --speed $(SPEED) --out results/fig6_9

test: setup  ## the test suite
	$(BIN)/python -m pytest

# The property-based tests with a large budget: FUZZ_EXAMPLES mutants of the shipped configs
# through validate, load_scenario and a short run (the default suite tries a few dozen)
FUZZ_EXAMPLES ?= 1000

fuzz: setup  ## property-based tests: FUZZ_EXAMPLES (1000) mutated configs, no traceback allowed
	DELAYCOMP_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(BIN)/python -m pytest -m fuzz -s \
	    tests/test_properties.py

bench: setup  ## kernel, RLS, step objects, sweep, MP-design and CLI start-up speed against references measured in the same run
	@echo "== kernel on the fig 6.8 loop, diagram built by hand =="
	$(BIN)/python bench/bench_kernel.py
	@echo "== kernel on configs/fig6_8.yaml (case tau10), built through the scenario path =="
	$(BIN)/python bench/bench_kernel.py --builder scenario_builder:fig6_8
	@echo "== RLS with forgetting factor, n = 200 parameters, inside the kernel =="
	$(BIN)/python bench/bench_rls.py
	@echo "== step objects (delaycomp.online): µs per step; the adaptive SP (n = 242) against its 50 ms period =="
	$(BIN)/python bench/bench_online.py
	@echo "== batched Nyquist + margins of 10 000 perturbed plants (figs 5.4/5.8) =="
	$(BIN)/python bench/bench_sweep.py
	@echo "== MP approximation: one cold design (target <= 1 s) and a warm re-design (<= 10 ms) =="
	$(BIN)/python bench/bench_mp_approx.py
	@echo "== CLI start-up: validate (target <= 2x python -c 'import yaml, pydantic') =="
	$(BIN)/python bench/bench_startup.py

$(FIGURES): setup
	$(DC) run configs/$@.yaml $(FASTFLAG)

# Every figure and sweep: one H∞ synthesis first fills the design cache they all read (the numba
# kernel is compiled into its cache meanwhile, once, instead of by every worker), then the
# sweeps and one `delaycomp run` of every figure config (its $(JOBS) worker processes each
# import the stack once), $(JOBS) jobs at a time, output kept per job.
JOBS    ?= $(shell nproc 2>/dev/null || echo 2)
SLOWEST := fig5_5 fig5_3 sp_baselines fig7_6 fig6_11

figures: setup  ## every figure and sweep (FAST=1: short runs, as CI)
	$(DC) design hinf & design=$$!; $(DC) warm; wait $$design
	$(MAKE) --no-print-directory -j$(JOBS) --output-sync=target FAST=$(FAST) maps runs \
	    $(filter-out maps,$(SWEEPS))

# every run target of FIGURES in one command, the slowest first
runs: setup  ## every figure config in one delaycomp run, one process per core
	$(DC) run --workers $(JOBS) $(FASTFLAG) \
	    $(patsubst %,configs/%.yaml,$(SLOWEST) $(filter-out $(SLOWEST),$(FIGURES)))

$(SWEEPS): setup
	$(DC) sweep configs/$@.yaml $(FASTFLAG)

# The map again, under an input step disturbance of 0.01 from t = 100 s (beyond the thesis; kept
# out of `figures` for its time budget; CI renders it in fast mode, `make report` includes it)
maps_disturbance: setup  ## the compensator map under an input step disturbance
	$(DC) sweep configs/maps.yaml $(FASTFLAG) --set name=maps_disturbance \
	    --set 'disturbance={type: step, amplitude: 0.01, t0: 100}' \
	    --set 'figure.title=Delay × plant-uncertainty map under an input step disturbance (0.01 from t = 100 s)'

sweeps: $(SWEEPS)  ## every sweep

# regenerates docs/reproduction.md (and docs/figures/) from fresh traces of every figure
report: figures maps_disturbance  ## regenerate docs/reproduction.md from fresh traces
	$(DC) report

lint: setup  ## ruff, the import-linter contracts of the stage order, mypy on the public API
	$(BIN)/ruff check delaycomp tests bench
	$(BIN)/lint-imports
	$(BIN)/mypy

clean:  ## remove results/ and pytest caches
	rm -rf results/*/ .pytest_cache
