/* Stress cases that need the library's internals (as tests/c does):
 *
 *   cfl-fixed-*   the CFL sweep with adaptivity off. The public API has no switch
 *                 for that: cfl is limited to (0, 1] and the substep is always
 *                 min(max_substep, cfl dx / (|v| + c)). We create the world with
 *                 cfl = 1 and max_substep = the fixed substep h = CFL dx / c0, and
 *                 zero the cached wave and stability speeds, so the bound keeps only its |v|
 *                 term (dx / |v|, far above h for a resting block). A substep the
 *                 library had to shorten below h means particle speeds reached
 *                 dx/h = c0/CFL: we count that as a blow-up too.
 *   inverted-F-*  particles whose deformation gradient is inverted, reflected,
 *                 zero or rank-1 (there is no public call to set F).
 */
#include "stress.h"
#include "materials.h"
#include "stats.h"
#include "stencil.h"
#include "step.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* P-wave speed of a material at rest, m/s (as materials.c computes it). */
static float p_wave(const mpmMaterialDef *m) {
    if (m->model == MPM_MODEL_FLUID) return sqrtf(m->bulk_modulus / m->density);
    float E = m->youngs_modulus, nu = m->poisson_ratio;
    float mu = E / (2.0f * (1.0f + nu)), la = E * nu / ((1.0f + nu) * (1.0f - 2.0f * nu));
    return sqrtf((la + 2.0f * mu) / m->density);
}

/* The largest CFL (in units of p_wave) the adaptive controller takes for the
 * material at rest with cfl = 1: c0 / max(c0, c_s), with the stability speed
 * c_s = sqrt(2 (lambda + mu)/rho) (K for lambda + mu of a fluid; materials.c,
 * mpm__wave_speed_j): 1/sqrt(2) for a fluid, 0.84 at nu = 0.3. */
static float controller_cfl(const mpmMaterialDef *m) {
    float s;
    if (m->model == MPM_MODEL_FLUID) {
        s = sqrtf(2.0f * m->bulk_modulus / m->density);
    } else {
        float E = m->youngs_modulus, nu = m->poisson_ratio;
        float mu = E / (2.0f * (1.0f + nu)), la = E * nu / ((1.0f + nu) * (1.0f - 2.0f * nu));
        s = sqrtf(2.0f * (la + mu) / m->density);
    }
    float c0 = p_wave(m);
    return c0 / fmaxf(c0, s);
}

static const char *const mat_names[4] = {"water", "sand", "jelly", "snow"};

/* One run at a fixed CFL: returns 1 if stable. why gets the failure. */
static int fixed_cfl_run(int material, float cfl, int n, int substeps, char *why, size_t wn) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = n;
    d.cell_size = 1.0f / (float)n;
    d.capacity = 8 * n * n;
    d.cfl = 1.0f;
    float c0 = p_wave(&d.materials[material]);
    float h = cfl * d.cell_size / c0;
    d.max_substep = h;
    mpmWorld *w = stress_world(&d);
    if (!w) {
        snprintf(why, wn, "create failed");
        return 0;
    }
    for (int k = 0; k < MPM_MAX_MATERIALS; k++) w->cache[k].wave_speed = w->cache[k].stable_speed = 0.0f; /* adaptivity off */
    stress_block(w, material, 0.15f, d.cell_size, 0.65f, 0.4f, 4, 0.0f, 0.0f, 0.05f, 7u + (uint64_t)material);
    double budget = stress_budget(w, 0.0);
    int ok = 1;
    for (int s = 0; s < substeps && ok; s++) {
        int r = mpm_world_step(w, h);
        if (r == MPM_ERR_UNSTABLE) {
            char sub[256];
            if (!stress_sane(w, 0.0, sub, sizeof sub)) snprintf(why, wn, "UNSTABLE left a bad state: %s", sub);
            else snprintf(why, wn, "clean MPM_ERR_UNSTABLE at substep %d", s);
            ok = 0;
            break;
        }
        if (r < 0) {
            snprintf(why, wn, "step failed: %s", mpm_world_last_error(w));
            ok = -1;
            break;
        }
        mpmStats st;
        mpm_world_get_stats(w, &st);
        if (st.last_substep < 0.999f * h) {
            snprintf(why, wn, "speed reached the CFL limit at substep %d (max speed %.3g m/s)", s, (double)st.max_speed);
            ok = 0;
            break;
        }
        if ((s & 15) == 15 || s == substeps - 1) {
            char sub[400];
            if (!stress_sane(w, budget, sub, sizeof sub)) {
                snprintf(why, wn, "substep %d: %s", s, sub);
                ok = 0;
            }
        }
    }
    /* Whatever happened, the state must still be finite and inside. */
    char sub[256];
    if (ok != 1 && !stress_sane(w, 0.0, sub, sizeof sub)) {
        snprintf(why, wn, "blow-up escaped the checks: %s", sub);
        ok = -1;
    }
    mpm_world_destroy(w);
    return ok;
}

