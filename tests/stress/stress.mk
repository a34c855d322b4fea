# Stress suite, sanitizer build and valgrind run (issue 7). Included by the root
# Makefile, which defines CC, WARN, BUILD, LIB_A, LIB_SRC, INCLUDE and deps-check.
#   make test-stress   short stress cases (< 3 min on 2 cores); ends "N passed, N failed"
#   make stress        long versions, incl. the 100 000-substep soak of a game level
#   make test-asan     the Check suite (tests/c) with libmpm compiled in, under ASan+UBSan
#   make valgrind      a representative small program under valgrind memcheck, must be clean

STRESS_SRC := $(wildcard tests/stress/*.c)
STRESS_BIN := $(BUILD)/stress
STRESS_CFLAGS := $(WARN) -O2 -g -fopenmp -I$(INCLUDE) -Ilibmpm/src

.PHONY: test-stress stress test-asan valgrind

$(STRESS_BIN): $(STRESS_SRC) tests/stress/stress.h $(LIB_A)
	@mkdir -p $(BUILD)
	$(CC) $(STRESS_CFLAGS) $(STRESS_SRC) $(LIB_A) -fopenmp -lm -o $@

# OMP_WAIT_POLICY=passive: idle OpenMP threads sleep instead of spinning, which
# matters when the machine is oversubscribed (the 4-thread reproducibility run on
# 2 cores); it changes no result.
test-stress: $(STRESS_BIN)
	OMP_WAIT_POLICY=passive $(STRESS_BIN)

stress: $(STRESS_BIN)
	OMP_WAIT_POLICY=passive $(STRESS_BIN) --long

# The whole Check suite with the library sources compiled in, under AddressSanitizer
# and UndefinedBehaviorSanitizer; any report aborts the run. CK_FORK=no as in test-c.
ASAN_BIN := $(BUILD)/test_mpm_asan
ASAN_FLAGS := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
$(ASAN_BIN): $(wildcard tests/c/*.c) $(wildcard tests/c/*.h) $(LIB_SRC) $(wildcard libmpm/src/*.h) libmpm/include/mpm.h | deps-check
	@mkdir -p $(BUILD)
	$(CC) $(WARN) $(ASAN_FLAGS) -fopenmp -I$(INCLUDE) -Ilibmpm/src $$(pkg-config --cflags check) \
	  $(wildcard tests/c/*.c) $(LIB_SRC) $$(pkg-config --libs check) -fopenmp -lm -o $@

test-asan: $(ASAN_BIN)
	CK_FORK=no ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 $(ASAN_BIN)

# valgrind memcheck of a small mixed scene (tests/stress/valgrind/valgrind_scene.c).
# The library sources are compiled in at -O2 without -march=native: valgrind 3.19
# does not decode AVX-512, which -march=native may emit (SIGILL under memcheck).
# OMP_NUM_THREADS=1: with more threads GNU libgomp keeps its worker threads'
# stacks/TLS alive at exit, which memcheck lists as "possibly lost"; the library
# itself is the same code at any thread count. --error-exitcode=1 fails on any error
# or definite/indirect/possible leak.
VALGRIND_BIN := $(BUILD)/valgrind_scene
$(VALGRIND_BIN): tests/stress/valgrind/valgrind_scene.c $(LIB_SRC) $(wildcard libmpm/src/*.h) libmpm/include/mpm.h
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -O2 -g -fopenmp -I$(INCLUDE) -Ilibmpm/src $< $(LIB_SRC) -fopenmp -lm -o $@

valgrind: $(VALGRIND_BIN)
	OMP_NUM_THREADS=1 valgrind --tool=memcheck --error-exitcode=1 --leak-check=full \
	  --errors-for-leak-kinds=definite,indirect,possible --show-leak-kinds=definite,indirect,possible \
	  --track-origins=yes -q $(VALGRIND_BIN)
