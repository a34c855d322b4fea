"""cffi build script for the ``mpm._mpm_cffi`` extension (out-of-line API mode).

The extension is compiled from libmpm's own C sources (every ``*.c`` in
``libmpm/src``, globbed so new files are picked up) together with the one
public header ``libmpm/include/mpm.h``.  The cdef is generated from that same
header, so the raw module can never drift from the C API: cffi checks every
struct layout and function signature against the real header at build time.

Where the libmpm sources are looked for, in order:

1. ``$MPM_LIBMPM_DIR`` (a directory holding ``include/mpm.h`` and ``src/``);
2. ``../libmpm`` next to this file (the repository layout: ``bindings/`` beside
   ``libmpm/``);
3. ``./libmpm`` next to this file (the copy bundled into an sdist).

The sources found are mirrored into ``build/_libmpm/`` (files removed from
``src/`` are removed there too) and compiled from there with relative paths.
Every build compiles them afresh: ``setup.py`` empties ``build/lib*`` and
``build/temp*`` before building, and cffi's in-place ``compile`` (below) forces
a rebuild.

Flags: ``-std=c99 -O3 -ffp-contract=off -fno-math-errno -fno-trapping-math -fopenmp`` (as the
Makefile: sqrtf as one instruction, and selects may compute both sides, so the
batch loops vectorise without AVX-512; results unchanged) and ``-fopenmp -lm`` at link time, never
``-ffast-math`` (the library's NaN checks rely on IEEE semantics).  Extra
compiler flags can be given in ``$MPM_EXTRA_CFLAGS`` (for example
``-march=native``).
"""
import glob
import os
import re
import shutil
import sys

from cffi import FFI

HERE = os.path.dirname(os.path.abspath(__file__))
MODULE = "mpm._mpm_cffi"


class LibmpmNotFound(RuntimeError):
    pass


def _is_libmpm(d):
    return os.path.isfile(os.path.join(d, "include", "mpm.h")) and glob.glob(os.path.join(d, "src", "*.c"))


def find_libmpm():
    """Return the directory holding libmpm's ``include/`` and ``src/``."""
    candidates = []
    env = os.environ.get("MPM_LIBMPM_DIR")
    if env:
        candidates.append(os.path.abspath(env))
    candidates.append(os.path.normpath(os.path.join(HERE, "..", "libmpm")))
    candidates.append(os.path.join(HERE, "libmpm"))
    for d in candidates:
        if _is_libmpm(d):
            return d
    raise LibmpmNotFound(
        "libmpm C sources not found. Looked for include/mpm.h and src/*.c in:\n  "
        + "\n  ".join(candidates)
        + "\nBuild from the libmpm repository (pip install ./bindings from the repository root), "
        "or set MPM_LIBMPM_DIR to the libmpm directory, or use an sdist made with "
        "'python -m build --sdist bindings' (it bundles the C sources)."
    )


def _sync_copy(src_dir, dst_dir, patterns):
    """Mirror files matching patterns from src_dir into dst_dir (mtime kept, stale files removed)."""
    os.makedirs(dst_dir, exist_ok=True)
    wanted = set()
    for pat in patterns:
        for f in glob.glob(os.path.join(src_dir, pat)):
            name = os.path.basename(f)
            wanted.add(name)
            dst = os.path.join(dst_dir, name)
            if not (os.path.exists(dst) and _same(f, dst)):
                shutil.copy2(f, dst)
    for name in os.listdir(dst_dir):
        if name not in wanted:
            os.remove(os.path.join(dst_dir, name))


def _same(a, b):
    st_a, st_b = os.stat(a), os.stat(b)
    if st_a.st_size != st_b.st_size or int(st_a.st_mtime) != int(st_b.st_mtime):
        return False
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


