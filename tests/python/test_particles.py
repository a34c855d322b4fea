"""Adding, reading, erasing, converting and counting particles."""
import numpy as np
import pytest

import mpm


def _grid_points(n, lo=0.1, hi=0.9, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(lo, hi, size=(n, 2))


def test_positions_round_trip_exactly(world):
    xy = _grid_points(500).astype(np.float32)
    v = _grid_points(500, -1, 1, seed=1).astype(np.float32)
    assert world.add_particles(xy, v, mpm.JELLY) == 500
    assert np.array_equal(world.positions(), xy)  # before any step the order is the insertion order
    assert np.array_equal(world.velocities(), v)
    assert np.array_equal(world.materials(), np.full(500, mpm.JELLY, np.uint8))
    assert np.array_equal(world.j(), np.ones(500, np.float32))
    assert np.array_equal(world.deformation(), np.broadcast_to(np.eye(2, dtype=np.float32), (500, 2, 2)))


@pytest.mark.parametrize("dtype", [np.float64, np.float32, np.float16, np.int64, np.uint8])
def test_any_real_dtype_is_converted_to_float32(dtype):
    with mpm.World(grid=(64, 64), cell_size=1.0) as w:  # a 64 m domain so integers fit inside
        xy = np.array([[3, 4], [10, 20], [30, 60]], dtype=dtype)
        assert w.add_particles(xy) == 3
        assert w.positions().dtype == np.float32
        assert np.array_equal(w.positions(), xy.astype(np.float32))


def test_non_contiguous_and_list_input(world):
    base = _grid_points(20)
    strided = np.asfortranarray(base)[::2]
    assert not strided.flags.c_contiguous
    assert world.add_particles(strided) == 10
    assert world.add_particles(base[:3].tolist()) == 3
    assert np.array_equal(world.positions()[:10], strided.astype(np.float32))
    assert np.array_equal(world.positions()[10:], base[:3].astype(np.float32))


def test_float64_rounds_like_c_float_cast(world):
    xy = np.array([[0.1, 0.2], [1 / 3, 2 / 3]])
    world.add_particles(xy)
    assert world.positions().tobytes() == xy.astype(np.float32).tobytes()


def test_readers_return_copies(world):
    world.add_particles([[0.5, 0.5]])
    p = world.positions()
    p[0] = (0.9, 0.9)
    assert world.positions()[0].tolist() == [0.5, 0.5]


def test_readers_fill_preallocated_out(world):
    xy = _grid_points(50).astype(np.float32)
    world.add_particles(xy)
    out = np.full((80, 2), -1.0, np.float32)
    got = world.positions(out=out)
    assert got.shape == (50, 2) and np.shares_memory(got, out)
    assert np.array_equal(out[:50], xy) and (out[50:] == -1).all()
    mats = np.zeros(50, np.uint8)
    assert world.materials(out=mats) is not None and (mats == mpm.WATER).all()
    F = np.zeros((60, 2, 2), np.float32)
    assert world.deformation(out=F).shape == (50, 2, 2)
    J = np.zeros(50, np.float32)
    assert np.array_equal(world.j(out=J), np.ones(50, np.float32))
    V = np.zeros((50, 2), np.float32)
    assert np.array_equal(world.velocities(out=V), np.zeros((50, 2), np.float32))
    with pytest.raises(mpm.CapacityError):  # too small: C says so, out is not partially trusted
        world.positions(out=np.zeros((49, 2), np.float32))
    with pytest.raises(TypeError):
        world.positions(out=np.zeros((50, 2), np.float64))
    with pytest.raises(mpm.InvalidArgumentError):
        world.positions(out=np.zeros((50, 3), np.float32))
    with pytest.raises(mpm.InvalidArgumentError):
        world.positions(out=np.zeros((100, 2), np.float32)[::2])


def test_empty_world_reads_empty_arrays(world):
    assert world.positions().shape == (0, 2)
    assert world.deformation().shape == (0, 2, 2)
    assert world.materials().shape == (0,)
    assert world.add_particles(np.zeros((0, 2))) == 0
    assert world.count() == 0


def test_add_rect_and_circle_counts(world):
    # 4 per cell: a 0.25 x 0.25 m rect on a 1/64 m grid covers 16 x 16 cells
    n = world.add_rect(0.25, 0.25, 0.5, 0.5, material=mpm.SAND, per_cell=4, seed=3)
    assert n == world.count() == world.count(mpm.mask(mpm.SAND))
    assert n == pytest.approx(16 * 16 * 4, rel=0.03)
    xy = world.positions()
    assert (xy >= 0.25).all() and (xy <= 0.5).all()
    m = world.add_circle(0.75, 0.75, 0.1, material=mpm.SNOW, per_cell=9, velocity=(1.0, -2.0))
    assert m == pytest.approx(np.pi * 6.4 ** 2 * 9, rel=0.05)
    v = world.velocities()[world.materials() == mpm.SNOW]
    assert np.allclose(v, (1.0, -2.0))
    assert world.count(mpm.mask(mpm.SNOW)) == m and world.count() == n + m


def test_fill_is_deterministic_in_seed():
    def fill(seed, call_seed):
        with mpm.World(grid=(32, 32), cell_size=1 / 32, seed=seed) as w:
            w.add_rect(0.2, 0.2, 0.6, 0.6, seed=call_seed)
            return w.positions()

    a = fill(1, 1)
    assert np.array_equal(a, fill(1, 1))
    assert not np.array_equal(a, fill(2, 1))
    assert not np.array_equal(a, fill(1, 2))


def test_erase_counts(world):
    xy = _grid_points(2000, seed=5)
    mats = np.array([mpm.WATER, mpm.SAND] * 1000)
    world.add_particles(xy[mats == mpm.WATER], material=mpm.WATER)
    world.add_particles(xy[mats == mpm.SAND], material=mpm.SAND)
    xy32 = xy.astype(np.float32).astype(np.float64)
    in_disk = ((xy32 - 0.5) ** 2).sum(axis=1) <= 0.2 ** 2
    expect_water = int((in_disk & (mats == mpm.WATER)).sum())
    assert 100 < expect_water < 1000
    assert world.erase_circle(0.5, 0.5, 0.2, mask=mpm.mask(mpm.WATER)) == expect_water
    assert world.count() == 2000 - expect_water
    assert world.count(mpm.mask(mpm.SAND)) == 1000
    assert world.erase_circle(0.5, 0.5, 0.2, mask=mpm.mask(mpm.WATER)) == 0  # nothing left there
    in_rect = (xy32[:, 0] >= 0.1) & (xy32[:, 0] <= 0.3) & (xy32[:, 1] >= 0.6) & (xy32[:, 1] <= 0.9)
    expect = int((in_rect & ~(in_disk & (mats == mpm.WATER))).sum())
    assert world.erase_rect(0.1, 0.6, 0.3, 0.9) == expect > 0
    assert world.count() == 2000 - expect_water - expect
    assert world.erase_rect(0.0, 0.0, 1.0, 1.0, mask=mpm.mask()) == 0
    rest = world.count()
    assert world.erase_rect(0.0, 0.0, 1.0, 1.0) == rest and world.count() == 0


def test_erase_keeps_survivor_order(world):
    xy = _grid_points(300, seed=9).astype(np.float32)
    world.add_particles(xy)
    keep = ~(((xy - 0.5) ** 2).sum(axis=1) <= 0.15 ** 2)
    world.erase_circle(0.5, 0.5, 0.15)
    assert np.array_equal(world.positions(), xy[keep])


def test_count_in_rect_and_circle(world):
    xy = _grid_points(1000, seed=11)
    world.add_particles(xy[:600], material=mpm.WATER)
    world.add_particles(xy[600:], material=mpm.JELLY)
    xy32 = xy.astype(np.float32).astype(np.float64)
    r = (xy32[:, 0] >= 0.2) & (xy32[:, 0] <= 0.6) & (xy32[:, 1] >= 0.3) & (xy32[:, 1] <= 0.7)
    assert world.count_in_rect(0.2, 0.3, 0.6, 0.7) == int(r.sum())
    assert world.count_in_rect(0.2, 0.3, 0.6, 0.7, mask=mpm.mask(mpm.JELLY)) == int(r[600:].sum())
    c = ((xy32 - (0.4, 0.6)) ** 2).sum(axis=1) <= 0.25 ** 2
    assert world.count_in_circle(0.4, 0.6, 0.25) == int(c.sum())
    assert world.count_in_circle(0.4, 0.6, 0.25, mask=mpm.mask(mpm.WATER)) == int(c[:600].sum())


def test_convert_rect_and_circle(world):
    xy = _grid_points(800, seed=13)
    world.add_particles(xy, material=mpm.WATER)
    xy32 = xy.astype(np.float32).astype(np.float64)
    left = xy32[:, 0] <= 0.5
    assert world.convert_rect(0.0, 0.0, 0.5, 1.0, material=mpm.SNOW) == int(left.sum())
    assert world.count(mpm.mask(mpm.SNOW)) == int(left.sum())
    assert np.array_equal(world.materials() == mpm.SNOW, left)
    disk = ((xy32 - 0.5) ** 2).sum(axis=1) <= 0.3 ** 2
    n = world.convert_circle(0.5, 0.5, 0.3, material=mpm.SAND, mask=mpm.mask(mpm.SNOW))
    assert n == int((disk & left).sum())
    assert world.count(mpm.mask(mpm.SAND)) == n and world.count() == 800