/* Sweep CFL 0.1 .. 2.0 for one material; record the critical CFL (first
 * unstable value). Pass: nothing ever escapes (positions inside, state finite,
 * or a clean UNSTABLE) and the critical CFL is above the largest CFL the
 * adaptive controller takes at rest (controller_cfl, for cfl = 1, the largest
 * cfl a world definition accepts). */
static int cfl_fixed(StressCtx *ctx, int material) {
    int n = ctx->long_mode ? 64 : 32, substeps = ctx->long_mode ? 3000 : 600;
    float critical = 0.0f;
    char why[512] = "", first_why[512] = "";
    int escaped = 0;
    for (int k = 1; k <= 20; k++) {
        float cfl = 0.1f * (float)k;
        int r = fixed_cfl_run(material, cfl, n, substeps, why, sizeof why);
        if (r == -1) {
            escaped = 1;
            snprintf(first_why, sizeof first_why, "CFL %.1f: %s", (double)cfl, why);
            break;
        }
        if (r == 0 && critical == 0.0f) {
            critical = cfl;
            snprintf(first_why, sizeof first_why, "%s", why);
            if (!ctx->long_mode) break; /* short mode: stop at the first unstable value */
        }
    }
    if (escaped) {
        snprintf(ctx->detail, sizeof ctx->detail, "%s: %s", mat_names[material], first_why);
        return 0;
    }
    mpmWorldDef d = mpm_world_default();
    float limit = controller_cfl(&d.materials[material]);
    if (critical == 0.0f)
        snprintf(ctx->detail, sizeof ctx->detail, "%s %dx%d, %d substeps: stable at every CFL 0.1..2.0 (critical > 2.0)",
                 mat_names[material], n, n, substeps);
    else
        snprintf(ctx->detail, sizeof ctx->detail, "%s %dx%d, %d substeps: critical CFL %.1f, controller's %.2f (%s)",
                 mat_names[material], n, n, substeps, (double)critical, (double)limit, first_why);
    return critical == 0.0f || critical > limit;
}

static int cfl_fixed_water(StressCtx *c) { return cfl_fixed(c, MPM_WATER); }
static int cfl_fixed_sand(StressCtx *c) { return cfl_fixed(c, MPM_SAND); }
static int cfl_fixed_jelly(StressCtx *c) { return cfl_fixed(c, MPM_JELLY); }
static int cfl_fixed_snow(StressCtx *c) { return cfl_fixed(c, MPM_SNOW); }

/* ---- inverted / degenerate deformation gradients ------------------------------ */

/* Elastic energy density bound of F for the fixed-corotated model, per unit
 * volume: mu |F - R|^2 + lambda/2 (J - 1)^2 (with R = identity as an upper bound). */
static double energy_bound(const mpmWorld *w, int material, const float F[4]) {
    const mpmMaterialCache *c = &w->cache[material];
    double a = F[0] - 1.0, b = F[1], e = F[2], f = F[3] - 1.0;
    double J = (double)F[0] * F[3] - (double)F[1] * F[2];
    double hard = w->def.materials[material].model == MPM_MODEL_SNOW ? exp(w->def.materials[material].hardening) : 1.0;
    return hard * (c->mu * (a * a + b * b + e * e + f * f) + 0.5 * c->lambda * (J - 1.0) * (J - 1.0) +
                   /* sand's Hencky energy at the 1e-6 singular-value floor */
                   (c->mu + c->lambda) * 2.0 * 13.8 * 13.8);
}

