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
#include <stdlib.h>
#include <string.h>

static int world_threads(const mpmWorld *w) { return w->def.threads > 0 ? w->def.threads : omp_get_max_threads(); }

#if defined(__SSE2__)
#include <emmintrin.h>
#define MPM_SSE 1
#endif

/* ---- step scratch: sparse blocks, the parallel sort -------------------------------
 * The grid is row-major nx*ny nodes, seen as MPM_BLOCK x MPM_BLOCK blocks. After
 * each sort the blocks that hold particles ("occupied") and their 8 neighbours
 * ("active") are listed: a particle drifts at most 2 cells from its block before
 * the next sort and its stencil reaches 1 node further, so every node it can touch
 * lies in the 3x3 blocks around its own. Only active blocks are cleared, updated
 * and read; every other node stays zero (a block leaving the active set is zeroed
 * once), so the grid's cost follows the occupied blocks, not the domain. */
#define NFLOAT 12
struct mpmStepScratch {
    int nkeys;
    int *occ;             /* occupied blocks by color: occ[occ_start[c] .. occ_start[c+1]) */
    int occ_start[5];
    int *active;          /* active blocks, ascending */
    int nactive;
    uint8_t *flag;        /* per block: bit 0 = active */
    int *hist;            /* hist_threads * nkeys: per-thread histograms of the sort */
    int hist_threads;
    /* spare particle arrays: the sort gathers into these and swaps them with w->p's */
    double *x, *y;
    float *f[NFLOAT];
    uint8_t *mat;
};

void mpm__step_free(mpmWorld *w) {
    mpmStepScratch *s = w->ss;
    if (!s) return;
    free(s->occ); free(s->active); free(s->flag); free(s->hist);
    free(s->x); free(s->y); free(s->mat);
    for (int k = 0; k < NFLOAT; k++) free(s->f[k]);
    free(s);
    w->ss = NULL;
}

int mpm__step_alloc(mpmWorld *w) {
    mpmStepScratch *s = calloc(1, sizeof *s);
    if (!s) return MPM_ERR_NOMEM;
    w->ss = s;
    size_t cap = (size_t)w->p.capacity;
    s->nkeys = w->nbands * w->nbx;
    s->occ = malloc(sizeof(int) * (size_t)s->nkeys);
    s->active = malloc(sizeof(int) * (size_t)s->nkeys);
    s->flag = calloc((size_t)s->nkeys, 1);
    s->hist = malloc(sizeof(int) * (size_t)s->nkeys);
    s->hist_threads = 1;
    s->x = malloc(sizeof(double) * cap);
    s->y = malloc(sizeof(double) * cap);
    s->mat = malloc(cap);
    int ok = s->occ && s->active && s->flag && s->hist && s->x && s->y && s->mat;
    for (int k = 0; k < NFLOAT; k++) ok &= (s->f[k] = malloc(sizeof(float) * cap)) != NULL;
    if (!ok) {
        mpm__step_free(w);
        return MPM_ERR_NOMEM;
    }
    return MPM_OK;
}

static void zero_block(mpmWorld *w, int k) {
    int bx = k % w->nbx, by = k / w->nbx;
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    int x1 = x0 + MPM_BLOCK < w->nx ? x0 + MPM_BLOCK : w->nx, y1 = y0 + MPM_BLOCK < w->ny ? y0 + MPM_BLOCK : w->ny;
    for (int y = y0; y < y1; y++) memset(w->grid + (size_t)y * w->nx + x0, 0, sizeof(mpmGridNode) * (size_t)(x1 - x0));
}

