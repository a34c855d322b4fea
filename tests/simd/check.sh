#!/bin/sh
# make test-simd: every vector implementation of the batch kernels
# (libmpm/src/simd.h) and every copy a build can carry must give the same
# state, bit for bit. Builds the benchmark against the library at each
# MPM_SIMD_LEVEL (0 plain C, 1 SSE2, 2 AVX, 3 AVX-512: at most what the build
# machine has), as a portable build (no -march: the AVX2 copy of the kernels,
# and with MPM_NO_AVX2=1 the baseline copy) and, if clang is installed, with
# clang; steps three scenes on one thread in each and compares the final state
# hashes with the default build's. Run from the repository root.
set -e
BUILD=${BUILD:-build}
CC=${CC:-cc}
scenes=water128,mixed,game
out=$BUILD/simd
mkdir -p $out

hashes() { # bench binary, extra environment -> "scene=hash ..."
    env $2 "$1" -r 1 -t 1 -s $scenes -o $out/run.csv >/dev/null
    tail -n +2 $out/run.csv | cut -d, -f1,15 | tr '\n' ' '
}

make --no-print-directory "$BUILD/bench" >/dev/null
want=$(hashes "$BUILD/bench" "")
echo "default build: $want"
fail=0
check() { # name, bench binary, environment
    got=$(hashes "$2" "$3")
    if [ "$got" = "$want" ]; then echo "same: $1"; else echo "DIFFERENT: $1: $got"; fail=1; fi
}
for level in 0 1 2 3; do
    make --no-print-directory -j2 BUILD=$out/level$level OPT="-O3 -DMPM_SIMD_LEVEL=$level" $out/level$level/bench >/dev/null
    check "MPM_SIMD_LEVEL=$level" $out/level$level/bench ""
done
make --no-print-directory -j2 BUILD=$out/portable ARCH= $out/portable/bench >/dev/null
check "portable build (ARCH=), the AVX2 copy where the CPU has AVX2" $out/portable/bench ""
check "portable build (ARCH=), MPM_NO_AVX2=1" $out/portable/bench "MPM_NO_AVX2=1"
if command -v clang >/dev/null 2>&1; then
    make --no-print-directory -j2 BUILD=$out/clang CC=clang $out/clang/bench >/dev/null
    check "clang, -march=native" $out/clang/bench ""
    make --no-print-directory -j2 BUILD=$out/clang-portable CC=clang ARCH= $out/clang-portable/bench >/dev/null
    check "clang, portable (ARCH=)" $out/clang-portable/bench ""
fi
[ $fail = 0 ] && echo "test-simd: every build gives the default build's hashes"
exit $fail
