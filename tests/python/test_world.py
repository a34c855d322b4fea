"""World creation, defaults mirroring C, lifetime, materials, stats."""
import gc
import inspect
import weakref

import numpy as np
import pytest

import mpm
from mpm._mpm_cffi import ffi, lib


def _f32(x):
    return np.float32(x)


def test_keyword_defaults_mirror_mpm_world_default():
    d = lib.mpm_world_default()
    p = {k: v.default for k, v in inspect.signature(mpm.World).parameters.items()}
    assert p["grid"] == (d.grid_width, d.grid_height)
    assert _f32(p["cell_size"]) == _f32(d.cell_size)
    assert _f32(p["gravity"][0]) == _f32(d.gravity[0]) and _f32(p["gravity"][1]) == _f32(d.gravity[1])
    assert p["capacity"] == d.capacity
    assert _f32(p["cfl"]) == _f32(d.cfl)
    assert _f32(p["max_substep"]) == _f32(d.max_substep)
    assert p["max_substeps"] == d.max_substeps
    assert p["threads"] == d.threads
    assert mpm.Boundary[p["boundary"].upper()] == d.boundary
    assert _f32(p["friction"]) == _f32(d.friction)
    assert p["seed"] == d.seed
    assert p["materials"] is None
    # and the documented values of the header
    assert p["grid"] == (128, 128) and p["cell_size"] == 1 / 128 and p["gravity"] == (0.0, -9.81)
    assert p["capacity"] == 1 << 16 and p["cfl"] == 0.5 and p["boundary"] == "separate"


def test_default_world_runs_with_the_c_default_definition():
    d = lib.mpm_world_default()
    with mpm.World() as w:
        got = ffi.new("mpmWorldDef *")
        assert lib.mpm_world_get_def(w._world, got) == 0
        assert bytes(ffi.buffer(got)) == bytes(ffi.buffer(ffi.new("mpmWorldDef *", d)))
        assert w.grid == (128, 128) and w.capacity == 65536 and w.boundary is mpm.Boundary.SEPARATE


def test_keywords_reach_c():
    mats = {5: mpm.Material.jelly(youngs_modulus=2e5)}
    with mpm.World(grid=(40, 24), cell_size=0.05, gravity=(1.5, -3.0), capacity=123, cfl=0.3,
                   max_substep=2e-3, max_substeps=77, threads=1, boundary="sticky", friction=0.5,
                   seed=99, materials=mats) as w:
        d = w.definition()
        assert d["grid"] == (40, 24) and w.width == 40 and w.height == 24
        assert d["cell_size"] == pytest.approx(0.05) and w.size == pytest.approx((2.0, 1.2))
        assert d["gravity"] == pytest.approx((1.5, -3.0))
        assert d["capacity"] == 123 and d["max_substeps"] == 77 and d["threads"] == 1 and d["seed"] == 99
        assert d["cfl"] == pytest.approx(0.3) and d["max_substep"] == pytest.approx(2e-3)
        assert d["boundary"] is mpm.Boundary.STICKY and d["friction"] == pytest.approx(0.5)
        assert d["materials"][5] == mpm.Material.jelly(youngs_modulus=2e5)
        assert d["materials"][0] == mpm.Material.water()  # mapping keeps the default table
        assert d["materials"][6].model is mpm.Model.NONE


def test_square_grid_and_sequence_material_table():
    with mpm.World(grid=16, cell_size=1 / 16, materials=[mpm.Material.sand(), None]) as w:
        assert w.grid == (16, 16)
        assert w.material(0) == mpm.Material.sand()
        assert w.material(1).model is mpm.Model.NONE  # a sequence replaces the whole table
        with pytest.raises(mpm.MaterialError):
            w.add_rect(0.2, 0.2, 0.4, 0.4, material=1)
        assert w.add_rect(0.2, 0.2, 0.4, 0.4, material=0) > 0


def test_presets_are_the_c_presets():
    d = lib.mpm_world_default()
    for mid, name in enumerate(("water", "sand", "jelly", "snow")):
        preset = getattr(mpm.Material, name)()
        assert preset == mpm.Material._from_c(getattr(lib, "mpm_material_" + name)())
        assert preset == mpm.Material._from_c(d.materials[mid])
    assert mpm.Material.water().model is mpm.Model.FLUID
    assert mpm.Material.water().density == 1000.0
    assert mpm.Material.sand().friction_angle == 30.0
    assert mpm.Material.snow().model is mpm.Model.SNOW and mpm.Material.jelly().model is mpm.Model.ELASTIC


def test_custom_material_and_set_material(world):
    rubber = mpm.Material(mpm.Model.ELASTIC, density=1100, youngs_modulus=3e5, poisson_ratio=0.4)
    world.set_material(7, rubber)
    assert world.material(7) == rubber
    assert world.add_rect(0.3, 0.3, 0.5, 0.5, material=7) > 0
    stiffer = rubber.replace(youngs_modulus=6e5)
    world.set_material(7, stiffer)  # same model: allowed while in use
    assert world.material(7).youngs_modulus == 6e5
    with pytest.raises(mpm.MaterialError) as e:  # model change of a slot in use: C refuses
        world.set_material(7, mpm.Material.water())
    assert "in use" in e.value.message and world.material(7) == stiffer
    with pytest.raises(mpm.InvalidArgumentError):  # C range check (density must be > 0)
        world.set_material(8, mpm.Material.water(density=-1.0))
    assert world.material(8).model is mpm.Model.NONE


