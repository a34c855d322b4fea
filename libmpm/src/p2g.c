/* Stage 1, particles to grid, on the team: every occupied block scatters its
 * particles into its own tile (the kernel, p2g_batch.c), and each active
 * block gathers the tiles that cover it. The gather of a block runs at the
 * start of its grid update (grid.c), so that a block waits only for the
 * tiles that cover it, not for the whole scatter (see scratch.h for the
 * tiles and why the sums do not depend on the threads). */
#include "p2g.h"
#include "scratch.h"
#include "sort.h"
#include "step.h"

#include <omp.h>
#include <string.h>

/* Stage 1a: every occupied block scatters its particles into its own tile
 * (this thread's blocks: see partition) and marks it done for epoch ep. No
 * barrier follows: the grid update of a block waits only for the tiles that
 * cover it (mpm__p2g_gather), so a thread that finishes its scatter early
 * starts on its grid blocks instead of idling. */
void mpm__p2g_scatter(mpmWorld *w, const mpmMaterialTable *t, float dt, unsigned ep, mpmTally *tally) {
    mpmStepScratch *s = w->ss;
    const int me = omp_get_thread_num();
    const double t0 = omp_get_wtime();
    double done = 0.0, stolen = 0.0;
    for (int o0, o1, got, from; (got = mpm__next_chunk(s, me, MPM_PHASE_SCATTER, 1, &o0, &o1, &from));) {
        for (int o = o0; o < o1; o++) {
            int k = s->occ[o];
            done += s->base_occ[o];
            if (got == 2) stolen += s->base_occ[o];
            int ox = (k % w->nbx) * MPM_BLOCK - MPM_TILE_ORIGIN, oy = (k / w->nbx) * MPM_BLOCK - MPM_TILE_ORIGIN;
            float *tile = s->tiles + (size_t)o * MPM_TILE_FLOATS;
            /* Zero only what the tile's last scatter touched, and track what this
             * one touches: the merge then reads only those nodes. A block's
             * particles mostly lie in its own cells (nodes -1 .. 8 of the 16), so
             * this skips most of the margin that the neighbours' merges would
             * otherwise read, often from the other core's cache. */
            uint8_t *tb = s->mark[o].box;
            for (int y = tb[2]; y < tb[3]; y++)
                memset(tile + 4 * ((size_t)y * MPM_TILE + tb[0]), 0, sizeof(float) * 4 * (size_t)(tb[1] - tb[0]));
            int box[4];
            s->kern->p2g_block(w, t, w->block_count[k], w->block_count[k + 1], dt, tile, ox, oy, box);
            for (int q = 0; q < 4; q++) tb[q] = (uint8_t)box[q];
            __atomic_store_n(&s->mark[o].ep, ep, __ATOMIC_RELEASE); /* after the tile and its box */
        }
    }
    tally->busy += omp_get_wtime() - t0;
    tally->done += done;
    tally->stolen += stolen;
}

/* Stage 1b for active block k (the gather): its nodes = the sum of the tiles that cover it,
 * in a fixed order (neighbour blocks row by row), as {m, px, py, mu} per node
 * into out (the block's first node; rows ostride nodes apart). Only the nodes
 * some tile touched are written: they lie in the block-local rectangle
 * [r[0], r[1]) x [r[2], r[3]) it returns (empty if nothing reached the block);
 * every other node of the block has no mass. */
