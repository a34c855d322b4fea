# libmpm - root Makefile. `make` builds the library, `make test` runs every test,
# `make play` runs the game. `make deps` installs what the build needs (Debian
# packages and the project venv) and is run automatically when something is missing.

CC      ?= cc
PREFIX  ?= /usr/local
BUILD   := build
VENV    := .venv
PY      := $(VENV)/bin/python

# Library flags: strict C99, no -ffast-math (it removes the NaN checks the step relies on).
# -ffp-contract=off: no fused multiply-add, so every build (GCC or clang, any -march)
# rounds alike and gives the same bits (GCC's -std=c99 implies it; clang's default does not).
# -fno-math-errno only says libmpm never reads errno: sqrtf becomes one instruction
# (same correctly rounded result), so the per-material batch loops vectorise.
# -fno-trapping-math only says libmpm never reads or traps on the FP exception
# flags: a select such as `ok ? a / n : 1` may then compute a / n in every lane
# (same results, bit for bit). Without it GCC 12 vectorises such loops only with
# AVX-512 masks: for -march=haswell or plain x86-64 (the Python bindings) the
# constitutive models, the F update and the G2P loop would run scalar.
WARN    := -std=c99 -Wall -Wextra -Wpedantic
OPT     ?= -O3
ARCH    ?= $(shell $(CC) -march=native -E -x c /dev/null >/dev/null 2>&1 && echo -march=native)
CFLAGS_LIB := $(WARN) $(OPT) $(ARCH) -ffp-contract=off -fno-math-errno -fno-trapping-math -fopenmp -fPIC -fvisibility=hidden -Ilibmpm/include -Ilibmpm/src
LDLIBS_LIB := -fopenmp -lm

