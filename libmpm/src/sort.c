/* Particle order (see sort.h). The sort runs on the whole team: per-thread
 * histograms of contiguous particle ranges, merged in thread order, give
 * exactly the serial stable order for any thread count. */
#include "sort.h"
#include "materials.h"
#include "scratch.h"

#include <omp.h>
#include <stdlib.h>
#include <string.h>

/* Make room for the per-thread sort histograms of a team of nt threads;
 * returns the team size that fits. */
int mpm__sort_reserve(mpmWorld *w, int nt) {
    mpmStepScratch *s = w->ss;
    if (nt > MPM_MAX_THREADS_SPLIT) nt = MPM_MAX_THREADS_SPLIT;
    if (nt > s->hist_threads) {
        int *h = realloc(s->hist, mpm__bytes(mpm__bytes((size_t)s->nkeys, (size_t)nt), sizeof(int)));
        if (!h) return s->hist_threads;
        s->hist = h;
        float *wh = realloc(s->whist, mpm__bytes(mpm__bytes((size_t)s->nkeys, (size_t)nt), sizeof(float)));
        if (!wh) return s->hist_threads;
        s->whist = wh;
        mpmShare *sh = calloc((size_t)nt + 1, sizeof(mpmShare));
        if (!sh) return s->hist_threads;
        free(s->share);
        s->share = sh;
        s->split_for = 0;
        s->hist_threads = nt;
    }
    return nt;
}

/* The blocks a sort looks at, [r0, r1) x [r2, r3): while the particles have
 * moved less than a block since the last sort (the drift bound), each is at
 * most one block from the old occupied blocks' bounding box, so the box
 * grown by 2 blocks holds every block that is or was occupied or active;
 * otherwise (and after particles were added or removed) the whole domain.
 * So a sort's cost follows the occupied blocks, not the domain. */
void mpm__sort_region(const mpmWorld *w, float drift, int r[4]) {
    const mpmStepScratch *s = w->ss;
    if (s->nocc > 0 && drift < (float)MPM_BLOCK && !s->sort_outside) {
        r[0] = s->obox[0] - 2 > 0 ? s->obox[0] - 2 : 0;
        r[1] = s->obox[1] + 2 < w->nbx ? s->obox[1] + 2 : w->nbx;
        r[2] = s->obox[2] - 2 > 0 ? s->obox[2] - 2 : 0;
        r[3] = s->obox[3] + 2 < w->nbands ? s->obox[3] + 2 : w->nbands;
    } else {
        r[0] = r[2] = 0;
        r[1] = w->nbx;
        r[3] = w->nbands;
    }
}

/* The sort, called by every thread of the team (or outside a parallel region),
 * after the particles moved at most drift cells since the last. */