/* Rebuild the occupied and active block lists from the sort's block offsets. */
static void update_blocks(mpmWorld *w) {
    mpmStepScratch *s = w->ss;
    const int *start = w->block_count;
    int nk = s->nkeys, nbx = w->nbx, nby = w->nbands;
    for (int a = 0; a < s->nactive; a++) s->flag[s->active[a]] = 2; /* was active */
    int ncol[4] = {0, 0, 0, 0};
    for (int k = 0; k < nk; k++) {
        if (start[k + 1] == start[k]) continue;
        int bx = k % nbx, by = k / nbx;
        ncol[(bx & 1) | ((by & 1) << 1)]++;
        for (int y = by - 1; y <= by + 1; y++)
            for (int x = bx - 1; x <= bx + 1; x++)
                if (x >= 0 && y >= 0 && x < nbx && y < nby) s->flag[y * nbx + x] |= 1;
    }
    s->nactive = 0;
    for (int k = 0; k < nk; k++) {
        if (s->flag[k] & 1) s->active[s->nactive++] = k;
        else if (s->flag[k] == 2) zero_block(w, k);
        s->flag[k] &= 1;
    }
    s->occ_start[0] = 0;
    for (int c = 0; c < 4; c++) s->occ_start[c + 1] = s->occ_start[c] + ncol[c];
    int fill[4] = {s->occ_start[0], s->occ_start[1], s->occ_start[2], s->occ_start[3]};
    for (int k = 0; k < nk; k++) {
        if (start[k + 1] == start[k]) continue;
        int bx = k % nbx, by = k / nbx;
        s->occ[fill[(bx & 1) | ((by & 1) << 1)]++] = k;
    }
}

/* ---- particle order ------------------------------------------------------------
 * Particles are kept in a stable counting sort by 8x8-cell block, row of blocks
 * major. Two blocks of the same color (block x and y parity) are two blocks
 * apart, and never scatter to the same grid node while particles have drifted
 * less than 3 cells since the sort, so stage_p2g scatters the four colors one
 * after the other, each color's blocks in parallel: no atomics, and every node
 * sums its contributions in one fixed order, so the result is bit-identical for
 * any thread count. The sort itself runs in parallel: per-thread histograms of
 * contiguous particle ranges, merged in thread order, give exactly the serial
 * stable order for any thread count. */

static inline int particle_key(const mpmWorld *w, double x, double y) {
    int cx = (int)(x * (double)w->inv_dx), cy = (int)(y * (double)w->inv_dx);
    return (cy / MPM_BLOCK) * w->nbx + cx / MPM_BLOCK;
}

void mpm__sort_particles(mpmWorld *w) {
    mpmParticles *p = &w->p;
    mpmStepScratch *s = w->ss;
    int n = p->count, nkeys = s->nkeys;
    int nt = n < 8192 ? 1 : world_threads(w);
    if (nt > s->hist_threads) {
        int *h = realloc(s->hist, sizeof(int) * (size_t)nkeys * (size_t)nt);
        if (h) {
            s->hist = h;
            s->hist_threads = nt;
        } else {
            nt = s->hist_threads;
        }
    }
    int *start = w->block_count;
    float *src[NFLOAT] = {p->vx, p->vy, p->c00, p->c01, p->c10, p->c11, p->f00, p->f01, p->f10, p->f11, p->j, p->vol};
#pragma omp parallel num_threads(nt)
    {
        int T = omp_get_num_threads(), t = omp_get_thread_num();
        int lo = (int)((long long)n * t / T), hi = (int)((long long)n * (t + 1) / T);
        int *h = s->hist + (size_t)t * nkeys;
        memset(h, 0, sizeof(int) * (size_t)nkeys);
        for (int i = lo; i < hi; i++) {
            int k = particle_key(w, p->x[i], p->y[i]);
            w->key[i] = k;
            h[k]++;
        }
#pragma omp barrier
#pragma omp single
        {
            int run = 0;
            for (int k = 0; k < nkeys; k++) {
                start[k] = run;
                for (int u = 0; u < T; u++) {
                    int *c = s->hist + (size_t)u * nkeys + k;
                    int v = *c;
                    *c = run;
                    run += v;
                }
            }
            start[nkeys] = run;
        }
        for (int i = lo; i < hi; i++) w->perm[h[w->key[i]]++] = i; /* perm[new] = old, stable */
#pragma omp barrier
#pragma omp for schedule(static)
        for (int i = 0; i < n; i++) {
            int o = w->perm[i];
            s->x[i] = p->x[o];
            s->y[i] = p->y[o];
            for (int k = 0; k < NFLOAT; k++) s->f[k][i] = src[k][o];
            s->mat[i] = p->mat[o];
        }
    }
    /* swap the sorted copies in */
    double *d = p->x; p->x = s->x; s->x = d;
    d = p->y; p->y = s->y; s->y = d;
    uint8_t *m = p->mat; p->mat = s->mat; s->mat = m;
    float **f[NFLOAT] = {&p->vx, &p->vy, &p->c00, &p->c01, &p->c10, &p->c11,
                         &p->f00, &p->f01, &p->f10, &p->f11, &p->j, &p->vol};
    for (int k = 0; k < NFLOAT; k++) {
        float *t = *f[k];
        *f[k] = s->f[k];
        s->f[k] = t;
    }
    update_blocks(w);
    w->drift = 0.0f;
}

