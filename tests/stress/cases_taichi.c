/* The configurations that crash or explode Taichi's examples, rebuilt in
 * libmpm. Each must run to completion: sane every frame, no NaN.
 *
 *   taichi-3162   mpm88 with n_grid raised from 128 to 200 (taichi-dev/taichi#3162:
 *                 the example explodes because its fixed dt no longer meets CFL).
 *                 mpm88: 8192 particles in [0.2, 0.6]^2 moving at (0, -1), p_rho 1,
 *                 p_vol (dx/2)^2, E 400 (weakly compressible, c = 20 m/s), g 9.8,
 *                 walls 3 cells thick, 50 substeps of 2e-4 s per frame.
 *   taichi-8345   mpm88 at 256x256 with dt 2e-4 (taichi-dev/taichi#8345: illegal
 *                 address / segfault). Here max_substep = 2e-4 s as the user asked,
 *                 the CFL bound takes over where 2e-4 is too long; and once more with
 *                 adaptivity off (internal), where CFL = 2e-4 * 20 * 256 = 1.02.
 *   taichi-8260   mpm99 (water, jelly, snow blocks; E 5e3, nu 0.2) driven into a
 *                 degenerate deformation gradient (taichi-dev/taichi#8260: NaN):
 *                 slammed into the floor at 30 m/s, and with F set to zero or
 *                 rank-1 for some particles (internal).
 */
#include "stress.h"
#include "materials.h"
#include "stats.h"
#include "stencil.h"
#include "step.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static mpmWorld *mpm88(int n, float max_substep, int fixed) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = n;
    d.cell_size = 1.0f / (float)n;
    d.gravity[1] = -9.8f;
    d.capacity = 8192;
    d.cfl = fixed ? 1.0f : 0.5f;
    d.max_substep = max_substep;
    d.boundary = MPM_BOUNDARY_SEPARATE;
    mpmMaterialDef m = mpm_material_water();
    m.density = 1.0f;
    m.bulk_modulus = 400.0f;
    d.materials[0] = m;
    mpmWorld *w = stress_world(&d);
    if (!w) return NULL;
    if (fixed)
        for (int k = 0; k < MPM_MAX_MATERIALS; k++) w->cache[k].wave_speed = w->cache[k].stable_speed = 0.0f;
    /* mpm88's bound = 3: walls three cells thick */
    float t = 3.0f / (float)n;
    mpm_solid_set_rect(w, 0.0f, 0.0f, t, 1.0f, 1, MPM_SOLID_ANY);
    mpm_solid_set_rect(w, 1.0f - t, 0.0f, 1.0f, 1.0f, 1, MPM_SOLID_ANY);
    mpm_solid_set_rect(w, 0.0f, 0.0f, 1.0f, t, 1, MPM_SOLID_ANY);
    mpm_solid_set_rect(w, 0.0f, 1.0f - t, 1.0f, 1.0f, 1, MPM_SOLID_ANY);
    float *xy = malloc(sizeof(float) * 2 * 8192), *v = malloc(sizeof(float) * 2 * 8192);
    StressRng r;
    rng_seed(&r, 88u);
    for (int i = 0; i < 8192; i++) {
        xy[2 * i] = 0.2f + 0.4f * rng_unit(&r);
        xy[2 * i + 1] = 0.2f + 0.4f * rng_unit(&r);
        v[2 * i] = 0.0f;
        v[2 * i + 1] = -1.0f;
    }
    float vol = 0.25f * d.cell_size * d.cell_size;
    int st = mpm_particles_add_with_volume(w, 0, 8192, xy, v, vol);
    free(xy);
    free(v);
    if (st != 8192) {
        mpm_world_destroy(w);
        return NULL;
    }
    return w;
}

/* allow_unstable: with adaptivity off at CFL > 1 an explicit solver cannot stay
 * stable; what must hold is that it stops with a clean MPM_ERR_UNSTABLE and a
 * finite, in-domain state (Taichi segfaults there). */
static int run_mpm88(StressCtx *ctx, int n, int fixed, const char *label, int allow_unstable) {
    int frames = ctx->long_mode ? 400 : 60; /* frames of 50 x 2e-4 = 1e-2 s */
    mpmWorld *w = mpm88(n, 2e-4f, fixed);
    if (!w) {
        snprintf(ctx->detail, sizeof ctx->detail, "%s: setup failed", label);
        return 0;
    }
    double budget = stress_budget(w, 0.0);
    int unstable;
    long long sub;
    char why[512];
    int ok = stress_run(w, frames, 50 * 2e-4f, budget, &unstable, &sub, why, sizeof why);
    mpmStats s;
    mpm_world_get_stats(w, &s);
    mpm_world_destroy(w);
    if (!ok || (unstable && !allow_unstable)) {
        snprintf(ctx->detail, sizeof ctx->detail, "%s: %s", label, why);
        return 0;
    }
    if (unstable) {
        snprintf(ctx->detail, sizeof ctx->detail, "%s: stopped cleanly, state finite and inside (%s)", label, why);
        return 1;
    }
    snprintf(ctx->detail, sizeof ctx->detail, "%s: %d frames (%.2f s) ran to completion, %lld substeps (last %.3g s), J in [%.3f, %.3f]",
             label, frames, s.time, sub, (double)s.last_substep, (double)s.min_j, (double)s.max_j);
    return 1;
}

