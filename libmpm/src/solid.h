/* Static solids (solid.c): cell tags and the wall normals the grid update reads. */
#ifndef MPM_SOLID_H
#define MPM_SOLID_H

#include "world.h"

void mpm__update_normals(mpmWorld *w);
void mpm__init_normals(mpmWorld *w); /* a new world: the border ring only */

/* Is the cell holding (x, y) metres solid? Outside the domain (or NaN/Inf)
 * counts as solid. Inline: the particle update asks it for every particle that
 * leaves its cell. */
static inline int mpm__cell_solid(const mpmWorld *w, double x, double y) {
    double gx = x * (double)w->inv_dx, gy = y * (double)w->inv_dx;
    /* test the range before converting to int */
    if (!(gx >= 0.0 && gy >= 0.0 && gx < (double)w->nx && gy < (double)w->ny)) return 1;
    int cx = (int)gx, cy = (int)gy;
    if (cx >= w->nx || cy >= w->ny) return 1;
    return w->solid[(size_t)cy * w->nx + cx] != 0;
}

#endif
