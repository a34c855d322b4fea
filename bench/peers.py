"""Peer benchmarks in Taichi on the CPU.

Performance: the bench's water and mixed scenes,

    python bench/peers.py --threads 2 [--csv build/bench_peers.csv]

Written for this benchmark after the public mpm88 / mpm99 examples: the same
algorithm (MLS-MPM, quadratic B-splines, float32, dense 2D grid), the same
particle counts and grids as bench/bench.c, a fixed substep as in the examples.
Prints one line per scene (M particle-substeps/s, median of 3 runs) and appends
the rows to the CSV. Taichi has no thread-count-independent scatter: it uses
float atomics, so its results are not bit-reproducible across thread counts.

Accuracy: the dam break of validation/problems.c (p3_dam_break, a
water column a wide and 2a tall against the left wall, Martin & Moyce 1952)
with mpm88's scheme and settings,

    python bench/peers.py --dam-break --threads 2 --runs 3 --res 12,24,48 \
        [--out build/accuracy/taichi] [--tag mpm88] [investigation knobs]

mpm88's scheme, written here as our own kernels: quadratic B-splines, APIC /
MLS transfers, the fluid pressure -E (J - 1) on a per-particle J, E = 400,
p_rho = 1, p_vol = (dx/2)^2, gravity 9.8, float32, the 3-cell "separating"
wall clamp (a node within 3 cells of a wall loses its velocity component into
the wall, nothing else), uniform random particle positions at mpm88's density
(8192 particles in 0.4 x 0.4 at dx = 1/128: 3.125 per cell), zero initial
velocity and J = 1 (mpm88 has no hydrostatic start), and mpm88's substep
dt = 2e-4 at dx = 1/128, kept at the same dt/dx (the same CFL number, sound
speed 20 units/s: c dt/dx = 0.51, a little less where a frame does not
split evenly) as the grid is refined. The column keeps
mpm88's length scale: a = 0.4 (mpm88's block), so c / sqrt(g a) = 10.1 at
every resolution; the grid is refined so that a spans 12, 24, 48 cells
(dx = a/12 ... a/48; dx = 1/128 of mpm88 is a/51). The tank is 6a x 2.6a
inside the clamp zones. Each frame of dT = 0.05 (T = t sqrt(2g/a)) is split
into equal substeps no longer than that dt (so the samples fall on frame
times, as in libmpm's run).

Each run is timed on the monotonic clock (time.perf_counter) from the particle
reset to the last sample, with the per-frame copy of positions and J to the
host included (libmpm's wall time includes its per-frame reads too), after one
warm-up run that compiles the kernels; the thread count is fixed
(cpu_max_num_threads). Every run writes a dump of the particle positions and
J at every frame, OUT/dam_TAG_res<R>_run<K>.bin; the front and the error are
NOT computed here: validation/bench_accuracy.c (make bench-accuracy, make
bench-peers) and build/val_explore peer FILE... read the dumps and run the
same C code as libmpm's dam break (dam_front and dam_metrics in
validation/problems.c) on them. Dump format (little endian): the header
struct '<8s6i11d' = magic b"TIDAM01\0", res, particles, frames, substeps,
threads, run, a, dx, x_wall, vol0 (area per particle for the layer
thickness: the column's area / particles), g, dT, wall (s), load average,
E, particles per cell, dt; then per frame float32 x,y of every particle and
float32 J of every particle.
"""
import argparse
import csv
import os
import statistics
import sys
import time


