/* The particle store's internal calls (particles.c). */
#ifndef MPM_PARTICLES_H
#define MPM_PARTICLES_H

#include "world.h"

/* Is (x, y) metres a place a particle may be: in a free cell of the domain
 * interior, and so is its float rounding (what the API reports)? */
int mpm__point_free(const mpmWorld *w, double x, double y);
/* Remove the particles with kill[i] set, keeping the others' order. */
void mpm__particles_remove(mpmWorld *w, const uint8_t *kill);
/* Particle i's state at rest: position, velocity, F = I, J = 1, C = 0. */
void mpm__particle_init_state(mpmWorld *w, int i, int material, float x, float y, float vx, float vy, float vol);

#endif
