/* The constitutive models, each in one place: presets, validation, the
 * Kirchhoff stress used by particles-to-grid, and the plastic return mapping
 * used by the particle update. */
#include "internal.h"
#include "linalg.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifndef MPM_AVX2_TU /* presets, validation, traits and wave speeds: once, in the baseline copy (see internal.h) */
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
    }
}

#endif

/* ---- stress: Kirchhoff tau = P F^T, per model ------------------------------ */

/* Fixed-corotated (Stomakhin et al. 2012): tau = 2 mu (F - R) F^T + lambda J (J - 1) I. */
MPM_INLINE void stress_corotated(float mu, float lambda, const float F[4], float tau[4]) {
    float R[4];
    mpm__polar_r(F, R);
    float J = F[0] * F[3] - F[1] * F[2];
    float A[4] = {F[0] - R[0], F[1] - R[1], F[2] - R[2], F[3] - R[3]};
    float l = lambda * J * (J - 1.0f);
    tau[0] = 2.0f * mu * (A[0] * F[0] + A[1] * F[1]) + l;
    tau[1] = 2.0f * mu * (A[0] * F[2] + A[1] * F[3]);
    tau[2] = 2.0f * mu * (A[2] * F[0] + A[3] * F[1]);
    tau[3] = 2.0f * mu * (A[2] * F[2] + A[3] * F[3]) + l;
}

/* Stomakhin et al. 2013 eq. 1: the Lame parameters harden by exp(xi (1 - Jp)). */
MPM_INLINE float snow_hardening(float hardening, float jp) {
    return mpm__expf(hardening * (1.0f - jp));
}

/* St. Venant-Kirchhoff with Hencky strain (Klar et al. 2016, eq. 26):
 * tau = U (2 mu e + lambda tr(e) I) U^T with e = log(sigma). */
MPM_INLINE void stress_hencky(float mu, float lambda, const float F[4], float tau[4]) {
    float U[4], sg[2], V[4];
    mpm__svd(F, U, sg, V);
    float e0 = mpm__log_abs(sg[0]), e1 = mpm__log_abs(sg[1]);
    float l = lambda * (e0 + e1);
    float d[2] = {2.0f * mu * e0 + l, 2.0f * mu * e1 + l};
    mpm__usv(U, d, U, tau);
}

/* Kirchhoff stress of particles i0 .. i0+n-1 (n <= MPM_BATCH), all of
 * material id, an elastic, snow or sand model: one model per loop, across the
 * particles, so it vectorises (linalg.h is branch-free). */
void mpm__stress_batch(const mpmWorld *w, int id, int i0, int n, float tau[4][MPM_BATCH]) {
    const mpmParticles *p = &w->p;
    const mpmMaterialDef *m = &w->def.materials[id];
    const float mu = w->cache[id].mu, lambda = w->cache[id].lambda, xi = m->hardening;
    /* restrict, not `omp simd`: GCC 12 does not vectorise omp-simd loops over
     * the small local arrays of linalg.h, but does vectorise these */
    const float *restrict f00 = p->f00 + i0, *restrict f01 = p->f01 + i0, *restrict f10 = p->f10 + i0,
                *restrict f11 = p->f11 + i0, *restrict jp = p->j + i0;
    float *restrict t0 = tau[0], *restrict t1 = tau[1], *restrict t2 = tau[2], *restrict t3 = tau[3];
    const int snow = m->model == MPM_MODEL_SNOW;
    switch (m->model) {
    case MPM_MODEL_ELASTIC:
    case MPM_MODEL_SNOW:
        for (int l = 0; l < n; l++) {
            float F[4] = {f00[l], f01[l], f10[l], f11[l]}, t[4];
            float h = mpm__select_bits(snow, snow_hardening(xi, jp[l]), 1.0f); /* see mpm__select_bits */
            stress_corotated(mu * h, lambda * h, F, t);
            t0[l] = t[0]; t1[l] = t[1]; t2[l] = t[2]; t3[l] = t[3];
        }
        return;
    case MPM_MODEL_SAND:
        for (int l = 0; l < n; l++) {
            float F[4] = {f00[l], f01[l], f10[l], f11[l]}, t[4];
            stress_hencky(mu, lambda, F, t);
            t0[l] = t[0]; t1[l] = t[1]; t2[l] = t[2]; t3[l] = t[3];
        }
        return;
    default:
        for (int l = 0; l < n; l++) tau[0][l] = tau[1][l] = tau[2][l] = tau[3][l] = 0.0f;
    }
}

