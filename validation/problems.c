/* The validation problems, each through the public API (mpm.h)
 * only. See docs/ACCURACY.md for the definitions of the metrics. */
#define _POSIX_C_SOURCE 199309L
#include "val.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include <time.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

double val_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

vcfg val_cfg(int res, float cfl, int ppc, int threads, int variant) {
    vcfg c;
    memset(&c, 0, sizeof c);
    c.res = res; c.cfl = cfl; c.ppc = ppc; c.threads = threads; c.variant = variant;
    return c;
}

static vres res_init(void) {
    vres r;
    memset(&r, 0, sizeof r);
    r.err = INFINITY;
    return r;
}

/* VAL_SLEEP=0 or 1 in the environment turns sleeping blocks off or on
 * (default: the library's, on), so that every problem runs both ways. */
static mpmWorld *make(mpmWorldDef *d) {
    const char *sleep = getenv("VAL_SLEEP");
    if (sleep) d->sleep = atoi(sleep) != 0;
    mpmWorld *w = NULL;
    int st = mpm_world_create(d, &w);
    if (st != MPM_OK) {
        fprintf(stderr, "world create failed: %s\n", mpm_status_string(st));
        return NULL;
    }
    return w;
}

/* step and account; returns 0 on success */
static int step(mpmWorld *w, float dt, vres *r) {
    int n = mpm_world_step(w, dt);
    if (n < 0) {
        fprintf(stderr, "step failed: %s: %s\n", mpm_status_string(n), mpm_world_last_error(w));
        return -1;
    }
    r->substeps += n;
    return 0;
}

static void finish(mpmWorld *w, vres *r, double t0) {
    r->wall = val_now() - t0;
    r->particles = mpm_particles_count(w, MPM_MASK_ALL);
    mpm_world_destroy(w);
}

/* ===================================================================== 1 ===
 * Free fall / projectile: a jelly block in free flight, stepped in equal
 * substeps h, must follow symplectic Euler's closed form
 *   x_n = x0 + v0 t + g t^2/2 + g t h/2,   t = n h.
 * Metric: the largest relative error of the displacement of the block's
 * centroid and of its bounding-box corner. Control: gravity off in the world. */
vres p1_free_fall(vcfg c) {
    vres r = res_init();
    mpmWorldDef d = mpm_world_default();
    int n = c.res > 0 ? c.res : 64;
    d.grid_width = d.grid_height = n;
    d.cell_size = 1.0f / (float)n;
    d.cfl = c.cfl;
    d.threads = c.threads;
    if (c.variant == V_CONTROL) d.gravity[1] = 0.0f;
    const double g = -9.81, v0x = 0.3, v0y = 1.0, T = 0.35;
    /* equal substeps just inside the CFL bound at the largest speed reached */
    double cw = sqrt((d.materials[MPM_JELLY].youngs_modulus * (1 - 0.3)) /
                     ((1 + 0.3) * (1 - 0.6) * d.materials[MPM_JELLY].density));
    double vend = sqrt(v0x * v0x + (v0y + g * T) * (v0y + g * T));
    double h = 0.999 * c.cfl * d.cell_size / (cw + vend + 0.5);
    int steps = (int)ceil(T / h);
    d.max_substep = (float)h;
    mpmWorld *w = make(&d);
    if (!w) return r;
    double t0 = val_now();
    int np = mpm_particles_fill_rect(w, MPM_JELLY, 0.2f, 0.55f, 0.3f, 0.65f, c.ppc, (float)v0x, (float)v0y, 5);
    float *x0 = malloc(sizeof(float) * 2 * (size_t)np), *x = malloc(sizeof(float) * 2 * (size_t)np);
    mpm_particles_get_positions(w, x0, np);
    float hf = (float)h;
    int fail = 0;
    for (int s = 0; s < steps && !fail; s++) fail = step(w, hf, &r);
    mpm_particles_get_positions(w, x, np);
    double t = (double)steps * (double)hf;
    double ex = v0x * t, ey = v0y * t + 0.5 * g * t * t + 0.5 * g * t * (double)hf;
    double sx0 = 0, sy0 = 0, sx = 0, sy = 0, mx0 = 1e9, my0 = 1e9, mx = 1e9, my = 1e9;
    for (int i = 0; i < np; i++) {
        sx0 += x0[2 * i]; sy0 += x0[2 * i + 1]; sx += x[2 * i]; sy += x[2 * i + 1];
        if (x0[2 * i] < mx0) mx0 = x0[2 * i];
        if (x0[2 * i + 1] < my0) my0 = x0[2 * i + 1];
        if (x[2 * i] < mx) mx = x[2 * i];
        if (x[2 * i + 1] < my) my = x[2 * i + 1];
    }
    double dxc = (sx - sx0) / np, dyc = (sy - sy0) / np;
    double e1 = fabs(dxc - ex) / fabs(ex), e2 = fabs(dyc - ey) / fabs(ey);
    double e3 = fabs((mx - mx0) - ex) / fabs(ex), e4 = fabs((my - my0) - ey) / fabs(ey);
    r.err = fmax(fmax(e1, e2), fmax(e3, e4));
    r.value = dyc;
    r.exact = ey;
    r.ok = !fail && r.substeps == steps;
    if (!r.ok) r.err = INFINITY;
    free(x0); free(x);
    finish(w, &r, t0);
    return r;
}

/* ===================================================================== 2 ===
 * Hydrostatic water column of height H on a slip floor between slip walls.
 * The fluid's Kirchhoff stress is tau = K (J - 1) I (mpm__fluid_tau), so its
 * Cauchy pressure is exactly p = -tau/J = K (1/J - 1). After the column has
 * settled (a viscous settling phase, then the time average over a window),
 * the base pressure is the least-squares line p(y) through the particles of
 * the lowest quarter of the column, evaluated at the floor. Exact: the weight
 * per width, rho g H. aux[0] = rms profile error against the exact weakly
 * compressible profile p = K (exp(rho0 g (y_s - y)/K) - 1) (dp/dy = -rho g with
 * rho = rho0 (1 + p/K)), relative to rho g H; the surface y_s sits at
 * (K/(rho0 g)) ln(1 + rho0 g H/K) above the floor. Control: gravity off. */
