"""Every kind of bad input raises the right exception; C statuses carry the library's message."""
import math

import numpy as np
import pytest

import mpm
from mpm._mpm_cffi import ffi, lib

NAN, INF = math.nan, math.inf


def test_exception_hierarchy():
    for cls in (mpm.NullArgumentError, mpm.InvalidArgumentError, mpm.OutOfDomainError,
                mpm.CapacityError, mpm.MaterialError):
        assert issubclass(cls, mpm.MpmError) and issubclass(cls, ValueError)
    assert issubclass(mpm.OutOfMemoryError, MemoryError) and issubclass(mpm.OutOfMemoryError, mpm.MpmError)
    assert issubclass(mpm.SimulationUnstable, RuntimeError) and issubclass(mpm.SimulationUnstable, mpm.MpmError)


@pytest.mark.parametrize("status,cls", [
    (lib.MPM_ERR_NULL, mpm.NullArgumentError),
    (lib.MPM_ERR_INVALID, mpm.InvalidArgumentError),
    (lib.MPM_ERR_OUT_OF_DOMAIN, mpm.OutOfDomainError),
    (lib.MPM_ERR_CAPACITY, mpm.CapacityError),
    (lib.MPM_ERR_MATERIAL, mpm.MaterialError),
    (lib.MPM_ERR_NOMEM, mpm.OutOfMemoryError),
    (lib.MPM_ERR_UNSTABLE, mpm.SimulationUnstable),
])
def test_every_status_maps_to_its_exception(status, cls):
    e = mpm._error_for(status, "the message")
    assert type(e) is cls and e.status == status and e.message == "the message"
    assert str(e) == "the message"  # no C status prefix; the name is still .status_name
    assert e.status_name == ffi.string(lib.mpm_status_string(status)).decode()
    assert str(mpm._error_for(status, "")) == e.status_name
    assert type(mpm._error_for(-99, "x")) is mpm.MpmError


def _raises_with_c_message(world, cls, fn, *args, **kw):
    with pytest.raises(cls) as e:
        fn(*args, **kw)
    assert e.value.message == world.last_error != ""  # the library's own message
    return e.value


# ---- caught by C (the authority), message from mpm_world_last_error -------------------------

def test_out_of_domain(world):
    for pt in ([-0.1, 0.5], [0.5, 1.5], [0.001, 0.5]):  # outside, outside, in the border ring
        e = _raises_with_c_message(world, mpm.OutOfDomainError, world.add_particles, [[0.5, 0.5], pt])
        assert e.status == lib.MPM_ERR_OUT_OF_DOMAIN
    assert world.count() == 0  # all or nothing
    world.set_solid_rect(0.4, 0.4, 0.6, 0.6)
    _raises_with_c_message(world, mpm.OutOfDomainError, world.add_particles, [[0.5, 0.5]])
    _raises_with_c_message(world, mpm.OutOfDomainError, world.solid_at, 2.0, 0.5)


def test_unset_material_slot(world):
    e = _raises_with_c_message(world, mpm.MaterialError, world.add_particles, [[0.5, 0.5]], material=9)
    assert "9" in e.message
    _raises_with_c_message(world, mpm.MaterialError, world.add_rect, 0.2, 0.2, 0.4, 0.4, material=9)
    _raises_with_c_message(world, mpm.MaterialError, world.convert_rect, 0, 0, 1, 1, material=9)


def test_over_capacity_changes_nothing():
    with mpm.World(grid=(32, 32), cell_size=1 / 32, capacity=100) as w:
        assert w.add_particles(np.full((60, 2), 0.5)) == 60
        h = w.state_hash()
        e = _raises_with_c_message(w, mpm.CapacityError, w.add_particles, np.full((41, 2), 0.5))
        assert "100" in e.message and e.status == lib.MPM_ERR_CAPACITY
        _raises_with_c_message(w, mpm.CapacityError, w.add_rect, 0.1, 0.1, 0.9, 0.9)
        assert w.count() == 60 and w.state_hash() == h
        assert w.add_particles(np.full((40, 2), 0.5)) == 40  # exactly full is fine