static int inverted(StressCtx *ctx) {
    /* F values: inverted (det < 0), reflected, zero, rank-1, nearly singular,
     * strongly inverted, and huge. */
    static const float Fs[][4] = {
        {-1.0f, 0.0f, 0.0f, 1.0f}, {0.5f, 0.0f, 0.0f, -0.5f}, {0.0f, 0.0f, 0.0f, 0.0f},
        {1.0f, 1.0f, 1.0f, 1.0f},  {1e-7f, 0.0f, 0.0f, 1e-7f}, {-2.0f, 0.3f, 0.1f, -0.01f},
        {0.0f, -1.0f, 1.0f, 0.0f}, {1e-30f, 0.0f, 0.0f, -1e-30f}};
    const int nF = (int)(sizeof Fs / sizeof Fs[0]);
    const int mats[3] = {MPM_SAND, MPM_JELLY, MPM_SNOW};
    int frames = ctx->long_mode ? 120 : 8, runs = 0, unstable_runs = 0;
    long long total = 0;
    for (int mi = 0; mi < 3; mi++)
        for (int k = 0; k < nF; k++) {
            mpmWorldDef d = mpm_world_default();
            d.grid_width = d.grid_height = 48;
            d.cell_size = 1.0f / 48.0f;
            d.capacity = 20000;
            mpmWorld *w = stress_world(&d);
            if (!w) return 0;
            /* a block of the material, and one lone particle, with F set */
            stress_block(w, mats[mi], 0.3f, 0.05f, 0.6f, 0.3f, 4, 0.0f, 0.0f, 0.0f, 11u);
            float lone[2] = {0.5f, 0.7f};
            mpm_particles_add(w, mats[mi], 1, lone, NULL);
            int n = w->p.count;
            double extra = 0.0;
            for (int i = 0; i < n; i += (i < n - 1 ? 5 : 1)) { /* every 5th, and the lone one */
                w->p.f00[i] = Fs[k][0]; w->p.f01[i] = Fs[k][1];
                w->p.f10[i] = Fs[k][2]; w->p.f11[i] = Fs[k][3];
                extra += w->p.vol[i] * energy_bound(w, mats[mi], Fs[k]);
            }
            mpm__refresh_stats(w);
            double budget = stress_budget(w, 1.25 * extra);
            int unstable;
            long long sub;
            char why[512];
            int ok = stress_run(w, frames, 1.0f / 60.0f, budget, &unstable, &sub, why, sizeof why);
            total += sub;
            runs++;
            unstable_runs += unstable;
            mpm_world_destroy(w);
            if (!ok) {
                snprintf(ctx->detail, sizeof ctx->detail, "%s with F = [%g %g; %g %g]: %s", mat_names[mats[mi]],
                         (double)Fs[k][0], (double)Fs[k][1], (double)Fs[k][2], (double)Fs[k][3], why);
                return 0;
            }
        }
    snprintf(ctx->detail, sizeof ctx->detail,
             "%d runs (sand, jelly, snow x %d inverted/zero/rank-1/reflected F), %d frames each, %lld substeps; %d ended "
             "in a clean UNSTABLE",
             runs, nF, frames, total, unstable_runs);
    return 1;
}

/* The public-API route to a degenerate F: a fluid compressed to a tiny J,
 * converted to jelly/snow/sand (F restarts as sqrt(J) I), then stepped. */
static int convert_tiny_j(StressCtx *ctx) {
    const int mats[3] = {MPM_SAND, MPM_JELLY, MPM_SNOW};
    const float Js[3] = {1e-6f, 1e-20f, 0.05f};
    long long total = 0;
    for (int mi = 0; mi < 3; mi++)
        for (int k = 0; k < 3; k++) {
            mpmWorldDef d = mpm_world_default();
            d.grid_width = d.grid_height = 48;
            d.cell_size = 1.0f / 48.0f;
            d.capacity = 20000;
            mpmWorld *w = stress_world(&d);
            if (!w) return 0;
            stress_block(w, MPM_WATER, 0.3f, 0.05f, 0.6f, 0.3f, 4, 0.0f, 0.0f, 0.0f, 5u);
            for (int i = 0; i < w->p.count; i++) w->p.j[i] = Js[k]; /* as if compressed */
            int conv = mpm_particles_convert_rect(w, 0.0f, 0.0f, 1.0f, 1.0f, 1u << MPM_WATER, mats[mi]);
            mpm__refresh_stats(w);
            double extra = 0.0;
            for (int i = 0; i < w->p.count; i++) {
                float F[4] = {w->p.f00[i], w->p.f01[i], w->p.f10[i], w->p.f11[i]};
                extra += w->p.vol[i] * energy_bound(w, mats[mi], F);
            }
            int unstable;
            long long sub;
            char why[512];
            int ok = conv > 0 && stress_run(w, ctx->long_mode ? 120 : 8, 1.0f / 60.0f, stress_budget(w, 1.25 * extra),
                                            &unstable, &sub, why, sizeof why);
            total += sub;
            mpm_world_destroy(w);
            if (!ok) {
                snprintf(ctx->detail, sizeof ctx->detail, "water at J=%g converted to %s: %s", (double)Js[k],
                         mat_names[mats[mi]], conv > 0 ? why : "convert failed");
                return 0;
            }
        }
    snprintf(ctx->detail, sizeof ctx->detail, "water at J = 1e-6, 1e-20, 0.05 converted to sand/jelly/snow: %lld substeps sane",
             total);
    return 1;
}

const StressCase stress_cases_internal[] = {
    {"cfl-fixed-water", "CFL sweep 0.1..2.0, adaptivity off (internal), water", cfl_fixed_water, 0},
    {"cfl-fixed-sand", "CFL sweep 0.1..2.0, adaptivity off (internal), sand", cfl_fixed_sand, 0},
    {"cfl-fixed-jelly", "CFL sweep 0.1..2.0, adaptivity off (internal), jelly", cfl_fixed_jelly, 0},
    {"cfl-fixed-snow", "CFL sweep 0.1..2.0, adaptivity off (internal), snow", cfl_fixed_snow, 0},
    {"inverted-F", "particles with inverted, reflected, zero, rank-1 F (internal)", inverted, 0},
    {"convert-tiny-J", "fluid at tiny J converted to solids (degenerate F)", convert_tiny_j, 0},
    {NULL, NULL, NULL, 0}};
