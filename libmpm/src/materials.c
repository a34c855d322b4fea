/* The material table: for each model its traits (flags and cost), presets,
 * validation, cached constants and wave speed. Its maths (stress, J update,
 * return mapping) is in models.h. */
#include "materials.h"
#include "models.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---- traits --------------------------------------------------------------- */

/* The costs: sand's SVD, logarithms and return mapping make a particle about
 * 1.5 times an inviscid fluid's, snow's hardening about 1.1, and a viscous
 * fluid takes the scalar stress (about 1.5). The sort sums them per block;
 * the work split corrects them by each thread's measured rate. */
mpmModelTraits mpm__model_traits(const mpmMaterialDef *m) {
    mpmModelTraits t = {0, 0, 0, 0, 0, 1.0f};
    switch (m->model) {
    case MPM_MODEL_FLUID:
        t.fluid = 1;
        t.inviscid = m->viscosity == 0.0f;
        t.cost = t.inviscid ? 1.0f : 1.5f;
        break;
    case MPM_MODEL_ELASTIC: t.uses_f = 1; break;
    case MPM_MODEL_SNOW: t.uses_f = t.plastic = t.j_is_jp = 1, t.cost = 1.1f; break;
    case MPM_MODEL_SAND: t.uses_f = t.plastic = 1, t.cost = 1.5f; break;
    default: break; /* MPM_MODEL_NONE: no particles */
    }
    return t;
}

void mpm__traits_table(const mpmWorld *w, mpmModelTraits t[MPM_MAX_MATERIALS]) {
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) t[m] = mpm__model_traits(&w->def.materials[m]);
}

void mpm__material_table(const mpmWorld *w, mpmMaterialTable *t) {
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        const mpmMaterialDef *md = &w->def.materials[m];
        const mpmModelTraits tr = mpm__model_traits(md);
        t->density[m] = md->density;
        t->mu[m] = md->wall_friction;
        t->bulk[m] = w->cache[m].lambda;
        t->cost[m] = tr.cost;
        t->fluid[m] = tr.fluid;
        t->inviscid_fluid[m] = tr.inviscid;
        t->plastic[m] = tr.plastic;
        t->solid_model[m] = tr.uses_f;
    }
}

/* ---- presets ------------------------------------------------------------ */

static mpmMaterialDef material_blank(mpmModel model, float density) {
    mpmMaterialDef m;
    memset(&m, 0, sizeof m);
    m.model = model;
    m.density = density;
    m.plastic_j_min = 1.0f;
    m.plastic_j_max = 1.0f;
    return m;
}

mpmMaterialDef mpm_material_water(void) {
    mpmMaterialDef m = material_blank(MPM_MODEL_FLUID, 1000.0f);
    m.bulk_modulus = 2.0e5f; /* c = sqrt(K/rho) ~ 14 m/s: Mach ~0.3 for metre-scale flows */
    return m;
}

mpmMaterialDef mpm_material_sand(void) {
    mpmMaterialDef m = material_blank(MPM_MODEL_SAND, 1600.0f);
    m.youngs_modulus = 3.5e5f;
    m.poisson_ratio = 0.3f;
    m.friction_angle = 30.0f;
    m.wall_friction = 0.6f; /* ~ tan 31 deg: a rough floor, so a pile does not slide away */
    /* mu(I) (Jop, Forterre & Pouliquen 2006): their mu_2 - mu_s = 0.26 and
     * I0 = 0.279 (glass beads), for grains of 2 mm (coarse sand) */
    m.friction_delta = 0.26f;
    m.friction_i0 = 0.279f;
    m.grain_diameter = 2.0e-3f;
    return m;
}

mpmMaterialDef mpm_material_jelly(void) {
    mpmMaterialDef m = material_blank(MPM_MODEL_ELASTIC, 1000.0f);
    m.youngs_modulus = 1.0e5f;
    m.poisson_ratio = 0.3f;
    return m;
}

mpmMaterialDef mpm_material_snow(void) {
    /* Stomakhin et al. 2013, Table 2 "reference" snow, scaled to a soft E. */
    mpmMaterialDef m = material_blank(MPM_MODEL_SNOW, 400.0f);
    m.youngs_modulus = 1.4e5f;
    m.poisson_ratio = 0.2f;
    m.critical_compression = 2.5e-2f;
    m.critical_stretch = 7.5e-3f;
    m.hardening = 10.0f;
    /* Jp in [0.3, 5]: the hardening factor exp(xi (1 - Jp)) stays below e^7 ~ 1.1e3,
     * so the wave speed (and the substep count) stays bounded under compaction. */
    m.plastic_j_min = 0.3f;
    m.plastic_j_max = 5.0f;
    return m;
}

