/* The MLS-MPM substep (Hu et al. 2018, "A Moving Least Squares Material Point
 * Method with Displacement Discontinuity and Two-Way Rigid Body Coupling"),
 * in its four stages:
 *
 *   1. mpm__stage_p2g          particles to grid: mass, momentum with the affine
 *                           matrix C and the MLS stress term (eq. 29)
 *   2. stage_grid_update    momentum to velocity, gravity, solid boundaries
 *   3. g2p                  grid to particles: velocity and C (APIC, eq. 8-10)
 *   4. particle_update      position, F (or J), plasticity, wall contact
 *
 * plus the substep controller mpm_world_step that picks each substep from the
 * CFL bound. Stages 3 and 4 run in one pass over the particles (each particle's
 * update needs only its own g2p result), which saves a sweep of memory.
 *
 * Quadratic B-splines; grid node (i, j) sits at the centre of cell (i, j). A
 * particle at x (metres) has base node floor(x/dx - 1) and the 3x3 nodes
 * base + (0..2); its offset to node base+a is (a - fx) dx with
 * fx = x/dx - 0.5 - base in [0.5, 1.5).
 */
#include "internal.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>

static int world_threads(const mpmWorld *w) { return w->def.threads > 0 ? w->def.threads : omp_get_max_threads(); }

/* ---- particle order ------------------------------------------------------------
 * Particles are kept in a stable counting sort by 8x8-cell block, row of blocks
 * ("band") major. Two bands two apart never scatter to the same grid node while
 * particles have drifted less than 3 cells since the sort, so stage_p2g scatters
 * all even bands in parallel, then all odd bands: no atomics, and every node
 * sums its contributions in one fixed order, so the result is bit-identical for
 * any thread count. */

void mpm__sort_particles(mpmWorld *w) {
    mpmParticles *p = &w->p;
    int n = p->count, nkeys = w->nbands * w->nbx;
    int *cnt = w->block_count;
    memset(cnt, 0, sizeof(int) * ((size_t)nkeys + 1));
    for (int i = 0; i < n; i++) {
        int cx = (int)(p->x[i] * (double)w->inv_dx), cy = (int)(p->y[i] * (double)w->inv_dx);
        int k = (cy / MPM_BAND) * w->nbx + cx / MPM_BAND;
        w->key[i] = k;
        cnt[k + 1]++;
    }
    for (int k = 0; k < nkeys; k++) cnt[k + 1] += cnt[k];
    for (int b = 0; b <= w->nbands; b++) w->band_start[b] = cnt[b < w->nbands ? b * w->nbx : nkeys];
    for (int i = 0; i < n; i++) w->perm[cnt[w->key[i]]++] = i; /* perm[new] = old, stable */
    double *d[] = {p->x, p->y};
    for (size_t a = 0; a < 2; a++) {
        for (int i = 0; i < n; i++) w->scratch[i] = d[a][w->perm[i]];
        memcpy(d[a], w->scratch, sizeof(double) * (size_t)n);
    }
    float *f[] = {p->vx, p->vy, p->c00, p->c01, p->c10, p->c11, p->f00, p->f01, p->f10, p->f11, p->j, p->vol};
    for (size_t a = 0; a < sizeof f / sizeof f[0]; a++) {
        float *t = (float *)w->scratch;
        for (int i = 0; i < n; i++) t[i] = f[a][w->perm[i]];
        memcpy(f[a], t, sizeof(float) * (size_t)n);
    }
    uint8_t *m = (uint8_t *)w->scratch;
    for (int i = 0; i < n; i++) m[i] = p->mat[w->perm[i]];
    memcpy(p->mat, m, (size_t)n);
    w->drift = 0.0f;
}

/* ---- 1. particles to grid ------------------------------------------------------ */

