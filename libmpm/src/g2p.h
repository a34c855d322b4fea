/* Stages 3 and 4 on the team (g2p.c). */
#ifndef MPM_G2P_H
#define MPM_G2P_H

#include "materials.h"
#include "team.h"

/* This thread's particles (and what it takes from others'): returns its count
 * of particles whose deformation would have become non-finite; leaves its
 * speed and J extremes and its tally of the substep in its share. Ends
 * without a barrier. */
int mpm__g2p_team(mpmWorld *w, const mpmMaterialTable *t, float dt, mpmTally *tally);

#endif
