/* Statistics and the state hash: what a caller reads about a whole world. */
#include "stats.h"
#include "materials.h"
#include "scratch.h"

#include <float.h>
#include <math.h>

void mpm__refresh_stats(mpmWorld *w) {
    const mpmParticles *p = &w->p;
    /* In double: a finite float speed above ~1.8e19 m/s squares to Inf in
     * float, and the stats must stay finite. The sums run in particle order
     * (the same for any thread count), so this loop stays serial: it runs once
     * per step, with the per-material lookups hoisted and the extremes as
     * selects (fmaxf/fminf are libm calls without -ffinite-math-only; NaN is
     * skipped by both), a few cycles a particle. */
    double dens[MPM_MAX_MATERIALS];
    mpmModelTraits traits[MPM_MAX_MATERIALS];
    mpm__traits_table(w, traits);
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) dens[m] = w->def.materials[m].density;
    double ke = 0.0, mass = 0.0, vmax2 = 0.0;
    float jmin = 1.0f, jmax = 1.0f;
    if (p->count > 0) jmin = 1e30f, jmax = -1e30f;
    for (int i = 0; i < p->count; i++) {
        const int mt = p->mat[i];
        double m = (double)p->vol[i] * dens[mt];
        double v2 = (double)p->vx[i] * p->vx[i] + (double)p->vy[i] * p->vy[i];
        ke += 0.5 * m * v2;
        mass += m;
        vmax2 = v2 > vmax2 ? v2 : vmax2;
        float J = mpm__model_j(p, i, &traits[mt]);
        jmin = J < jmin ? J : jmin;
        jmax = J > jmax ? J : jmax;
    }
    w->stats.particle_count = p->count;
    w->stats.kinetic_energy = ke;
    w->stats.total_mass = mass;
    /* Speeds enter at most FLT_MAX (velocity_ok), but two finite grid
     * velocity components can make a faster one: saturate, never +Inf. */
    const double vmax = sqrt(vmax2);
    w->stats.max_speed = vmax < (double)FLT_MAX ? (float)vmax : FLT_MAX;
    w->stats.min_j = jmin;
    w->stats.max_j = jmax;
    /* a sleeping block holds the particles it fell asleep with (an edit that
     * adds or removes any wakes it) */
    const mpmStepScratch *s = w->ss;
    long long sleeping = 0;
    if (s->sleep_on)
        for (int k = 0; k < s->nkeys; k++) sleeping += s->asleep[k] ? s->sleep_n[k] : 0;
    if (sleeping > p->count) sleeping = p->count;
    w->stats.sleeping_count = (int)sleeping;
    w->stats.awake_count = p->count - (int)sleeping;
}

int mpm_world_get_stats(const mpmWorld *cw, mpmStats *out) {
    mpmWorld *w = (mpmWorld *)cw; /* only the error buffer is written */
    if (!w) return MPM_ERR_NULL;
    if (!out) return mpm__fail(w, MPM_ERR_NULL, "output stats are NULL");
    *out = w->stats; /* a query, like mpm_world_get_def */
    return MPM_OK;
}

#define fnv mpm__fnv

uint64_t mpm_world_hash(const mpmWorld *w) {
    uint64_t h = 14695981039346656037ull;
    if (!w) return h;
    const mpmParticles *p = &w->p;
    size_t n = (size_t)p->count * sizeof(float);
#define MPM_FLOAT_ARRAY_(name, hashed) {p->name, hashed},
    const struct { const float *a; int hashed; } f[] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_ARRAY_)};
#undef MPM_FLOAT_ARRAY_
    h = fnv(h, &p->count, sizeof p->count);
    h = fnv(h, p->x, (size_t)p->count * sizeof(double));
    h = fnv(h, p->y, (size_t)p->count * sizeof(double));
    for (size_t k = 0; k < sizeof f / sizeof f[0]; k++)
        if (f[k].hashed) h = fnv(h, f[k].a, n);
    h = fnv(h, p->mat, (size_t)p->count);
    return h;
}