/* ---- 1. particles to grid ------------------------------------------------------ */

static void p2g_particle(mpmWorld *w, int i, float dt) {
    const mpmParticles *p = &w->p;
    const float dx = w->dx, inv_dx = w->inv_dx;
    mpmStencil st;
    mpm__stencil(p->x[i], p->y[i], inv_dx, &st);
    const int bx = st.bx, by = st.by;
    const float fx = st.fx, fy = st.fy, *wx = st.wx, *wy = st.wy;
    int id = p->mat[i];
    const mpmMaterialDef *md = &w->def.materials[id];
    float mass = p->vol[i] * md->density;
    float tau[4];
    if (md->model == MPM_MODEL_FLUID && md->viscosity == 0.0f) {
        /* inviscid fluid, as in mpm__stress (mpm__fluid_tau): no F, no SVD */
        float J = p->j[i];
        tau[0] = tau[3] = mpm__fluid_tau(w->cache[id].lambda, J);
        tau[1] = tau[2] = 0.0f;
    } else {
        mpm__stress(w, i, tau);
    }
    /* MLS-MPM fuses the stress divergence into the affine momentum (Hu et al.
     * 2018, eq. 29): A = -dt V0 M^-1 tau + m C, with M^-1 = 4/dx^2 for quadratic
     * B-splines, so node momentum gains w (m v + A (x_i - x_p)). */
    float s = -dt * p->vol[i] * 4.0f * inv_dx * inv_dx;
    float a00 = s * tau[0] + mass * p->c00[i], a01 = s * tau[1] + mass * p->c01[i];
    float a10 = s * tau[2] + mass * p->c10[i], a11 = s * tau[3] + mass * p->c11[i];
    float mvx = mass * p->vx[i], mvy = mass * p->vy[i];
    float mmu = mass * md->wall_friction;
#ifdef MPM_SSE
    /* one node = {m, px, py, mu}: node += w (Q + dxp Dx + dy Dy), 4 lanes at once */
    const __m128 Q = _mm_setr_ps(mass, mvx, mvy, mmu), Dx = _mm_setr_ps(0.0f, a00, a10, 0.0f),
                 Dy = _mm_setr_ps(0.0f, a01, a11, 0.0f);
    __m128 E[3];
    for (int a = 0; a < 3; a++) E[a] = _mm_add_ps(Q, _mm_mul_ps(_mm_set1_ps(((float)a - fx) * dx), Dx));
    for (int b = 0; b < 3; b++) {
        __m128 dy = _mm_set1_ps(((float)b - fy) * dx);
        float *row = (float *)(w->grid + (size_t)(by + b) * w->nx + bx);
        for (int a = 0; a < 3; a++) {
            __m128 c = _mm_mul_ps(_mm_set1_ps(wx[a] * wy[b]), _mm_add_ps(E[a], _mm_mul_ps(dy, Dy)));
            _mm_storeu_ps(row + 4 * a, _mm_add_ps(_mm_loadu_ps(row + 4 * a), c));
        }
    }
#else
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
#endif
}

