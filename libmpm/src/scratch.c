/* The step's state (see scratch.h): its allocation with a world, and the
 * sparse block lists every sort rebuilds. */
#include "scratch.h"
#include "step.h"

#include <stdlib.h>
#include <string.h>

/* Fresh tiles hold garbage: mark them as touched everywhere, so that their
 * first scatter zeroes them whole, and as holding epoch 0, which no substep
 * uses. */
static void marks_fresh(mpmTileMark *mark, int from, int to) {
    for (int o = from; o < to; o++) {
        mark[o].ep = 0;
        mark[o].box[0] = mark[o].box[2] = 0;
        mark[o].box[1] = mark[o].box[3] = MPM_TILE;
    }
}

/* Free a world's step state (mpm_world_destroy). */
void mpm__step_free(mpmWorld *w) {
    mpmStepScratch *s = w->ss;
    if (!s) return;
    free(s->occ); free(s->tile_of); free(s->share); free(s->cost); free(s->base_occ); free(s->tiles); free(s->mark); free(s->active); free(s->flag); free(s->hist); free(s->whist); free(s->gvx); free(s->gvy);
    free(s->asleep); free(s->rest); free(s->motion); free(s->sleep_n); free(s->kcost); free(s->socc); free(s->frozen); free(s->srun);
    free(s);
    w->ss = NULL;
}

/* Allocate a world's step state (mpm_world_create). */
int mpm__step_alloc(mpmWorld *w) {
    mpmStepScratch *s = calloc(1, sizeof *s);
    if (!s) return MPM_ERR_NOMEM;
    w->ss = s;
    s->nap = mpm__wait_passive();
    s->kern = mpm__kernels_select();
    s->nkeys = w->nbands * w->nbx;
    s->occ = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->tile_of = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    /* Tiles for as many blocks as the particles can occupy (each occupied
     * block holds at least one particle), so a running world's heap does not
     * grow; capped at 16384 tiles (64 MiB, touched only as far as used),
     * beyond which mpm__update_blocks grows the pool. */
    s->tile_cap = s->nkeys < w->def.capacity ? s->nkeys : w->def.capacity;
    if (s->tile_cap > 16384) s->tile_cap = 16384;
    if (s->tile_cap < 1) s->tile_cap = 1;
    s->tiles = malloc(mpm__bytes((size_t)s->tile_cap, sizeof(float) * MPM_TILE_FLOATS));
    s->mark = malloc(mpm__bytes((size_t)s->tile_cap, sizeof *s->mark));
    if (s->mark) marks_fresh(s->mark, 0, s->tile_cap);
    s->active = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->flag = calloc((size_t)s->nkeys, 1);
    s->hist = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->whist = malloc(mpm__bytes((size_t)s->nkeys, sizeof(float)));
    s->hist_threads = 1;
    s->share = calloc(2, sizeof(mpmShare));
    s->cost = malloc(mpm__bytes((size_t)s->nkeys + 1, sizeof(double)));
    s->base_occ = malloc(mpm__bytes((size_t)s->nkeys, sizeof(double)));
    /* 4 floats of padding: the G2P kernel reads one node past a stencil row */
    s->gvx = calloc((size_t)w->nx * (size_t)w->ny + 4, sizeof(float));
    s->gvy = calloc((size_t)w->nx * (size_t)w->ny + 4, sizeof(float));
    s->sleep_on = w->def.sleep;
    s->asleep = calloc((size_t)s->nkeys, 1);
    s->rest = calloc((size_t)s->nkeys, sizeof(float));
    s->motion = calloc((size_t)s->nkeys, sizeof(uint32_t));
    s->sleep_n = calloc((size_t)s->nkeys, sizeof(int));
    s->kcost = calloc((size_t)s->nkeys, sizeof(double));
    s->socc = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->frozen = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->srun = malloc(mpm__bytes((size_t)s->nkeys, 2 * sizeof(int)));
    int ok = s->asleep && s->rest && s->motion && s->sleep_n && s->kcost && s->socc && s->frozen && s->srun;
    ok = ok && s->share && s->cost && s->base_occ && s->occ && s->tile_of && s->tiles && s->mark && s->active && s->flag && s->hist && s->whist && s->gvx && s->gvy;
    if (!ok) {
        mpm__step_free(w);
        return MPM_ERR_NOMEM;
    }
    return MPM_OK;
}

/* The per-particle arrays of the step (see mpmLanes). */
void mpm__step_lanes(mpmWorld *w, mpmLanes *l) {
    mpmStepScratch *s = w->ss;
    size_t cap = (size_t)w->def.capacity;
    s->sbase = mpm__lanes_take(l, sizeof(int) * cap);
    s->sfx = mpm__lanes_take(l, sizeof(float) * cap);
    s->sfy = mpm__lanes_take(l, sizeof(float) * cap);
    s->x = mpm__lanes_take(l, sizeof(double) * cap);
    s->y = mpm__lanes_take(l, sizeof(double) * cap);
    for (int k = 0; k < MPM_NFLOAT; k++) s->f[k] = mpm__lanes_take(l, sizeof(float) * cap);
    s->mat = mpm__lanes_take(l, cap);
    s->id = mpm__lanes_take(l, sizeof(uint32_t) * cap);
    s->pmotion = mpm__lanes_take(l, sizeof(uint32_t) * cap);
}

