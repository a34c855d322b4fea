# bench/bench.mk - the performance benchmark, included by the root
# Makefile, which defines CC, WARN, BUILD, LIB_A and INCLUDE.
#
#   make bench         build $(BUILD)/bench and run every scene at 1 and 2 threads;
#                      prints a table and writes $(BUILD)/bench.csv
#   make bench BENCH_ARGS="-r 7 -s water128,game"   other options (see bench/bench.c)
#   make bench-peers   the same water and mixed scenes in Taichi on the CPU
#                      (bench/peers.py, in a venv under $(BUILD)); then the dam break
#                      of the accuracy suite with its Taichi peer (mpm88's scheme at
#                      12, 24, 48 cells over a) in the same run: make bench-accuracy
#                      ONLY=dam_break (docs/accuracy/dam_break*.csv and
#                      dam_break*.png); skipped with a message if Taichi cannot be
#                      installed
#   make bench-pair REV=<git revision> [PAIR_ARGS="--scenes game --rounds 20"]
#                      the paired frame-by-frame A/B of the library at REV against
#                      the work tree's, every scene at 1 and 2 threads
#                      (bench/pair.py; see bench/README.md)

BENCH      := $(BUILD)/bench
BENCH_ARGS ?=

PAIR_REV_DIR := $(BUILD)/pair-rev
PAIR_ARGS  ?=

.PHONY: bench bench-build bench-peers bench-pair

# The game scene builds its world with the game's own loader and world setup
# (game/level.c, game/play.c; neither needs SDL).
BENCH_GAME_SRC := game/level.c game/play.c

$(BENCH): bench/bench.c $(BENCH_GAME_SRC) game/level.h game/play.h $(LIB_A) $(INCLUDE)/mpm.h
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -O2 -fopenmp -I$(INCLUDE) -Igame bench/bench.c $(BENCH_GAME_SRC) $(LIB_A) -fopenmp -lm -o $@

bench-build: $(BENCH)

# REV's library (its own sources and Makefile, from git archive) under the work
# tree's bench.c and game code, so that only the library differs between A and B.
bench-pair: $(BENCH)
	@test -n "$(REV)" || { echo "bench-pair: give the revision to compare with, e.g. make bench-pair REV=HEAD~1"; exit 2; }
	rm -rf $(PAIR_REV_DIR) && mkdir -p $(PAIR_REV_DIR)
	git archive $(REV) libmpm Makefile | tar -x -C $(PAIR_REV_DIR)
	$(MAKE) --no-print-directory -C $(PAIR_REV_DIR) -f Makefile build/libmpm.a
	$(CC) $(WARN) -O2 -fopenmp -I$(PAIR_REV_DIR)/libmpm/include -Igame bench/bench.c $(BENCH_GAME_SRC) \
	  $(PAIR_REV_DIR)/build/libmpm.a -fopenmp -lm -o $(BUILD)/bench-rev
	python3 bench/pair.py $(BUILD)/bench-rev $(BENCH) $(PAIR_ARGS)

bench: $(BENCH)
	$(BENCH) -o $(BUILD)/bench.csv $(BENCH_ARGS)

PEERS_VENV := $(BUILD)/peers-venv
PEERS_CSV  := $(BUILD)/bench_peers.csv
PEERS_CMP  := $(BUILD)/bench_for_peers.csv

bench-peers: $(BENCH)
	@if [ ! -x $(PEERS_VENV)/bin/python ] || ! $(PEERS_VENV)/bin/python -c 'import taichi' >/dev/null 2>&1; then \
	  python3 -m venv $(PEERS_VENV) >/dev/null 2>&1 && $(PEERS_VENV)/bin/python -m pip install -q taichi==1.7.4 >/dev/null 2>&1; \
	fi; \
	if ! $(PEERS_VENV)/bin/python -c 'import taichi' >/dev/null 2>&1; then \
	  echo "bench-peers: Taichi could not be installed into $(PEERS_VENV); skipping the peer comparison"; exit 0; \
	fi; \
	rm -f $(PEERS_CSV); \
	$(BENCH) -s water128,water256,mixed -o $(PEERS_CMP) $(BENCH_ARGS) && \
	for t in 1 2; do TI_LOG_LEVEL=warn $(PEERS_VENV)/bin/python bench/peers.py --threads $$t --csv $(PEERS_CSV) || exit 1; done && \
	$(PEERS_VENV)/bin/python bench/peers.py --compare $(PEERS_CMP) --csv $(PEERS_CSV) && \
	echo "bench-peers: the dam break against Taichi's mpm88 scheme (make bench-accuracy ONLY=dam_break)" && \
	$(MAKE) --no-print-directory bench-accuracy ONLY=dam_break