void mpm__stress(const mpmWorld *w, int i, float tau[4]) {
    const mpmParticles *p = &w->p;
    int id = p->mat[i];
    const mpmMaterialDef *m = &w->def.materials[id];
    const mpmMaterialCache *c = &w->cache[id];
    switch (m->model) {
    case MPM_MODEL_FLUID: {
        /* Weakly compressible fluid, tau = K (J - 1) I (mpm__fluid_tau), from the
         * volumetric energy psi(J) = K (J - 1 - ln J) (tau = J psi'(J)): one of
         * the standard volumetric energies (Doll & Schweizerhof 2000, J. Appl.
         * Mech. 67, 17-21) and the pressure of Hu et al.'s mpm88 (tau = E (J - 1)).
         * Its Cauchy pressure p = -tau/J = K (1/J - 1) = K (rho/rho0 - 1) is the
         * linear equation of state of weakly compressible SPH (the Tait/Cole
         * form B ((rho/rho0)^gamma - 1) with gamma = 1; Monaghan 1994, J. Comput.
         * Phys. 110, 399-406).
         * Why not K J (J - 1) (energy K/2 (J - 1)^2): its pressure K (1 - J)
         * stays below K and its energy below K/2 as J -> 0, so a hard impact
         * can crush water to J = 0; here psi -> infinity as J -> 0, so no
         * finite kinetic energy can.
         * Why not Tait with gamma = 7: its sound speed grows as J^-3, and soft
         * water (TaiCro's, c = 1.2 m/s) sits at J ~ 0.6 at the bottom of a pool,
         * where that is 4.6 times the substeps.
         * Tension: the tensile Cauchy stress K (1 - 1/J) stays below K as
         * J -> infinity (K J (J - 1)'s grows as K (J - 1)); water holds little
         * tension, and a bounded one keeps stretched spray from snapping back.
         * Viscosity adds the deviatoric Kirchhoff stress J eta (C + C^T - tr C I),
         * with C (the MLS affine matrix) standing in for the velocity gradient. */
        float J = p->j[i];
        float pr = mpm__fluid_tau(c->lambda, J);
        tau[0] = tau[3] = pr;
        tau[1] = tau[2] = 0.0f;
        if (m->viscosity > 0.0f) {
            float e = m->viscosity * J;
            float tr = p->c00[i] + p->c11[i];
            tau[0] += e * (2.0f * p->c00[i] - tr);
            tau[3] += e * (2.0f * p->c11[i] - tr);
            tau[1] += e * (p->c01[i] + p->c10[i]);
            tau[2] = tau[1];
        }
        return;
    }
    case MPM_MODEL_ELASTIC:
    case MPM_MODEL_SNOW:
    case MPM_MODEL_SAND: {
        float t[4][MPM_BATCH];
        mpm__stress_batch(w, id, i, 1, t);
        for (int k = 0; k < 4; k++) tau[k] = t[k][0];
        return;
    }
    default:
        tau[0] = tau[1] = tau[2] = tau[3] = 0.0f;
    }
}

/* ---- plasticity: return mapping after F^{n+1} = (I + dt C) F^n ----------- */

/* Snow (Stomakhin et al. 2013, sec. 5): clamp the elastic singular values to
 * [1 - theta_c, 1 + theta_s]; what is clamped away moves into Jp. */
MPM_INLINE void plastic_snow(float lo, float hi, float jmin, float jmax, float F[4], float *jp) {
    float U[4], sg[2], V[4];
    mpm__svd(F, U, sg, V);
    float c0 = mpm__minf(mpm__maxf(sg[0], lo), hi), c1 = mpm__minf(mpm__maxf(sg[1], lo), hi);
    float j = *jp * (sg[0] * sg[1]) / (c0 * c1);
    /* Clamp Jp so exp(xi (1 - Jp)) cannot overflow (and the wave speed stays
     * bounded); the first select also catches NaN. */
    j = j >= jmin ? j : jmin;
    *jp = j > jmax ? jmax : j;
    float d[2] = {c0, c1};
    mpm__usv(U, d, V, F);
}

/* Sand (Klar et al. 2016, Alg. 2 / eq. 27), in Hencky strain e = log sigma:
 * tension beyond cohesion projects to the cone tip (case II), otherwise the
 * deviatoric part shrinks by the plastic multiplier dgamma (case III); inside
 * the cone (case I) F is kept as it is. Cases are selects, not branches. */
