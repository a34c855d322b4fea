/* Static solids: a tag per cell (0 = empty), editable at run time. The grid
 * update reads the wall normals computed here; the particle update reads the
 * tags directly so that no particle ever enters a solid cell. */
#include "solid.h"
#include "particles.h"
#include "region.h"
#include "sleep.h"
#include "stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Outward normal of each solid node: the normalised sum of the directions to
 * its empty 8-neighbours. Nodes buried in solid, or in a wall one cell thin
 * with free space on both sides, get n = 0 and are treated as sticky. */
static void normal_at(mpmWorld *w, int x, int y) {
    size_t id = (size_t)y * w->nx + x;
    float nx = 0.0f, ny = 0.0f;
    if (w->solid[id]) {
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                int X = x + dx, Y = y + dy;
                if ((dx || dy) && X >= 0 && Y >= 0 && X < w->nx && Y < w->ny && !w->solid[(size_t)Y * w->nx + X]) {
                    float s = (dx && dy) ? 0.70710678f : 1.0f;
                    nx += s * (float)dx;
                    ny += s * (float)dy;
                }
            }
        float n = sqrtf(nx * nx + ny * ny);
        if (n > 1e-3f) nx /= n, ny /= n;
        else nx = ny = 0.0f;
    } else {
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                int X = x + dx, Y = y + dy;
                if ((dx || dy) && (!dx || !dy) && X >= 0 && Y >= 0 && X < w->nx && Y < w->ny && w->solid[(size_t)Y * w->nx + X]) {
                    nx -= (float)dx;
                    ny -= (float)dy;
                }
            }
        float n = sqrtf(nx * nx + ny * ny);
        if (n > 1e-3f) nx /= n, ny /= n;
        else nx = ny = 0.0f;
    }
    w->normal[2 * id] = nx;
    w->normal[2 * id + 1] = ny;
}

static void update_normals_box(mpmWorld *w, int x0, int y0, int x1, int y1) {
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > w->nx - 1) x1 = w->nx - 1;
    if (y1 > w->ny - 1) y1 = w->ny - 1;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) normal_at(w, x, y);
}

void mpm__update_normals(mpmWorld *w) { update_normals_box(w, 0, 0, w->nx - 1, w->ny - 1); }

/* A new world's normals: only the border ring and the cells next to it have
 * any (the rest are 0, as calloc left them), so creation touches O(perimeter)
 * of the normal array rather than all of it. */
void mpm__init_normals(mpmWorld *w) {
    update_normals_box(w, 0, 0, w->nx - 1, 1);
    update_normals_box(w, 0, w->ny - 2, w->nx - 1, w->ny - 1);
    update_normals_box(w, 0, 2, 1, w->ny - 3);
    update_normals_box(w, w->nx - 2, 2, w->nx - 1, w->ny - 3);
}

/* Remove the particles standing in solid cells (after an edit filled them). */
static void evict_particles(mpmWorld *w) {
    mpmParticles *p = &w->p;
    int n = 0;
    for (int i = 0; i < p->count; i++) n += mpm__cell_solid(w, p->x[i], p->y[i]);
    if (!n) return;
    uint8_t *kill = malloc((size_t)p->count);
    if (!kill) return; /* cannot happen in practice; particles then stay and are pushed by the walls */
    for (int i = 0; i < p->count; i++) kill[i] = (uint8_t)mpm__cell_solid(w, p->x[i], p->y[i]);
    mpm__particles_remove(w, kill);
    free(kill);
    w->drift = MPM_ORDER_INVALID;
    mpm__refresh_stats(w);
}