static void p2g_particle(mpmWorld *w, int i, float dt) {
    const mpmParticles *p = &w->p;
    const float dx = w->dx, inv_dx = w->inv_dx;
    double gx = p->x[i] * (double)inv_dx, gy = p->y[i] * (double)inv_dx;
    int bx = (int)(gx - 1.0), by = (int)(gy - 1.0);
    float fx = (float)(gx - 0.5 - bx), fy = (float)(gy - 0.5 - by);
    float wx[3], wy[3];
    mpm__weights(fx, wx);
    mpm__weights(fy, wy);
    float mass = p->vol[i] * w->def.materials[p->mat[i]].density;
    float tau[4];
    mpm__stress(w, i, tau);
    /* MLS-MPM fuses the stress divergence into the affine momentum (Hu et al.
     * 2018, eq. 29): A = -dt V0 M^-1 tau + m C, with M^-1 = 4/dx^2 for quadratic
     * B-splines, so node momentum gains w (m v + A (x_i - x_p)). */
    float s = -dt * p->vol[i] * 4.0f * inv_dx * inv_dx;
    float a00 = s * tau[0] + mass * p->c00[i], a01 = s * tau[1] + mass * p->c01[i];
    float a10 = s * tau[2] + mass * p->c10[i], a11 = s * tau[3] + mass * p->c11[i];
    float mvx = mass * p->vx[i], mvy = mass * p->vy[i];
    float mmu = mass * w->def.materials[p->mat[i]].wall_friction;
    for (int b = 0; b < 3; b++) {
        float dy = ((float)b - fy) * dx;
        mpmGridNode *row = w->grid + (size_t)(by + b) * w->nx + bx;
        for (int a = 0; a < 3; a++) {
            float dxp = ((float)a - fx) * dx;
            float wt = wx[a] * wy[b];
            row[a].m += wt * mass;
            row[a].px += wt * (mvx + a00 * dxp + a01 * dy);
            row[a].py += wt * (mvy + a10 * dxp + a11 * dy);
            row[a].mu += wt * mmu;
        }
    }
}

void mpm__stage_p2g(mpmWorld *w, float dt) {
    if (w->drift > 2.0f) mpm__sort_particles(w);
    memset(w->grid, 0, sizeof(mpmGridNode) * (size_t)w->nx * (size_t)w->ny);
    int nt = world_threads(w);
    for (int color = 0; color < 2; color++) {
#pragma omp parallel for num_threads(nt) schedule(dynamic, 1)
        for (int b = color; b < w->nbands; b += 2)
            for (int i = w->band_start[b]; i < w->band_start[b + 1]; i++) p2g_particle(w, i, dt);
    }
}

/* ---- 2. grid update ---------------------------------------------------------------- */

/* Boundary condition at a solid node with outward normal n (n = 0: inside the
 * solid or a thin wall: sticky). */
static void boundary(const mpmWorld *w, float n0, float n1, float mu, float *vx, float *vy) {
    if (w->def.boundary == MPM_BOUNDARY_STICKY || (n0 == 0.0f && n1 == 0.0f)) {
        *vx = *vy = 0.0f;
        return;
    }
    float vn = *vx * n0 + *vy * n1;
    if (w->def.boundary == MPM_BOUNDARY_SLIP || vn < 0.0f) {
        float tx = *vx - vn * n0, ty = *vy - vn * n1;
        if (w->def.boundary == MPM_BOUNDARY_SEPARATE && mu > 0.0f) {
            /* Coulomb: the tangential speed drops by mu |vn|, and not past zero. */
            float vt = sqrtf(tx * tx + ty * ty);
            float k = vt > 0.0f ? fmaxf(0.0f, 1.0f + mu * vn / vt) : 0.0f;
            tx *= k;
            ty *= k;
        }
        *vx = tx;
        *vy = ty;
    }
}

static int stage_grid_update(mpmWorld *w, float dt) {
    const float gx = dt * w->def.gravity[0], gy = dt * w->def.gravity[1];
    int bad = 0, nt = world_threads(w);
#pragma omp parallel for num_threads(nt) reduction(+ : bad) schedule(static)
    for (int y = 0; y < w->ny; y++) {
        mpmGridNode *row = w->grid + (size_t)y * w->nx;
        for (int x = 0; x < w->nx; x++) {
            mpmGridNode *g = row + x;
            if (g->m <= 0.0f) continue;
            float vx = g->px / g->m + gx, vy = g->py / g->m + gy;
            size_t id = (size_t)y * w->nx + x;
            if (w->solid[id] || w->normal[2 * id] != 0.0f || w->normal[2 * id + 1] != 0.0f)
                boundary(w, w->normal[2 * id], w->normal[2 * id + 1], w->def.friction + g->mu / g->m, &vx, &vy);
            bad += !(mpm__finite(vx) && mpm__finite(vy));
            g->px = vx;
            g->py = vy;
        }
    }
    return bad;
}

/* ---- 3. grid to particles ------------------------------------------------------- */