def helpers(ti):
    """The pieces the scenes share, as in mpm88/mpm99: quadratic B-spline
    stencil, APIC scatter and gather, and mpm88's wall clamp."""
    @ti.func
    def stencil(xp, dx):
        g = xp / dx
        b = int(g - 0.5)
        f = g - b
        w = ti.Matrix.rows([0.5 * (1.5 - f) ** 2, 0.75 - (f - 1.0) ** 2, 0.5 * (f - 0.5) ** 2])
        return b, f, w

    @ti.func
    def scatter(gv: ti.template(), gm: ti.template(), b, f, w, dx, mass, mv, A):
        for i, j in ti.static(ti.ndrange(3, 3)):
            o = ti.Vector([i, j])
            wt = w[i, 0] * w[j, 1]
            gv[b + o] += wt * (mv + A @ ((o - f) * dx))
            gm[b + o] += wt * mass

    @ti.func
    def gather(gv: ti.template(), b, f, w, dx):
        nv = ti.Vector.zero(ti.f32, 2)
        nC = ti.Matrix.zero(ti.f32, 2, 2)
        for i, j in ti.static(ti.ndrange(3, 3)):
            o = ti.Vector([i, j])
            wt = w[i, 0] * w[j, 1]
            u = gv[b + o]
            nv += wt * u
            nC += 4.0 * wt * u.outer_product((o - f) * dx) / dx ** 2
        return nv, nC

    @ti.func
    def walls(gv: ti.template(), i, j, nx, ny, bound: ti.template(), mode: ti.template()):
        """mode 0: mpm88's clamp (a node within `bound` cells of a wall loses
        only its velocity component into that wall: slip, free to separate);
        mode 1: sticky (such a node loses its whole velocity)."""
        if ti.static(mode == 0):
            if i < bound and gv[i, j][0] < 0: gv[i, j][0] = 0
            if i > nx - bound and gv[i, j][0] > 0: gv[i, j][0] = 0
            if j < bound and gv[i, j][1] < 0: gv[i, j][1] = 0
            if j > ny - bound and gv[i, j][1] > 0: gv[i, j][1] = 0
        else:
            if i < bound or i > nx - bound or j < bound or j > ny - bound:
                gv[i, j] = ti.Vector.zero(ti.f32, 2)

    return stencil, scatter, gather, walls


def fluid_fields(ti, n, nx, ny):
    """mpm88's fields: n particles (x, v, C, J) and an nx x ny grid (velocity, mass)."""
    return (ti.Vector.field(2, ti.f32, n), ti.Vector.field(2, ti.f32, n), ti.Matrix.field(2, 2, ti.f32, n),
            ti.field(ti.f32, n), ti.Vector.field(2, ti.f32, (nx, ny)), ti.field(ti.f32, (nx, ny)))


def mpm88_substep(ti, x, v, C, J, gv, gm, dx, dt, E, gravity, bound, mode, rho=1.0):
    """One mpm88 substep as a kernel over the given fields: P2G with the
    pressure -E (J - 1) of the per-particle J, grid update with gravity and
    the wall clamp, G2P with J *= 1 + dt tr(C)."""
    stencil, scatter, gather, walls = helpers(ti)
    n = x.shape[0]
    nx, ny = gm.shape
    vol = (0.5 * dx) ** 2
    mass = vol * rho

    @ti.kernel
    def substep():
        for I in ti.grouped(gm):
            gm[I] = 0.0
            gv[I] = ti.Vector.zero(ti.f32, 2)
        for p in range(n):
            b, f, w = stencil(x[p], dx)
            s = -dt * 4.0 * E * vol * (J[p] - 1.0) / dx ** 2
            A = ti.Matrix([[s, 0.0], [0.0, s]]) + mass * C[p]
            scatter(gv, gm, b, f, w, dx, mass, mass * v[p], A)
        for i, j in gm:
            if gm[i, j] > 0:
                gv[i, j] /= gm[i, j]
            gv[i, j][1] -= dt * gravity
            walls(gv, i, j, nx, ny, bound, mode)
        for p in range(n):
            b, f, w = stencil(x[p], dx)
            nv, nC = gather(gv, b, f, w, dx)
            v[p] = nv
            x[p] += dt * nv
            J[p] *= 1.0 + dt * nC.trace()
            C[p] = nC

    return substep