def test_mask_helper():
    assert mpm.mask() == 0
    assert mpm.mask(mpm.WATER) == 1
    assert mpm.mask(mpm.WATER, mpm.SNOW) == 0b1001
    assert mpm.mask(15) == 1 << 15
    with pytest.raises(mpm.MaterialError):
        mpm.mask(16)


def test_context_manager_and_double_close():
    with mpm.World(grid=(16, 16), cell_size=1 / 16) as w:
        assert not w.closed
        w.add_rect(0.2, 0.2, 0.5, 0.5)
    assert w.closed
    w.close()  # second close is a no-op
    with pytest.raises(mpm.NullArgumentError):
        w.step(0.01)
    with pytest.raises(mpm.NullArgumentError):
        w.positions()
    assert "closed" in repr(w)


def test_world_freed_on_garbage_collection(monkeypatch):
    destroyed = []

    def spy_destroy(p):
        destroyed.append(int(ffi.cast("uintptr_t", p)))
        lib.mpm_world_destroy(p)

    monkeypatch.setattr(mpm, "_WORLD_DESTROY", spy_destroy)
    w = mpm.World(grid=(16, 16), cell_size=1 / 16)
    addr = int(ffi.cast("uintptr_t", w._world))
    ref = weakref.ref(w)
    del w
    gc.collect()
    assert ref() is None
    assert destroyed == [addr]
    # close() frees right away and exactly once
    w = mpm.World(grid=(16, 16), cell_size=1 / 16)
    addr = int(ffi.cast("uintptr_t", w._world))
    del destroyed[:]
    w.close()
    assert destroyed == [addr]
    w.close()
    del w
    gc.collect()
    assert destroyed == [addr]


def test_stats_attributes(world):
    s = world.stats
    assert isinstance(s, mpm.Stats) and s.particle_count == 0 and s.time == 0.0
    n = world.add_rect(0.2, 0.2, 0.5, 0.5, material=mpm.SAND)
    assert world.particle_count == n == len(world) == world.stats.particle_count
    rho = mpm.Material.sand().density
    assert world.total_mass == pytest.approx(n * rho * world.cell_size ** 2 / 4, rel=1e-5)
    k = world.step(0.01)
    s = world.stats
    assert s.substeps == k >= 1 and s.total_substeps == k == world.total_substeps
    assert s.time == pytest.approx(0.01) and world.time == s.time
    assert s.max_speed > 0 and world.kinetic_energy > 0 and s.last_substep > 0
    assert s.min_j <= 1.0 + 1e-3 and s.max_j >= s.min_j
    assert world.stable_substep() > 0


def test_gravity_setter(world):
    world.gravity = (0.0, 0.0)
    assert world.gravity == (0.0, 0.0)
    world.add_particles([[0.5, 0.5]], [[0.1, 0.0]])
    world.step(0.01)
    v = world.velocities()
    assert v[0, 1] == pytest.approx(0.0, abs=1e-6) and v[0, 0] == pytest.approx(0.1, rel=1e-3)
    world.set_gravity(0.0, -1.0)
    assert world.gravity == (0.0, -1.0)


def test_state_hash_tracks_state(world):
    h0 = world.state_hash()
    world.add_rect(0.2, 0.2, 0.4, 0.4)
    h1 = world.state_hash()
    assert isinstance(h1, int) and 0 <= h1 < 2 ** 64 and h1 != h0
    world.step(0.005)
    assert world.state_hash() != h1


def test_empty_world_step_only_advances_the_clock(world):
    assert world.step(0.25) == 0
    assert world.time == pytest.approx(0.25) and world.total_substeps == 0
    world.add_particles([[0.5, 0.5]])
    assert world.step(0.001) >= 1


def test_sleep_settings_and_counts():
    """A settled pile falls asleep (stats count it), an erase wakes what it
    reaches, sleep=False never sleeps, and bad settings are refused."""
    counts = {}
    for sleep in (True, False):
        w = mpm.World(grid=(64, 48), cell_size=1 / 64, friction=0.6, threads=2, sleep=sleep)
        assert w.definition()["sleep"] is sleep
        assert w.definition()["sleep_time"] == pytest.approx(0.5)
        n = w.add_rect(0.1, 0.02, 0.9, 0.1, material=mpm.SAND, seed=7)
        for _ in range(240):
            w.step(1 / 60)
        s = w.stats
        assert s.awake_count + s.sleeping_count == s.particle_count == n
        counts[sleep] = s.sleeping_count
        if sleep:
            w.erase_circle(0.9, 0.02, 0.06)
            assert 0 < w.stats.sleeping_count < s.sleeping_count
            w.threads = 1
            assert w.threads == 1
            w.sleep = False
            assert w.sleep is False and w.stats.sleeping_count == 0
    assert counts[True] >= 0.9 * n and counts[False] == 0
    for bad in ({"sleep_speed": -1.0}, {"sleep_time": 0.0}, {"sleep": 2}):
        with pytest.raises(mpm.InvalidArgumentError):
            mpm.World(**bad)