def make_cdef(header_text):
    """Turn mpm.h into a cffi cdef.

    Comments are removed; only what sits directly inside the include guard is
    kept (so the ``__cplusplus`` and ``MPM_API`` conditional blocks go);
    ``#include`` lines are dropped; ``MPM_API`` is removed; object-like macros
    become ``#define NAME ...`` (their values are taken from the compiler in
    API mode), except plain decimal integers, which are kept as literals so
    they can size arrays in the cdef.
    """
    text = re.sub(r"/\*.*?\*/", " ", header_text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    out = []
    depth = 0
    guard = None
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("#"):
            directive = line[1:].strip()
            word = directive.split(None, 1)[0] if directive else ""
            if word in ("if", "ifdef", "ifndef"):
                depth += 1
                if depth == 1 and word == "ifndef":
                    guard = directive.split()[1]
            elif word == "endif":
                depth -= 1
            elif word == "define" and depth == 1:
                parts = directive.split(None, 2)
                name = parts[1]
                value = parts[2].strip() if len(parts) > 2 else ""
                if name == guard or "(" in name or not value:
                    continue
                if re.fullmatch(r"[0-9]+", value):
                    out.append("#define %s %s" % (name, value))
                else:
                    out.append("#define %s ..." % name)
            continue
        if depth != 1:
            continue
        out.append(re.sub(r"\bMPM_API\b\s*", "", raw))
    return "\n".join(out) + "\n"


def source_digest(libmpm_dir):
    """sha256 over include/mpm.h and src/*.c, src/*.h (names and contents, sorted)."""
    import hashlib

    h = hashlib.sha256()
    files = [os.path.join("include", "mpm.h")] + sorted(
        os.path.join("src", os.path.basename(f))
        for pat in ("*.c", "*.h")
        for f in glob.glob(os.path.join(libmpm_dir, "src", pat))
    )
    for rel in files:
        with open(os.path.join(libmpm_dir, rel), "rb") as f:
            data = f.read()
        h.update(rel.replace(os.sep, "/").encode() + b"\0" + str(len(data)).encode() + b"\0" + data)
    return h.hexdigest()


def _compile_args():
    args = ["-std=c99", "-O3", "-ffp-contract=off", "-fno-math-errno", "-fno-trapping-math", "-fopenmp"]
    extra = os.environ.get("MPM_EXTRA_CFLAGS", "").split()
    if any(a in ("-ffast-math", "-Ofast") for a in extra):
        raise RuntimeError("libmpm must not be built with -ffast-math/-Ofast (it removes the NaN checks)")
    return args + extra


def build_ffi():
    libmpm = find_libmpm()
    stage = os.path.join(HERE, "build", "_libmpm")
    _sync_copy(os.path.join(libmpm, "include"), os.path.join(stage, "include"), ["mpm.h"])
    _sync_copy(os.path.join(libmpm, "src"), os.path.join(stage, "src"), ["*.c", "*.h"])
    # relative paths when run from bindings/ (setup.py, pip) keep objects under build/temp*/
    rel = os.path.relpath(stage, HERE) if os.path.abspath(os.getcwd()) == HERE else stage
    sources = sorted(glob.glob(os.path.join(rel, "src", "*.c")))
    # the .c files too: kernels_avx2.c #includes p2g_batch.c and g2p_batch.c
    depends = sorted(glob.glob(os.path.join(rel, "src", "*.[ch]"))) + [os.path.join(rel, "include", "mpm.h")]
    with open(os.path.join(stage, "include", "mpm.h")) as f:
        header = f.read()

    digest = source_digest(stage)
    ffi = FFI()
    ffi.cdef(make_cdef(header))
    # not part of mpm.h: lets the tests tell a stale build from the current sources
    ffi.cdef("const char *mpm_bindings_source_digest(void);")
    ffi.set_source(
        MODULE,
        '#include "mpm.h"\n'
        "static const char *mpm_bindings_source_digest(void) { return \"%s\"; }\n" % digest,
        sources=sources,
        depends=depends,
        include_dirs=[os.path.join(rel, "include"), os.path.join(rel, "src")],
        extra_compile_args=_compile_args(),
        extra_link_args=["-fopenmp", "-lm"],
    )
    return ffi


ffibuilder = build_ffi()

if __name__ == "__main__":
    # Build in place for development: python bindings/mpm_build.py  (writes bindings/mpm/_mpm_cffi*.so;
    # objects go to bindings/build/). Then run with PYTHONPATH=bindings.
    os.chdir(HERE)
    ffibuilder = build_ffi()  # again, now with paths relative to bindings/
    sys.exit(0 if ffibuilder.compile(tmpdir=".", verbose=True) else 1)