void mpm__sort_team(mpmWorld *w, float drift, unsigned ep) {
    mpmParticles *p = &w->p;
    mpmStepScratch *s = w->ss;
    int n = p->count, nkeys = s->nkeys, nbx = w->nbx;
    int *start = w->block_count;
    int T = omp_get_num_threads(), t = omp_get_thread_num();
    int lo = (int)((long long)n * t / T), hi = (int)((long long)n * (t + 1) / T);
    int *h = s->hist + (size_t)t * nkeys;
    float *wh = s->whist + (size_t)t * nkeys;
    float cost[MPM_MAX_MATERIALS];
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) cost[m] = mpm__model_traits(&w->def.materials[m]).cost;
    int r[4];
    /* a second pass only if the first found a particle outside its region
     * (never expected: a guard); mpm__sort_region then gives the whole domain */
    for (int pass = 0; pass < 2; pass++) {
        mpm__sort_region(w, drift, r); /* the same on every thread: reads only what the last sort left */
        for (int by = r[2]; by < r[3]; by++) {
            memset(h + by * nbx + r[0], 0, sizeof(int) * (size_t)(r[1] - r[0]));
            memset(wh + by * nbx + r[0], 0, sizeof(float) * (size_t)(r[1] - r[0]));
        }
        int out = 0;
        const double inv_dx = (double)w->inv_dx;
        const double *px = p->x, *py = p->y; /* hoisted: read through p each time, they compiled to gathers */
        int *key = w->key;
#pragma omp simd reduction(| : out)
        for (int i = lo; i < hi; i++) {
            int bx = (int)(px[i] * inv_dx) / MPM_BLOCK, by = (int)(py[i] * inv_dx) / MPM_BLOCK;
            out |= (bx < r[0]) | (bx >= r[1]) | (by < r[2]) | (by >= r[3]);
            key[i] = by * nbx + bx;
        }
        /* Counted run by run: the particles are still nearly in key order, and
         * a count kept in a register does not wait on its own store, as h[k]++
         * on the same k does particle after particle. */
        for (int i = lo, j; i < hi; i = j) {
            const int k = w->key[i];
            float c = 0.0f;
            for (j = i; j < hi && w->key[j] == k; j++) c += cost[p->mat[j]];
            h[k] += j - i;
            wh[k] += c;
        }
        if (out) __atomic_store_n(&s->sort_outside, 1, __ATOMIC_RELAXED);
        mpm__team_barrier(s, T);
        if (!__atomic_load_n(&s->sort_outside, __ATOMIC_RELAXED)) break;
    }
    if (t == 0) {
        /* per block and thread, in this order: the serial stable order */
        int run = 0;
        for (int by = r[2]; by < r[3]; by++) {
            for (int bx = r[0]; bx < r[1]; bx++) {
                int k = by * nbx + bx;
                start[k] = run;
                for (int u = 0; u < T; u++) {
                    int *c = s->hist + (size_t)u * nkeys + k;
                    int v = *c;
                    *c = run;
                    run += v;
                }
            }
            start[by * nbx + r[1]] = run; /* the end of the row's last block (or the next row's first) */
        }
        start[nkeys] = run;
        /* the new block lists and split now, so that each thread gathers the
         * particles of its own run into its own cache */
        mpm__update_blocks(w, r, ep);
        for (int q = 0; q < s->nocc + s->nsocc; q++) {
            const int k = q < s->nocc ? s->occ[q] : s->socc[q - s->nocc];
            double c = 0.0;
            for (int u = 0; u < T; u++) c += s->whist[(size_t)u * nkeys + k];
            s->kcost[k] = c;
        }
        for (int o = 0; o < s->nocc; o++) s->base_occ[o] = s->kcost[s->occ[o]];
        mpm__partition(w, T);
        mpm__claims_reset(w, T);
    }
    mpm__team_barrier(s, T);
    for (int i = lo, j; i < hi; i = j) { /* perm[new] = old, stable; run by run as above */
        const int k = w->key[i];
        int at = h[k];
        for (j = i; j < hi && w->key[j] == k; j++) w->perm[at++] = j;
        h[k] = at;
    }
    mpm__team_barrier(s, T);
#define MPM_FLOAT_ARRAY_(name, hashed) p->name,
    float *src[MPM_NFLOAT] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_ARRAY_)};
#undef MPM_FLOAT_ARRAY_
    /* each thread gathers from its run's first block to the next run's,
     * sleeping blocks between them included: every particle once */
    const int g0 = t == 0 ? 0 : start[s->share[t].key], g1 = t + 1 == T ? n : start[s->share[t + 1].key];
    for (int i = g0, n; i < g1; i += n) {
        /* mostly runs of particles that kept their order: copied as ranges */
        const int o = w->perm[i];
        for (n = 1; i + n < g1 && w->perm[i + n] == o + n;) n++;
        if (n >= 8) {
            memcpy(s->x + i, p->x + o, sizeof(double) * (size_t)n);
            memcpy(s->y + i, p->y + o, sizeof(double) * (size_t)n);
            for (int k = 0; k < MPM_NFLOAT; k++) memcpy(s->f[k] + i, src[k] + o, sizeof(float) * (size_t)n);
            memcpy(s->mat + i, p->mat + o, (size_t)n);
            memcpy(s->id + i, p->id + o, sizeof(uint32_t) * (size_t)n);
            continue;
        }
        for (int a = 0; a < n; a++) {
            s->x[i + a] = p->x[o + a];
            s->y[i + a] = p->y[o + a];
            for (int k = 0; k < MPM_NFLOAT; k++) s->f[k][i + a] = src[k][o + a];
            s->mat[i + a] = p->mat[o + a];
            s->id[i + a] = p->id[o + a];
        }
    }
    mpm__team_barrier(s, T);
    /* swap the sorted copies in */
    if (t == 0) {
        double *d = p->x; p->x = s->x; s->x = d;
        d = p->y; p->y = s->y; s->y = d;
        uint8_t *m = p->mat; p->mat = s->mat; s->mat = m;
        uint32_t *id = p->id; p->id = s->id; s->id = id;
#define MPM_FLOAT_LANE_(name, hashed) &p->name,
        float **f[MPM_NFLOAT] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_LANE_)};
#undef MPM_FLOAT_LANE_
        for (int k = 0; k < MPM_NFLOAT; k++) {
            float *tmp = *f[k];
            *f[k] = s->f[k];
            s->f[k] = tmp;
        }
        s->sort_outside = 0;
        w->drift = 0.0f;
    }
    mpm__team_barrier(s, T);
}
