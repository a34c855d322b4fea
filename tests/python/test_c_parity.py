"""The same scene stepped from C (tests/python/c_scene.c) and from Python is bit-identical.

c_scene.c is compiled with the system C compiler twice: against build/libmpm.a
(the library as the root Makefile builds it, -O3 -march=native) and straight
from libmpm/src/*.c with the flags of the Python extension. Both must give the
same bytes as the Python run, with 1 and with 2 OpenMP threads, and the second
also with MPM_NO_AVX2=1: a build for plain x86-64 (the extension's) carries an
AVX2 copy of the batch kernels that it runs on a CPU with AVX2 (libmpm/src/kernels.h),
and the variable keeps the baseline copy, so on such a CPU the Python run (the
AVX2 copy) is checked against the baseline one.
"""
import os
import shutil
import subprocess

import numpy as np
import pytest

import mpm

from conftest import ROOT

STEPS = 60
CC = os.environ.get("CC", "cc")
SCENE_C = ROOT / "tests" / "python" / "c_scene.c"
LIB_A = ROOT / "build" / "libmpm.a"


def build_scene(threads):
    """Python twin of c_scene.c - keep the two in sync."""
    w = mpm.World(grid=(64, 48), cell_size=1 / 64, capacity=20000, threads=threads, seed=12345, friction=0.25)
    w.set_solid_rect(0.45, 0.0, 0.6, 0.12, tag=3)
    w.add_rect(0.05, 0.05, 0.3, 0.55, material=mpm.WATER, per_cell=4, seed=7)
    w.add_circle(0.8, 0.15, 0.1, material=mpm.SAND, per_cell=4, seed=8)
    w.add_rect(0.5, 0.4, 0.6, 0.5, material=mpm.JELLY, per_cell=6, velocity=(-0.5, 0.0), seed=9)
    i = np.arange(40)
    xy = np.stack([(40 + i % 10) / 64, (36 + i // 10) / 64], axis=1)
    v = np.stack([np.full(40, 0.25), (i % 3) * 0.5], axis=1)
    w.add_particles(xy, v, material=mpm.SNOW)
    for s in range(STEPS):
        w.step(1 / 240)
        if s == STEPS // 2:
            w.erase_circle(0.2, 0.1, 0.05)
            w.convert_rect(0.7, 0.0, 1.0, 0.2, material=mpm.SNOW, mask=mpm.mask(mpm.SAND))
    return w


def _compile(kind, out):
    if shutil.which(CC) is None:
        pytest.fail("no C compiler %r to build tests/python/c_scene.c" % CC)
    inc = ["-I", str(ROOT / "libmpm" / "include")]
    if kind == "libmpm.a":
        if not LIB_A.exists():
            pytest.skip("build/libmpm.a not built (make lib); the 'sources' variant still runs")
        cmd = [CC, "-std=c99", "-O2", *inc, str(SCENE_C), str(LIB_A), "-fopenmp", "-lm", "-o", str(out)]
    else:
        srcs = sorted(str(p) for p in (ROOT / "libmpm" / "src").glob("*.c"))
        cmd = [CC, "-std=c99", "-O3", "-fno-math-errno", "-fno-trapping-math", "-fopenmp", *inc,
               "-I", str(ROOT / "libmpm" / "src"),
               str(SCENE_C), *srcs, "-lm", "-o", str(out)]
    subprocess.run(cmd, check=True)
    return out


@pytest.fixture(scope="module", params=["libmpm.a", "sources"])
def c_scene(request, tmp_path_factory):
    return _compile(request.param, tmp_path_factory.mktemp("c_scene") / "c_scene")


@pytest.mark.parametrize("no_avx2", [False, True], ids=["default", "MPM_NO_AVX2"])
@pytest.mark.parametrize("threads", [1, 2])
def test_python_and_c_give_identical_bytes(c_scene, tmp_path, threads, no_avx2):
    out = tmp_path / "scene.bin"
    env = dict(os.environ)
    env.pop("MPM_NO_AVX2", None)
    if no_avx2:
        env["MPM_NO_AVX2"] = "1"
    res = subprocess.run([str(c_scene), str(threads), str(STEPS), str(out)],
                         check=True, capture_output=True, text=True, env=env)
    n_c, hash_c = res.stdout.split()
    with build_scene(threads) as w:
        py = w.positions().tobytes() + w.velocities().tobytes()
        n_py, hash_py = len(w), "%016x" % w.state_hash()
        assert w.time > 0.2 and n_py > 2000
    c = out.read_bytes()
    assert int(n_c) == n_py
    assert len(c) == len(py) == 16 * n_py
    assert c == py, "first differing byte at %d" % next(i for i, (a, b) in enumerate(zip(c, py)) if a != b)
    assert hash_c == hash_py


def test_thread_counts_agree():
    with build_scene(1) as a, build_scene(2) as b:
        assert a.state_hash() == b.state_hash()
        assert a.positions().tobytes() == b.positions().tobytes()
