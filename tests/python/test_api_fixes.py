"""Regression tests of the Python API fixes (copy/pickle, masks, read-only maps, ...)."""
import copy
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import mpm
from mpm._mpm_cffi import ffi

# ---- 1. copy / deepcopy / pickle --------------------------------------------------------------


def test_copy_then_close_does_not_crash_the_original():
    code = textwrap.dedent("""
        import copy, mpm
        w = mpm.World(grid=(32, 32), cell_size=1 / 32)
        w.add_rect(0.2, 0.2, 0.4, 0.4)
        try:
            c = copy.copy(w)
        except TypeError as e:
            print("TypeError:", e)
        else:
            c.close()
        w.step(1 / 60)
        print("ok")
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, (res.returncode, res.stderr)
    assert "TypeError:" in res.stdout and "ok" in res.stdout


@pytest.mark.parametrize("fn", [copy.copy, copy.deepcopy, pickle.dumps,
                                lambda w: pickle.dumps(w, protocol=0)])
def test_world_cannot_be_copied_or_pickled(world, fn):
    world.add_rect(0.2, 0.2, 0.4, 0.4)
    with pytest.raises(TypeError, match="cannot be copied or pickled"):
        fn(world)
    world.step(1 / 60)  # still usable


# ---- 3. solid_map is read-only ------------------------------------------------------------------


def test_solid_map_is_read_only(world):
    m = world.solid_map
    assert not m.flags.writeable
    with pytest.raises(ValueError):
        m[30, 30] = 1
    world.solid_map = m  # the round trip still works
    edited = m.copy()
    edited[30, 30] = 1
    world.solid_map = edited
    assert world.solid_map[30, 30] == 1


