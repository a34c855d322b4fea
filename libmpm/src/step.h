/* What the rest of the library needs of the step: its state's lifetime
 * (scratch.c), stage 1 alone for the conservation tests (p2g.c) and the
 * scalar reference substep (reference.c). */
#ifndef MPM_STEP_H
#define MPM_STEP_H

#include "world.h"

int mpm__step_alloc(mpmWorld *w);            /* called by mpm_world_create; MPM_OK or MPM_ERR_NOMEM */
void mpm__step_free(mpmWorld *w);            /* called by mpm_world_destroy */
void mpm__step_lanes(mpmWorld *w, mpmLanes *l); /* the step's per-particle arrays (mpmLanes) */
void mpm__stage_p2g(mpmWorld *w, float dt);  /* stage 1 alone: the merged mass and momentum land in w->grid */

/* One substep of dt seconds by the scalar reference step (reference.c): no
 * sort, no threads; MPM_OK or MPM_ERR_NOMEM. The tests compare it with the
 * fast step. */
int mpm__reference_step(mpmWorld *w, float dt);

/* The stress and return mapping of the kernels a world's step runs (the
 * build's or the CPU's instruction set, kernels.c), for the model tests:
 * tau of particle i; the return mapping of particles i0 .. i0+n-1 (n <= 16),
 * all of material id, for the lanes with on[l] set, after a substep of dt s. */
void mpm__stress(const mpmWorld *w, int i, float tau[4]);
void mpm__plasticity(mpmWorld *w, int id, int i0, int n, const int *on, float dt);

#endif
