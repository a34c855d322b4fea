"""Solid map edits: rect, circle, bulk map from numpy, tags and the border ring."""
import numpy as np
import pytest

import mpm


def test_default_map_is_the_border_ring(world):
    m = world.solid_map
    assert m.shape == (64, 64) and m.dtype == np.uint8
    ring = np.zeros((64, 64), bool)
    ring[0, :] = ring[-1, :] = ring[:, 0] = ring[:, -1] = True
    assert (m[ring] == mpm.SOLID_BORDER).all() and (m[~ring] == 0).all()


def test_set_solid_rect_tags_cells_by_centre_and_row0_is_bottom(world):
    dx = 1 / 64
    # cells 10..19 in x and 2..4 in y have centres inside this rectangle
    changed = world.set_solid_rect(10 * dx, 2 * dx, 20 * dx - 1e-4, 5 * dx - 1e-4, tag=5)
    assert changed == 30
    m = world.solid_map
    assert (m[2:5, 10:20] == 5).all() and (m[1:-1, 1:-1] != 0).sum() == 30
    assert world.solid_at(15.5 * dx, 3.5 * dx) == 5 and world.solid_at(15.5 * dx, 60.5 * dx) == 0
    assert world.solid_at(0.1 * dx, 0.5) == mpm.SOLID_BORDER
    # where= limits the change to cells of some tags
    assert world.set_solid_rect(0, 0, 1, 1, tag=7, where=mpm.solid_mask(5)) == 30
    assert (world.solid_map == 7).sum() == 30
    assert world.set_solid_rect(0, 0, 1, 1, tag=0, where=mpm.solid_mask(5)) == 0
    assert world.set_solid_rect(0, 0, 1, 1, tag=0) == 30  # clear all (border untouched)
    assert (world.solid_map[1:-1, 1:-1] == 0).all() and (world.solid_map[0] == mpm.SOLID_BORDER).all()


def test_set_solid_circle_and_particle_removal(world):
    n = world.add_rect(0.3, 0.3, 0.7, 0.7)
    changed = world.set_solid_circle(0.5, 0.5, 0.1, tag=2)
    assert changed == pytest.approx(np.pi * 6.4 ** 2, rel=0.15)
    m = world.solid_map
    assert (m == 2).sum() == changed
    # particles inside the new solid cells were removed
    xy = world.positions()
    cells = (xy * 64).astype(int)
    assert (m[cells[:, 1], cells[:, 0]] == 0).all()
    assert world.count() < n


def test_solid_map_from_bool_array(world):
    dx = 1 / 64
    world.add_rect(0.1, 0.1, 0.9, 0.3)
    solid = np.zeros((64, 64), bool)
    solid[5:10, 20:40] = True   # rows 5..9 from the bottom
    world.solid_map = solid
    m = world.solid_map
    assert (m[5:10, 20:40] == 1).all() and (m[1:-1, 1:-1] != 0).sum() == 100
    assert (m[0] == mpm.SOLID_BORDER).all()  # the border ring is kept whatever the array says
    assert world.solid_at(30.5 * dx, 7.5 * dx) == 1 and world.solid_at(30.5 * dx, 56.5 * dx) == 0
    xy = world.positions()
    cells = (xy * 64).astype(int)
    assert not solid[cells[:, 1], cells[:, 0]].any()
    with pytest.raises(mpm.OutOfDomainError):
        world.add_particles([[30.5 * dx, 7.5 * dx]])


def test_solid_map_from_tag_array_round_trips(world):
    tags = np.zeros((64, 64), np.uint8)
    tags[10:12, 3:6] = 4
    tags[40, 40] = 30
    world.set_solid_map(tags.astype(np.int64))
    m = world.solid_map
    assert (m[10:12, 3:6] == 4).all() and m[40, 40] == 30
    world.solid_map = m  # border tag 31 on the ring is accepted (and ignored)
    assert np.array_equal(world.solid_map, m)