def dam_break(args):
    """The dam-break peer: see the module docstring."""
    import math
    import struct
    import numpy as np
    import taichi as ti

    ti.init(arch=ti.cpu, cpu_max_num_threads=args.threads, default_fp=ti.f32, offline_cache=True,
            log_level=ti.WARN, random_seed=args.seed)
    os.makedirs(args.out, exist_ok=True)
    version = ".".join(str(v) for v in ti.__version__)
    a, g, E = args.a, 9.8, args.E
    tscale = math.sqrt(2.0 * g / a)
    dT, nfr = 0.05, 72  # T = 0.05 .. 3.6, as p3_dam_break
    frame = dT / tscale
    bound = args.bound
    v0 = args.v0
    for res in [int(r) for r in args.res.split(",")]:
        dx = a / res
        # mpm88: dt = 2e-4 at dx = 1/128 and E = 400; the same dt/dx (and dt c) here
        dt_max = 2e-4 * 128.0 * dx * math.sqrt(400.0 / E) * args.dt_scale
        nsub = int(math.ceil(frame / dt_max - 1e-9))
        dt = frame / nsub
        wall_cells = bound if args.wall_cells is None else args.wall_cells
        xw = wall_cells * dx
        nx = int(math.ceil(6.0 * res)) + wall_cells + bound + 1
        ny = int(math.ceil(2.6 * res)) + wall_cells + bound + 1
        n = int(round(args.ppc * 2 * res * res))
        x, v, C, J, gv, gm = fluid_fields(ti, n, nx, ny)

        @ti.kernel
        def reset():
            for p in range(n):
                x[p] = [xw + a * ti.random(), xw + 2.0 * a * ti.random()]
                v[p] = [0.0, v0]
                C[p] = ti.Matrix.zero(ti.f32, 2, 2)
                J[p] = 1.0

        substep = mpm88_substep(ti, x, v, C, J, gv, gm, dx, dt, E, g, bound, args.boundary)
        reset()  # warm-up: compile every kernel and the copies
        substep()
        x.to_numpy(); J.to_numpy()
        ti.sync()
        walls_s = []
        for run in range(args.runs):
            frames = []
            t0 = time.perf_counter()
            reset()
            for _ in range(nfr):
                for _ in range(nsub):
                    substep()
                frames.append((x.to_numpy(), J.to_numpy()))
            ti.sync()
            wall = time.perf_counter() - t0
            walls_s.append(wall)
            load = os.getloadavg()[0]
            path = os.path.join(args.out, f"dam_{args.tag}_res{res}_run{run}.bin")
            with open(path, "wb") as fh:
                fh.write(struct.pack("<8s6i11d", b"TIDAM01\0", res, n, nfr, nsub * nfr, args.threads, run,
                                     a, dx, xw, 2.0 * a * a / n, g, dT, wall, load, E, args.ppc, dt))
                for xs, js in frames:
                    fh.write(np.ascontiguousarray(xs, dtype="<f4").tobytes())
                    fh.write(np.ascontiguousarray(js, dtype="<f4").tobytes())
        print(f"taichi {version} dam break {args.tag}: {res} cells/a, {n} p, {nx}x{ny} grid, {nsub * nfr} substeps "
              f"(dt {dt:.3e}), threads {args.threads}: wall median {statistics.median(walls_s):.3f} s "
              f"(min {min(walls_s):.3f} max {max(walls_s):.3f}, {args.runs} runs)", flush=True)
    return 0

