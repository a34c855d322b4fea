/* The largest particle speed and the extremes of j per material that the
 * particle pass (g2p_batch.c) reports for the next substep's CFL bound
 * (step.c). The wave speed of a particle depends only on its material and,
 * monotonically, on its j field (mpm__wave_speed_j), so its maximum over the
 * particles is reached at the smallest or the largest j of some material:
 * tracking those extremes gives exactly the per-particle max. */
#ifndef MPM_EXTREMES_H
#define MPM_EXTREMES_H

#include "world.h"

#include <math.h>

typedef struct mpmExtremes {
    float v2; /* largest |v|^2, m^2/s^2 */
    float jlo[MPM_MAX_MATERIALS], jhi[MPM_MAX_MATERIALS];
} mpmExtremes;

static inline void mpm__extremes_init(mpmExtremes *e) {
    e->v2 = 0.0f;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        e->jlo[m] = INFINITY;
        e->jhi[m] = -INFINITY;
    }
}

static inline void mpm__extremes_add(mpmExtremes *e, int m, float v2, float j) {
    if (v2 > e->v2) e->v2 = v2;
    if (j < e->jlo[m]) e->jlo[m] = j;
    if (j > e->jhi[m]) e->jhi[m] = j;
}

static inline void mpm__extremes_merge(mpmExtremes *into, const mpmExtremes *e) {
    if (e->v2 > into->v2) into->v2 = e->v2;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        if (e->jlo[m] < into->jlo[m]) into->jlo[m] = e->jlo[m];
        if (e->jhi[m] > into->jhi[m]) into->jhi[m] = e->jhi[m];
    }
}

#endif
