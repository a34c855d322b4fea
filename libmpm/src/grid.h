/* Stage 2 on the team (grid.c). */
#ifndef MPM_GRID_H
#define MPM_GRID_H

#include "world.h"

/* This thread's active blocks (and what it takes from others'): gather,
 * update; returns its count of nodes whose velocity is not finite. */
int mpm__grid_update_team(mpmWorld *w, float dt, unsigned ep);

#endif
