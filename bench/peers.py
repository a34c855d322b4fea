"""Peer benchmark (issue 6): the bench's water and mixed scenes in Taichi on the CPU.

    python bench/peers.py --threads 2 [--csv build/bench_peers.csv]

Written for this benchmark after the public mpm88 / mpm99 examples: the same
algorithm (MLS-MPM, quadratic B-splines, float32, dense 2D grid), the same
particle counts and grids as bench/bench.c, a fixed substep as in the examples.
Prints one line per scene (M particle-substeps/s, median of 3 runs) and appends
the rows to the CSV. Taichi has no thread-count-independent scatter: it uses
float atomics, so its results are not bit-reproducible across thread counts.
"""
import argparse
import csv
import os
import statistics
import sys
import time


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
    args = ap.parse_args()
    if args.compare:
        return compare(args.compare, args.csv)

    import taichi as ti

    ti.init(arch=ti.cpu, cpu_max_num_threads=args.threads, default_fp=ti.f32, offline_cache=True,
            log_level=ti.WARN)

    # The pieces both scenes share, as in mpm88/mpm99: quadratic B-spline
    # stencil, APIC scatter and gather, and mpm88's 3-cell wall clamp.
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
    def walls(gv: ti.template(), i, j, res):
        if i < 3 and gv[i, j][0] < 0: gv[i, j][0] = 0
        if i > res - 3 and gv[i, j][0] > 0: gv[i, j][0] = 0
        if j < 3 and gv[i, j][1] < 0: gv[i, j][1] = 0
        if j > res - 3 and gv[i, j][1] > 0: gv[i, j][1] = 0

    def water_scene(n, res):
        dx = 1.0 / res
        dt = 2e-4 * 128 / res
        vol = (0.5 * dx) ** 2
        rho = 1.0
        mass = vol * rho
        E = 400.0
        x = ti.Vector.field(2, ti.f32, n)
        v = ti.Vector.field(2, ti.f32, n)
        C = ti.Matrix.field(2, 2, ti.f32, n)
        J = ti.field(ti.f32, n)
        gv = ti.Vector.field(2, ti.f32, (res, res))
        gm = ti.field(ti.f32, (res, res))

        @ti.kernel
        def reset():
            for p in range(n):
                x[p] = [0.2 + 0.4 * ti.random(), 0.2 + 0.4 * ti.random()]
                v[p] = [0.0, -1.0]
                C[p] = ti.Matrix.zero(ti.f32, 2, 2)
                J[p] = 1.0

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
                gv[i, j][1] -= dt * 9.8
                walls(gv, i, j, res)
            for p in range(n):
                b, f, w = stencil(x[p], dx)
                nv, nC = gather(gv, b, f, w, dx)
                v[p] = nv
                x[p] += dt * nv
                J[p] *= 1.0 + dt * nC.trace()
                C[p] = nC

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
                    walls(gv, i, j, res)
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