LIB_SRC := $(wildcard libmpm/src/*.c)
LIB_OBJ := $(patsubst libmpm/src/%.c,$(BUILD)/obj/%.o,$(LIB_SRC))
LIB_A   := $(BUILD)/libmpm.a
PC      := $(BUILD)/libmpm.pc
INCLUDE := libmpm/include

# The version is defined once, in mpm.h (MPM_VERSION_MAJOR/MINOR/PATCH)
VERSION := $(shell sed -n 's/^\#define MPM_VERSION_\(MAJOR\|MINOR\|PATCH\) \([0-9]*\).*/\2/p' libmpm/include/mpm.h | paste -sd.)
VERSION_MAJOR := $(firstword $(subst ., ,$(VERSION)))
# The shared library as distributions lay it out: the file libmpm.so.<major>.<minor>.<patch>
# with SONAME libmpm.so.<major> (what programs record and the loader looks for), and the
# symlinks libmpm.so.<major> -> the file and libmpm.so -> libmpm.so.<major> (what -lmpm finds).
SONAME      := libmpm.so.$(VERSION_MAJOR)
LIB_SO_FILE := libmpm.so.$(VERSION)
LIB_SO      := $(BUILD)/libmpm.so
# exports only mpm_* (libmpm/libmpm.map)
LIB_MAP     := libmpm/libmpm.map

.PHONY: all lib deps deps-check deps-game test test-c test-readme test-install examples install clean play bench
all: lib
lib: $(LIB_A) $(LIB_SO) $(PC)

$(BUILD)/obj/%.o: libmpm/src/%.c libmpm/include/mpm.h $(wildcard libmpm/src/*.h) | $(BUILD)/obj
	$(CC) $(CFLAGS_LIB) -c $< -o $@

# the AVX2 copy of the batch kernels #includes them (see libmpm/src/kernels.h)
$(BUILD)/obj/kernels_avx2.o: libmpm/src/p2g_batch.c libmpm/src/g2p_batch.c

$(BUILD)/obj:
	mkdir -p $@

$(LIB_A): $(LIB_OBJ)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/$(LIB_SO_FILE): $(LIB_OBJ) $(LIB_MAP)
	$(CC) -shared -Wl,-soname,$(SONAME) -Wl,--version-script=$(LIB_MAP) -o $@ $(LIB_OBJ) $(LDLIBS_LIB)

$(BUILD)/$(SONAME): $(BUILD)/$(LIB_SO_FILE)
	ln -sf $(LIB_SO_FILE) $@

$(LIB_SO): $(BUILD)/$(SONAME)
	ln -sf $(SONAME) $@

# Libs carries -Wl,-rpath,${libdir}: a program linked with `pkg-config --libs [--static]
# libmpm` finds libmpm.so.<major> in its prefix without LD_LIBRARY_PATH or ldconfig,
# wherever PREFIX is.
PC_TEXT = prefix=$(1)\nlibdir=$(2)\nincludedir=$(3)\n\nName: libmpm\nDescription: 2D MLS-MPM simulation library\nVersion: $(VERSION)\nCflags: -I$${includedir}\nLibs: -L$${libdir} -Wl,-rpath,$${libdir} -lmpm\nLibs.private: -fopenmp -lm\n
$(PC): Makefile | $(BUILD)/obj
	printf '$(call PC_TEXT,$(abspath $(BUILD)),$${prefix},$(abspath $(INCLUDE)))' > $@

install: lib
	install -d $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/include
	install -m 644 $(LIB_A) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(BUILD)/$(LIB_SO_FILE) $(DESTDIR)$(PREFIX)/lib/
	ln -sf $(LIB_SO_FILE) $(DESTDIR)$(PREFIX)/lib/$(SONAME)
	ln -sf $(SONAME) $(DESTDIR)$(PREFIX)/lib/libmpm.so
	install -m 644 libmpm/include/mpm.h $(DESTDIR)$(PREFIX)/include/
	printf '$(call PC_TEXT,$(PREFIX),$${prefix}/lib,$${prefix}/include)' > $(DESTDIR)$(PREFIX)/lib/pkgconfig/libmpm.pc

# ---- dependencies ---------------------------------------------------------
# clang, libclang-rt-14-dev, libomp-dev: the libFuzzer targets (fuzz/fuzz.mk; libFuzzer
# and the sanitizer runtimes are in libclang-rt-14-dev on Debian 12, which clang only
# recommends; libomp for clang's -fopenmp). valgrind: `make valgrind`.
# libsdl2-image-dev: the game's PNG screenshots (IMG_SavePNG).
DEB_PKGS := check pkg-config libsdl2-dev libsdl2-image-dev python3-venv python3-dev clang libclang-rt-14-dev libomp-dev valgrind
# The game needs only these (make play installs no test toolchain): deps-game.
GAME_DEB_PKGS := pkg-config libsdl2-dev libsdl2-image-dev
deps: $(VENV)/.ok deps-check
deps-check deps-game:
	@missing=""; for p in $(if $(filter deps-game,$@),$(GAME_DEB_PKGS),$(DEB_PKGS)); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
# validation/requirements.txt: matplotlib for the accuracy plots (make plots)
$(VENV)/.ok: bindings/requirements-dev.txt validation/requirements.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r bindings/requirements-dev.txt -r validation/requirements.txt
	touch $@

# ---- C tests (Check) ------------------------------------------------------
CHECK_CFLAGS = $(WARN) -O2 -fopenmp -I$(INCLUDE) -Ilibmpm/src $(shell pkg-config --cflags check 2>/dev/null)
CHECK_LIBS   = $(shell pkg-config --libs check 2>/dev/null) -fopenmp -lm
TEST_SRC := $(wildcard tests/c/*.c)
$(BUILD)/test_mpm: $(TEST_SRC) $(wildcard tests/c/*.h) $(LIB_A) | deps-check
	$(CC) $(CHECK_CFLAGS) $(TEST_SRC) $(LIB_A) $(CHECK_LIBS) -o $@

# CK_FORK=no: GNU OpenMP is not fork-safe once a parallel region ran in the
# parent, so Check runs every test in-process (each test creates its own world).
# The Check suite runs even when the README's example or the install checks fail; each is reported.
test-c: $(BUILD)/test_mpm $(BUILD)/hello lib
	@rc=0; $(MAKE) --no-print-directory test-readme || { echo "test-c: the README's C example FAILED"; rc=1; }; \
	$(MAKE) --no-print-directory test-install || { echo "test-c: the install and export checks FAILED"; rc=1; }; \
	CK_FORK=no OMP_WAIT_POLICY=passive $(BUILD)/test_mpm || { echo "test-c: the Check suite FAILED"; rc=1; }; \
	exit $$rc

# Every suite that a fragment below defines joins `make test`. tests/stress/stress.mk
# adds the stress cases, the Check suite under ASan+UBSan and valgrind; fuzz/fuzz.mk
# the two 60 s libFuzzer runs.
TEST_SUITES := test-c test-simd $(if $(wildcard bindings/bindings.mk),test-python) $(if $(wildcard game/game.mk),test-game) \
               $(if $(wildcard validation/validation.mk),test-accuracy) \
               $(if $(wildcard tests/stress/stress.mk),test-stress test-asan valgrind) \
               $(if $(wildcard fuzz/fuzz.mk),test-fuzz)
test: deps lib
	@set -e; for t in $(TEST_SUITES); do echo "== $$t"; s=$$(date +%s); $(MAKE) --no-print-directory $$t; \
	  echo "== $$t passed in $$(( $$(date +%s) - s )) s"; done
	@echo "all test suites passed: $(TEST_SUITES)"

# Every vector implementation and kernel copy gives the same bits (tests/simd/check.sh).
.PHONY: test-simd
test-simd: lib
	@BUILD=$(BUILD) CC=$(CC) sh tests/simd/check.sh

# ---- examples -------------------------------------------------------------
EXAMPLES := $(BUILD)/dam_break $(BUILD)/hello
$(BUILD)/%: examples/%.c $(LIB_A)
	$(CC) $(WARN) -O2 -I$(INCLUDE) $< $(LIB_A) -fopenmp -lm -o $@
examples: $(EXAMPLES)

# The README's C example is examples/hello.c, verbatim: build it, run it, and
# check the README still shows exactly that file.
test-readme: $(BUILD)/hello
	$(BUILD)/hello
	@awk '/^```c$$/{f=1;next} /^```$$/{if(f)exit} f' README.md | diff - examples/hello.c \
	  && echo "README C example matches examples/hello.c"

# make install into a temporary PREFIX, then the README's pkg-config line builds and runs
# examples/hello.c there (tests/install/test_install.sh); libmpm.so exports exactly the
# MPM_API functions of mpm.h (tests/install/test_exports.sh).
test-install: lib
	MAKE="$(MAKE)" tests/install/test_install.sh
	tests/install/test_exports.sh $(LIB_SO)

-include bindings/bindings.mk
-include game/game.mk
-include bench/bench.mk
-include validation/validation.mk
-include tests/stress/stress.mk
-include fuzz/fuzz.mk

clean:
	rm -rf $(BUILD)