static int set_shape(mpmWorld *w, const mpmShape *s, int tag, uint32_t where) {
    if (!w) return MPM_ERR_NULL;
    int st = mpm__shape_check(w, s);
    if (st != MPM_OK) return st;
    if (tag < 0 || tag >= MPM_SOLID_BORDER)
        return mpm__fail(w, MPM_ERR_INVALID, "solid tag must be in 0..%d (got %d)", MPM_SOLID_BORDER - 1, tag);
    int rows[2], r[2];
    mpm__shape_rows(w, s, rows);
    int changed = 0, filled = 0, box[4] = {w->nx, w->ny, -1, -1}; /* the changed cells' bounds */
    for (int y = rows[0]; y <= rows[1]; y++) {
        mpm__shape_span(w, s, y, r);
        for (int x = r[0]; x <= r[1]; x++) {
            size_t id = (size_t)y * w->nx + x;
            int cur = w->solid[id];
            double cx = ((double)x + 0.5) * (double)w->dx, cy = ((double)y + 0.5) * (double)w->dx;
            if (cur == tag || !((where >> cur) & 1u) || !mpm__shape_contains(s, cx, cy)) continue;
            w->solid[id] = (uint8_t)tag;
            changed++;
            filled |= cur == 0;
            if (x < box[0]) box[0] = x;
            if (y < box[1]) box[1] = y;
            if (x > box[2]) box[2] = x;
            if (y > box[3]) box[3] = y;
        }
    }
    if (changed) {
        mpm__sleep_wake_box(w, (double)box[0] * w->dx, (double)box[1] * w->dx, (double)(box[2] + 1) * w->dx,
                            (double)(box[3] + 1) * w->dx);
        update_normals_box(w, box[0] - 1, box[1] - 1, box[2] + 1, box[3] + 1);
        if (filled) evict_particles(w);
    }
    mpm__ok(w);
    return changed;
}

int mpm_solid_set_rect(mpmWorld *w, float x0, float y0, float x1, float y1, int tag, uint32_t where) {
    mpmShape s = {0, x0, y0, x1, y1};
    return set_shape(w, &s, tag, where);
}

int mpm_solid_set_circle(mpmWorld *w, float cx, float cy, float r, int tag, uint32_t where) {
    mpmShape s = {1, cx, cy, r, 0.0f};
    return set_shape(w, &s, tag, where);
}

int mpm_solid_set_map(mpmWorld *w, const uint8_t *tags, size_t count) {
    if (!w) return MPM_ERR_NULL;
    if (!tags) return mpm__fail(w, MPM_ERR_NULL, "solid map is NULL");
    size_t cells = (size_t)w->nx * (size_t)w->ny;
    if (count != cells) return mpm__fail(w, MPM_ERR_INVALID, "solid map has %zu cells, the grid has %zu", count, cells);
    for (int y = 1; y < w->ny - 1; y++)
        for (int x = 1; x < w->nx - 1; x++) {
            int t = tags[(size_t)y * w->nx + x];
            if (t >= MPM_SOLID_BORDER)
                return mpm__fail(w, MPM_ERR_INVALID, "solid tag %d at cell (%d, %d) is outside 0..%d", t, x, y,
                                 MPM_SOLID_BORDER - 1);
        }
    for (int y = 1; y < w->ny - 1; y++)
        memcpy(w->solid + (size_t)y * w->nx + 1, tags + (size_t)y * w->nx + 1, (size_t)w->nx - 2);
    mpm__update_normals(w);
    mpm__sleep_wake_all(w);
    evict_particles(w);
    mpm__ok(w);
    return MPM_OK;
}

int mpm_solid_get_map(const mpmWorld *cw, uint8_t *out, size_t count) {
    mpmWorld *w = (mpmWorld *)cw;
    if (!w) return MPM_ERR_NULL;
    if (!out) return mpm__fail(w, MPM_ERR_NULL, "output buffer is NULL");
    size_t cells = (size_t)w->nx * (size_t)w->ny;
    if (count < cells) return mpm__fail(w, MPM_ERR_CAPACITY, "buffer holds %zu cells, the grid has %zu", count, cells);
    memcpy(out, w->solid, cells);
    return MPM_OK;
}

int mpm_solid_get(const mpmWorld *cw, float x, float y) {
    mpmWorld *w = (mpmWorld *)cw;
    if (!w) return MPM_ERR_NULL;
    if (!mpm__finite(x) || !mpm__finite(y)) return mpm__fail(w, MPM_ERR_INVALID, "point must be finite");
    if (x < 0.0f || y < 0.0f || x >= (float)w->nx * w->dx || y >= (float)w->ny * w->dx)
        return mpm__fail(w, MPM_ERR_OUT_OF_DOMAIN, "point (%g, %g) is outside the domain", (double)x, (double)y);
    /* The same cell mapping as mpm__cell_solid (in double): in float, a point just
     * below a cell edge (y = 0.26f with dx = 0.01) can round up into the next
     * cell, and a particle the step keeps out of a solid cell would be reported
     * inside it. */
    int cx = (int)((double)x * (double)w->inv_dx), cy = (int)((double)y * (double)w->inv_dx);
    if (cx >= w->nx) cx = w->nx - 1;
    if (cy >= w->ny) cy = w->ny - 1;
    return w->solid[(size_t)cy * w->nx + cx];
}
