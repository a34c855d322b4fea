"""Free fall against the discrete closed form, and simple physical sanity checks."""
import numpy as np
import pytest

import mpm


@pytest.mark.parametrize("material", [mpm.WATER, mpm.SAND, mpm.JELLY, mpm.SNOW])
def test_free_fall_matches_symplectic_euler_closed_form(material):
    # Isolated particles (16 cells apart) in a 4 m domain fall freely. The update is
    # symplectic Euler, v_{k+1} = v_k + g dt, x_{k+1} = x_k + v_{k+1} dt, hence
    #   x_n = x0 + v0 t + g t^2/2 + g t dt/2,   v_n = v0 + g t,   t = n dt,
    # provided every step is exactly one substep.
    with mpm.World(grid=(64, 64), cell_size=1 / 16) as w:
        x0 = np.array([[1.0, 3.0], [2.0, 3.2], [3.0, 2.8]])
        v0 = np.array([[0.5, 1.0], [-0.3, 0.0], [0.0, -1.0]])
        w.add_particles(x0, v0, material=material)
        dt, n = 5e-4, 1000
        for _ in range(n):
            assert w.step(dt) == 1
        dt = float(np.float32(dt))
        t = n * dt
        g = np.array(w.gravity)
        assert w.time == pytest.approx(t, rel=1e-9)
        # the library may reorder particles; here x stays sorted as inserted
        p = w.positions().astype(np.float64)
        v = w.velocities().astype(np.float64)
        order = np.argsort(p[:, 0])
        p, v = p[order], v[order]
        expect = x0 + v0 * t + g * t * t / 2 + g * t * dt / 2
        tol = 2e-4  # m; the discrete term g t dt / 2 is 1.2e-3 m, float32 drift ~4e-5 m
        assert np.abs(p - expect).max() < tol
        assert np.abs(v - (v0 + g * t)).max() < tol
        # the test can tell the discrete form from the continuous one
        assert np.abs(p - (x0 + v0 * t + g * t * t / 2)).max() > 4 * tol


def test_zero_gravity_keeps_uniform_motion():
    with mpm.World(grid=(32, 32), cell_size=1 / 32, gravity=(0.0, 0.0)) as w:
        w.add_particles([[0.3, 0.5]], [[0.2, -0.1]], material=mpm.JELLY)
        for _ in range(100):
            w.step(1e-3)
        assert w.positions()[0] == pytest.approx((0.3 + 0.02, 0.5 - 0.01), abs=1e-5)


def test_water_column_settles_and_mass_is_conserved():
    with mpm.World(grid=(48, 48), cell_size=1 / 48, threads=1) as w:
        n = w.add_rect(0.05, 0.05, 0.35, 0.6)
        m0 = w.total_mass
        y0 = w.positions()[:, 1].mean()
        for _ in range(60):
            w.step(1 / 60)
        xy = w.positions()
        assert len(w) == n and w.total_mass == pytest.approx(m0, rel=1e-6)
        assert xy[:, 1].mean() < y0 - 0.1  # the column collapsed (centre of mass fell)
        assert xy[:, 0].max() > 0.6  # and spread to the right
        lo, hi = np.float32(1 / 48), np.float32(1 - 1 / 48)  # the border ring is solid
        inside = (xy >= lo).all() and (xy <= hi).all()
        assert inside and np.isfinite(w.velocities()).all()
        grid = w.mass_grid()
        assert grid.shape == (48, 48) and grid.sum() == pytest.approx(m0, rel=1e-4)
        # Quadratic B-splines reproduce linear functions, so the grid's first moment is the
        # particles' mean position; cell (x, y) is centred at ((x+.5) dx, (y+.5) dx), row 0 = bottom.
        centres = np.arange(48) + 0.5
        rows = (grid.sum(axis=1) * centres).sum() / grid.sum()
        cols = (grid.sum(axis=0) * centres).sum() / grid.sum()
        assert abs(rows - xy[:, 1].mean() * 48) < 0.02
        assert abs(cols - xy[:, 0].mean() * 48) < 0.02
