# Validation suite: make test-accuracy, make bench-accuracy, make plots.
# Included by the root Makefile (CC, WARN, BUILD, LIB_A, INCLUDE, VENV, PY come from there).
VAL_SRC    := validation/problems.c
VAL_HDR    := validation/val.h
VAL_CFLAGS := $(WARN) -O2 -fopenmp -I$(INCLUDE)
VAL_LIBS   := -fopenmp -lm
# Oversubscribed machines (other jobs on the 2 cores) make spinning OpenMP
# threads pathologically slow; the passive wait policy keeps timings sane.
VAL_ENV    := OMP_WAIT_POLICY=passive

.PHONY: test-accuracy bench-accuracy plots
$(BUILD)/test_accuracy: validation/test_accuracy.c $(VAL_SRC) $(VAL_HDR) $(LIB_A)
	$(CC) $(VAL_CFLAGS) validation/test_accuracy.c $(VAL_SRC) $(LIB_A) $(VAL_LIBS) -o $@
$(BUILD)/bench_accuracy: validation/bench_accuracy.c $(VAL_SRC) $(VAL_HDR) $(LIB_A)
	$(CC) $(VAL_CFLAGS) validation/bench_accuracy.c $(VAL_SRC) $(LIB_A) $(VAL_LIBS) -o $@
$(BUILD)/val_explore: validation/explore.c $(VAL_SRC) $(VAL_HDR) $(LIB_A)
	$(CC) $(VAL_CFLAGS) validation/explore.c $(VAL_SRC) $(LIB_A) $(VAL_LIBS) -o $@

# every check twice: with sleeping blocks on (the default) and off, the same bands
test-accuracy: $(BUILD)/test_accuracy
	@echo "test-accuracy: sleep on"; $(VAL_ENV) VAL_SLEEP=1 $(BUILD)/test_accuracy
	@echo "test-accuracy: sleep off"; $(VAL_ENV) VAL_SLEEP=0 $(BUILD)/test_accuracy

# The plots docs/accuracy/*.png, drawn by matplotlib (project venv) from the CSVs
# docs/accuracy/*.csv that bench-accuracy writes; no runs. `make plots ONLY=bar`: one problem.
plots: $(VENV)/.ok
	$(PY) validation/plot.py $(ONLY)

# the full sweeps, then the plots; REPEATS=3 VAL_THREADS=2 by default; `make bench-accuracy ONLY=bar` runs one problem.
# docs/ACCURACY.md is validation/ACCURACY.in.md, then the tables of the full run (docs/accuracy/tables.md), then
# the column collapse's section (docs/accuracy/collapse.md, also rewritten by `ONLY=collapse`).
# The dam break runs its Taichi peer (bench/peers.py --dam-break) in the same run when
# build/peers-venv has Taichi (make bench-peers installs it); otherwise it says so and runs without.
PEER_VENV_PY := $(BUILD)/peers-venv/bin/python
bench-accuracy: $(BUILD)/bench_accuracy $(BUILD)/val_explore $(VENV)/.ok
	@mkdir -p $(BUILD)/accuracy docs/accuracy
	@peer=""; \
	if [ -z "$(ONLY)" ] || [ "$(ONLY)" = dam_break ]; then \
	  if [ -x $(PEER_VENV_PY) ] && $(PEER_VENV_PY) -c 'import taichi' >/dev/null 2>&1; then peer=$(PEER_VENV_PY); \
	  else echo "bench-accuracy: no Taichi in build/peers-venv: the dam break runs without its Taichi peer (make bench-peers installs it)"; fi; \
	fi; \
	echo "PEER_PY=$$peer $(VAL_ENV) $(BUILD)/bench_accuracy $(ONLY)"; \
	PEER_PY=$$peer $(VAL_ENV) $(BUILD)/bench_accuracy $(ONLY)
	$(PY) validation/plot.py $(ONLY)
	@if [ -z "$(ONLY)" ] || [ "$(ONLY)" = collapse ]; then \
	  cat validation/ACCURACY.in.md docs/accuracy/tables.md docs/accuracy/collapse.md > docs/ACCURACY.md && echo "wrote docs/ACCURACY.md"; fi
