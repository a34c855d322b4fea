#!/bin/sh
# libmpm.so exports exactly the functions mpm.h declares with MPM_API, and nothing else
# (no internal mpm__* helper, no OpenMP critical-section lock, no other symbol).
# Usage (from the repository root; make test-install runs it): tests/install/test_exports.sh build/libmpm.so
set -eu
so=${1:-build/libmpm.so}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

nm -D --defined-only "$so" | awk '{print $NF}' | sort -u > "$tmp/exported"
# MPM_API declarations: the name before the first '(' of each declaration
sed -n 's/^MPM_API[^(]*[^a-zA-Z0-9_(]\(mpm_[a-zA-Z0-9_]*\) *(.*/\1/p' libmpm/include/mpm.h | sort -u > "$tmp/api"

[ -s "$tmp/api" ] || { echo "test-exports: no MPM_API function found in mpm.h" >&2; exit 1; }
if grep -v '^mpm_' "$tmp/exported" > "$tmp/bad"; then
    echo "test-exports: $so exports symbols outside the API (nm -D --defined-only):" >&2
    sed 's/^/  /' "$tmp/bad" >&2
    exit 1
fi
if ! cmp -s "$tmp/api" "$tmp/exported"; then
    echo "test-exports: the exports of $so differ from mpm.h's MPM_API functions (< mpm.h only, > $so only):" >&2
    diff "$tmp/api" "$tmp/exported" | grep '^[<>]' >&2
    exit 1
fi
echo "test-exports: $so exports exactly the $(wc -l < "$tmp/api") MPM_API functions of mpm.h"