def test_unstable_step_raises_and_changes_nothing():
    with mpm.World(grid=(32, 32), cell_size=1 / 32, max_substeps=1) as w:
        w.add_rect(0.2, 0.2, 0.5, 0.5)
        h, t = w.state_hash(), w.time
        e = _raises_with_c_message(w, mpm.SimulationUnstable, w.step, 0.1)
        assert "max_substeps" in e.message and isinstance(e, RuntimeError)
        assert w.state_hash() == h and w.time == t


def test_create_errors_from_c():
    # mpm_world_create has no last-error channel: the status name is the message
    with pytest.raises(mpm.InvalidArgumentError):
        mpm.World(threads=100000)  # the C range (0..1024) is not documented in the header
    with pytest.raises(mpm.InvalidArgumentError):
        mpm.World(materials={0: mpm.Material.water(density=0.0)})


def test_c_is_the_final_authority_without_python_checks(world):
    # bypass the Python layer: the raw API rejects the same inputs
    w = world._world
    xy = ffi.new("float[2]", [NAN, 0.5])
    assert lib.mpm_particles_add(w, 0, 1, xy, ffi.NULL) == lib.MPM_ERR_INVALID
    assert lib.mpm_particles_add(w, 0, 1, ffi.NULL, ffi.NULL) == lib.MPM_ERR_NULL
    assert lib.mpm_particles_add(w, 99, 1, ffi.new("float[2]", [0.5, 0.5]), ffi.NULL) == lib.MPM_ERR_MATERIAL
    assert lib.mpm_world_step(w, 0.0) == lib.MPM_ERR_INVALID
    assert lib.mpm_world_step(w, NAN) == lib.MPM_ERR_INVALID
    assert lib.mpm_particles_fill_rect(w, 0, 0.2, 0.2, 0.4, 0.4, 0, 0, 0, 0) == lib.MPM_ERR_INVALID
    assert lib.mpm_particles_erase_circle(w, 0.5, 0.5, NAN, 1) == lib.MPM_ERR_INVALID
    assert lib.mpm_solid_set_rect(w, 0.2, 0.2, 0.4, 0.4, 31, lib.MPM_SOLID_ANY) == lib.MPM_ERR_INVALID
    assert world.count() == 0


# ---- caught in Python before C ------------------------------------------------------------

@pytest.mark.parametrize("bad", [
    [[NAN, 0.5]], [[0.5, INF]], [[0.5, 0.5], [-INF, 0.5]], [[1e39, 0.5]],  # 1e39 overflows float32
])
def test_non_finite_coordinates(world, bad):
    with pytest.raises(mpm.InvalidArgumentError) as e:
        world.add_particles(bad)
    assert "finite" in e.value.message and isinstance(e.value, ValueError)
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_particles([[0.5, 0.5]] * len(bad), velocities=bad)
    assert world.count() == 0


@pytest.mark.parametrize("shape", [(3,), (3, 3), (3, 1), (2, 2, 2), (0,), ()])
def test_bad_shape(world, shape):
    with pytest.raises(mpm.InvalidArgumentError) as e:
        world.add_particles(np.full(shape, 0.5))
    assert "shape" in e.value.message


def test_velocity_rows_must_match(world):
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_particles([[0.5, 0.5], [0.6, 0.6]], velocities=[[0.0, 0.0]])


@pytest.mark.parametrize("data", [
    np.array([[0.5 + 0j, 0.5]]), np.array([["a", "b"]]), np.array([[True, False]]),
    np.array([[None, 0.5]], dtype=object),
])
def test_bad_dtype(world, data):
    with pytest.raises(TypeError):
        world.add_particles(data)