static void g2p(const mpmWorld *w, int i, float v[2], float C[4]) {
    const mpmParticles *p = &w->p;
    const float dx = w->dx, inv_dx = w->inv_dx;
    double gx = p->x[i] * (double)inv_dx, gy = p->y[i] * (double)inv_dx;
    int bx = (int)(gx - 1.0), by = (int)(gy - 1.0);
    float fx = (float)(gx - 0.5 - bx), fy = (float)(gy - 0.5 - by);
    float wx[3], wy[3];
    mpm__weights(fx, wx);
    mpm__weights(fy, wy);
    float vx = 0, vy = 0, b00 = 0, b01 = 0, b10 = 0, b11 = 0;
    for (int b = 0; b < 3; b++) {
        float dy = ((float)b - fy) * dx;
        const mpmGridNode *row = w->grid + (size_t)(by + b) * w->nx + bx;
        for (int a = 0; a < 3; a++) {
            float dxp = ((float)a - fx) * dx;
            float wt = wx[a] * wy[b];
            float ux = wt * row[a].px, uy = wt * row[a].py;
            vx += ux;
            vy += uy;
            b00 += ux * dxp; b01 += ux * dy;
            b10 += uy * dxp; b11 += uy * dy;
        }
    }
    /* APIC: C = B D^-1 with D^-1 = 4/dx^2 (Jiang et al. 2015, eq. 10). */
    float k = 4.0f * inv_dx * inv_dx;
    v[0] = vx; v[1] = vy;
    C[0] = k * b00; C[1] = k * b01; C[2] = k * b10; C[3] = k * b11;
}

/* ---- 4. particle update ---------------------------------------------------------- */

/* Move particle i by dt v, never into a solid cell: a blocked axis is dropped
 * (the particle slides along the wall) and its velocity component zeroed. The
 * corner test stops a diagonal step between two solid cells. Since the CFL
 * bound keeps a step below one cell, nothing tunnels through a one-cell wall. */
/* A position is blocked if it, or its float rounding (what the API reports),
 * lies in a solid cell: a particle just below a wall must not be reported
 * on it. */
static int blocked(const mpmWorld *w, double x, double y) {
    return mpm__cell_solid(w, x, y) || mpm__cell_solid(w, (float)x, (float)y);
}

static void advect(mpmWorld *w, int i, float dt, float v[2]) {
    mpmParticles *p = &w->p;
    double x = p->x[i], y = p->y[i];
    double nx = x + (double)dt * v[0], ny = y + (double)dt * v[1];
    if (!blocked(w, nx, ny) && !(blocked(w, nx, y) && blocked(w, x, ny))) {
        p->x[i] = nx;
        p->y[i] = ny;
        return;
    }
    if (!blocked(w, nx, y)) {
        p->x[i] = nx;
        v[1] = 0.0f;
    } else if (!blocked(w, x, ny)) {
        p->y[i] = ny;
        v[0] = 0.0f;
    } else {
        v[0] = v[1] = 0.0f;
    }
}

/* Returns 1 if the new F or J was not finite (then the old one is kept). */
static int particle_update(mpmWorld *w, int i, float dt, float v[2], const float C[4]) {
    mpmParticles *p = &w->p;
    advect(w, i, dt, v);
    p->vx[i] = v[0]; p->vy[i] = v[1];
    p->c00[i] = C[0]; p->c01[i] = C[1]; p->c10[i] = C[2]; p->c11[i] = C[3];
    if (w->def.materials[p->mat[i]].model == MPM_MODEL_FLUID) {
        /* dJ/dt = J div v, with div v = tr C. */
        float J = p->j[i] * (1.0f + dt * (C[0] + C[3]));
        if (!(mpm__finite(J) && J > 0.0f)) return 1;
        p->j[i] = J;
        return 0;
    }
    /* F^{n+1} = (I + dt C) F^n (Hu et al. 2018, eq. 17 with grad v = C). */
    float a00 = 1.0f + dt * C[0], a01 = dt * C[1], a10 = dt * C[2], a11 = 1.0f + dt * C[3];
    float f00 = a00 * p->f00[i] + a01 * p->f10[i], f01 = a00 * p->f01[i] + a01 * p->f11[i];
    float f10 = a10 * p->f00[i] + a11 * p->f10[i], f11 = a10 * p->f01[i] + a11 * p->f11[i];
    if (!(mpm__finite(f00) && mpm__finite(f01) && mpm__finite(f10) && mpm__finite(f11))) return 1;
    p->f00[i] = f00; p->f01[i] = f01; p->f10[i] = f10; p->f11[i] = f11;
    mpm__plasticity(w, i);
    return 0;
}