vres p2_hydrostatic(vcfg c) {
    vres r = res_init();
    const double H = 0.4, W = 0.2;
    double dx = H / c.res;
    mpmWorldDef d = mpm_world_default();
    d.cell_size = (float)dx;
    d.grid_width = (int)lround(W / dx) + 2;
    d.grid_height = (int)lround(H / dx) + 6;
    if (d.grid_width < 8) d.grid_width = 8;
    d.cfl = c.cfl;
    d.threads = c.threads;
    d.boundary = MPM_BOUNDARY_SLIP;
    d.capacity = d.grid_width * d.grid_height * c.ppc + 16;
    double g = 9.81;
    if (c.variant == V_CONTROL) d.gravity[1] = 0.0f;
    mpmMaterialDef water = d.materials[MPM_WATER];
    d.materials[MPM_WATER].viscosity = (float)(0.02 * water.density * dx * sqrt(water.bulk_modulus / water.density)); /* settling only */
    mpmWorld *w = make(&d);
    if (!w) return r;
    double t0 = val_now();
    double Wf = (d.grid_width - 2) * dx; /* fluid spans wall to wall */
    int np = mpm_particles_fill_rect(w, MPM_WATER, (float)dx, (float)dx, (float)(dx + Wf), (float)(dx + H), c.ppc,
                                     0, 0, 11);
    mpmStats st;
    mpm_world_get_stats(w, &st);
    double Hm = st.total_mass / (water.density * Wf); /* column height from its mass */
    double pex = water.density * g * Hm, K = water.bulk_modulus, rho = water.density;
    float *xy = malloc(sizeof(float) * 2 * (size_t)np), *J = malloc(sizeof(float) * (size_t)np);
    int fail = 0;
    /* load the column quasi-statically: gravity ramps smoothly from 0 over
     * 12 acoustic periods 4H/c (so the column hardly oscillates), with a
     * settling viscosity, then holds for 4 periods inviscid */
    const double Pac = 4.0 * H / sqrt(K / rho), ramp = 12 * Pac, hold = 4 * Pac, window = 4 * Pac;
    const double frame = Pac / 20;
    double gfull = d.gravity[1];
    for (double t = 0; t < ramp - 1e-9 && !fail; t += frame) {
        mpm_world_set_gravity(w, 0.0f, (float)(gfull * 0.5 * (1.0 - cos(M_PI * (t + frame) / ramp))));
        fail = step(w, (float)frame, &r);
    }
    mpm_world_set_material(w, MPM_WATER, &water); /* inviscid from here */
    for (double t = 0; t < hold - 1e-9 && !fail; t += frame) fail = step(w, (float)frame, &r);
    double pb_sum = 0, prof_sum = 0;
    int samples = 0;
    double ys = dx + K / (rho * g) * log1p(rho * g * Hm / K);
    for (double t = 0; t < window - 1e-9 && !fail; t += frame) {
        fail = step(w, (float)frame, &r);
        mpm_particles_get_positions(w, xy, np);
        mpm_particles_get_j(w, J, np);
        /* least-squares quadratic p(y) over every particle (the weakly
         * compressible profile is slightly convex), evaluated at the floor */
        double S[5] = {0}, Sp[3] = {0}, pr = 0;
        for (int i = 0; i < np; i++) {
            double y = xy[2 * i + 1] - dx, p = K * (1.0 / (double)J[i] - 1.0);
            double pe = (ys > y + dx) ? K * expm1(rho * g * (ys - y - dx) / K) : 0.0;
            pr += (p - pe) * (p - pe);
            double yk = 1;
            for (int q = 0; q < 5; q++) { S[q] += yk; if (q < 3) Sp[q] += yk * p; yk *= y; }
        }
        /* normal equations [S0 S1 S2; S1 S2 S3; S2 S3 S4] (c0 c1 c2) = Sp: Cramer for c0 */
        double M[3][3] = {{S[0], S[1], S[2]}, {S[1], S[2], S[3]}, {S[2], S[3], S[4]}};
        double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                     M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
        double d0 = Sp[0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (Sp[1] * M[2][2] - M[1][2] * Sp[2]) +
                    M[0][2] * (Sp[1] * M[2][1] - M[1][1] * Sp[2]);
        pb_sum += d0 / det;
        prof_sum += sqrt(pr / np);
        samples++;
    }
    double pb = pb_sum / samples;
    r.value = pb;
    r.exact = pex;
    r.err = fabs(pb - pex) / pex;
    r.aux[0] = prof_sum / samples / pex;
    r.ok = !fail;
    if (!r.ok) r.err = INFINITY;
    free(xy); free(J);
    finish(w, &r, t0);
    return r;
}

/* ===================================================================== 3 ===
 * Dam break against Martin & Moyce (1952): a water column a wide and 2a tall
 * against the left wall, a = 2.25 in = 0.05715 m as in the experiment.
 * Front: particles are binned in columns of width dx/2 from the wall; the
 * layer thickness of a column is the area of its particles (V0 J each)
 * over the column width. The front is the largest particle x in the last
 * column of the run of columns, continuous from the wall, whose thickness is
 * at least 2% of a. Metric: the largest relative error of Z = x_front/a
 * against the data for T = t sqrt(2g/a) in [1, 3.5] (data interpolated
 * linearly); aux[0] = late slope dZ/dT (least squares over T in [2, 3.5]),
 * aux[1] = the slope of the data over the same interval, aux[2] = the time
 * shift dT that minimises the error and aux[3] = the error after that shift.
 * Variants:
 *   V_REAL     column settled to hydrostatic J behind a gate (a one-cell solid
 *              wall at x = a, removed at t = 0), water K = 2e5 (the preset)
 *   V_CONTROL  the same with gravity at 1/4 (must fail the band)
 *   V_ALT1     mpm88-like: released at J = 1 (no hydrostatic start)
 *   V_ALT2     hydrostatic start, K x 10 (sound speed 45 m/s)
 *   V_ALT3     hydrostatic start, Coulomb friction 0.1 on the floor
 *   V_ALT4     hydrostatic start, K / 10 (sound speed 4.5 m/s)
 *   V_ALT5     hydrostatic start, sticky (no-slip) floor and walls
 */
static const double MM_A = 0.05715;
static double mmT[64], mmZ[64];
static int mmN = 0;

int mm_load(const char *path, double *T, double *Z, int max) {
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[512];
    int n = 0;
    while (fgets(line, sizeof line, f) && n < max) {
        double a, b;
        if (line[0] == '#') continue;
        if (sscanf(line, "%lf,%lf", &a, &b) == 2) { T[n] = a; Z[n] = b; n++; }
    }
    fclose(f);
    return n;
}

double mm_interp(const double *T, const double *Z, int n, double t) {
    if (t <= T[0]) return Z[0] + (Z[1] - Z[0]) * (t - T[0]) / (T[1] - T[0]);
    for (int i = 1; i < n; i++)
        if (t <= T[i]) return Z[i - 1] + (Z[i] - Z[i - 1]) * (t - T[i - 1]) / (T[i] - T[i - 1]);
    return Z[n - 1];
}

static const char *mm_path(void) {
    const char *p = getenv("MM_DATA");
    return p ? p : "validation/data/martin_moyce_1952.csv";
}

/* The front of the continuous layer (see the comment above): shared by
 * libmpm's run and the Taichi peer's dumps (dam_peer_load). */
double dam_front(const float *xy, const float *J, int np, double vol0, double dx, double a, double xwall) {
    double bw = 0.5 * dx;
    int nb = 4096;
    static double area[4096], xmax[4096];
    for (int b = 0; b < nb; b++) area[b] = 0, xmax[b] = 0;
    for (int i = 0; i < np; i++) {
        int b = (int)((xy[2 * i] - xwall) / bw);
        if (b < 0) b = 0;
        if (b >= nb) continue;
        area[b] += vol0 * J[i];
        if (xy[2 * i] > xmax[b]) xmax[b] = xy[2 * i];
    }
    double f = xwall;
    for (int b = 0; b < nb; b++) {
        if (area[b] / bw < 0.02 * a) break;
        f = xmax[b];
    }
    return f - xwall;
}

/* The metrics of a front series Zs at T = dT (k + 1), k < ns: see above. */
int dam_metrics(const double *Zs, int ns, double dT, vres *r) {
    if (!mmN) mmN = mm_load(mm_path(), mmT, mmZ, 64);
    if (mmN < 4) { fprintf(stderr, "cannot read %s\n", mm_path()); return -1; }
    double emax = 0, s1 = 0, st = 0, stt = 0, sz = 0, stz = 0, sd = 0, std_ = 0;
    for (int k = 0; k < ns; k++) {
        double T = dT * (k + 1), Zd = mm_interp(mmT, mmZ, mmN, T);
        if (T >= 1.0 - 1e-9 && T <= 3.5 + 1e-9) {
            double e = fabs(Zs[k] - Zd) / Zd;
            if (e > emax) { emax = e; r->value = Zs[k]; r->exact = Zd; }
        }
        if (T >= 2.0 - 1e-9 && T <= 3.5 + 1e-9) {
            s1 += 1; st += T; stt += T * T; sz += Zs[k]; stz += T * Zs[k]; sd += Zd; std_ += T * Zd;
        }
    }
    double den = s1 * stt - st * st;
    r->aux[0] = (s1 * stz - st * sz) / den;
    r->aux[1] = (s1 * std_ - st * sd) / den;
    /* best time shift: Z_sim(T) ~ Z_data(T + shift) */
    double best = 1e9, bshift = 0;
    for (double sh = -1.0; sh <= 1.0 + 1e-9; sh += 0.01) {
        double em = 0;
        for (int k = 0; k < ns; k++) {
            double T = dT * (k + 1);
            if (T < 1.0 - 1e-9 || T > 3.5 + 1e-9) continue;
            double Zd = mm_interp(mmT, mmZ, mmN, T + sh);
            double e = fabs(Zs[k] - Zd) / Zd;
            if (e > em) em = e;
        }
        if (em < best) { best = em; bshift = sh; }
    }
    r->aux[2] = bshift;
    r->aux[3] = best;
    r->nseries = ns < 128 ? ns : 128;
    for (int k = 0; k < r->nseries; k++) r->series[k] = Zs[k];
    r->err = emax;
    return 0;
}

vres p3_dam_break(vcfg c) {
    vres r = res_init();
    if (!mmN) mmN = mm_load(mm_path(), mmT, mmZ, 64);
    if (mmN < 4) { fprintf(stderr, "cannot read %s\n", mm_path()); return r; }
    const double a = MM_A, g = 9.81;
    double dx = a / c.res;
    mpmWorldDef d = mpm_world_default();
    d.cell_size = (float)dx;
    d.grid_width = (int)ceil(6.0 * c.res) + 2;
    d.grid_height = (int)ceil(2.6 * c.res) + 2;
    d.cfl = c.cfl;
    d.threads = c.threads;
    d.capacity = 2 * c.res * c.res * c.ppc + 64;
    mpmMaterialDef water = d.materials[MPM_WATER];
    if (c.variant == V_ALT2) water.bulk_modulus *= 10.0f;
    if (c.variant == V_ALT4) water.bulk_modulus /= 10.0f;
    if (c.variant == V_CONTROL) d.gravity[1] = (float)(-g / 4.0);
    if (c.variant == V_ALT5) d.boundary = MPM_BOUNDARY_STICKY;
    int hydro = c.variant != V_ALT1;
    d.materials[MPM_WATER] = water;
    if (hydro) d.materials[MPM_WATER].viscosity = 2.0f; /* settling only */
    mpmWorld *w = make(&d);
    if (!w) return r;
    double t0 = val_now();
    double xw = dx; /* the left wall's face (the border ring is one cell) */
    int np = mpm_particles_fill_rect(w, MPM_WATER, (float)xw, (float)dx, (float)(xw + a), (float)(dx + 2 * a), c.ppc,
                                     0, 0, 3);
    float *xy = malloc(sizeof(float) * 2 * (size_t)np), *J = malloc(sizeof(float) * (size_t)np);
    int fail = 0;
    if (hydro) {
        /* gate: the solid column of cells just right of the water */
        mpm_solid_set_rect(w, (float)(xw + a + 0.1 * dx), 0.0f, (float)(xw + a + 0.9 * dx), (float)(3 * a), 1,
                           MPM_SOLID_ANY);
        for (int k = 0; k < 60 && !fail; k++) fail = step(w, 0.005f, &r);
        mpm_world_set_material(w, MPM_WATER, &water);
        for (int k = 0; k < 10 && !fail; k++) fail = step(w, 0.002f, &r);
        mpm_solid_set_rect(w, (float)(xw + a + 0.1 * dx), 0.0f, (float)(xw + a + 0.9 * dx), (float)(3 * a), 0,
                           MPM_SOLID_ANY);
    }
    if (c.variant == V_ALT3) {
        water.wall_friction = 0.1f;
        mpm_world_set_material(w, MPM_WATER, &water);
    }
    double vol0 = dx * dx / c.ppc;
    double tscale = sqrt(2 * g / a); /* T = t tscale */
    double Tend = 3.6, dT = 0.05;
    int nfr = (int)lround(Tend / dT);
    double Ts[128], Zs[128] = {0};
    int ns = 0;
    for (int k = 1; k <= nfr && !fail; k++) {
        fail = step(w, (float)(dT / tscale), &r);
        mpm_particles_get_positions(w, xy, np);
        mpm_particles_get_j(w, J, np);
        Ts[ns] = k * dT;
        Zs[ns] = dam_front(xy, J, np, vol0, dx, a, xw) / a;
        if (c.verbose) fprintf(stderr, "T %.3f Z %.4f data %.4f\n", Ts[ns], Zs[ns], mm_interp(mmT, mmZ, mmN, Ts[ns]));
        ns++;
    }
    if (dam_metrics(Zs, ns, dT, &r)) fail = 1;
    r.ok = !fail && ns == nfr;
    if (!r.ok) r.err = INFINITY;
    free(xy); free(J);
    finish(w, &r, t0);
    return r;
}

/* The Taichi peer's dam break (bench/peers.py --dam-break): read one dump
 * of particle positions and J at T = dT (k + 1) and measure it with the same
 * dam_front and dam_metrics as libmpm's run; the wall time is the peer's own
 * (its header). Returns 0 on success. */
static unsigned long long rd_le(const unsigned char *p, int n) {
    unsigned long long v = 0;
    for (int k = n - 1; k >= 0; k--) v = (v << 8) | p[k];
    return v;
}
static double rd_f64(const unsigned char *p) {
    unsigned long long u = rd_le(p, 8);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}
int dam_peer_stride = 1;
int dam_peer_load(const char *path, vpeer *h, vres *r) {
    *r = res_init();
    memset(h, 0, sizeof *h);
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    unsigned char hd[8 + 6 * 4 + 11 * 8];
    if (fread(hd, 1, sizeof hd, f) != sizeof hd || memcmp(hd, "TIDAM01", 8) != 0) {
        fprintf(stderr, "%s: not a dam-break dump\n", path);
        fclose(f);
        return -1;
    }
    int iv[6];
    double dv[11];
    for (int k = 0; k < 6; k++) iv[k] = (int)(int32_t)(uint32_t)rd_le(hd + 8 + 4 * k, 4);
    for (int k = 0; k < 11; k++) dv[k] = rd_f64(hd + 32 + 8 * k);
    h->res = iv[0]; h->particles = iv[1]; h->frames = iv[2]; h->substeps = iv[3]; h->threads = iv[4]; h->run = iv[5];
    h->a = dv[0]; h->dx = dv[1]; h->xwall = dv[2]; h->vol0 = dv[3]; h->g = dv[4]; h->dT = dv[5];
    h->wall = dv[6]; h->load = dv[7]; h->E = dv[8]; h->ppc = dv[9]; h->dt = dv[10];
    int np = h->particles, nf = h->frames;
    if (np <= 0 || nf <= 0 || nf > 128 || !(h->a > 0) || !(h->dx > 0)) { fclose(f); return -1; }
    float *xy = malloc(sizeof(float) * 3 * (size_t)np), *J = xy + 2 * (size_t)np;
    unsigned char *raw = malloc(12 * (size_t)np);
    double Zs[128];
    int ns = 0;
    for (int k = 0; k < nf; k++) {
        if (fread(raw, 1, 12 * (size_t)np, f) != 12 * (size_t)np) break;
        for (size_t i = 0; i < 3 * (size_t)np; i++) {
            uint32_t u = (uint32_t)rd_le(raw + 4 * i, 4);
            memcpy(&xy[i], &u, sizeof u); /* xy then J, contiguous */
        }
        int m = np, st = dam_peer_stride > 1 ? dam_peer_stride : 1;
        if (st > 1) { /* investigation: every st-th particle, each standing for st particles' area */
            m = 0;
            for (int i = 0; i < np; i += st) { xy[2 * m] = xy[2 * i]; xy[2 * m + 1] = xy[2 * i + 1]; J[m] = J[i]; m++; }
        }
        Zs[ns++] = dam_front(xy, J, m, h->vol0 * np / m, h->dx, h->a, h->xwall) / h->a;
    }
    fclose(f);
    free(xy); free(raw);
    if (ns != nf || dam_metrics(Zs, ns, h->dT, r)) { r->err = INFINITY; return -1; }
    r->ok = 1;
    r->wall = h->wall;
    r->substeps = h->substeps;
    r->particles = np;
    return 0;
}

/* ===================================================================== 4 ===
 * Elastic bar, axial vibration, fixed-free: a bar of length L = 1 m and
 * height L/8 (at least 4 cells), nu = 0, E = 1e5 Pa, rho = 1000 kg/m^2
 * (c = 10 m/s), its left end against the left border with a sticky boundary,
 * clear of the floor and the ceiling, no gravity. It starts in its first mode,
 * v(x) = v0 sin(pi x / 2L), v0 = 1e-3 c. Period: from the zero crossings of
 * the total momentum over 3 periods; exact 4L/c. aux[0] = amplitude decay per
 * period (1 - ratio of successive momentum peaks). Particles on a regular
 * lattice of k x k per cell (V_ALT1: the library's jittered fill instead).
 * Control: E 4% too high. */
vres p4_bar(vcfg c) {
    vres r = res_init();
    const double L = 1.0, E = 1e5, rho = 1000.0, cw = sqrt(E / rho), P = 4 * L / cw;
    double dx = L / c.res;
    int hc = c.res / 8 < 4 ? 4 : c.res / 8;
    mpmWorldDef d = mpm_world_default();
    d.cell_size = (float)dx;
    d.grid_width = c.res + 8;
    d.grid_height = hc + 12;
    d.cfl = c.cfl;
    d.threads = c.threads;
    d.gravity[1] = 0.0f;
    d.boundary = MPM_BOUNDARY_STICKY;
    d.capacity = (c.res + 2) * (hc + 2) * (c.ppc + 8);
    /* no 1 ms cap: the CFL number (within the sampling frame P/300) sets the substep, so the CFL sweep sweeps */
    d.max_substep = (float)(P / 300.0);
    mpmMaterialDef m = mpm_material_jelly();
    m.youngs_modulus = (float)(c.variant == V_CONTROL ? 1.04 * E : E);
    m.poisson_ratio = 0.0f;
    m.density = (float)rho;
    d.materials[4] = m;
    mpmWorld *w = make(&d);
    if (!w) return r;
    double t0 = val_now();
    double x0 = dx, y0 = 6 * dx;
    int np = mpm_particles_fill_rect(w, 4, (float)x0, (float)y0, (float)(x0 + L), (float)(y0 + hc * dx), c.ppc, 0, 0, 7);
    size_t nalloc = (size_t)d.capacity + (size_t)np;
    float *xy = malloc(sizeof(float) * 2 * nalloc), *v = malloc(sizeof(float) * 2 * nalloc);
    mpm_particles_get_positions(w, xy, np);
    if (c.variant != V_ALT1) {
        /* a regular lattice of k x k particles per cell (k = round(sqrt(ppc))),
         * the classic MPM start; V_ALT1 keeps the library's jittered fill */
        int kq = (int)lround(sqrt((double)c.ppc));
        if (kq < 1) kq = 1;
        int nxq = c.res * kq, nyq = hc * kq;
        np = 0;
        for (int j = 0; j < nyq; j++)
            for (int i = 0; i < nxq; i++) {
                xy[2 * np] = (float)(x0 + (i + 0.5) * dx / kq);
                xy[2 * np + 1] = (float)(y0 + (j + 0.5) * dx / kq);
                np++;
            }
        c.ppc = kq * kq;
    }
    double v0 = 1e-3 * cw;
    for (int i = 0; i < np; i++) {
        v[2 * i] = (float)(v0 * sin(M_PI * (xy[2 * i] - x0) / (2 * L)));
        v[2 * i + 1] = 0;
    }
    mpm_particles_erase_rect(w, 0, 0, (float)(d.grid_width * dx), (float)(d.grid_height * dx), MPM_MASK_ALL);
    mpm_particles_add_with_volume(w, 4, np, xy, v, (float)(dx * dx / c.ppc));
    int fail = 0, nsamp = 300 * 3 + 1;
    double h = P / 300.0;
    double prev = 0, tprev = 0, cross[16], peaks[16], pk = 0;
    int nc = 0, npk = 0;
    for (int k = 0; k < nsamp && !fail; k++) {
        if (k > 0) fail = step(w, (float)h, &r);
        mpm_particles_get_velocities(w, v, np);
        double mom = 0;
        for (int i = 0; i < np; i++) mom += v[2 * i];
        double t = k * h;
        if (fabs(mom) > pk) pk = fabs(mom);
        if (k > 0 && ((prev > 0) != (mom > 0)) && nc < 16) {
            cross[nc++] = tprev + (t - tprev) * prev / (prev - mom);
            if (npk < 16) peaks[npk++] = pk;
            pk = 0;
        }
        prev = mom; tprev = t;
    }
    /* crossings at P/4, 3P/4, 5P/4 ...: period = 2 * mean spacing */
    double per = nc >= 2 ? 2.0 * (cross[nc - 1] - cross[0]) / (nc - 1) : 0;
    r.value = per;
    r.exact = P;
    r.err = fabs(per - P) / P;
    /* peaks[0] is the initial half-lobe; peaks k, k+2 are a period apart */
    r.aux[0] = npk >= 4 ? 1.0 - pow(peaks[npk - 1] / peaks[1], 2.0 / (npk - 2)) : NAN;
    r.ok = !fail && nc >= 4;
    if (!r.ok) r.err = INFINITY;
    free(xy); free(v);
    finish(w, &r, t0);
    return r;
}

/* ===================================================================== 5 ===
 * Sand angle of repose. The preset sand (phi = 30 deg, wall friction 0.6 on
 * the floor, separate boundary). The surface of the deposit is the layer
 * thickness of particle columns of width dx (area V0 J over the column
 * width); the slope angle is atan of the least-squares slope of that
 * thickness over the flank, walking in from the toe, where it lies between
 * 15% and 65% of the top (the mean of the 5 highest columns): the pour
 * leaves a rounded, flattened top under the source that is not a slope. aux[0] = the friction angle; value = the measured angle (deg).
 * Variants:
 *   V_REAL     slow pour: grains rain from a narrow source onto the centre of
 *              the floor, the source kept a few cells above the top
 *   V_ALT1     collapse of a square column (0.2 m) against the left wall
 *   V_CONTROL  the slow pour onto a frictionless floor (wall_friction 0)
 *   V_ALT2     the slow pour with friction angle 40 deg (band against 40) */
static double flank_angle(const double *hgt, double bw, int from, int to, int dir) {
    /* robust top: the mean of the 5 highest columns of the range */
    double top5[5] = {0, 0, 0, 0, 0};
    int imax = from;
    double hm = 0;
    for (int b = from; b < to; b++) {
        double h = hgt[b];
        if (h > hm) { hm = h; imax = b; }
        for (int q = 0; q < 5; q++)
            if (h > top5[q]) { for (int z = 4; z > q; z--) top5[z] = top5[z - 1]; top5[q] = h; break; }
    }
    double hmax = (top5[0] + top5[1] + top5[2] + top5[3] + top5[4]) / 5.0;
    /* the flank: from the toe inward while the surface is below 65% of the top */
    double s1 = 0, sx = 0, sxx = 0, sy = 0, sxy = 0;
    int b = dir > 0 ? to - 1 : from, end = dir > 0 ? imax : imax;
    for (; dir > 0 ? b > end : b < end; b += dir > 0 ? -1 : 1) {
        double h = hgt[b];
        if (h > 0.65 * hmax) break;
        if (h < 0.15 * hmax) continue;
        double x = (b + 0.5) * bw;
        s1 += 1; sx += x; sxx += x * x; sy += h; sxy += x * h;
    }
    if (s1 < 3) return 0;
    double slope = (s1 * sxy - sx * sy) / (s1 * sxx - sx * sx);
    return atan(fabs(slope)) * 180.0 / M_PI;
}

vres p5_sand(vcfg c) {
    vres r = res_init();
    const double Lx = 1.0;
    double dx = Lx / c.res;
    mpmWorldDef d = mpm_world_default();
    d.cell_size = (float)dx;
    d.grid_width = c.res;
    d.grid_height = c.res / 2;
    d.cfl = c.cfl;
    d.threads = c.threads;
    d.capacity = c.res * c.res * c.ppc;
    mpmMaterialDef s = mpm_material_sand();
    if (c.variant == V_CONTROL) s.wall_friction = 0.0f;
    if (c.variant == V_ALT2) s.friction_angle = 40.0f;
    d.materials[MPM_SAND] = s;
    mpmWorld *w = make(&d);
    if (!w) return r;
    double t0 = val_now();
    int fail = 0;
    double frame = 0.01;
    int cap = d.capacity;
    float *xy = malloc(sizeof(float) * 2 * (size_t)cap), *J = malloc(sizeof(float) * (size_t)cap);
    float *J2 = malloc(sizeof(float) * 2 * (size_t)cap);
    int nb = d.grid_width;
    double *hgt = calloc((size_t)nb, sizeof(double));
    double vol0 = dx * dx / c.ppc;
    if (c.variant == V_ALT1) {
        mpm_particles_fill_rect(w, MPM_SAND, (float)dx, (float)dx, (float)(dx + 0.2), (float)(dx + 0.2), c.ppc, 0, 0, 9);
        for (int k = 0; k < 150 && !fail; k++) fail = step(w, (float)frame, &r);
    } else {
        /* pour: a stream 4 cells wide at the centre, its mouth 3 cells above the top,
         * falling at 0.3 m/s, until the pile is 0.15 m high */
        double xc = 0.5 * Lx, hw = 2 * dx, top = dx, target = 0.15;
        int k = 0;
        uint32_t seed = 1;
        /* at most 1.5x the rows a pile at the friction angle needs (the control never gets there) */
        int kmax = (int)(1.5 * target * target / tan(s.friction_angle * M_PI / 180.0) / (4 * dx * dx)) + 10;
        while (top < dx + target && k < kmax && !fail) {
            double y = top + 3 * dx;
            if (y + dx < (d.grid_height - 2) * dx)
                mpm_particles_fill_rect(w, MPM_SAND, (float)(xc - hw), (float)y, (float)(xc + hw), (float)(y + dx), c.ppc,
                                        0.0f, -0.3f, seed++);
            fail = step(w, (float)(dx / 0.3), &r); /* one row per cell fallen */
            int n = mpm_particles_get_positions(w, xy, cap);
            mpm_particles_get_velocities(w, J2, cap);
            top = dx; /* the top of the resting heap under the source */
            for (int i = 0; i < n; i++)
                if (fabs(xy[2 * i] - xc) < 3 * dx && xy[2 * i + 1] > top &&
                    J2[2 * i] * J2[2 * i] + J2[2 * i + 1] * J2[2 * i + 1] < 0.01f)
                    top = xy[2 * i + 1];
            k++;
        }
        for (int q = 0; q < 50 && !fail; q++) fail = step(w, (float)frame, &r);
    }
    int n = mpm_particles_get_positions(w, xy, cap);
    mpm_particles_get_j(w, J, cap);
    for (int i = 0; i < n; i++) {
        int b = (int)(xy[2 * i] / dx);
        if (b >= 0 && b < nb) hgt[b] += vol0 * J[i] / dx;
    }
    double ang;
    if (c.variant == V_ALT1) ang = flank_angle(hgt, dx, 1, nb - 1, +1);
    else {
        double al = flank_angle(hgt, dx, 1, nb / 2, -1), ar = flank_angle(hgt, dx, nb / 2, nb - 1, +1);
        r.aux[1] = al; r.aux[2] = ar;
        ang = 0.5 * (al + ar);
    }
    if (c.verbose)
        for (int b = 0; b < nb; b++) fprintf(stderr, "x %.4f h %.4f\n", (b + 0.5) * dx, hgt[b]);
    r.value = ang;
    r.exact = s.friction_angle;
    r.aux[0] = s.friction_angle;
    r.err = fabs(ang - s.friction_angle);
    r.ok = !fail;
    if (!r.ok) r.err = INFINITY;
    free(xy); free(J); free(J2); free(hgt);
    finish(w, &r, t0);
    return r;
}

/* ===================================================================== 6 ===
 * Two colliding elastic disks (Sulsky, Chen & Schreyer 1994): jelly disks of
 * radius 0.15 m (the library's jelly preset, E 1e5 Pa, nu 0.3) at (0.3, 0.3)
 * and (0.7, 0.7) m moving at (1, 1) and (-1, -1) m/s toward each other, no
 * gravity; run to 0.2 s (contact ~0.094 s, separation before 0.2 s, no wall
 * contact). Metric: the largest change of the total momentum over the run
 * relative to the momentum of one disk (err; the two jittered disks need not
 * hold exactly equal mass, so the change, not the total, is measured);
 * aux[0] = kinetic energy at 0.2 s / initial (the strain energy is not
 * exposed by the API: after separation it is the vibration energy left in
 * the disks); aux[2] = the smallest KE during contact / initial.
 * Control: gravity on (an external force: the system's momentum is not
 * conserved, so the drift must be far out of any conservation band). */
vres p6_disks(vcfg c) {
    vres r = res_init();
    const double Lx = 1.0;
    double dx = Lx / c.res;
    mpmWorldDef d = mpm_world_default();
    d.cell_size = (float)dx;
    d.grid_width = d.grid_height = c.res;
    d.cfl = c.cfl;
    d.threads = c.threads;
    d.gravity[1] = c.variant == V_CONTROL ? -9.81f : 0.0f;
    d.capacity = c.res * c.res * c.ppc;
    mpmWorld *w = make(&d);
    if (!w) return r;
    double t0 = val_now();
    const double rad = 0.15, v0 = 1.0;
    int n1 = mpm_particles_fill_circle(w, MPM_JELLY, 0.3f, 0.3f, (float)rad, c.ppc, (float)v0, (float)v0, 1);
    int n2 = mpm_particles_fill_circle(w, MPM_JELLY, 0.7f, 0.7f, (float)rad, c.ppc, (float)-v0, (float)-v0, 2);
    int np = n1 + n2;
    float *v = malloc(sizeof(float) * 2 * (size_t)np);
    mpmStats st;
    mpm_world_get_stats(w, &st);
    double ke0 = st.kinetic_energy, m1 = st.total_mass / 2, p1 = m1 * v0 * sqrt(2.0);
    double pmax = 0, kemin = ke0, px0 = 0, py0 = 0;
    int fail = 0;
    mpm_particles_get_velocities(w, v, np);
    for (int i = 0; i < np; i++) { px0 += v[2 * i]; py0 += v[2 * i + 1]; }
    /* contact at t ~ 0.094 s, separation by ~0.15 s; stop at 0.2 s, before the walls */
    for (int k = 0; k < 40 && !fail; k++) {
        fail = step(w, 0.005f, &r);
        mpm_particles_get_velocities(w, v, np);
        double px = -px0, py = -py0;
        mpmStats s2;
        mpm_world_get_stats(w, &s2);
        for (int i = 0; i < np; i++) { px += v[2 * i]; py += v[2 * i + 1]; }
        double pm = sqrt(px * px + py * py) * st.total_mass / np; /* equal particle masses */
        if (pm > pmax) pmax = pm;
        if (s2.kinetic_energy < kemin) kemin = s2.kinetic_energy;
    }
    mpm_world_get_stats(w, &st);
    r.err = pmax / p1;
    r.value = st.kinetic_energy / ke0;
    r.aux[0] = st.kinetic_energy / ke0;
    r.aux[2] = kemin / ke0;
    r.ok = !fail;
    free(v);
    finish(w, &r, t0);
    return r;
}

/* ===================================================================== 7 ===
 * Granular column collapse (Lube et al. 2005, J. Fluid Mech. 508, 175-199 and
 * PRE 72, 041301; Lajeunesse et al. 2005, Phys. Fluids 17, 103302): a column
 * of the sand preset, L0 wide (c.res cells of 2.5 mm) and H0 = a L0 tall,
 * against the left wall on the floor (both with the preset's wall friction
 * 0.6, separate boundary), released under gravity and run until it is at
 * rest: at least 4 tau (tau = sqrt(H0/g)), then until its kinetic energy is
 * below 1e-5 M g H0, at most 12 tau.
 * Front: particles are binned in columns one cell (dx) wide from the wall;
 * the layer thickness of a column is the area of its particles (V0 J each)
 * over the column width, smoothed as the mean over the column and its two
 * neighbours; walking out from the wall, the front Lf is the largest
 * particle x in the last column of the unbroken run of columns whose
 * smoothed thickness is at least max(dx/2, 0.02 L0). One particle is dx/12
 * thick in the smoothed measure, so a column needs about six particles
 * around it: spray, single grains and detached clumps never count, while a
 * deposit's thin toe, one or two particles thick, is not cut at the first
 * column that happens to hold one particle.
 * value = (Lf - L0)/L0; exact = Lube's law; aux[0] = the final height at the
 * wall H_f/L0 (the mean thickness of the first cell); aux[1] = the time to
 * rest / tau; aux[2] = the front of every particle (spray included) (x - L0)/L0;
 * aux[3] = the final kinetic energy / (M g H0); series[k] = the deposit's
 * thickness / L0 over x/L0 in [k/8, (k+1)/8) (nseries = 128).
 * Variants:
 *   V_REAL     released from rest (F = I, stress-free) at t = 0
 *   V_ALT1     released from its lithostatic stress: the column is loaded by
 *              gravity ramped over 10 acoustic periods behind a one-cell gate,
 *              on a frictionless floor and walls (uniaxial strain), then the
 *              gate is removed and the friction restored at t = 0
 *   V_CONTROL  the same column of water (released from rest): must fail
 *   V_ALT2     floor and wall friction 1.0 instead of 0.6
 *   V_ALT3     friction angle 35 deg instead of 30
 *   V_ALT4     rate-independent sand: the preset without its mu(I) rise
 *              (friction_delta 0)
 *   V_ALT5     rate-independent sand 10 times stiffer (E 3.5e6 Pa)
 * For investigations the environment overrides the sand's parameters:
 * COLLAPSE_E (Pa), COLLAPSE_DMU, COLLAPSE_I0, COLLAPSE_D (m). */
static double collapse_law(double a, double lin, double pw) {
    double p = pw * pow(a, 2.0 / 3.0), l = lin * a;
    return l < p ? l : p;
}
double collapse_lube(double a) { return collapse_law(a, 1.2, 1.9); }
double collapse_lajeunesse(double a) { return collapse_law(a, 1.8, 2.3); }

vres p7_collapse(vcfg c) {
    vres r = res_init();
    const double dx = 0.0025, g = 9.81, a = c.aspect > 0 ? c.aspect : 1.0;
    const int nL = c.res;
    const double L0 = nL * dx, H0 = a * L0, tau = sqrt(H0 / g);
    /* room for 1.6 x Lajeunesse's runout (water: it runs into the far wall) */
    int nx = (int)ceil(nL * (1.0 + 1.6 * collapse_lajeunesse(a))) + 8, ny = (int)ceil(nL * a) + 6;
    nx = (nx + 7) / 8 * 8;
    ny = (ny + 7) / 8 * 8;
    mpmWorldDef d = mpm_world_default();
    d.cell_size = (float)dx;
    d.grid_width = nx;
    d.grid_height = ny < 16 ? 16 : ny;
    d.cfl = c.cfl;
    d.threads = c.threads;
    d.capacity = (int)((double)nL * (nL * a + 2) * c.ppc) + 64;
    const int mat = c.variant == V_CONTROL ? MPM_WATER : MPM_SAND;
    mpmMaterialDef s = d.materials[mat];
    if (c.variant == V_ALT2) s.wall_friction = 1.0f;
    if (c.variant == V_ALT3) s.friction_angle = 35.0f;
    if (c.variant == V_ALT4 || c.variant == V_ALT5) s.friction_delta = 0.0f;
    if (c.variant == V_ALT5) s.youngs_modulus *= 10.0f;
    /* investigation only (val_explore): override the sand's E and mu(I) parameters */
    if (getenv("COLLAPSE_E")) s.youngs_modulus = (float)atof(getenv("COLLAPSE_E"));
    if (getenv("COLLAPSE_DMU")) s.friction_delta = (float)atof(getenv("COLLAPSE_DMU"));
    if (getenv("COLLAPSE_I0")) s.friction_i0 = (float)atof(getenv("COLLAPSE_I0"));
    if (getenv("COLLAPSE_D")) s.grain_diameter = (float)atof(getenv("COLLAPSE_D"));
    d.materials[mat] = s;
    mpmWorld *w = make(&d);
    if (!w) return r;
    double t0 = val_now();
    int np = mpm_particles_fill_rect(w, mat, (float)dx, (float)dx, (float)(dx + L0), (float)(dx + H0), c.ppc, 0, 0, 17);
    float *xy = malloc(sizeof(float) * 2 * (size_t)np), *J = malloc(sizeof(float) * (size_t)np);
    int fail = np <= 0;
    mpmStats st;
    mpm_world_get_stats(w, &st);
    const double M = st.total_mass, vol0 = dx * dx / c.ppc;
    if (c.variant == V_ALT1 && !fail) {
        /* lithostatic start: uniaxial strain behind a gate, no friction */
        mpmMaterialDef s0 = s;
        s0.wall_friction = 0.0f;
        mpm_world_set_material(w, mat, &s0);
        mpm_solid_set_rect(w, (float)(dx + L0 + 0.1 * dx), 0.0f, (float)(dx + L0 + 0.9 * dx), (float)(H0 + 4 * dx), 1,
                           MPM_SOLID_ANY);
        double cw = sqrt((s.youngs_modulus * (1 - s.poisson_ratio)) /
                         ((1 + s.poisson_ratio) * (1 - 2 * s.poisson_ratio) * s.density));
        double ramp = 10 * 4 * H0 / cw, fr = ramp / 100;
        for (int k = 0; k < 100 && !fail; k++) {
            mpm_world_set_gravity(w, 0.0f, (float)(-g * 0.5 * (1.0 - cos(M_PI * (k + 1) / 100.0))));
            fail = step(w, (float)fr, &r);
        }
        for (int k = 0; k < 20 && !fail; k++) fail = step(w, (float)fr, &r);
        mpm_world_set_material(w, mat, &s);
        mpm_solid_set_rect(w, (float)(dx + L0 + 0.1 * dx), 0.0f, (float)(dx + L0 + 0.9 * dx), (float)(H0 + 4 * dx), 0,
                           MPM_SOLID_ANY);
    }
    double t = 0, frame = tau / 20, ke = 0;
    while (!fail) {
        fail = step(w, (float)frame, &r);
        t += frame;
        mpm_world_get_stats(w, &st);
        ke = st.kinetic_energy / (M * g * H0);
        if (c.verbose) {
            /* investigation: the share of particles at the cone's tip (F a rotation: stress-free) */
            float *Fd = malloc(sizeof(float) * 4 * (size_t)np);
            int ntip = 0;
            mpm_particles_get_deformation(w, Fd, np);
            for (int i = 0; i < np; i++) {
                const float *f = Fd + 4 * i;
                double fro = (double)f[0] * f[0] + (double)f[1] * f[1] + (double)f[2] * f[2] + (double)f[3] * f[3];
                double det = (double)f[0] * f[3] - (double)f[1] * f[2];
                if (fabs(fro - 2.0) < 1e-5 && fabs(det - 1.0) < 1e-5) ntip++;
            }
            free(Fd);
            fprintf(stderr, "t/tau %.2f KE/MgH0 %.3g stress-free %.3f\n", t / tau, ke, (double)ntip / np);
        }
        if ((t >= 4 * tau && ke < 1e-5) || t >= 12 * tau) break;
    }
    mpm_particles_get_positions(w, xy, np);
    mpm_particles_get_j(w, J, np);
    const double bw = dx, thr = fmax(0.5 * dx, 0.02 * L0);
    int nb = nx;
    double *area = calloc((size_t)nb, sizeof(double)), *xmax = calloc((size_t)nb, sizeof(double));
    double xall = 0, jsum = 0;
    for (int i = 0; i < np; i++) jsum += J[i];
    if (c.verbose) {
        double *top = calloc((size_t)nx, sizeof(double)), ga = 0;
        for (int i = 0; i < np; i++) {
            int b = (int)((xy[2 * i] - dx) / dx);
            if (b >= 0 && b < nx && xy[2 * i + 1] - dx > top[b]) top[b] = xy[2 * i + 1] - dx;
        }
        for (int b = 0; b < nx; b++) ga += top[b] * dx;
        fprintf(stderr, "mean J of the deposit %.4f, area under the top surface / L0 H0 %.4f\n", jsum / np, ga / (L0 * H0));
        free(top);
    }
    for (int i = 0; i < np; i++) {
        double x = xy[2 * i] - dx;
        int b = (int)(x / bw);
        if (b < 0) b = 0;
        if (b >= nb) continue;
        area[b] += vol0 * J[i];
        if (x > xmax[b]) xmax[b] = x;
        if (x > xall) xall = x;
    }
    double front = 0;
    for (int b = 0; b < nb; b++) {
        double sm = (area[b] + (b > 0 ? area[b - 1] : area[b]) + (b + 1 < nb ? area[b + 1] : 0.0)) / (3.0 * bw);
        if (sm < thr) break;
        if (xmax[b] > front) front = xmax[b];
    }
    r.nseries = 128;
    for (int k = 0; k < 128; k++) {
        double s0 = 0;
        int m = 0;
        for (int b = 0; b < nb; b++) {
            double xc = (b + 0.5) * bw / L0;
            if (xc >= k / 8.0 && xc < (k + 1) / 8.0) { s0 += area[b] / bw; m++; }
        }
        r.series[k] = m ? s0 / m / L0 : 0.0;
    }
    r.value = (front - L0) / L0;
    r.exact = collapse_lube(a);
    r.aux[0] = area[0] / bw / L0;
    r.aux[1] = t / tau;
    r.aux[2] = (xall - L0) / L0;
    r.aux[3] = ke;
    double lo = 0.8 * collapse_lube(a), hi = 1.2 * collapse_lajeunesse(a);
    r.err = r.value < lo ? (lo - r.value) / lo : r.value > hi ? (r.value - hi) / hi : 0.0;
    r.ok = !fail;
    if (!r.ok) r.err = INFINITY;
    free(xy); free(J); free(area); free(xmax);
    finish(w, &r, t0);
    return r;
}