@pytest.mark.parametrize("material", [-1, 16, 255])
def test_material_id_out_of_range(world, material):
    with pytest.raises(mpm.MaterialError):
        world.add_particles([[0.5, 0.5]], material=material)
    with pytest.raises(mpm.MaterialError):
        world.add_circle(0.5, 0.5, 0.1, material=material)
    with pytest.raises(mpm.MaterialError):
        world.set_material(material, mpm.Material.water())


def test_material_id_must_be_integer(world):
    with pytest.raises(TypeError):
        world.add_particles([[0.5, 0.5]], material=1.0)


@pytest.mark.parametrize("dt", [0.0, -0.01, NAN, INF, -INF])
def test_bad_dt(world, dt):
    with pytest.raises(mpm.InvalidArgumentError):
        world.step(dt)
    assert world.time == 0.0


def test_bad_scalar_arguments(world):
    with pytest.raises(mpm.InvalidArgumentError):
        world.erase_circle(0.5, 0.5, NAN)
    with pytest.raises(mpm.InvalidArgumentError):
        world.count_in_rect(0, 0, INF, 1)
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_rect(0.1, 0.1, 0.5, 0.5, per_cell=0)
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_rect(0.1, 0.1, 0.5, 0.5, per_cell=65)
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_rect(0.1, 0.1, 0.5, 0.5, seed=-1)
    with pytest.raises(TypeError):
        world.count(mask=-1)
    with pytest.raises(mpm.InvalidArgumentError):
        mpm.Mask(-1)
    with pytest.raises(mpm.InvalidArgumentError):
        mpm.Mask(1 << 32)
    with pytest.raises(mpm.InvalidArgumentError):
        world.add_particles([[0.5, 0.5]], volume=0.0)
    with pytest.raises(mpm.InvalidArgumentError):
        world.set_gravity(NAN, 0)
    with pytest.raises(mpm.InvalidArgumentError):
        world.set_solid_rect(0.1, 0.1, 0.2, 0.2, tag=31)
    with pytest.raises(TypeError):
        world.erase_circle("x", 0.5, 0.1)


@pytest.mark.parametrize("kw", [
    dict(grid=(4, 64)), dict(grid=(64, 7)), dict(grid=(1, 2, 3)), dict(cell_size=0.0), dict(cell_size=NAN),
    dict(capacity=0), dict(cfl=0.0), dict(cfl=1.5), dict(max_substep=-1.0), dict(max_substeps=0),
    dict(threads=-1), dict(boundary="bouncy"), dict(boundary=7), dict(friction=-0.1), dict(seed=1 << 32),
    dict(gravity=(0.0, INF)), dict(materials=[mpm.Material.water()] * 17), dict(materials={16: None}),
])
def test_bad_world_definition(kw):
    with pytest.raises(mpm.MpmError) as e:
        mpm.World(**kw)
    assert isinstance(e.value, ValueError)


def test_bad_material_values():
    with pytest.raises(mpm.InvalidArgumentError):
        mpm.Material.water(bulk_modulus=NAN)
    with pytest.raises(mpm.MaterialError):
        mpm.Material(model=42)
    with pytest.raises(TypeError):
        mpm.World(materials={0: "water"})


def test_bad_solid_map(world):
    good = world.solid_map
    with pytest.raises(mpm.InvalidArgumentError):
        world.solid_map = good[:-1]
    with pytest.raises(mpm.InvalidArgumentError):
        world.solid_map = good.T[:, :-1]
    bad = good.copy()
    bad[10, 10] = 31
    with pytest.raises(mpm.InvalidArgumentError):
        world.solid_map = bad
    with pytest.raises(mpm.InvalidArgumentError):
        world.solid_map = good.astype(np.int32) - 1
    with pytest.raises(TypeError):
        world.solid_map = good.astype(np.float32)
    assert np.array_equal(world.solid_map, good)


def test_bad_mass_grid_out(world):
    with pytest.raises(mpm.InvalidArgumentError):
        world.mass_grid(out=np.zeros((64, 63), np.float32))
    with pytest.raises(TypeError):
        world.mass_grid(out=np.zeros((64, 64)))
