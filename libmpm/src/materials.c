/* The constitutive models, each in one place: presets, validation, the
 * Kirchhoff stress used by particles-to-grid, and the plastic return mapping
 * used by the particle update. */
#include "internal.h"
#include "linalg.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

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
        return;
    }
    float E = m->youngs_modulus, nu = m->poisson_ratio;
    c->mu = E / (2.0f * (1.0f + nu));
    c->lambda = E * nu / ((1.0f + nu) * (1.0f - 2.0f * nu));
    c->wave_speed = sqrtf((c->lambda + 2.0f * c->mu) / m->density);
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

/* ---- stress: Kirchhoff tau = P F^T, per model ------------------------------ */

/* Fixed-corotated (Stomakhin et al. 2012): tau = 2 mu (F - R) F^T + lambda J (J - 1) I. */
static void stress_corotated(float mu, float lambda, const float F[4], float tau[4]) {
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
static float snow_hardening(const mpmMaterialDef *m, float jp) {
    return expf(m->hardening * (1.0f - jp));
}

void mpm__stress(const mpmWorld *w, int i, float tau[4]) {
    const mpmParticles *p = &w->p;
    int id = p->mat[i];
    const mpmMaterialDef *m = &w->def.materials[id];
    const mpmMaterialCache *c = &w->cache[id];
    float F[4] = {p->f00[i], p->f01[i], p->f10[i], p->f11[i]};
    switch (m->model) {
    case MPM_MODEL_FLUID: {
        /* Weakly compressible: energy K/2 (J-1)^2 gives tau = K J (J - 1) I.
         * Known limit: the Cauchy pressure K (1 - J) stops growing as J -> 0, so
         * very hard impacts can crush water (docs/RELIABILITY.md, open).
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
        stress_corotated(c->mu, c->lambda, F, tau);
        return;
    case MPM_MODEL_SNOW: {
        float h = snow_hardening(m, p->j[i]);
        stress_corotated(c->mu * h, c->lambda * h, F, tau);
        return;
    }
    case MPM_MODEL_SAND: {
        /* St. Venant-Kirchhoff with Hencky strain (Klar et al. 2016, eq. 26):
         * tau = U (2 mu e + lambda tr(e) I) U^T with e = log(sigma). */
        float U[4], s[2], V[4];
        mpm__svd(F, U, s, V);
        float e0 = logf(fmaxf(fabsf(s[0]), 1e-6f)), e1 = logf(fmaxf(fabsf(s[1]), 1e-6f));
        float l = c->lambda * (e0 + e1);
        float d[2] = {2.0f * c->mu * e0 + l, 2.0f * c->mu * e1 + l};
        mpm__usv(U, d, U, tau);
        return;
    }
    default:
        tau[0] = tau[1] = tau[2] = tau[3] = 0.0f;
    }
}

/* ---- plasticity: return mapping after F^{n+1} = (I + dt C) F^n ----------- */

/* Snow (Stomakhin et al. 2013, sec. 5): clamp the elastic singular values to
 * [1 - theta_c, 1 + theta_s]; what is clamped away moves into Jp. */
static void plastic_snow(mpmWorld *w, int i, const mpmMaterialDef *m) {
    mpmParticles *p = &w->p;
    float F[4] = {p->f00[i], p->f01[i], p->f10[i], p->f11[i]};
    float U[4], s[2], V[4];
    mpm__svd(F, U, s, V);
    float lo = 1.0f - m->critical_compression, hi = 1.0f + m->critical_stretch;
    float c0 = fminf(fmaxf(s[0], lo), hi), c1 = fminf(fmaxf(s[1], lo), hi);
    float jp = p->j[i] * (s[0] * s[1]) / (c0 * c1);
    /* Clamp Jp so exp(xi (1 - Jp)) cannot overflow (and the wave speed stays bounded). */
    if (!(jp >= m->plastic_j_min)) jp = m->plastic_j_min; /* also catches NaN */
    if (jp > m->plastic_j_max) jp = m->plastic_j_max;
    p->j[i] = jp;
    float d[2] = {c0, c1}, Fn[4];
    mpm__usv(U, d, V, Fn);
    p->f00[i] = Fn[0]; p->f01[i] = Fn[1]; p->f10[i] = Fn[2]; p->f11[i] = Fn[3];
}

/* Sand (Klar et al. 2016, Alg. 2 / eq. 27), in Hencky strain e = log sigma:
 * tension beyond cohesion projects to the cone tip, otherwise the deviatoric
 * part shrinks by the plastic multiplier dgamma. */
static void plastic_sand(mpmWorld *w, int i, const mpmMaterialCache *c) {
    mpmParticles *p = &w->p;
    float F[4] = {p->f00[i], p->f01[i], p->f10[i], p->f11[i]};
    float U[4], s[2], V[4];
    mpm__svd(F, U, s, V);
    float e0 = logf(fmaxf(fabsf(s[0]), 1e-6f)), e1 = logf(fmaxf(fabsf(s[1]), 1e-6f));
    float tr = e0 + e1;
    float h0 = e0 - 0.5f * tr, h1 = e1 - 0.5f * tr;
    float hn = sqrtf(h0 * h0 + h1 * h1);
    float a = c->dp_alpha, k = c->dp_k;
    if (a > 0.0f && a * tr - k >= 0.0f) {
        /* Case II: the tip of the cone; pure (cohesive) dilation remains. */
        e0 = e1 = (a > 0.0f ? 0.5f * k / a : 0.0f);
    } else {
        float dg = hn + a * tr - k;
        if (dg <= 0.0f && !(s[0] < 0.0f || s[1] < 0.0f)) return; /* Case I: elastic, F unchanged */
        if (dg > 0.0f && hn > 0.0f) {
            float f = 1.0f - dg / hn; /* Case III: project the deviator onto the cone */
            e0 = 0.5f * tr + h0 * f;
            e1 = 0.5f * tr + h1 * f;
        }
    }
    float d[2] = {expf(e0), expf(e1)}, Fn[4];
    mpm__usv(U, d, V, Fn);
    p->f00[i] = Fn[0]; p->f01[i] = Fn[1]; p->f10[i] = Fn[2]; p->f11[i] = Fn[3];
}

int mpm__plasticity(const mpmWorld *cw, int i) {
    mpmWorld *w = (mpmWorld *)cw;
    int id = w->p.mat[i];
    const mpmMaterialDef *m = &w->def.materials[id];
    if (m->model == MPM_MODEL_SNOW) plastic_snow(w, i, m);
    else if (m->model == MPM_MODEL_SAND) plastic_sand(w, i, &w->cache[id]);
    return 0;
}

/* P-wave speed of particle i, m/s: sets the stability bound dt <= cfl dx / (|v| + c)
 * (Sun, Shinar & Schroeder 2020). Snow's hardening raises the moduli by h, so c
 * by sqrt(h); a stretched fluid (J > 1) stiffens as d tau/dJ = K (2J - 1). */
float mpm__wave_speed(const mpmWorld *w, int i) { return mpm__wave_speed_j(w, w->p.mat[i], w->p.j[i]); }

/* The same for a particle of material id whose j field is j. step.c takes the
 * CFL bound from the extremes of j per material, so this must stay monotone in j. */
float mpm__wave_speed_j(const mpmWorld *w, int id, float j) {
    const mpmMaterialDef *m = &w->def.materials[id];
    float c = w->cache[id].wave_speed;
    if (m->model == MPM_MODEL_SNOW) return c * sqrtf(snow_hardening(m, j));
    if (m->model == MPM_MODEL_FLUID) return j > 1.0f ? c * sqrtf(2.0f * j - 1.0f) : c;
    return c;
}
