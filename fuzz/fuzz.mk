# libFuzzer targets. Included by the root Makefile, which defines CC,
# WARN, BUILD, LIB_SRC, INCLUDE and deps-check.
#   make fuzz           build both targets and run each for FUZZ_TIME seconds (60);
#                       part of `make test` (as test-fuzz). Reads the committed
#                       corpus fuzz/corpus/<target>/ and writes new inputs only to
#                       build/fuzz/new/<target>/ (the work tree stays clean)
#   make fuzz-build     build only
#   make fuzz-regress   replay the committed corpus once (fast; no fuzzing)
#   make fuzz-merge     minimise committed corpus + build/fuzz/new into fuzz/corpus/
#                       (the one target that changes fuzz/corpus; commit the result)
# Needs clang with libFuzzer and libomp. Debian 12 packages (dpkg -S on the files):
# clang (clang-14), libclang-rt-14-dev (libclang_rt.fuzzer-x86_64.a and the
# ASan/UBSan runtimes; only a Recommends of clang), libomp-dev (libomp-14-dev:
# libomp.so for clang's -fopenmp). They are in the root Makefile's DEB_PKGS, so
# `make deps` (deps-check) installs them; fuzz-deps is the same step.

FUZZ_CC    ?= clang
FUZZ_TIME  ?= 60
FUZZ_FLAGS := -std=c99 -g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZ_API   := $(BUILD)/fuzz/fuzz_api
FUZZ_LEVEL := $(BUILD)/fuzz/fuzz_level
FUZZ_NEW   := $(BUILD)/fuzz/new

.PHONY: fuzz test-fuzz fuzz-build fuzz-regress fuzz-deps fuzz-merge

fuzz-deps: deps-check

