/* Stage 1 on the team (p2g.c). */
#ifndef MPM_P2G_H
#define MPM_P2G_H

#include "materials.h"
#include "team.h"

/* Stage 1a: this thread's occupied blocks (and what it takes from others')
 * scatter their particles into their tiles, each marked done for epoch ep. */
void mpm__p2g_scatter(mpmWorld *w, const mpmMaterialTable *t, float dt, unsigned ep, mpmTally *tally);
/* Stage 1b: active block k's nodes = the sum of the tiles of epoch ep that
 * cover it, as {m, px, py, mu} into out (rows ostride nodes apart); r = the
 * block-local rectangle of nodes written (the rest have no mass). */
void mpm__p2g_gather(const mpmWorld *w, int k, unsigned ep, float *out, size_t ostride, int r[4]);

#endif
