/* A batch: MPM_BATCH consecutive particles of one block, the unit of both
 * particle passes (p2g_batch.c, g2p_batch.c). The per-particle arithmetic
 * (stencil, weights, stress, affine terms, the J and position updates) runs
 * across the batch in `omp simd` loops, so it vectorises over particles,
 * while the scatter to the 3x3 nodes stays one particle at a time
 * (neighbouring particles share nodes). Every lane does exactly the
 * arithmetic of the one-particle code (no FMA contraction under -std=c99),
 * so the results do not depend on the batching or on the vector width. */
#ifndef MPM_BATCH_H
#define MPM_BATCH_H

#include "models.h"
#include "scratch.h"
#include "stencil.h"

#include <string.h>

typedef struct mpmBatch {
    int base[MPM_BATCH];                    /* index of the stencil's base node */
    int tbase[MPM_BATCH];                   /* the same node in the block's tile (P2G) */
    float fx[MPM_BATCH], fy[MPM_BATCH];     /* offsets from the base node, grid units */
    float wx[3][MPM_BATCH], wy[3][MPM_BATCH];
    uint8_t mat[MPM_BATCH];
} mpmBatch;

/* The stencils of particles i0 .. i0+n-1 (mpm__stencil, across the batch),
 * kept for this substep's g2p (the particles do not move in between), and
 * their base nodes in the tile whose first node is (ox, oy); box[.][l] grows
 * to hold lane l's tile nodes. */
MPM_INLINE void mpm__batch_stencil(const mpmWorld *w, int i0, int n, int ox, int oy, mpmBatch *b, int box[4][MPM_BATCH]) {
    const double *X = w->p.x + i0, *Y = w->p.y + i0;
    const uint8_t *M = w->p.mat + i0;
    int *sbase = w->ss->sbase + i0;
    float *sfx = w->ss->sfx + i0, *sfy = w->ss->sfy + i0;
    const double inv_dx = (double)w->inv_dx;
    const int nx = w->nx;
#pragma omp simd
    for (int l = 0; l < n; l++) {
        double gx = X[l] * inv_dx, gy = Y[l] * inv_dx;
        int bx = (int)(gx - 1.0), by = (int)(gy - 1.0);
        float fx = (float)(gx - 0.5 - bx), fy = (float)(gy - 0.5 - by);
        MPM_WEIGHTS(fx, b->wx[0][l], b->wx[1][l], b->wx[2][l]);
        MPM_WEIGHTS(fy, b->wy[0][l], b->wy[1][l], b->wy[2][l]);
        b->fx[l] = sfx[l] = fx;
        b->fy[l] = sfy[l] = fy;
        b->base[l] = sbase[l] = by * nx + bx;
        /* The drift bound keeps the stencil inside the tile (see MPM_TILE); the
         * clamp only makes that memory-safe by construction. */
        int tx = bx - ox, ty = by - oy;
        tx = tx < 0 ? 0 : tx > MPM_TILE - 3 ? MPM_TILE - 3 : tx;
        ty = ty < 0 ? 0 : ty > MPM_TILE - 3 ? MPM_TILE - 3 : ty;
        b->tbase[l] = ty * MPM_TILE + tx;
        b->mat[l] = M[l];
        /* the tile nodes touched, per lane (reduced once per block) */
        box[0][l] = tx < box[0][l] ? tx : box[0][l];
        box[1][l] = tx > box[1][l] ? tx : box[1][l];
        box[2][l] = ty < box[2][l] ? ty : box[2][l];
        box[3][l] = ty > box[3][l] ? ty : box[3][l];
    }
}

/* The stencils mpm__batch_stencil kept in this substep's P2G. */
MPM_INLINE void mpm__batch_stencil_kept(const mpmWorld *w, int i0, int n, mpmBatch *b) {
    const uint8_t *M = w->p.mat + i0;
    const int *sbase = w->ss->sbase + i0;
    const float *sfx = w->ss->sfx + i0, *sfy = w->ss->sfy + i0;
#pragma omp simd
    for (int l = 0; l < n; l++) {
        float fx = sfx[l], fy = sfy[l];
        MPM_WEIGHTS(fx, b->wx[0][l], b->wx[1][l], b->wx[2][l]);
        MPM_WEIGHTS(fy, b->wy[0][l], b->wy[1][l], b->wy[2][l]);
        b->fx[l] = fx;
        b->fy[l] = fy;
        b->base[l] = sbase[l];
        b->mat[l] = M[l];
    }
}

/* 1 if every lane of the batch holds the same material. */
MPM_INLINE int mpm__batch_one_material(const mpmBatch *b, int n) {
#if MPM_BATCH == 16
    if (n == MPM_BATCH) { /* the 16 ids as two words, not a byte loop */
        const uint64_t one = UINT64_C(0x0101010101010101) * b->mat[0];
        uint64_t lo, hi;
        memcpy(&lo, b->mat, 8);
        memcpy(&hi, b->mat + 8, 8);
        return (lo == one) & (hi == one);
    }
#endif
    int same = 1;
    for (int l = 1; l < n; l++) same &= b->mat[l] == b->mat[0];
    return same;
}

#endif
