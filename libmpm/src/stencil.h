/* The quadratic B-spline stencil that particles-to-grid, grid-to-particles
 * and the mass queries share, so that all of them see the same nodes and
 * weights. Grid node (i, j) sits at the centre of cell (i, j); a particle at
 * x (metres) has base node floor(x/dx - 1) and the 3x3 nodes base + (0..2);
 * its offset to node base+a is (a - fx) dx with fx = x/dx - 0.5 - base in
 * [0.5, 1.5). */
#ifndef MPM_STENCIL_H
#define MPM_STENCIL_H

#include "core.h"

/* Quadratic B-spline weights (Hu et al. 2018, eq. 123 of the MPM course notes)
 * into the lvalues w0, w1, w2: fx is the particle position relative to the
 * base node, in [0.5, 1.5). The middle weight, 0.75 - (fx - 1)^2, is written
 * as the complement so the weights sum to 1 without a rounding bias (a
 * biased sum slowly drains momentum). A macro, so that the batch kernels'
 * lane loops store straight into their lane arrays and vectorise; the tests
 * check it through mpm__weights. */
#define MPM_WEIGHTS(fx, w0, w1, w2)                               \
    do {                                                          \
        const float a_ = 1.5f - (fx), c_ = (fx) - 0.5f;           \
        const float v0_ = 0.5f * a_ * a_, v2_ = 0.5f * c_ * c_;   \
        (w0) = v0_;                                               \
        (w1) = 1.0f - v0_ - v2_;                                  \
        (w2) = v2_;                                               \
    } while (0)

MPM_INLINE void mpm__weights(float fx, float *w0, float *w1, float *w2) { MPM_WEIGHTS(fx, *w0, *w1, *w2); }

/* The 3x3 stencil of a particle at (x, y) metres: base node (bx, by) =
 * floor(x/dx - 1), offsets fx, fy in [0.5, 1.5) (grid units, from the base
 * node) and the weights along each axis. */
typedef struct mpmStencil {
    int bx, by;
    float fx, fy, wx[3], wy[3];
} mpmStencil;

MPM_INLINE void mpm__stencil(double x, double y, float inv_dx, mpmStencil *s) {
    double gx = x * (double)inv_dx, gy = y * (double)inv_dx;
    s->bx = (int)(gx - 1.0);
    s->by = (int)(gy - 1.0);
    s->fx = (float)(gx - 0.5 - s->bx);
    s->fy = (float)(gy - 0.5 - s->by);
    mpm__weights(s->fx, &s->wx[0], &s->wx[1], &s->wx[2]);
    mpm__weights(s->fy, &s->wy[0], &s->wy[1], &s->wy[2]);
}

#endif
