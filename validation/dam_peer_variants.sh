#!/bin/sh
# The dam-break peer's investigation (docs/ACCURACY.md, "Why mpm88's scheme is
# ahead of the data"): Taichi's mpm88 scheme (bench/peers.py --dam-break) with
# one setting changed at a time, RUNS runs each at 12, 24, 48 cells over a,
# measured with libmpm's own front and metric (build/val_explore peers).
#
#   make build/val_explore && sh validation/dam_peer_variants.sh [TAG...]
#
# Env: PY (default build/peers-venv/bin/python), RUNS (3), THREADS (2),
# OUT (build/accuracy/taichi-variants), EXPLORE (build/val_explore).
# Prints one markdown table; the dumps stay in OUT.
set -e
PY=${PY:-build/peers-venv/bin/python}
RUNS=${RUNS:-3}
THREADS=${THREADS:-2}
OUT=${OUT:-build/accuracy/taichi-variants}
EXPLORE=${EXPLORE:-build/val_explore}
if ! "$PY" -c 'import taichi' >/dev/null 2>&1; then
  echo "dam_peer_variants: no Taichi in $PY (make bench-peers installs it); skipped"; exit 0
fi
# tag: the settings that differ from mpm88's (see bench/peers.py --help)
args() {
  case $1 in
    mpm88) ;;                              # mpm88: E 400, 3.125 random particles/cell, dt 2e-4 at dx 1/128, 3-cell separating clamp
    E100) echo --E 100 ;;                  # 4x softer (c / sqrt(g a) = 5.1)
    E1400) echo --E 1400 ;;                # libmpm's stiffness in Froude units (c / sqrt(g a) = 18.9, libmpm: 14.1 m/s / sqrt(9.81 a))
    E4000) echo --E 4000 ;;                # 10x stiffer (c / sqrt(g a) = 31.9)
    ppc4) echo --ppc 4 ;;                  # libmpm's 4 particles per cell (uniform random)
    ppc9) echo --ppc 9 ;;
    E1400ppc4) echo --E 1400 --ppc 4 ;;    # libmpm's stiffness and particle count
    E1400ppc9) echo --E 1400 --ppc 9 ;;
    dthalf) echo --dt-scale 0.5 ;;         # half mpm88's dt (CFL 0.26)
    sticky) echo --boundary 1 ;;           # no-slip clamp zone instead of the separating one
    wall2) echo --wall-cells 2 ;;          # column and front measured from 2 cells (the clamp zone creeps by ~1 cell)
    v0m1) echo --v0 -1 ;;                  # mpm88's own initial velocity (0, -1), not a dam break
    *) echo "unknown tag $1" >&2; exit 2 ;;
  esac
}
TAGS=${*:-"mpm88 E100 E1400 E4000 ppc4 ppc9 E1400ppc4 E1400ppc9 dthalf sticky wall2 v0m1"}
mkdir -p "$OUT"
for t in $TAGS; do
  a=$(args "$t")
  rm -f "$OUT"/dam_"$t"_res*_run*.bin
  # shellcheck disable=SC2086
  OMP_WAIT_POLICY=passive "$PY" bench/peers.py --dam-break --threads "$THREADS" --runs "$RUNS" \
    --out "$OUT" --tag "$t" $a >&2
done
# shellcheck disable=SC2086
"$EXPLORE" peers "$OUT" $TAGS
