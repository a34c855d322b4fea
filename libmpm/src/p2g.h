/* Stage 1 on the team (p2g.c), and its gather: inline, because the grid
 * update (grid.c) gathers each block into a buffer on its own stack, which
 * the compiler then knows no tile overlaps. */
#ifndef MPM_P2G_H
#define MPM_P2G_H

#include "materials.h"
#include "scratch.h"
#include "team.h"

#include <string.h>

/* Stage 1a: this thread's occupied blocks (and what it takes from others')
 * scatter their particles into their tiles, each marked done for epoch ep. */
void mpm__p2g_scatter(mpmWorld *w, const mpmMaterialTable *t, float dt, unsigned ep, mpmTally *tally);
/* Stage 1b for active block k (the gather) in a substep of dt seconds, once
 * the tiles of epoch ep that cover it are scattered: its nodes = the sum of
 * those tiles, in a fixed order (neighbour blocks row by row), as {m, px, py, mu} per node
 * into out (the block's first node; rows ostride nodes apart). Only the nodes
 * some tile touched are written: they lie in the block-local rectangle
 * [r[0], r[1]) x [r[2], r[3]) it returns (empty if nothing reached the block);
 * every other node of the block has no mass. A sleeping neighbour's frozen
 * tile holds its particles' mass and their stress impulse per second of
 * substep (sleep.h): its momentum counts dt times. */
static inline void mpm__p2g_gather(const mpmWorld *w, int k, unsigned ep, float dt, float *out, size_t ostride, int r[4]) {
    const mpmStepScratch *s = w->ss;
    int bx = k % w->nbx, by = k / w->nbx;
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    int x1 = x0 + MPM_BLOCK < w->nx ? x0 + MPM_BLOCK : w->nx, y1 = y0 + MPM_BLOCK < w->ny ? y0 + MPM_BLOCK : w->ny;
    int src[9][8], n = 0; /* each covering tile: o, its nodes in the block [xa, xb) x [ya, yb), its origin, frozen */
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
            const int frozen = o >= s->nocc;
            const unsigned want = frozen ? s->frozen_ep : ep;
            for (int rounds = 0; __atomic_load_n(&s->mark[o].ep, __ATOMIC_ACQUIRE) != want;) mpm__spin(&rounds, s->nap);
            const uint8_t *tb = s->mark[o].box; /* the tile is zero outside */
            int ox = nx * MPM_BLOCK - MPM_TILE_ORIGIN, oy = ny * MPM_BLOCK - MPM_TILE_ORIGIN;
            int xa = x0 > ox + tb[0] ? x0 : ox + tb[0], xb = x1 < ox + tb[1] ? x1 : ox + tb[1];
            int ya = y0 > oy + tb[2] ? y0 : oy + tb[2], yb = y1 < oy + tb[3] ? y1 : oy + tb[3];
            if (xa >= xb || ya >= yb) continue;
            int *q = src[n++];
            q[0] = o; q[1] = xa; q[2] = xb; q[3] = ya; q[4] = yb; q[5] = ox; q[6] = oy; q[7] = frozen;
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
            if (!q[7]) {
                for (int j = 0; j < 4 * (q[2] - q[1]); j++) g[j] += tr[j];
            } else {
                for (int j = 0; j < 4 * (q[2] - q[1]); j += 4) {
                    g[j] += tr[j];
                    g[j + 1] += dt * tr[j + 1];
                    g[j + 2] += dt * tr[j + 2];
                    g[j + 3] += tr[j + 3];
                }
            }
        }
    }
}


#endif
