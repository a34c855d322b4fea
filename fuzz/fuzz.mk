# libFuzzer targets (issue 7). Included by the root Makefile, which defines CC,
# WARN, BUILD, LIB_SRC, INCLUDE and deps-check.
#   make fuzz           build both targets and run each for FUZZ_TIME seconds (60)
#                       on its corpus in fuzz/corpus/<target>/ (new inputs kept there)
#   make fuzz-build     build only
#   make fuzz-regress   replay the committed corpus once (fast; no fuzzing)
# Needs clang with libFuzzer and libomp (Debian: clang libomp-dev); fuzz-deps
# installs them if missing.

FUZZ_CC    ?= clang
FUZZ_TIME  ?= 60
FUZZ_FLAGS := -std=c99 -g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZ_API   := $(BUILD)/fuzz/fuzz_api
FUZZ_LEVEL := $(BUILD)/fuzz/fuzz_level
FUZZ_DEB   := clang libomp-dev

.PHONY: fuzz fuzz-build fuzz-regress fuzz-deps fuzz-merge

fuzz-deps:
	@missing=""; for p in $(FUZZ_DEB); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

$(FUZZ_API): fuzz/fuzz_api.c $(LIB_SRC) $(wildcard libmpm/src/*.h) libmpm/include/mpm.h | fuzz-deps
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_FLAGS) -fopenmp -I$(INCLUDE) -Ilibmpm/src fuzz/fuzz_api.c $(LIB_SRC) -lm -o $@

$(FUZZ_LEVEL): fuzz/fuzz_level.c game/level.c game/level.h | fuzz-deps
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_FLAGS) -Igame fuzz/fuzz_level.c game/level.c -lm -o $@

fuzz-build: $(FUZZ_API) $(FUZZ_LEVEL)

# Each run: -max_total_time bounds it; new coverage-increasing inputs go into the
# corpus directory (fuzz/corpus/<target>/, small files, commit-ready; run
# `make fuzz-merge` to minimise it). The last line of each log gives the
# executions run ("Done N runs in T second(s)").
# OMP_NUM_THREADS=1: the fuzzer's worlds are tiny; threads add only noise.
FUZZ_RUN = OMP_NUM_THREADS=1 ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
fuzz: fuzz-build
	@mkdir -p fuzz/corpus/api fuzz/corpus/level $(BUILD)/fuzz/artifacts/
	$(FUZZ_RUN) $(FUZZ_API) -max_total_time=$(FUZZ_TIME) -max_len=4096 -timeout=20 -rss_limit_mb=2048 \
	  -artifact_prefix=$(BUILD)/fuzz/artifacts/api- -print_final_stats=1 fuzz/corpus/api > $(BUILD)/fuzz/api.log 2>&1; \
	  rc=$$?; grep -E "^(Done|stat::number_of_executed_units|SUMMARY|==[0-9]+==ERROR|fuzz_api oracle)" $(BUILD)/fuzz/api.log; exit $$rc
	$(FUZZ_RUN) $(FUZZ_LEVEL) -max_total_time=$(FUZZ_TIME) -max_len=16384 -timeout=20 -rss_limit_mb=2048 \
	  -dict=fuzz/level.dict -artifact_prefix=$(BUILD)/fuzz/artifacts/level- -print_final_stats=1 fuzz/corpus/level > $(BUILD)/fuzz/level.log 2>&1; \
	  rc=$$?; grep -E "^(Done|stat::number_of_executed_units|SUMMARY|==[0-9]+==ERROR|fuzz_level oracle)" $(BUILD)/fuzz/level.log; exit $$rc
	@echo "fuzz: both targets ran $(FUZZ_TIME) s without a finding"

fuzz-regress: fuzz-build
	$(FUZZ_RUN) $(FUZZ_API) -runs=0 fuzz/corpus/api
	$(FUZZ_RUN) $(FUZZ_LEVEL) -runs=0 fuzz/corpus/level

# Minimise the corpora in place (keeps only inputs that add coverage).
fuzz-merge: fuzz-build
	rm -rf $(BUILD)/fuzz/merge && mkdir -p $(BUILD)/fuzz/merge/api $(BUILD)/fuzz/merge/level
	$(FUZZ_RUN) $(FUZZ_API) -merge=1 $(BUILD)/fuzz/merge/api fuzz/corpus/api
	$(FUZZ_RUN) $(FUZZ_LEVEL) -merge=1 -dict=fuzz/level.dict $(BUILD)/fuzz/merge/level fuzz/corpus/level
	cp fuzz/corpus/api/regress_* $(BUILD)/fuzz/merge/api/ 2>/dev/null || true
	rm -rf fuzz/corpus/api fuzz/corpus/level && mv $(BUILD)/fuzz/merge/api $(BUILD)/fuzz/merge/level fuzz/corpus/