/* ---- validation and cached constants -------------------------------------- */

#define BAD(...) do { snprintf(why, n, __VA_ARGS__); return MPM_ERR_INVALID; } while (0)

static int positive(float v) { return mpm__finite(v) && v > 0.0f; }

int mpm__material_check(const mpmMaterialDef *m, char *why, size_t n) {
    if (m->model == MPM_MODEL_NONE) return MPM_OK;
    if (m->model < MPM_MODEL_FLUID || m->model > MPM_MODEL_SAND) BAD("unknown model %d", (int)m->model);
    if (!positive(m->density)) BAD("density must be finite and > 0");
    if (!mpm__finite(m->wall_friction) || m->wall_friction < 0.0f) BAD("wall_friction must be finite and >= 0");
    if (m->model == MPM_MODEL_FLUID) {
        if (!positive(m->bulk_modulus)) BAD("fluid bulk_modulus must be finite and > 0");
        if (!mpm__finite(m->viscosity) || m->viscosity < 0.0f) BAD("fluid viscosity must be finite and >= 0");
        return MPM_OK;
    }
    if (!positive(m->youngs_modulus)) BAD("youngs_modulus must be finite and > 0");
    if (!mpm__finite(m->poisson_ratio) || m->poisson_ratio < 0.0f || m->poisson_ratio >= 0.5f)
        BAD("poisson_ratio must be in [0, 0.5)");
    if (m->model == MPM_MODEL_SNOW) {
        if (!positive(m->critical_compression) || m->critical_compression >= 1.0f)
            BAD("snow critical_compression must be in (0, 1)");
        if (!positive(m->critical_stretch)) BAD("snow critical_stretch must be finite and > 0");
        if (!mpm__finite(m->hardening) || m->hardening < 0.0f || m->hardening > 50.0f)
            BAD("snow hardening must be in [0, 50]");
        if (!positive(m->plastic_j_min) || !mpm__finite(m->plastic_j_max) || m->plastic_j_min > 1.0f ||
            m->plastic_j_max < 1.0f)
            BAD("snow plastic_j_min must be in (0, 1] and plastic_j_max >= 1");
        if (m->hardening * (1.0f - m->plastic_j_min) > 20.0f)
            BAD("snow hardening * (1 - plastic_j_min) must be <= 20 (hardening factor e^20 at most)");
    }
    if (m->model == MPM_MODEL_SAND) {
        if (!mpm__finite(m->friction_angle) || m->friction_angle < 0.0f || m->friction_angle >= 90.0f)
            BAD("sand friction_angle must be in [0, 90) degrees");
        if (!mpm__finite(m->cohesion) || m->cohesion < 0.0f) BAD("sand cohesion must be finite and >= 0");
        if (m->friction_angle == 0.0f && m->cohesion == 0.0f)
            BAD("sand needs friction_angle > 0 or cohesion > 0");
        if (!mpm__finite(m->friction_delta) || m->friction_delta < 0.0f || m->friction_delta >= 1.0f)
            BAD("sand friction_delta must be in [0, 1)");
        if (!mpm__finite(m->friction_i0) || m->friction_i0 < 0.0f || !mpm__finite(m->grain_diameter) ||
            m->grain_diameter < 0.0f)
            BAD("sand friction_i0 and grain_diameter must be finite and >= 0");
        if (m->friction_delta > 0.0f && !(m->friction_i0 >= 1e-6f && m->grain_diameter > 0.0f))
            BAD("sand with friction_delta > 0 needs friction_i0 >= 1e-6 and grain_diameter > 0");
    }
    return MPM_OK;
}

