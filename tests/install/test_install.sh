#!/bin/sh
# `make install` into a fresh PREFIX lays down libmpm.so.<version> with SONAME
# libmpm.so.<major>, the symlinks libmpm.so.<major> and libmpm.so, the archive,
# the header and libmpm.pc; the README's pkg-config line, run as written, builds
# examples/hello.c into a binary that runs without LD_LIBRARY_PATH and loads the
# library from that PREFIX.
# Usage (from the repository root; make test-install runs it): tests/install/test_install.sh
set -eu
MAKE=${MAKE:-make}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "test-install: $*" >&2; exit 1; }

version=$(sed -n 's/^#define MPM_VERSION_\(MAJOR\|MINOR\|PATCH\) \([0-9]*\).*/\2/p' libmpm/include/mpm.h | paste -sd.)
major=${version%%.*}
prefix="$tmp/opt/libmpm-$version"   # a prefix the loader knows nothing about
$MAKE --no-print-directory install PREFIX="$prefix" > "$tmp/install.log" 2>&1 || { cat "$tmp/install.log" >&2; fail "make install failed"; }
lib="$prefix/lib"

[ -f "$lib/libmpm.so.$version" ] && [ ! -L "$lib/libmpm.so.$version" ] || fail "no file $lib/libmpm.so.$version"
[ "$(readlink "$lib/libmpm.so.$major" || true)" = "libmpm.so.$version" ] || fail "libmpm.so.$major is not a link to libmpm.so.$version"
[ "$(readlink "$lib/libmpm.so" || true)" = "libmpm.so.$major" ] || fail "libmpm.so is not a link to libmpm.so.$major"
[ -f "$lib/libmpm.a" ] && [ -f "$prefix/include/mpm.h" ] && [ -f "$lib/pkgconfig/libmpm.pc" ] || fail "archive, header or .pc missing"
soname=$(readelf -d "$lib/libmpm.so.$version" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
[ "$soname" = "libmpm.so.$major" ] || fail "SONAME is '$soname', not libmpm.so.$major"

# the README's line, exactly as the README shows it
line=$(grep -o 'cc hello.c $(pkg-config [^)`]*)' README.md | head -n 1)
[ -n "$line" ] || fail "the README's pkg-config line (cc hello.c \$(pkg-config ...)) not found"
mkdir "$tmp/user" && cp examples/hello.c "$tmp/user/"
(cd "$tmp/user" && PKG_CONFIG_PATH="$lib/pkgconfig" sh -c "$line") > "$tmp/cc.log" 2>&1 \
    || { cat "$tmp/cc.log" >&2; fail "'$line' failed"; }
out=$(cd "$tmp/user" && env -u LD_LIBRARY_PATH ./a.out 2>&1) || fail "the binary built by '$line' does not run: $out"
echo "$out" | grep -q '^[0-9]* particles, [0-9]* sand erased' || fail "unexpected output: $out"
# if it links libmpm dynamically, the loader must take it from PREFIX (not from an installed copy elsewhere)
if readelf -d "$tmp/user/a.out" | grep -q 'NEEDED.*libmpm'; then
    readelf -d "$tmp/user/a.out" | grep -q "NEEDED.*\[libmpm.so.$major\]" || fail "a.out does not need libmpm.so.$major"
    loaded=$(cd "$tmp/user" && env -u LD_LIBRARY_PATH ldd ./a.out | sed -n 's/.*libmpm[^ ]* => \([^ ]*\).*/\1/p')
    [ "$loaded" = "$lib/libmpm.so.$major" ] || fail "a.out loads libmpm from '$loaded', not from $lib"
fi
echo "test-install: make install PREFIX=<tmp> and the README's '$line' give a binary that runs: $out"