void mpm__zero_block(mpmWorld *w, int k) {
    int bx = k % w->nbx, by = k / w->nbx;
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    int x1 = x0 + MPM_BLOCK < w->nx ? x0 + MPM_BLOCK : w->nx, y1 = y0 + MPM_BLOCK < w->ny ? y0 + MPM_BLOCK : w->ny;
    for (int y = y0; y < y1; y++) memset(w->grid + (size_t)y * w->nx + x0, 0, sizeof(mpmGridNode) * (size_t)(x1 - x0));
}

/* Rebuild the block lists from the sort's block offsets (see scratch.h), and
 * give every awake occupied block a tile. Only the blocks of region r (see
 * mpm__sort_region) are looked at: it holds every occupied block, old and new,
 * and their neighbours, and outside it every block is neither.
 *
 * A sleeping block (sleep.h) is occupied but not listed in occ: no stage runs
 * on its particles, and only the awake blocks' neighbours are active. One
 * that now holds a particle count other than the one it fell asleep with has
 * been reached by awake particles: it wakes. A sleeping block with an active
 * block among its 3x3 (an awake one within two blocks) gets a frozen tile
 * after the awake ones, nocc + j, which the scatter of substep ep fills and
 * the gathers of later substeps read. */
void mpm__update_blocks(mpmWorld *w, const int r[4], unsigned ep) {
    mpmStepScratch *s = w->ss;
    const int *start = w->block_count;
    int nbx = w->nbx, nby = w->nbands;
    for (int a = 0; a < s->nactive; a++) s->flag[s->active[a]] |= MPM_FLAG_WAS;
    s->nocc = s->nsocc = s->nfrozen = s->nsrun = 0;
    s->obox[0] = nbx; s->obox[1] = 0; s->obox[2] = nby; s->obox[3] = 0;
    for (int by = r[2]; by < r[3]; by++)
        for (int bx = r[0]; bx < r[1]; bx++) {
            int k = by * nbx + bx, n = start[k + 1] - start[k];
            s->tile_of[k] = -1;
            s->flag[k] &= (uint8_t)~(MPM_FLAG_ACTIVE | MPM_FLAG_OCC);
            if (n == 0) {
                s->asleep[k] = 0;
                continue;
            }
            s->flag[k] |= MPM_FLAG_OCC;
            if (bx < s->obox[0]) s->obox[0] = bx;
            if (bx + 1 > s->obox[1]) s->obox[1] = bx + 1;
            if (by < s->obox[2]) s->obox[2] = by;
            if (by + 1 > s->obox[3]) s->obox[3] = by + 1;
            if (s->asleep[k] && n != s->sleep_n[k]) {
                s->asleep[k] = 0;
                s->rest[k] = 0.0f;
            }
            if (s->asleep[k]) {
                s->socc[s->nsocc++] = k;
                if (s->nsrun > 0 && s->srun[2 * s->nsrun - 1] == start[k]) s->srun[2 * s->nsrun - 1] = start[k + 1];
                else s->srun[2 * s->nsrun] = start[k], s->srun[2 * s->nsrun + 1] = start[k + 1], s->nsrun++;
                continue;
            }
            s->tile_of[k] = s->nocc;
            s->occ[s->nocc++] = k;
        }
    for (int o = 0; o < s->nocc; o++) {
        int bx = s->occ[o] % nbx, by = s->occ[o] / nbx;
        for (int y = by - 1; y <= by + 1; y++)
            for (int x = bx - 1; x <= bx + 1; x++)
                if (x >= 0 && y >= 0 && x < nbx && y < nby) s->flag[y * nbx + x] |= MPM_FLAG_ACTIVE;
    }
    s->nactive = 0;
    for (int by = r[2]; by < r[3]; by++)
        for (int bx = r[0]; bx < r[1]; bx++) {
            int k = by * nbx + bx;
            if (s->flag[k] & MPM_FLAG_ACTIVE) s->active[s->nactive++] = k;
            else if (s->flag[k] & MPM_FLAG_WAS) mpm__zero_block(w, k);
            s->flag[k] &= (uint8_t)~MPM_FLAG_WAS;
        }
    for (int q = 0; q < s->nsocc; q++) {
        int k = s->socc[q], bx = k % nbx, by = k / nbx, near = 0;
        for (int y = by - 1; y <= by + 1; y++)
            for (int x = bx - 1; x <= bx + 1; x++)
                if (x >= 0 && y >= 0 && x < nbx && y < nby) near |= s->flag[y * nbx + x] & MPM_FLAG_ACTIVE;
        if (!near) continue;
        s->tile_of[k] = s->nocc + s->nfrozen;
        s->frozen[s->nfrozen++] = k;
    }
    s->frozen_ep = ep;
    const int need = s->nocc + s->nfrozen;
    if (need > s->tile_cap) {
        int cap = need > 2 * s->tile_cap ? need : 2 * s->tile_cap;
        float *t = realloc(s->tiles, mpm__bytes((size_t)cap, sizeof(float) * MPM_TILE_FLOATS));
        if (t) s->tiles = t;
        mpmTileMark *m = t ? realloc(s->mark, mpm__bytes((size_t)cap, sizeof *s->mark)) : NULL;
        if (m) s->mark = m;
        if (t && m) {
            marks_fresh(s->mark, s->tile_cap, cap);
            s->tile_cap = cap;
        } else {
            s->nomem = 1;
        }
    }
}
