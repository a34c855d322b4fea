/* Stage 2, the grid update: each active block's gathered momentum becomes
 * velocity, gravity is added, and solid nodes apply the boundary condition. */
#include "grid.h"
#include "p2g.h"
#include "scratch.h"

#include <math.h>
#include <omp.h>

/* Boundary condition at a solid node with outward normal n (n = 0: inside the
 * solid or a thin wall: sticky). */
static void boundary(const mpmWorld *w, float n0, float n1, float mu, float *vx, float *vy) {
    if (w->def.boundary == MPM_BOUNDARY_STICKY || (n0 == 0.0f && n1 == 0.0f)) {
        *vx = *vy = 0.0f;
        return;
    }
    float vn = *vx * n0 + *vy * n1;
    if (w->def.boundary == MPM_BOUNDARY_SLIP || vn < 0.0f) {
        float tx = *vx - vn * n0, ty = *vy - vn * n1;
        if (w->def.boundary == MPM_BOUNDARY_SEPARATE && mu > 0.0f) {
            /* Coulomb: the tangential speed drops by mu |vn|, and not past zero. */
            float vt = sqrtf(tx * tx + ty * ty);
            float k = vt > 0.0f ? fmaxf(0.0f, 1.0f + mu * vn / vt) : 0.0f;
            tx *= k;
            ty *= k;
        }
        *vx = tx;
        *vy = ty;
    }
}

/* Stage 2 for active block k: merge its tiles (stage 1b) into a block-sized
 * buffer, then momentum to velocity, gravity and the solid boundaries, into
 * gvx/gvy. Returns its count of nodes whose velocity is not finite. */
static int grid_update_block(mpmWorld *w, int k, unsigned ep, float dt, float gx, float gy) {
    mpmStepScratch *s = w->ss;
    mpmGridNode merged[MPM_BLOCK * MPM_BLOCK];
    int bx = k % w->nbx, by = k / w->nbx, bad = 0, r[4];
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    mpm__p2g_gather(w, k, ep, dt, (float *)merged, MPM_BLOCK, r);
    /* Only the nodes with mass: g2p reads a node only if one of its
     * particles scattered to it this substep (the same stencil), so a node
     * without mass is never read and its velocity is left as it was. */
    for (int y = y0 + r[2]; y < y0 + r[3]; y++) {
        for (int x = x0 + r[0]; x < x0 + r[1]; x++) {
            const mpmGridNode *g = merged + (y - y0) * MPM_BLOCK + (x - x0);
            size_t id = (size_t)y * w->nx + x;
            if (g->m <= 0.0f) {
                s->gvx[id] = s->gvy[id] = 0.0f;
                continue;
            }
            float vx = g->px / g->m + gx, vy = g->py / g->m + gy;
            if (w->solid[id] || w->normal[2 * id] != 0.0f || w->normal[2 * id + 1] != 0.0f)
                boundary(w, w->normal[2 * id], w->normal[2 * id + 1], w->def.friction + g->mu / g->m, &vx, &vy);
            bad += !(mpm__finite(vx) && mpm__finite(vy));
            s->gvx[id] = vx;
            s->gvy[id] = vy;
        }
    }
    return bad;
}

/* Stage 2 on the team: the active blocks, in chunks (see mpm__next_chunk).
 * Returns this thread's count of nodes whose velocity is not finite. */
int mpm__grid_update_team(mpmWorld *w, float dt, unsigned ep) {
    const float gx = dt * w->def.gravity[0], gy = dt * w->def.gravity[1];
    mpmStepScratch *s = w->ss;
    const int me = omp_get_thread_num();
    int bad = 0;
    for (int q0, q1, from; mpm__next_chunk(s, me, MPM_PHASE_GRID, 1, &q0, &q1, &from);)
        for (int q = q0; q < q1; q++) bad += grid_update_block(w, s->active[q], ep, dt, gx, gy);
    return bad;
}
