/* Regions: the rectangles and disks that erase, convert, count, fill and the
 * solid edits act on.
 *
 * Membership is decided in double precision for every finite input. A float
 * radius or coordinate is at most ~3.4e38, so (x - cx)^2 + (y - cy)^2 and r^2
 * stay below ~5e77, far inside double's range: a disk lying 1e19 m away from
 * the domain holds nothing, and one around the domain holds everything, where
 * the same test in float overflows both sides to +Inf and holds everything.
 * The cells a region may touch (rows, then a span per row, so that a disk
 * far outside costs one test per row) are computed in double too and clamped before any
 * conversion to int (converting an out-of-range value is undefined behaviour).
 * The membership test itself, mpm__shape_contains, is inline in region.h:
 * the queries call it once per particle. */
#include "region.h"

#include <math.h>

int mpm__shape_check(mpmWorld *w, const mpmShape *s) {
    if (!mpm__finite(s->x0) || !mpm__finite(s->y0) || !mpm__finite(s->x1) || (!s->circle && !mpm__finite(s->y1)))
        return mpm__fail(w, MPM_ERR_INVALID, "region coordinates must be finite");
    if (s->circle && !(s->x1 > 0.0f)) return mpm__fail(w, MPM_ERR_INVALID, "radius must be > 0 (got %g)", (double)s->x1);
    if (!s->circle && !(s->x1 > s->x0 && s->y1 > s->y0))
        return mpm__fail(w, MPM_ERR_INVALID, "rectangle needs x0 < x1 and y0 < y1");
    return MPM_OK;
}

/* floor(v) + shift clamped to [lo, hi], with the range tested before the
 * conversion to int. */
static int cell_clamp(double v, int shift, int lo, int hi) {
    double f = floor(v) + (double)shift;
    if (!(f >= (double)lo)) return lo;
    if (f >= (double)hi) return hi;
    return (int)f;
}

void mpm__shape_rows(const mpmWorld *w, const mpmShape *s, int r[2]) {
    double y0 = s->y0, y1 = s->y1;
    if (s->circle) {
        y0 = (double)s->y0 - (double)s->x1;
        y1 = (double)s->y0 + (double)s->x1;
    }
    /* One cell of margin each side: inv_dx is a rounded 1/dx, and the callers
     * test each point exactly anyway. The border ring is never included. */
    const double inv = (double)w->inv_dx;
    r[0] = cell_clamp(y0 * inv, -1, 1, w->ny - 1);
    r[1] = cell_clamp(y1 * inv, 1, 0, w->ny - 2);
}

void mpm__shape_span(const mpmWorld *w, const mpmShape *s, int cy, int r[2]) {
    double x0 = s->x0, x1 = s->x1;
    if (s->circle) {
        /* The disk's chord over the row's band [cy dx, (cy + 1) dx], widened by
         * 1e-6 r: the membership test rounds r^2 - d^2 by a few ulps of r^2,
         * which moves a chord's end by up to ~1e-8 r where the row grazes the
         * disk (h = sqrt(r^2 - d^2) is ill-conditioned there). */
        const double dx = (double)w->dx, r0 = (double)s->x1, cyd = (double)s->y0;
        const double b0 = (double)cy * dx, b1 = b0 + dx;
        const double d = cyd < b0 ? b0 - cyd : cyd > b1 ? cyd - b1 : 0.0;
        const double m = 1e-6 * r0 + 2.0 * dx;
        if (d > r0 + m) {
            r[0] = 1;
            r[1] = 0;
            return;
        }
        const double h2 = r0 * r0 - d * d, h = (h2 > 0.0 ? sqrt(h2) : 0.0) + m;
        x0 = (double)s->x0 - h;
        x1 = (double)s->x0 + h;
    }
    const double inv = (double)w->inv_dx;
    r[0] = cell_clamp(x0 * inv, -1, 1, w->nx - 1);
    r[1] = cell_clamp(x1 * inv, 1, 0, w->nx - 2);
}