/* Stages 3 and 4 over every particle. Returns the count of particles whose
 * deformation would have become non-finite; *vmax and *cmax get the largest
 * speed and wave speed for the next substep's CFL bound. */
static int stage_g2p_update(mpmWorld *w, float dt, float *vmax, float *cmax) {
    int bad = 0, n = w->p.count, nt = world_threads(w);
    float v2max = 0.0f, cm = 0.0f;
#pragma omp parallel for num_threads(nt) reduction(+ : bad) reduction(max : v2max, cm) schedule(static)
    for (int i = 0; i < n; i++) {
        float v[2], C[4];
        g2p(w, i, v, C);
        bad += particle_update(w, i, dt, v, C);
        v2max = fmaxf(v2max, v[0] * v[0] + v[1] * v[1]);
        cm = fmaxf(cm, mpm__wave_speed(w, i));
    }
    *vmax = sqrtf(v2max);
    *cmax = cm;
    return bad;
}

/* ---- substep control ---------------------------------------------------------------- */

static void speeds(const mpmWorld *w, float *vmax, float *cmax) {
    float v2 = 0.0f, c = 0.0f;
    for (int i = 0; i < w->p.count; i++) {
        v2 = fmaxf(v2, w->p.vx[i] * w->p.vx[i] + w->p.vy[i] * w->p.vy[i]);
        c = fmaxf(c, mpm__wave_speed(w, i));
    }
    *vmax = sqrtf(v2);
    *cmax = c;
}

/* CFL bound of explicit MPM: information may cross at most cfl of a cell per
 * substep, carried by the material (|v|) or by its elastic waves (c), cf. Sun,
 * Shinar & Schroeder 2020 and Fang et al. 2018. */
static float stable_dt(const mpmWorld *w, float vmax, float cmax) {
    float s = vmax + cmax;
    float dt = s > 0.0f ? w->def.cfl * w->dx / s : w->def.max_substep;
    return fminf(dt, w->def.max_substep);
}

float mpm_world_stable_substep(const mpmWorld *w) {
    if (!w) return 0.0f;
    float vmax, cmax;
    speeds(w, &vmax, &cmax);
    return stable_dt(w, vmax, cmax);
}

int mpm_world_step(mpmWorld *w, float dt) {
    if (!w) return MPM_ERR_NULL;
    if (!mpm__finite(dt) || dt <= 0.0f) return mpm__fail(w, MPM_ERR_INVALID, "dt must be finite and > 0 (got %g)", (double)dt);
    w->stats.substeps = 0;
    if (w->p.count == 0) {
        w->stats.time += dt;
        mpm__ok(w);
        return 0;
    }
    float vmax, cmax;
    speeds(w, &vmax, &cmax);
    double need = ceil((double)dt / (double)stable_dt(w, vmax, cmax));
    if (need > (double)w->def.max_substeps)
        return mpm__fail(w, MPM_ERR_UNSTABLE, "step of %g s needs %.0f substeps (speed %g m/s, wave speed %g m/s), over max_substeps %d",
                         (double)dt, need, (double)vmax, (double)cmax, w->def.max_substeps);
    double left = dt;
    int taken = 0, status = MPM_OK;
    while (left > 0.0) {
        /* Equal substeps over what is left, each within the current bound. */
        double h0 = stable_dt(w, vmax, cmax);
        double k = ceil(left / h0);
        float h = (float)(left / k);
        if (taken >= w->def.max_substeps) {
            status = mpm__fail(w, MPM_ERR_UNSTABLE, "max_substeps %d reached with %g s of the step left (speed %g m/s)",
                               w->def.max_substeps, left, (double)vmax);
            break;
        }
        mpm__stage_p2g(w, h);
        int bad = stage_grid_update(w, h);
        if (bad) {
            status = mpm__fail(w, MPM_ERR_UNSTABLE, "grid velocity not finite at %d nodes; particles left unchanged", bad);
            break;
        }
        bad = stage_g2p_update(w, h, &vmax, &cmax);
        w->drift += vmax * h * w->inv_dx;
        taken++;
        w->stats.total_substeps++;
        w->stats.time += h;
        w->stats.last_substep = h;
        left = k > 1.0 ? left - h : 0.0;
        if (bad) {
            status = mpm__fail(w, MPM_ERR_UNSTABLE, "deformation of %d particles would overflow; kept their previous F/J", bad);
            break;
        }
    }
    w->stats.substeps = taken;
    mpm__refresh_stats(w);
    if (status != MPM_OK) return status;
    mpm__ok(w);
    return taken;
}