static int taichi_3162(StressCtx *ctx) {
    if (!run_mpm88(ctx, 128, 0, "mpm88 128", 0)) return 0;
    char keep[512];
    snprintf(keep, sizeof keep, "%.500s", ctx->detail);
    if (!run_mpm88(ctx, 200, 0, "mpm88 200", 0)) return 0;
    char d2[512];
    snprintf(d2, sizeof d2, "%.500s", ctx->detail);
    snprintf(ctx->detail, sizeof ctx->detail, "%.240s; %.240s", d2, keep);
    return 1;
}

static int taichi_8345(StressCtx *ctx) {
    if (!run_mpm88(ctx, 256, 0, "256x256 max_substep 2e-4", 0)) return 0;
    char keep[512];
    snprintf(keep, sizeof keep, "%.500s", ctx->detail);
    if (!run_mpm88(ctx, 256, 1, "256x256 fixed 2e-4 (CFL 1.02, internal)", 1)) return 0;
    char d2[512];
    snprintf(d2, sizeof d2, "%.500s", ctx->detail);
    snprintf(ctx->detail, sizeof ctx->detail, "%.240s; %.240s", keep, d2);
    return 1;
}

/* mpm99: three blocks (water, jelly, snow) of E 5e3, nu 0.2, rho 1. */
static int taichi_8260(StressCtx *ctx) {
    int frames = ctx->long_mode ? 120 : 4;
    long long total = 0;
    for (int variant = 0; variant < 2; variant++) {
        mpmWorldDef d = mpm_world_default(); /* 128 x 128 as mpm99 (long mode); 64 x 64 short */
        if (!ctx->long_mode) {
            d.grid_width = d.grid_height = 64;
            d.cell_size = 1.0f / 64.0f;
        }
        d.capacity = 20000;
        d.gravity[1] = -9.8f * 1.0f;
        mpmMaterialDef water = mpm_material_water(), jelly = mpm_material_jelly(), snow = mpm_material_snow();
        water.density = jelly.density = snow.density = 1.0f;
        float E = 5e3f, nu = 0.2f;
        water.bulk_modulus = E / (3.0f * (1.0f - 2.0f * nu));
        jelly.youngs_modulus = 0.3f * E; /* mpm99: jelly h = 0.3 */
        jelly.poisson_ratio = nu;
        snow.youngs_modulus = E;
        snow.poisson_ratio = nu;
        snow.critical_stretch = 4.5e-3f;
        d.materials[MPM_WATER] = water;
        d.materials[MPM_JELLY] = jelly;
        d.materials[MPM_SNOW] = snow;
        mpmWorld *w = stress_world(&d);
        if (!w) return 0;
        const int mats[3] = {MPM_WATER, MPM_JELLY, MPM_SNOW};
        float vy = variant == 0 ? -30.0f : 0.0f;
        for (int g = 0; g < 3; g++)
            mpm_particles_fill_rect(w, mats[g], 0.3f + 0.1f * (float)g, 0.05f + 0.32f * (float)g, 0.5f + 0.1f * (float)g,
                                    0.25f + 0.32f * (float)g, 4, 0.0f, vy, (uint32_t)g + 1u);
        double extra = 0.0;
        if (variant == 1) {
            /* degenerate F: zero, rank-1, and inverted, for every 7th solid particle */
            for (int i = 0; i < w->p.count; i++) {
                if (w->def.materials[w->p.mat[i]].model == MPM_MODEL_FLUID || i % 7) continue;
                float F[3][4] = {{0, 0, 0, 0}, {1, 2, 0.5f, 1}, {0.2f, 0, 0, -0.2f}};
                const float *f = F[(i / 7) % 3];
                w->p.f00[i] = f[0]; w->p.f01[i] = f[1]; w->p.f10[i] = f[2]; w->p.f11[i] = f[3];
                const mpmMaterialCache *c = &w->cache[w->p.mat[i]];
                extra += w->p.vol[i] * 1e5 * (c->mu + c->lambda); /* generous: e^10 hardening x |F - I|^2 */
            }
            mpm__refresh_stats(w);
        }
        double budget = stress_budget(w, extra);
        int unstable;
        long long sub;
        char why[512];
        int ok = 1;
        for (int f = 0; f < frames && ok; f++) {
            double t0 = stress_now();
            ok = stress_run(w, 1, 1.0f / 60.0f, budget, &unstable, &sub, why, sizeof why) && !unstable;
            total += sub;
            if (getenv("STRESS_VERBOSE"))
                fprintf(stderr, "  mpm99 variant %d frame %d: %lld substeps, %.2f s\n", variant, f, sub, stress_now() - t0);
        }
        mpm_world_destroy(w);
        if (!ok) {
            snprintf(ctx->detail, sizeof ctx->detail, "mpm99 %s: %s", variant ? "with degenerate F" : "slammed at 30 m/s", why);
            return 0;
        }
    }
    snprintf(ctx->detail, sizeof ctx->detail, "mpm99 slammed at 30 m/s, and with zero/rank-1/inverted F: %d frames each ran to completion, %lld substeps, no NaN", frames, total);
    return 1;
}

const StressCase stress_cases_taichi[] = {
    {"taichi-3162-mpm88-200", "mpm88 at n_grid 200 (taichi#3162)", taichi_3162, 0},
    {"taichi-8345-256-dt2e-4", "mpm88 at 256x256, dt 2e-4 (taichi#8345)", taichi_8345, 0},
    {"taichi-8260-degenerate-F", "mpm99 with degenerate F (taichi#8260)", taichi_8260, 0},
    {NULL, NULL, NULL, 0}};
