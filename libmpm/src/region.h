/* Regions (region.c): the rectangles and disks that erase, convert, count,
 * fill and the solid edits act on. */
#ifndef MPM_REGION_H
#define MPM_REGION_H

#include "world.h"

typedef struct mpmShape {
    int circle;
    float x0, y0, x1, y1; /* rectangle, or centre (x0, y0) and radius x1 */
} mpmShape;
/* MPM_OK, or MPM_ERR_INVALID (with the message) for a non-finite or empty region. */
int mpm__shape_check(mpmWorld *w, const mpmShape *s);
/* Rows r[0]..r[1] (inclusive, inside the border ring) holding every cell that
 * a point of the region may lie in; empty if r[0] > r[1]. */
void mpm__shape_rows(const mpmWorld *w, const mpmShape *s, int r[2]);
/* The same for the cells of row cy: columns r[0]..r[1], a superset of those
 * with a point of the region. */
void mpm__shape_span(const mpmWorld *w, const mpmShape *s, int cy, int r[2]);
/* Is the point (x, y) metres in the region? Decided in double, exact for any
 * finite region (see region.c). Inline: the queries call it per particle. */
static inline int mpm__shape_contains(const mpmShape *s, double x, double y) {
    if (s->circle) {
        double dx = x - (double)s->x0, dy = y - (double)s->y0, r = (double)s->x1;
        return dx * dx + dy * dy <= r * r;
    }
    return x >= (double)s->x0 && x <= (double)s->x1 && y >= (double)s->y0 && y <= (double)s->y1;
}

#endif