MPM_INLINE void plastic_sand(float a, float k, float F[4]) {
    float U[4], sg[2], V[4];
    mpm__svd(F, U, sg, V);
    float e0 = mpm__log_abs(sg[0]), e1 = mpm__log_abs(sg[1]);
    float tr = e0 + e1;
    float h0 = e0 - 0.5f * tr, h1 = e1 - 0.5f * tr;
    float hn = sqrtf(h0 * h0 + h1 * h1);
    int tip = (a > 0.0f) & (a * tr - k >= 0.0f);
    float dg = hn + a * tr - k;
    int elastic = !tip & (dg <= 0.0f) & !((sg[0] < 0.0f) | (sg[1] < 0.0f));
    int project = !tip & (dg > 0.0f) & (hn > 0.0f);
    float f = 1.0f - dg / (project ? hn : 1.0f);
    float tipe = a > 0.0f ? 0.5f * k / (a > 0.0f ? a : 1.0f) : 0.0f;
    e0 = tip ? tipe : project ? 0.5f * tr + h0 * f : e0;
    e1 = tip ? tipe : project ? 0.5f * tr + h1 * f : e1;
    float d[2] = {mpm__expf(e0), mpm__expf(e1)}, Fn[4];
    mpm__usv(U, d, V, Fn);
    for (int q = 0; q < 4; q++) F[q] = elastic ? F[q] : Fn[q];
}

/* The plastic return mapping of particles i0 .. i0+n-1 (n <= MPM_BATCH), all
 * of material id, for the lanes with on[l] set, across the batch. */
void mpm__plasticity_batch(mpmWorld *w, int id, int i0, int n, const int *on) {
    mpmParticles *p = &w->p;
    const mpmMaterialDef *m = &w->def.materials[id];
    const mpmMaterialCache *c = &w->cache[id];
    float *restrict f00 = p->f00 + i0, *restrict f01 = p->f01 + i0, *restrict f10 = p->f10 + i0,
          *restrict f11 = p->f11 + i0, *restrict jp = p->j + i0;
    /* constants in locals: the stores below could alias the material tables */
    const float lo = 1.0f - m->critical_compression, hi = 1.0f + m->critical_stretch;
    const float jmin = m->plastic_j_min, jmax = m->plastic_j_max, a = c->dp_alpha, k = c->dp_k;
    if (m->model == MPM_MODEL_SNOW) {
        for (int l = 0; l < n; l++) {
            float F[4] = {f00[l], f01[l], f10[l], f11[l]}, j = jp[l];
            plastic_snow(lo, hi, jmin, jmax, F, &j);
            f00[l] = mpm__select_bits(on[l], F[0], f00[l]); f01[l] = mpm__select_bits(on[l], F[1], f01[l]);
            f10[l] = mpm__select_bits(on[l], F[2], f10[l]); f11[l] = mpm__select_bits(on[l], F[3], f11[l]);
            jp[l] = mpm__select_bits(on[l], j, jp[l]);
        }
    } else if (m->model == MPM_MODEL_SAND) {
        for (int l = 0; l < n; l++) {
            float F[4] = {f00[l], f01[l], f10[l], f11[l]};
            plastic_sand(a, k, F);
            f00[l] = mpm__select_bits(on[l], F[0], f00[l]); f01[l] = mpm__select_bits(on[l], F[1], f01[l]);
            f10[l] = mpm__select_bits(on[l], F[2], f10[l]); f11[l] = mpm__select_bits(on[l], F[3], f11[l]);
        }
    }
}

#ifndef MPM_AVX2_TU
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
 * fluid). step.c takes the CFL bound from the extremes of j per material, so
 * this must stay monotone in j. */
float mpm__wave_speed_j(const mpmWorld *w, int id, float j) {
    const mpmMaterialDef *m = &w->def.materials[id];
    float c = w->cache[id].wave_speed, cs = w->cache[id].stable_speed;
    if (m->model == MPM_MODEL_SNOW) {
        float h = sqrtf(snow_hardening(m->hardening, j));
        c *= h;
        cs *= h;
    } else if (m->model == MPM_MODEL_FLUID && j > 1.0f) {
        /* c = sqrt(K/rho0) at every J (see above); c_s grows as sqrt(J d tau/dJ / K) */
        cs *= sqrtf(mpm__fluid_stiffness(1.0f, j));
    }
    return fmaxf(c, w->def.cfl * cs);
}
#endif
