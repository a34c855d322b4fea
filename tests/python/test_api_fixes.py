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
        c = copy.copy(w)
        c.close()
        w.step(1 / 60)
        print("ok", len(w))
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, (res.returncode, res.stderr)
    assert "ok" in res.stdout


@pytest.mark.parametrize("fn", [copy.copy, copy.deepcopy, lambda w: pickle.loads(pickle.dumps(w)),
                                lambda w: pickle.loads(pickle.dumps(w, protocol=0))],
                         ids=["copy", "deepcopy", "pickle", "pickle0"])
def test_copies_are_independent_and_step_identically(world, fn):
    world.add_rect(0.2, 0.2, 0.4, 0.4, material=mpm.SAND)
    world.add_rect(0.5, 0.2, 0.7, 0.4)
    for _ in range(5):
        world.step(1 / 60)
    c = fn(world)
    assert c is not world and c.state_hash() == world.state_hash()
    assert np.array_equal(c.ids(), world.ids())
    for _ in range(10):
        world.step(1 / 60)
        c.step(1 / 60)
    assert c.state_hash() == world.state_hash()
    c.erase_rect(0.0, 0.0, 1.0, 1.0)  # independent: the original keeps its particles
    assert len(c) == 0 and len(world) > 0


def test_save_load_restore_and_bad_bytes(world, tmp_path):
    world.add_circle(0.5, 0.5, 0.1, material=mpm.JELLY)
    world.step(1 / 60)
    path = tmp_path / "w.mpm"
    world.save(path)
    other = mpm.World.load(path)
    assert other.state_hash() == world.state_hash()
    data = path.read_bytes()
    bad = bytearray(data)
    bad[len(bad) // 2] ^= 1
    h = other.state_hash()
    with pytest.raises(mpm.InvalidArgumentError, match="snapshot"):
        other.restore(bytes(bad))
    with pytest.raises(mpm.InvalidArgumentError, match="snapshot"):
        mpm.World.from_snapshot(data[:-1])
    assert other.state_hash() == h  # unchanged by the refused restores
    fresh = mpm.World(grid=(16, 16), cell_size=1 / 16)
    fresh.restore(data)
    assert fresh.grid == world.grid and fresh.state_hash() == world.state_hash()


def test_ids_follow_particles(world):
    world.add_rect(0.2, 0.2, 0.35, 0.5)
    world.add_rect(0.35, 0.2, 0.5, 0.5, material=mpm.SAND)
    ids0 = world.ids()
    assert ids0.dtype == np.uint32 and np.array_equal(ids0, np.arange(len(world)))
    mat0 = world.materials()  # in add order: row k is id k
    prev = world.positions()
    permuted = False
    for _ in range(20):
        world.step(1 / 60)
        ids = world.ids()
        assert np.array_equal(np.sort(ids), ids0)  # every id once
        permuted |= not np.array_equal(ids, ids0)
        order = np.argsort(ids)  # row order[k] holds the particle with id k
        assert np.array_equal(world.materials()[order], mat0)  # an id keeps its particle's material
        now = world.positions()[order]
        # and its particle moves continuously: under |v| dt (a splash reaches ~7 m/s) a frame
        assert np.abs(now - prev).max() < 0.25
        prev = now
    assert permuted  # the sort did reorder the rows


def test_add_particles_per_particle_material_and_volume(world):
    xy = np.array([[0.3, 0.3], [0.4, 0.3], [0.5, 0.3]])
    assert world.add_particles(xy, material=[mpm.WATER, mpm.SAND, mpm.SNOW], volume=[1e-5, 2e-5, 3e-5]) == 3
    assert world.materials().tolist() == [0, 1, 3]
    assert world.total_mass == pytest.approx(1e-5 * 1000 + 2e-5 * 1600 + 3e-5 * 400, rel=1e-6)
    assert world.add_particles(xy, material=mpm.JELLY, volume=np.full(3, 1e-5)) == 3
    with pytest.raises(mpm.MaterialError):
        world.add_particles(xy, material=[0, 1, 16])
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_particles(xy, material=[0, 1])
    with pytest.raises(TypeError):
        world.add_particles(xy, material=[0.5, 1.0, 2.0])
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_particles(xy, volume=[1e-5, -1.0, 1e-5])
    assert len(world) == 6


def test_step_progress_and_stop(world):
    world.add_rect(0.2, 0.2, 0.6, 0.6)
    seen = []
    world.PROGRESS_INTERVAL = 0.0
    n = world.step(0.02, progress=lambda done, total: seen.append((done, total)))
    assert n == len(seen) and seen[-1][0] == pytest.approx(0.02)
    with pytest.raises(mpm.StepStopped):
        world.step(0.02, progress=lambda done, total: True)
    assert world.stats.substeps == 1


def test_ctrl_c_interrupts_a_long_step_quickly():
    code = textwrap.dedent("""
        import os, signal, sys, threading, time, mpm
        w = mpm.World(grid=(128, 128), cell_size=1 / 128, threads=1, max_substeps=10**8)
        w.add_rect(0.1, 0.1, 0.9, 0.6)
        t = {}
        def fire():
            time.sleep(1.0)
            t["sent"] = time.monotonic()
            os.kill(os.getpid(), signal.SIGINT)
        threading.Thread(target=fire, daemon=True).start()
        try:
            w.step(30.0)
            print("finished")
        except KeyboardInterrupt:
            print("interrupted after %.3f s" % (time.monotonic() - t["sent"]))
            w.step(1 / 60)  # the world is still usable
            print("usable")
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "interrupted after" in res.stdout and "usable" in res.stdout, res.stdout
    delay = float(res.stdout.split("interrupted after")[1].split()[0])
    assert delay <= 0.2, res.stdout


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


# ---- 4. step types, truthiness ----------------------------------------------------------------


@pytest.mark.parametrize("bad", ["0.01", b"0.01", None, [0.01], 1j])
def test_step_rejects_non_real(world, bad):
    with pytest.raises(TypeError):
        world.step(bad)
    assert world.time == 0.0


def test_step_accepts_real_numbers(world):
    world.step(np.float32(0.01))
    world.step(np.float64(0.01))
    world.step(1)
    assert world.time == pytest.approx(1.02)


def test_empty_world_is_truthy(world):
    assert len(world) == 0
    assert bool(world) is True
    world.add_rect(0.1, 0.1, 0.2, 0.2)
    assert bool(world) is True


# ---- 9. J docstring ---------------------------------------------------------------------------


def test_j_docstring_mentions_snow_plastic_jp():
    doc = mpm.World.j.__doc__
    assert "Jp" in doc and "snow" in doc.lower()
# ---- 5. material fields come from C ------------------------------------------------------------


def test_material_fields_match_the_c_struct():
    c_fields = [f for f, _ in ffi.typeof("mpmMaterialDef").fields]
    import dataclasses
    assert [f.name for f in dataclasses.fields(mpm.Material)] == c_fields


def test_sand_preset_keeps_wall_friction(world):
    sand = mpm.Material.sand()
    assert sand.wall_friction == pytest.approx(0.6)
    world.set_material(mpm.SAND, sand)
    assert world.material(mpm.SAND).wall_friction == pytest.approx(0.6)
    assert world.material(mpm.SAND) == sand
    world.set_material(mpm.SAND, sand.replace(wall_friction=0.25))
    assert world.material(mpm.SAND).wall_friction == 0.25


# ---- 7. messages without the C status prefix ----------------------------------------------------


def test_messages_have_no_c_status_prefix(world):
    world.close()
    with pytest.raises(mpm.NullArgumentError) as e:
        world.step(0.01)
    assert str(e.value) == "the world is closed"


def test_material_error_message(world):
    world.add_rect(0.1, 0.1, 0.2, 0.2, material=mpm.WATER)
    with pytest.raises(mpm.MaterialError) as e:
        world.set_material(mpm.WATER, mpm.Material.sand())
    assert str(e.value) == "material 0 is in use by particles and cannot change model"
    assert e.value.status_name == "unknown material"


# ---- 6. world definition checks by C ----------------------------------------------------------


def test_world_definition_reason_comes_from_c():
    with pytest.raises(mpm.InvalidArgumentError) as e:
        mpm.World(grid=(100000, 100000))
    msg = str(e.value)
    assert "16384" in msg and "100000" in msg and "rejected" not in msg
    with pytest.raises(mpm.InvalidArgumentError, match="threads"):
        mpm.World(threads=5000)
    with pytest.raises(mpm.InvalidArgumentError, match="material 0"):
        mpm.World(materials={0: mpm.Material.water(bulk_modulus=-1)})


# ---- 8. empty lists, float64 positions --------------------------------------------------------


def test_add_empty_list(world):
    assert world.add_particles([]) == 0
    assert world.add_particles([], velocities=[]) == 0
    assert world.add_particles(np.zeros((0, 2))) == 0
    assert world.count() == 0


def test_positions_float64(world):
    xy = np.array([[0.123456789012, 0.5], [0.3, 0.7000000001]])
    world.add_particles(xy)
    p64 = world.positions(dtype=np.float64)
    assert p64.dtype == np.float64 and p64.shape == (2, 2)
    assert np.array_equal(p64, xy.astype(np.float32).astype(np.float64))  # stored from float32 input
    assert world.positions().dtype == np.float32
    world.step(0.01)
    p64, p32 = world.positions(dtype="float64"), world.positions()
    assert np.array_equal(p64.astype(np.float32), p32)
    out = np.zeros((5, 2))
    assert world.positions(out=out, dtype=np.float64).base is out
    with pytest.raises(TypeError):
        world.positions(out=np.zeros((5, 2), np.float32), dtype=np.float64)
    with pytest.raises(TypeError):
        world.positions(dtype=np.int32)


# ---- 2. masks ---------------------------------------------------------------------------------


def _mixed(world):
    world.add_rect(0.1, 0.1, 0.3, 0.3, material=mpm.WATER)
    world.add_rect(0.6, 0.1, 0.8, 0.2, material=mpm.SAND)
    water = int((world.materials() == mpm.WATER).sum())
    sand = int((world.materials() == mpm.SAND).sum())
    assert water != sand and water > 0 and sand > 0
    return water, sand


def test_material_ids_are_accepted_as_masks(world):
    water, sand = _mixed(world)
    assert world.count(mpm.WATER) == water
    assert world.count(mpm.SAND) == sand
    assert world.count(mpm.mask(mpm.WATER, mpm.SAND)) == water + sand
    assert world.count(mpm.WATER | mpm.SAND) == water + sand
    assert world.count([mpm.WATER, mpm.SAND]) == water + sand
    assert world.count((mpm.SAND,)) == sand
    assert world.count(mpm.Mask(0b10)) == sand  # explicit raw bits
    assert world.count(mpm.ALL) == world.count() == water + sand
    assert world.count(mpm.mask()) == 0 and world.count([]) == 0
    assert world.count_in_rect(0, 0, 1, 1, mpm.SAND) == sand
    assert world.count_in_circle(0.2, 0.2, 0.3, [mpm.WATER]) == water
    assert world.mass_grid(mpm.SAND).sum() > 0 and world.mass_grid(mpm.mask()).sum() == 0
    assert world.convert_rect(0, 0, 1, 1, material=mpm.SNOW, mask=mpm.SAND) == sand
    assert world.erase_rect(0, 0, 1, 1, mask=mpm.SNOW) == sand
    assert world.erase_circle(0.2, 0.2, 0.3, mask=[mpm.WATER]) == water


def test_mask_type():
    m = mpm.mask(mpm.WATER, mpm.SAND)
    assert isinstance(m, mpm.Mask) and int(m) == 0b11
    assert mpm.SAND in m and mpm.JELLY not in m
    assert m.materials == (0, 1)
    assert mpm.ALL == mpm.MASK_ALL == 0xFFFFFFFF and isinstance(mpm.ALL, mpm.Mask)
    assert isinstance(mpm.WATER, mpm.MaterialId) and mpm.WATER == 0
    assert repr(mpm.SAND) == "mpm.SAND" and "SAND" in repr(m)
    assert mpm.mask(9) == mpm.Mask(1 << 9)


@pytest.mark.parametrize("bad", [0, 1, 5, np.int64(2), True, 1.0, "water"])
def test_bare_int_mask_is_refused(world, bad):
    for call in (lambda: world.count(bad),
                 lambda: world.count_in_rect(0, 0, 1, 1, bad),
                 lambda: world.count_in_circle(0.5, 0.5, 0.1, bad),
                 lambda: world.erase_rect(0, 0, 1, 1, mask=bad),
                 lambda: world.erase_circle(0.5, 0.5, 0.1, mask=bad),
                 lambda: world.convert_rect(0, 0, 1, 1, material=1, mask=bad),
                 lambda: world.convert_circle(0.5, 0.5, 0.1, material=1, mask=bad),
                 lambda: world.mass_grid(bad)):
        with pytest.raises(TypeError, match=r"mpm\.mask\("):
            call()


def test_mask_is_not_a_material_id(world):
    with pytest.raises(TypeError):
        world.add_rect(0.1, 0.1, 0.3, 0.3, material=mpm.mask(mpm.SAND))
    with pytest.raises(mpm.MaterialError):
        world.count([mpm.WATER, 16])
    with pytest.raises(TypeError):
        world.count(mpm.solid_mask(1))


def test_solid_where_masks(world):
    assert world.set_solid_rect(0.2, 0.2, 0.4, 0.4, tag=5) > 0
    n5 = int((world.solid_map == 5).sum())
    # bare ints are refused: where=5 used to select tags 0 and 2 (bits), changing nothing
    with pytest.raises(TypeError, match=r"mpm\.solid_mask\("):
        world.set_solid_circle(0.3, 0.3, 0.3, tag=0, where=5)
    with pytest.raises(TypeError):
        world.set_solid_rect(0, 0, 1, 1, tag=0, where=mpm.mask(mpm.WATER))
    assert world.set_solid_circle(0.3, 0.3, 0.3, tag=0, where=mpm.solid_mask(5)) == n5
    assert world.set_solid_rect(0.2, 0.2, 0.4, 0.4, tag=6, where=[0]) == n5
    assert world.set_solid_rect(0.2, 0.2, 0.4, 0.4, tag=7, where=mpm.SOLID_ANY) == n5
    assert world.set_solid_rect(0.2, 0.2, 0.4, 0.4, tag=0, where=mpm.solid_mask()) == 0
    assert isinstance(mpm.SOLID_ANY, mpm.SolidMask) and mpm.SOLID_ANY == 0xFFFFFFFF
    with pytest.raises(mpm.InvalidArgumentError):
        mpm.solid_mask(32)