void mpm__stage_p2g(mpmWorld *w, float dt) {
    if (w->drift > 2.0f) mpm__sort_particles(w);
    mpmStepScratch *s = w->ss;
    int nt = world_threads(w);
    if (w->p.count < 2048) nt = 1;
#pragma omp parallel num_threads(nt)
    {
#pragma omp for schedule(static)
        for (int a = 0; a < s->nactive; a++) zero_block(w, s->active[a]);
        for (int color = 0; color < 4; color++) {
#pragma omp for schedule(dynamic, 1)
            for (int o = s->occ_start[color]; o < s->occ_start[color + 1]; o++) {
                int k = s->occ[o];
                for (int i = w->block_count[k]; i < w->block_count[k + 1]; i++) p2g_particle(w, i, dt);
            }
        }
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
    const mpmStepScratch *s = w->ss;
    int bad = 0, nt = world_threads(w);
    if (w->p.count < 2048) nt = 1;
#pragma omp parallel for num_threads(nt) reduction(+ : bad) schedule(static)
    for (int q = 0; q < s->nactive; q++) {
        int k = s->active[q], bx = k % w->nbx, by = k / w->nbx;
        int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
        int x1 = x0 + MPM_BLOCK < w->nx ? x0 + MPM_BLOCK : w->nx, y1 = y0 + MPM_BLOCK < w->ny ? y0 + MPM_BLOCK : w->ny;
        for (int y = y0; y < y1; y++) {
            mpmGridNode *row = w->grid + (size_t)y * w->nx;
            for (int x = x0; x < x1; x++) {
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
    }
    return bad;
}

/* ---- 3. grid to particles ------------------------------------------------------- */

static void g2p(const mpmWorld *w, int i, float v[2], float C[4]) {
    const mpmParticles *p = &w->p;
    const float dx = w->dx, inv_dx = w->inv_dx;
    mpmStencil st;
    mpm__stencil(p->x[i], p->y[i], inv_dx, &st);
    const int bx = st.bx, by = st.by;
    const float fx = st.fx, fy = st.fy, *wx = st.wx, *wy = st.wy;
    float vx, vy, b00, b01, b10, b11;
#ifdef MPM_SSE
    /* lanes {m, vx, vy, mu}: sum w u, w u dxp and w u dy over the 3x3 nodes */
    __m128 sv = _mm_setzero_ps(), sx = _mm_setzero_ps(), sy = _mm_setzero_ps();
    __m128 dxv[3];
    for (int a = 0; a < 3; a++) dxv[a] = _mm_set1_ps(((float)a - fx) * dx);
    for (int b = 0; b < 3; b++) {
        __m128 dy = _mm_set1_ps(((float)b - fy) * dx);
        const float *row = (const float *)(w->grid + (size_t)(by + b) * w->nx + bx);
        for (int a = 0; a < 3; a++) {
            __m128 u = _mm_mul_ps(_mm_set1_ps(wx[a] * wy[b]), _mm_loadu_ps(row + 4 * a));
            sv = _mm_add_ps(sv, u);
            sx = _mm_add_ps(sx, _mm_mul_ps(u, dxv[a]));
            sy = _mm_add_ps(sy, _mm_mul_ps(u, dy));
        }
    }
    float lv[4], lx[4], ly[4];
    _mm_storeu_ps(lv, sv);
    _mm_storeu_ps(lx, sx);
    _mm_storeu_ps(ly, sy);
    vx = lv[1]; vy = lv[2];
    b00 = lx[1]; b01 = ly[1];
    b10 = lx[2]; b11 = ly[2];
#else
    vx = vy = b00 = b01 = b10 = b11 = 0.0f;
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
#endif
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

static inline int cell_of(const mpmWorld *w, double x) { return (int)(x * (double)w->inv_dx); }

static void advect(mpmWorld *w, int i, float dt, float v[2]) {
    mpmParticles *p = &w->p;
    double x = p->x[i], y = p->y[i];
    double nx = x + (double)dt * v[0], ny = y + (double)dt * v[1];
    /* Fast path: a particle that stays in its cell (in double and in its float
     * rounding) cannot become blocked, since its current cell is free. */
    if (cell_of(w, nx) == cell_of(w, x) && cell_of(w, ny) == cell_of(w, y) &&
        cell_of(w, (float)nx) == cell_of(w, (float)x) && cell_of(w, (float)ny) == cell_of(w, (float)y)) {
        p->x[i] = nx;
        p->y[i] = ny;
        return;
    }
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
static int particle_update(mpmWorld *w, int i, int model, float dt, float v[2], const float C[4]) {
    mpmParticles *p = &w->p;
    advect(w, i, dt, v);
    p->vx[i] = v[0]; p->vy[i] = v[1];
    p->c00[i] = C[0]; p->c01[i] = C[1]; p->c10[i] = C[2]; p->c11[i] = C[3];
    if (model == MPM_MODEL_FLUID) {
        /* dJ/dt = J div v, with div v = tr C: a fluid needs no F. */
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
    if (model == MPM_MODEL_SNOW || model == MPM_MODEL_SAND) mpm__plasticity(w, i);
    return 0;
}

/* Largest particle speed and wave speed. The wave speed of a particle depends
 * only on its material and, monotonically, on its j field (mpm__wave_speed_j),
 * so its maximum over the particles is reached at the smallest or the largest j
 * of some material: tracking those extremes gives exactly the per-particle max. */
typedef struct Extremes {
    float v2;
    float jlo[MPM_MAX_MATERIALS], jhi[MPM_MAX_MATERIALS];
} Extremes;

static void extremes_init(Extremes *e) {
    e->v2 = 0.0f;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        e->jlo[m] = INFINITY;
        e->jhi[m] = -INFINITY;
    }
}

static inline void extremes_add(Extremes *e, int m, float v2, float j) {
    if (v2 > e->v2) e->v2 = v2;
    if (j < e->jlo[m]) e->jlo[m] = j;
    if (j > e->jhi[m]) e->jhi[m] = j;
}

static void extremes_merge(Extremes *into, const Extremes *e) {
    if (e->v2 > into->v2) into->v2 = e->v2;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        if (e->jlo[m] < into->jlo[m]) into->jlo[m] = e->jlo[m];
        if (e->jhi[m] > into->jhi[m]) into->jhi[m] = e->jhi[m];
    }
}

static void extremes_speeds(const mpmWorld *w, const Extremes *e, float *vmax, float *cmax) {
    float c = 0.0f;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        if (!(e->jlo[m] <= e->jhi[m])) continue; /* no particle of this material */
        c = fmaxf(c, mpm__wave_speed_j(w, m, e->jlo[m]));
        c = fmaxf(c, mpm__wave_speed_j(w, m, e->jhi[m]));
    }
    *vmax = sqrtf(e->v2);
    *cmax = c;
}

/* Stages 3 and 4 over every particle. Returns the count of particles whose
 * deformation would have become non-finite; *vmax and *cmax get the largest
 * speed and wave speed for the next substep's CFL bound. */
static int stage_g2p_update(mpmWorld *w, float dt, float *vmax, float *cmax) {
    int bad = 0, n = w->p.count, nt = world_threads(w);
    if (n < 2048) nt = 1;
    uint8_t model[MPM_MAX_MATERIALS];
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) model[m] = (uint8_t)w->def.materials[m].model;
    Extremes all;
    extremes_init(&all);
#pragma omp parallel num_threads(nt) reduction(+ : bad)
    {
        Extremes e;
        extremes_init(&e);
#pragma omp for schedule(dynamic, 512) nowait
        for (int i = 0; i < n; i++) {
            float v[2], C[4];
            int m = w->p.mat[i];
            g2p(w, i, v, C);
            bad += particle_update(w, i, model[m], dt, v, C);
            extremes_add(&e, m, v[0] * v[0] + v[1] * v[1], w->p.j[i]);
        }
#pragma omp critical(mpm_extremes)
        extremes_merge(&all, &e);
    }
    extremes_speeds(w, &all, vmax, cmax);
    return bad;
}

/* ---- substep control ---------------------------------------------------------------- */

static void speeds(const mpmWorld *w, float *vmax, float *cmax) {
    const mpmParticles *p = &w->p;
    int n = p->count, nt = n < 8192 ? 1 : world_threads(w);
    Extremes all;
    extremes_init(&all);
#pragma omp parallel num_threads(nt)
    {
        Extremes e;
        extremes_init(&e);
#pragma omp for schedule(static) nowait
        for (int i = 0; i < n; i++) extremes_add(&e, p->mat[i], p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i], p->j[i]);
#pragma omp critical(mpm_extremes)
        extremes_merge(&all, &e);
    }
    extremes_speeds(w, &all, vmax, cmax);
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
