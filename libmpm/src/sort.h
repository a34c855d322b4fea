/* Particle order (sort.c): particles are kept in a stable counting sort by
 * 8x8-cell block, row of blocks major, so each block's particles are one
 * contiguous range. */
#ifndef MPM_SORT_H
#define MPM_SORT_H

#include "world.h"

/* Make room for the per-thread sort histograms of a team of nt threads;
 * returns the team size that fits. */
int mpm__sort_reserve(mpmWorld *w, int nt);
/* The blocks a sort looks at, [r0, r1) x [r2, r3). */
void mpm__sort_region(const mpmWorld *w, float drift, int r[4]);
/* The sort, called by every thread of the team (or outside a parallel
 * region), after the particles moved at most drift cells since the last and
 * before the scatter of substep ep; it rebuilds the block lists, splits the
 * work and loads the claims. */
void mpm__sort_team(mpmWorld *w, float drift, unsigned ep);

#endif
