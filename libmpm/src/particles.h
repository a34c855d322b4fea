/* The particle store's internal calls (particles.c). */
#ifndef MPM_PARTICLES_H
#define MPM_PARTICLES_H

#include "world.h"

/* Remove the particles with kill[i] set, keeping the others' order. */
void mpm__particles_remove(mpmWorld *w, const uint8_t *kill);
/* Particle i's state at rest: position, velocity, F = I, J = 1, C = 0. */
void mpm__particle_init_state(mpmWorld *w, int i, int material, float x, float y, float vx, float vy, float vol);

#endif
