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

/* Scatter the particles of block k into tile o, its origin (ox, oy): zero
 * only what the tile's last scatter touched, and track what this one touches,
 * so that the merge reads only those nodes. A block's particles mostly lie in
 * its own cells (nodes -1 .. 8 of the 16), so this skips most of the margin
 * that the neighbours' merges would otherwise read, often from the other
 * core's cache. Marks the tile done for epoch ep. */
static void scatter_tile(mpmWorld *w, const mpmMaterialTable *t, int k, int o, float dt, unsigned ep) {
    mpmStepScratch *s = w->ss;
    int ox = (k % w->nbx) * MPM_BLOCK - MPM_TILE_ORIGIN, oy = (k / w->nbx) * MPM_BLOCK - MPM_TILE_ORIGIN;
    float *tile = s->tiles + (size_t)o * MPM_TILE_FLOATS;
    uint8_t *tb = s->mark[o].box;
    for (int y = tb[2]; y < tb[3]; y++)
        memset(tile + 4 * ((size_t)y * MPM_TILE + tb[0]), 0, sizeof(float) * 4 * (size_t)(tb[1] - tb[0]));
    int box[4];
    s->kern->p2g_block(w, t, w->block_count[k], w->block_count[k + 1], dt, tile, ox, oy, box);
    for (int q = 0; q < 4; q++) tb[q] = (uint8_t)box[q];
    __atomic_store_n(&s->mark[o].ep, ep, __ATOMIC_RELEASE); /* after the tile and its box */
}

/* Stage 1a: every awake occupied block scatters its particles into its own tile
 * (this thread's blocks: see partition) and marks it done for epoch ep. No
 * barrier follows: the grid update of a block waits only for the tiles that
 * cover it (mpm__p2g_gather), so a thread that finishes its scatter early
 * starts on its grid blocks instead of idling. */
void mpm__p2g_scatter(mpmWorld *w, const mpmMaterialTable *t, float dt, unsigned ep, mpmTally *tally) {
    mpmStepScratch *s = w->ss;
    const int me = omp_get_thread_num(), T = omp_get_num_threads();
    const double t0 = omp_get_wtime();
    double done = 0.0, stolen = 0.0;
    /* After the lists were rebuilt, the frozen tiles of the sleeping blocks
     * next to awake ones: their particles are at rest (v = C = 0), so a
     * scatter of one second gives their mass and their stress impulse per
     * second, which the gathers scale by each substep's length (sleep.h).
     * Dealt out by index before any claim: a gather waits for them. */
    if (s->frozen_ep == ep)
        for (int j = me; j < s->nfrozen; j += T) scatter_tile(w, t, s->frozen[j], s->nocc + j, 1.0f, ep);
    for (int o0, o1, got, from; (got = mpm__next_chunk(s, me, MPM_PHASE_SCATTER, 1, &o0, &o1, &from));) {
        for (int o = o0; o < o1; o++) {
            done += s->base_occ[o];
            if (got == 2) stolen += s->base_occ[o];
            scatter_tile(w, t, s->occ[o], o, dt, ep);
        }
    }
    tally->busy += omp_get_wtime() - t0;
    tally->done += done;
    tally->stolen += stolen;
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
        if (sort_now) mpm__sort_team(w, w->drift, ep);
        if (!w->ss->nomem) mpm__p2g_scatter(w, &t, dt, ep, &tally);
#pragma omp barrier
        const mpmStepScratch *s = w->ss;
        const int me = omp_get_thread_num();
        for (int a = s->share[me].act0; !s->nomem && a < s->share[me + 1].act0; a++) {
            int k = s->active[a], r[4];
            mpm__zero_block(w, k); /* the merge writes only the nodes that have mass */
            mpm__p2g_gather(w, k, ep, dt, (float *)(w->grid + (size_t)(k / w->nbx) * MPM_BLOCK * w->nx + (size_t)(k % w->nbx) * MPM_BLOCK),
                            (size_t)w->nx, r);
        }
    }
    w->ss->epoch++;
}