void mpm__p2g_gather(const mpmWorld *w, int k, unsigned ep, float *out, size_t ostride, int r[4]) {
    const mpmStepScratch *s = w->ss;
    int bx = k % w->nbx, by = k / w->nbx;
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    int x1 = x0 + MPM_BLOCK < w->nx ? x0 + MPM_BLOCK : w->nx, y1 = y0 + MPM_BLOCK < w->ny ? y0 + MPM_BLOCK : w->ny;
    int src[9][7], n = 0; /* each covering tile: o, its nodes in the block [xa, xb) x [ya, yb), its origin */
    r[0] = r[2] = MPM_BLOCK;
    r[1] = r[3] = 0;
    for (int ny = by - 1; ny <= by + 1; ny++) {
        for (int nx = bx - 1; nx <= bx + 1; nx++) {
            if (nx < 0 || ny < 0 || nx >= w->nbx || ny >= w->nbands) continue;
            int o = s->tile_of[ny * w->nbx + nx];
            if (o < 0) continue;
            /* Wait for the tile's scatter: it was claimed before this thread
             * left the scatter (every claim was taken), and a scatter waits
             * for nothing, so this ends. */
            for (int rounds = 0; __atomic_load_n(&s->mark[o].ep, __ATOMIC_ACQUIRE) != ep;) mpm__spin(&rounds, s->nap);
            const uint8_t *tb = s->mark[o].box; /* the tile is zero outside */
            int ox = nx * MPM_BLOCK - MPM_TILE_ORIGIN, oy = ny * MPM_BLOCK - MPM_TILE_ORIGIN;
            int xa = x0 > ox + tb[0] ? x0 : ox + tb[0], xb = x1 < ox + tb[1] ? x1 : ox + tb[1];
            int ya = y0 > oy + tb[2] ? y0 : oy + tb[2], yb = y1 < oy + tb[3] ? y1 : oy + tb[3];
            if (xa >= xb || ya >= yb) continue;
            int *q = src[n++];
            q[0] = o; q[1] = xa; q[2] = xb; q[3] = ya; q[4] = yb; q[5] = ox; q[6] = oy;
            if (xa - x0 < r[0]) r[0] = xa - x0;
            if (xb - x0 > r[1]) r[1] = xb - x0;
            if (ya - y0 < r[2]) r[2] = ya - y0;
            if (yb - y0 > r[3]) r[3] = yb - y0;
        }
    }
    for (int y = r[2]; y < r[3]; y++) memset(out + 4 * ((size_t)y * ostride + (size_t)r[0]), 0, sizeof(float) * 4 * (size_t)(r[1] - r[0]));
    for (int c = 0; c < n; c++) {
        const int *q = src[c], ox = q[5], oy = q[6];
        const float *tile = s->tiles + (size_t)q[0] * MPM_TILE_FLOATS;
        for (int y = q[3]; y < q[4]; y++) {
            float *g = out + 4 * ((size_t)(y - y0) * ostride + (size_t)(q[1] - x0));
            const float *tr = tile + 4 * ((size_t)(y - oy) * MPM_TILE + (size_t)(q[1] - ox));
            for (int j = 0; j < 4 * (q[2] - q[1]); j++) g[j] += tr[j];
        }
    }
}

/* Stage 1 alone, for the conservation tests: the merged mass and momentum
 * land in w->grid. */
void mpm__stage_p2g(mpmWorld *w, float dt) {
    mpmMaterialTable t;
    mpm__material_table(w, &t);
    int nt = mpm__sort_reserve(w, w->p.count < 2048 ? 1 : mpm__world_threads(w)), sort_now = w->drift > MPM_MAX_DRIFT;
#pragma omp parallel num_threads(nt)
    {
#pragma omp single
        if (!sort_now) {
            if (w->ss->split_for != omp_get_num_threads()) mpm__partition(w, omp_get_num_threads());
            mpm__claims_reset(w, omp_get_num_threads());
        }
        mpmTally tally = {0.0, 0.0, 0.0};
        const unsigned ep = w->ss->epoch + 1;
        if (sort_now) mpm__sort_team(w, w->drift);
        if (!w->ss->nomem) mpm__p2g_scatter(w, &t, dt, ep, &tally);
#pragma omp barrier
        const mpmStepScratch *s = w->ss;
        const int me = omp_get_thread_num();
        for (int a = s->share[me].act0; !s->nomem && a < s->share[me + 1].act0; a++) {
            int k = s->active[a], r[4];
            mpm__zero_block(w, k); /* the merge writes only the nodes that have mass */
            mpm__p2g_gather(w, k, ep, (float *)(w->grid + (size_t)(k / w->nbx) * MPM_BLOCK * w->nx + (size_t)(k % w->nbx) * MPM_BLOCK),
                            (size_t)w->nx, r);
        }
    }
    w->ss->epoch++;
}