void mpm__material_cache(const mpmMaterialDef *m, mpmMaterialCache *c) {
    memset(c, 0, sizeof *c);
    if (m->model == MPM_MODEL_NONE) return;
    if (m->model == MPM_MODEL_FLUID) {
        c->lambda = m->bulk_modulus;
        c->wave_speed = sqrtf(m->bulk_modulus / m->density);
        c->stable_speed = sqrtf(2.0f * m->bulk_modulus / m->density);
        return;
    }
    float E = m->youngs_modulus, nu = m->poisson_ratio;
    c->mu = E / (2.0f * (1.0f + nu));
    c->lambda = E * nu / ((1.0f + nu) * (1.0f - 2.0f * nu));
    c->wave_speed = sqrtf((c->lambda + 2.0f * c->mu) / m->density);
    c->stable_speed = sqrtf(2.0f * (c->lambda + c->mu) / m->density);
    if (m->model == MPM_MODEL_SAND) {
        /* In 2D the Drucker-Prager cone fitted to Mohr-Coulomb in the plane
         * (the plane-strain fit) is exact: Mohr's circle radius |t1 - t2|/2 <=
         * -p sin(phi) + c cos(phi) with p = tr(tau)/2. With Hencky strain e,
         * tau = 2 mu e + lambda tr(e) I, so |t1 - t2|/2 = sqrt(2) mu |e_hat| and
         * the yield condition is |e_hat| + alpha tr(e) - k <= 0 with
         * alpha = (lambda + mu) sin(phi) / (sqrt(2) mu), k = c cos(phi) / (sqrt(2) mu).
         * An infinite slope of such a material stands up to phi (the angle of repose). */
        float phi = m->friction_angle * 3.14159265358979f / 180.0f;
        c->dp_alpha = (c->lambda + c->mu) * sinf(phi) / (1.41421356f * c->mu);
        c->dp_k = m->cohesion * cosf(phi) / (1.41421356f * c->mu);
        /* mu(I) (models.h, mpm__sand_rate_dl): |tau|/p rises by friction_delta,
         * the cone slope by (lambda + mu) friction_delta / (sqrt 2 mu) */
        c->dp_rate_alpha = (c->lambda + c->mu) * m->friction_delta / (1.41421356f * c->mu);
        c->dp_rate_q = m->friction_delta > 0.0f
                           ? 1.41421356f * m->grain_diameter * sqrtf(m->density / (c->lambda + c->mu)) : 0.0f;
    }
}


/* P-wave speed of particle i, m/s: sets the stability bound dt <= cfl dx / (|v| + c)
 * (Sun, Shinar & Schroeder 2020). Snow's hardening raises the moduli by h, so c
 * by sqrt(h).
 * The fluid is barotropic, p(rho) with p = -tau/J and rho = rho0/J, so its sound
 * speed is c^2 = dp/drho (e.g. Landau & Lifshitz, Fluid Mechanics, sec. 64):
 *     c^2 = (dp/dJ) / (drho/dJ) = (J dtau/dJ - tau) / rho0.
 * The first term is the stiffness of tau itself, the second the geometric one
 * (the current density rho0/J). For tau = K (J - 1) this is K J - K (J - 1) = K
 * for every J: c = sqrt(K/rho0) exactly, the cached wave speed (tau = K J (J - 1)
 * would have c = J sqrt(K/rho0), vanishing as J -> 0).
 *
 * The c returned is the larger of that wave speed and cfl times the stability
 * speed c_s, so that every cfl <= 1 keeps the substep inside the explicit limit
 * dt < dx / c_s, which is below the P-wave CFL 1:
 * with lumped grid mass the highest frequency of the whole system is at most the
 * highest frequency of one particle on its own 3x3 nodes (the element eigenvalue
 * bound: sparse particles, spray, are the worst case). For one particle the APIC
 * transfer keeps v and C exactly, so the substep is symplectic Euler on its
 * affine modes, stable only while dt omega < 2. With D = dx^2/4 I the inertia of
 * an affine mode is m dx^2/4 per |C|^2, and the stiffest one, a dilatation, has
 * omega^2 = 8 (lambda + mu) / (rho dx^2), so c_s = omega dx / 2 =
 * sqrt(2 (lambda + mu) / rho). For a fluid lambda + mu is its stiffness
 * J d tau/dJ at the current J (mpm__fluid_stiffness; V0 and m are fixed, so the
 * geometric term of the sound speed does not enter): c_s = sqrt(2 K J / rho0).
 * In units of the P-wave speed the limit is CFL 1/sqrt(2) = 0.71 for a fluid at
 * J = 1, 0.84 for nu = 0.3, 0.89 for nu = 0.2 (one particle at a fixed substep
 * blows up at 0.72 (water) and 0.84 (jelly)). For J <= 1 the fluid's c_s uses
 * the J = 1 value, an upper bound; both terms stay monotone in j. */
/* For a particle of material id whose j field is j (Jp for snow, J for a
 * fluid). The step takes the CFL bound from the extremes of j per material, so
 * this must stay monotone in j. */
float mpm__wave_speed_j(const mpmWorld *w, int id, float j) {
    const mpmMaterialDef *m = &w->def.materials[id];
    float c = w->cache[id].wave_speed, cs = w->cache[id].stable_speed;
    if (m->model == MPM_MODEL_SNOW) {
        float h = sqrtf(mpm__snow_hardening(m->hardening, j));
        c *= h;
        cs *= h;
    } else if (m->model == MPM_MODEL_FLUID && j > 1.0f) {
        /* c = sqrt(K/rho0) at every J (see above); c_s grows as sqrt(J d tau/dJ / K) */
        cs *= sqrtf(mpm__fluid_stiffness(1.0f, j));
    }
    return fmaxf(c, w->def.cfl * cs);
}