def compare(bench_csv, peers_csv):
    """Ratios libmpm / Taichi for every scene and thread count in both CSVs."""
    try:
        with open(bench_csv) as fh:
            ours = {(r["scene"], int(r["threads"])): float(r["mpss"]) for r in csv.DictReader(fh)}
        with open(peers_csv) as fh:
            theirs = {(r["scene"][len("taichi-"):], int(r["threads"])): float(r["mpss"]) for r in csv.DictReader(fh)}
    except OSError as e:
        print(f"bench-peers: {e}")
        return 0
    print(f"{'scene':9s} {'thr':>3s} {'libmpm Mpss':>12s} {'taichi Mpss':>12s} {'ratio':>7s}")
    for key in sorted(theirs):
        if key in ours:
            print(f"{key[0]:9s} {key[1]:3d} {ours[key]:12.2f} {theirs[key]:12.2f} {ours[key] / theirs[key]:6.1f}x")
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--csv", default="build/bench_peers.csv")
    ap.add_argument("--compare", help="print libmpm/taichi ratios against this bench.csv and exit")
    dam = ap.add_argument_group("dam break")
    dam.add_argument("--dam-break", action="store_true", help="run the dam-break peer instead of the performance scenes")
    dam.add_argument("--res", default="12,24,48", help="cells across the column width a")
    dam.add_argument("--out", default="build/accuracy/taichi", help="directory of the dumps")
    dam.add_argument("--tag", default="mpm88", help="name of this configuration in the dump file names")
    dam.add_argument("--seed", type=int, default=0)
    dam.add_argument("--a", type=float, default=0.4, help="column width (mpm88 units; its block is 0.4)")
    dam.add_argument("--E", type=float, default=400.0, help="bulk modulus (mpm88: 400)")
    dam.add_argument("--ppc", type=float, default=3.125, help="particles per cell (mpm88: 3.125)")
    dam.add_argument("--dt-scale", type=float, default=1.0, help="factor on mpm88's dt")
    dam.add_argument("--bound", type=int, default=3, help="clamp zone in cells (mpm88: 3)")
    dam.add_argument("--boundary", type=int, default=0, help="0 mpm88's separating clamp, 1 sticky")
    dam.add_argument("--v0", type=float, default=0.0, help="initial vertical velocity (mpm88's own scene: -1; a dam break: 0)")
    dam.add_argument("--wall-cells", type=int, default=None,
                     help="wall face (column's left and bottom edge) in cells from the grid origin (default: --bound)")
    args = ap.parse_args()
    if args.compare:
        return compare(args.compare, args.csv)
    if args.dam_break:
        return dam_break(args)

    import taichi as ti

    ti.init(arch=ti.cpu, cpu_max_num_threads=args.threads, default_fp=ti.f32, offline_cache=True,
            log_level=ti.WARN)

    stencil, scatter, gather, walls = helpers(ti)

    def water_scene(n, res):
        dx = 1.0 / res
        x, v, C, J, gv, gm = fluid_fields(ti, n, res, res)

        @ti.kernel
        def reset():
            for p in range(n):
                x[p] = [0.2 + 0.4 * ti.random(), 0.2 + 0.4 * ti.random()]
                v[p] = [0.0, -1.0]
                C[p] = ti.Matrix.zero(ti.f32, 2, 2)
                J[p] = 1.0

        substep = mpm88_substep(ti, x, v, C, J, gv, gm, dx, 2e-4 * 128 / res, 400.0, 9.8, 3, 0)
        return reset, substep

    def mixed_scene(n_group=3000, res=128):
        n = 4 * n_group
        dx = 1.0 / res
        dt = 1e-4
        vol = (0.5 * dx) ** 2
        mass = vol
        E, nu = 1e3, 0.2
        mu0, la0 = E / (2 * (1 + nu)), E * nu / ((1 + nu) * (1 - 2 * nu))
        sin_phi = 0.5  # 30 degrees
        alpha = (2.0 / 3.0) ** 0.5 * 2 * sin_phi / (3 - sin_phi)
        x = ti.Vector.field(2, ti.f32, n)
        v = ti.Vector.field(2, ti.f32, n)
        C = ti.Matrix.field(2, 2, ti.f32, n)
        F = ti.Matrix.field(2, 2, ti.f32, n)
        mat = ti.field(ti.i32, n)
        Jp = ti.field(ti.f32, n)
        gv = ti.Vector.field(2, ti.f32, (res, res))
        gm = ti.field(ti.f32, (res, res))

        @ti.kernel
        def reset():
            for p in range(n):
                k = p // n_group  # 0 water, 1 jelly, 2 snow, 3 sand
                ox = ti.select(k == 3, 0.05, 0.3 + 0.1 * k)
                oy = ti.select(k == 3, 0.05, 0.05 + 0.32 * k)
                x[p] = [ox + 0.2 * ti.random(), oy + 0.2 * ti.random()]
                mat[p] = k
                v[p] = [0.0, 0.0]
                F[p] = ti.Matrix.identity(ti.f32, 2)
                C[p] = ti.Matrix.zero(ti.f32, 2, 2)
                Jp[p] = 1.0

        @ti.kernel
        def substep():
            for I in ti.grouped(gm):
                gm[I] = 0.0
                gv[I] = ti.Vector.zero(ti.f32, 2)
            for p in range(n):
                b, f, w = stencil(x[p], dx)
                F[p] = (ti.Matrix.identity(ti.f32, 2) + dt * C[p]) @ F[p]
                h = ti.exp(10 * (1.0 - Jp[p]))
                if mat[p] == 1:
                    h = 0.3
                mu, la = mu0 * h, la0 * h
                if mat[p] == 0:
                    mu = 0.0
                U, sig, V = ti.svd(F[p])
                stress = ti.Matrix.zero(ti.f32, 2, 2)
                if mat[p] == 3:
                    # Drucker-Prager return mapping in Hencky strain (Klar et al. 2016)
                    e = ti.Vector([ti.log(ti.max(ti.abs(sig[0, 0]), 1e-6)), ti.log(ti.max(ti.abs(sig[1, 1]), 1e-6))])
                    tr = e.sum()
                    eh = e - tr / 2
                    ehn = eh.norm() + 1e-12
                    dg = ehn + (la + mu) / mu * tr * alpha
                    if tr >= 0:
                        e = ti.Vector([0.0, 0.0])
                    elif dg > 0:
                        e = e - dg / ehn * eh
                    F[p] = U @ ti.Matrix([[ti.exp(e[0]), 0.0], [0.0, ti.exp(e[1])]]) @ V.transpose()
                    ls = la * e.sum()
                    stress = U @ ti.Matrix([[2 * mu * e[0] + ls, 0.0], [0.0, 2 * mu * e[1] + ls]]) @ U.transpose()
                else:
                    Jv = 1.0
                    for d in ti.static(range(2)):
                        ns = sig[d, d]
                        if mat[p] == 2:
                            ns = ti.min(ti.max(sig[d, d], 1 - 2.5e-2), 1 + 4.5e-3)
                        Jp[p] *= sig[d, d] / ns
                        sig[d, d] = ns
                        Jv *= ns
                    if mat[p] == 0:
                        F[p] = ti.Matrix.identity(ti.f32, 2) * ti.sqrt(Jv)
                    elif mat[p] == 2:
                        F[p] = U @ sig @ V.transpose()
                    stress = 2 * mu * (F[p] - U @ V.transpose()) @ F[p].transpose() + \
                        ti.Matrix.identity(ti.f32, 2) * la * Jv * (Jv - 1)
                A = (-dt * vol * 4 / dx ** 2) * stress + mass * C[p]
                scatter(gv, gm, b, f, w, dx, mass, mass * v[p], A)
            for i, j in gm:
                if gm[i, j] > 0:
                    gv[i, j] /= gm[i, j]
                    gv[i, j][1] -= dt * 50
                    walls(gv, i, j, res, res, 3, 0)
            for p in range(n):
                b, f, w = stencil(x[p], dx)
                nv, nC = gather(gv, b, f, w, dx)
                v[p], C[p] = nv, nC
                x[p] += dt * nv

        return reset, substep, n

    scenes = []
    r, s = water_scene(8192, 128)
    scenes.append(("water128", 8192, r, s, 600))
    r, s = water_scene(32768, 256)
    scenes.append(("water256", 32768, r, s, 200))
    r, s, n = mixed_scene()
    scenes.append(("mixed", n, r, s, 400))

    rows = []
    for name, n, reset, substep, steps in scenes:
        times = []
        for _ in range(args.runs):
            reset()
            for _ in range(20):  # compile and warm up
                substep()
            ti.sync()
            t0 = time.perf_counter()
            for _ in range(steps):
                substep()
            ti.sync()
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        mpss = n * steps / t * 1e-6
        version = ".".join(str(v) for v in ti.__version__)
        print(f"taichi {version} {name:9s} {n:6d} p  threads {args.threads}  {mpss:8.2f} M particle-substeps/s")
        rows.append([f"taichi-{name}", n, args.threads, steps, f"{t:.6f}", f"{mpss:.4f}"])
    new = not os.path.exists(args.csv)
    with open(args.csv, "a", newline="") as fh:
        wr = csv.writer(fh)
        if new:
            wr.writerow(["scene", "particles", "threads", "substeps", "seconds", "mpss"])
        wr.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