# fuzz_api is built with OpenMP (clang -fopenmp, libomp): its programs pick
# threads 0, 1 or 2 per world, so the parallel step is fuzzed too.
$(FUZZ_API): fuzz/fuzz_api.c $(LIB_SRC) $(wildcard libmpm/src/*.h) libmpm/include/mpm.h | deps-check
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_FLAGS) -fopenmp -I$(INCLUDE) -Ilibmpm/src fuzz/fuzz_api.c $(LIB_SRC) -lm -o $@

$(FUZZ_LEVEL): fuzz/fuzz_level.c game/level.c game/level.h | deps-check
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_FLAGS) -Igame fuzz/fuzz_level.c game/level.c -lm -o $@

fuzz-build: $(FUZZ_API) $(FUZZ_LEVEL)

# Each run: -max_total_time bounds it. libFuzzer writes new coverage-increasing
# inputs only into the FIRST corpus directory given, so the runs get a fresh
# build/fuzz/new/<target>/ first and read the committed fuzz/corpus/<target>/
# second: a run (in CI or locally) never changes the work tree, and what it found
# stays in build/fuzz/new/ for `make fuzz-merge`. A crash, leak, sanitizer report
# or oracle failure stops the run with a nonzero status; the input is saved as
# build/fuzz/artifacts/<target>-crash-* (add it to fuzz/corpus/<target>/ as
# regress_<name> once fixed). The last lines of each log give the executions run
# ("Done N runs in T second(s)", stat::number_of_executed_units).
# OMP_NUM_THREADS=1: worlds with threads = 0 get one thread (the fuzzer's worlds
# are tiny); worlds that ask for 2 still get 2.
FUZZ_RUN = OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
FUZZ_GREP = grep -E "^(INFO: Seed:|Done|stat::number_of_executed_units|stat::new_units_added|SUMMARY|==[0-9]+==ERROR|fuzz_[a-z]+ oracle)"
# The two targets build and fuzz side by side (each fuzzer is one process on
# one core; fuzz_api's 2-thread worlds share): the same FUZZ_TIME each, half
# the wall time of running them one after the other on 2 cores.
FUZZ_ARGS_API   = -max_len=4096 -artifact_prefix=$(BUILD)/fuzz/artifacts/api-
FUZZ_ARGS_LEVEL = -max_len=16384 -dict=fuzz/level.dict -artifact_prefix=$(BUILD)/fuzz/artifacts/level-
fuzz: | deps-check
	@$(MAKE) --no-print-directory -j2 fuzz-build
	@rm -rf $(FUZZ_NEW) && mkdir -p $(FUZZ_NEW)/api $(FUZZ_NEW)/level $(BUILD)/fuzz/artifacts/
	@for t in api level; do \
	  if [ $$t = api ]; then bin=$(FUZZ_API); args="$(FUZZ_ARGS_API)"; else bin=$(FUZZ_LEVEL); args="$(FUZZ_ARGS_LEVEL)"; fi; \
	  ( $(FUZZ_RUN) $$bin -max_total_time=$(FUZZ_TIME) -timeout=20 -rss_limit_mb=2048 $$args -print_final_stats=1 \
	      $(FUZZ_NEW)/$$t fuzz/corpus/$$t > $(BUILD)/fuzz/$$t.log 2>&1; echo $$? > $(BUILD)/fuzz/$$t.rc ) & \
	done; wait; fail=0; \
	for t in api level; do \
	  rc=$$(cat $(BUILD)/fuzz/$$t.rc); echo "fuzz_$$t: exit $$rc"; $(FUZZ_GREP) $(BUILD)/fuzz/$$t.log; \
	  [ "$$rc" = 0 ] || { tail -n 60 $(BUILD)/fuzz/$$t.log; fail=1; }; \
	done; [ $$fail = 0 ]
	@echo "fuzz: both targets ran $(FUZZ_TIME) s without a finding" \
	  "(new inputs: $$(ls $(FUZZ_NEW)/api | wc -l) api, $$(ls $(FUZZ_NEW)/level | wc -l) level, in $(FUZZ_NEW)/)"

# The `make test` suite. Each bounded run starts by executing every input of the
# committed corpus (regress_* included), so it is also the regression replay.
test-fuzz: fuzz

fuzz-regress: fuzz-build
	$(FUZZ_RUN) $(FUZZ_API) -runs=0 fuzz/corpus/api > $(BUILD)/fuzz/regress-api.log 2>&1 \
	  || { tail -n 60 $(BUILD)/fuzz/regress-api.log; exit 1; }
	$(FUZZ_RUN) $(FUZZ_LEVEL) -runs=0 fuzz/corpus/level > $(BUILD)/fuzz/regress-level.log 2>&1 \
	  || { tail -n 60 $(BUILD)/fuzz/regress-level.log; exit 1; }
	@echo "fuzz-regress: $$(ls fuzz/corpus/api | wc -l) api and $$(ls fuzz/corpus/level | wc -l) level inputs replayed, no finding"

# Minimise the committed corpora together with what the last `make fuzz` found
# (build/fuzz/new/), in place: keeps only inputs that add coverage, and every
# regress_* input.
fuzz-merge: fuzz-build
	rm -rf $(BUILD)/fuzz/merge && mkdir -p $(BUILD)/fuzz/merge/api $(BUILD)/fuzz/merge/level $(FUZZ_NEW)/api $(FUZZ_NEW)/level
	$(FUZZ_RUN) $(FUZZ_API) -merge=1 $(BUILD)/fuzz/merge/api fuzz/corpus/api $(FUZZ_NEW)/api
	$(FUZZ_RUN) $(FUZZ_LEVEL) -merge=1 -dict=fuzz/level.dict $(BUILD)/fuzz/merge/level fuzz/corpus/level $(FUZZ_NEW)/level
	cp fuzz/corpus/api/regress_* $(BUILD)/fuzz/merge/api/ 2>/dev/null || true
	cp fuzz/corpus/level/regress_* $(BUILD)/fuzz/merge/level/ 2>/dev/null || true
	rm -rf fuzz/corpus/api fuzz/corpus/level && mv $(BUILD)/fuzz/merge/api $(BUILD)/fuzz/merge/level fuzz/corpus/
