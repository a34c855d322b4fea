/* Numerical stress cases through the public API only. */
#include "stress.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const mat_names[4] = {"water", "sand", "jelly", "snow"};

/* Shared by the cases below: a note per run that ended in a clean UNSTABLE. */
#define UNSTABLE_OK(label)                                                      \
    do {                                                                        \
        if (!ok) {                                                              \
            snprintf(ctx->detail, sizeof ctx->detail, "%s: %s", (label), why);  \
            return 0;                                                           \
        }                                                                       \
        if (unstable) nunst++, stress_note(notes, sizeof notes, (label), why);  \
    } while (0)

static mpmWorldDef small_def(int n) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = n;
    d.cell_size = 1.0f / (float)n;
    d.capacity = 16 * n * n;
    return d;
}

/* Run a prepared world for frames of 1/60 s with the standard budget plus extra. */
static int run_std(mpmWorld *w, int frames, double extra, char *why, size_t n, long long *sub, int *unstable) {
    double budget = stress_budget(w, extra);
    return stress_run(w, frames, 1.0f / 60.0f, budget, unstable, sub, why, n);
}

/* ---- CFL sweep with adaptivity on ------------------------------------------------
 * def.cfl from 0.1 to 1.0 for each material must never blow up; 1.1 .. 2.0 must be
 * refused at create with MPM_ERR_INVALID. The scene shakes the block with a
 * random velocity and drops it. */
static int cfl_adaptive(StressCtx *ctx) {
    /* short: cfl 0.2, 0.5, 0.8, 1.0 (and the refusals); long: every 0.1 */
    int n = ctx->long_mode ? 96 : 64, frames = ctx->long_mode ? 90 : 25;
    long long total = 0;
    int runs = 0;
    for (int m = 0; m < 4; m++)
        for (int k = 1; k <= 20; k++) {
            if (!ctx->long_mode && k <= 10 && k != 2 && k != 5 && k != 8 && k != 10) continue;
            mpmWorldDef d = small_def(n);
            d.cfl = 0.1f * (float)k;
            if (k > 10) {
                mpmWorld *w = NULL;
                int st = mpm_world_create(&d, &w);
                if (st != MPM_ERR_INVALID || w) {
                    snprintf(ctx->detail, sizeof ctx->detail, "cfl %.1f was not refused (status %d)", (double)d.cfl, st);
                    mpm_world_destroy(w);
                    return 0;
                }
                continue;
            }
            mpmWorld *w = stress_world(&d);
            if (!w) return 0;
            stress_block(w, m, 0.2f, 0.3f, 0.6f, 0.7f, 4, 0.0f, -3.0f, 1.0f, 100u + (uint64_t)k);
            char why[512];
            long long sub;
            int unstable;
            int ok = run_std(w, frames, 0.0, why, sizeof why, &sub, &unstable);
            total += sub;
            runs++;
            mpm_world_destroy(w);
            if (!ok || unstable) {
                snprintf(ctx->detail, sizeof ctx->detail, "%s at cfl %.1f: %s", mat_names[m], (double)d.cfl, why);
                return 0;
            }
        }
    snprintf(ctx->detail, sizeof ctx->detail,
             "%d runs (4 materials x cfl %s, %dx%d, %d frames), %lld substeps, no blow-up; cfl 1.1..2.0 refused", runs,
             ctx->long_mode ? "0.1..1.0" : "0.2, 0.5, 0.8, 1.0",
             n, n, frames, total);
    return 1;
}

/* ---- 20 m/s drop onto the floor, and 20 m/s against one-cell walls --------------- */
static int drop20(StressCtx *ctx) {
    int n = ctx->long_mode ? 128 : 64, frames = ctx->long_mode ? 120 : 30;
    long long total = 0;
    char notes[700] = "";
    int nunst = 0;
    for (int m = 0; m < 4; m++) {
        mpmWorldDef d = small_def(n);
        mpmWorld *w = stress_world(&d);
        if (!w) return 0;
        mpm_particles_fill_rect(w, m, 0.55f, 0.3f, 0.85f, 0.6f, 4, 0.0f, -20.0f, 9u);
        /* a box of one-cell rock walls, cells 4..24, with particles inside
         * thrown at 20 m/s into its walls: none may get out */
        float c = 1.0f / (float)n, b0 = 4.0f * c, b1 = 25.0f * c;
        mpm_solid_set_rect(w, b0, b0, b1, b1, 1, MPM_SOLID_ANY);
        mpm_solid_set_rect(w, b0 + c, b0 + c, b1 - c, b1 - c, 0, MPM_SOLID_ANY);
        mpm_particles_fill_rect(w, m, b0 + 2 * c, b0 + 2 * c, b0 + 8 * c, b1 - 2 * c, 4, -20.0f, 3.0f, 10u);
        mpm_particles_fill_rect(w, m, b1 - 8 * c, b0 + 2 * c, b1 - 2 * c, b1 - 2 * c, 4, 20.0f, -3.0f, 11u);
        mpm_particles_fill_rect(w, m, b0 + 9 * c, b0 + 2 * c, b1 - 9 * c, b0 + 6 * c, 4, 0.0f, -20.0f, 12u);
        mpm_particles_fill_rect(w, m, b0 + 9 * c, b1 - 6 * c, b1 - 9 * c, b1 - 2 * c, 4, 0.0f, 20.0f, 13u);
        int inside0 = mpm_particles_count_in_rect(w, b0 + c, b0 + c, b1 - c, b1 - c, MPM_MASK_ALL);
        char why[512];
        long long sub;
        int unstable;
        int ok = run_std(w, frames, 0.0, why, sizeof why, &sub, &unstable);
        total += sub;
        int inside = mpm_particles_count_in_rect(w, b0 + c, b0 + c, b1 - c, b1 - c, MPM_MASK_ALL);
        mpm_world_destroy(w);
        if (!ok) {
            snprintf(ctx->detail, sizeof ctx->detail, "%s: %s", mat_names[m], why);
            return 0;
        }
        if (inside != inside0) {
            snprintf(ctx->detail, sizeof ctx->detail, "%s: %d of %d particles got through a one-cell wall", mat_names[m],
                     inside0 - inside, inside0);
            return 0;
        }
        if (unstable) nunst++, stress_note(notes, sizeof notes, mat_names[m], why);
    }
    snprintf(ctx->detail, sizeof ctx->detail,
             "4 materials dropped at 20 m/s on the floor and thrown at 20 m/s into a one-cell-wall box (%dx%d, %d frames): "
             "%lld substeps, sane, none escaped the box; %d runs ended in a clean MPM_ERR_UNSTABLE %s",
             n, n, frames, total, nunst, notes);
    return 1;
}

/* ---- stiff jelly beside soft water ------------------------------------------------ */
static int jelly_water(StressCtx *ctx) {
    int n = ctx->long_mode ? 128 : 48, frames = ctx->long_mode ? 120 : 15;
    char notes[700] = "";
    int nunst = 0;
    mpmWorldDef d = small_def(n);
    d.materials[MPM_JELLY].youngs_modulus = 1e7f;  /* 100x the preset: c ~ 116 m/s */
    d.materials[MPM_WATER].bulk_modulus = 2e4f;    /* 0.1x: c ~ 4.5 m/s */
    mpmWorld *w = stress_world(&d);
    if (!w) return 0;
    mpm_particles_fill_rect(w, MPM_JELLY, 0.1f, 0.02f, 0.4f, 0.5f, 4, 0.0f, 0.0f, 1u);
    mpm_particles_fill_rect(w, MPM_WATER, 0.4f + 0.5f / (float)n, 0.02f, 0.9f, 0.6f, 4, -2.0f, 0.0f, 2u);
    mpm_particles_fill_circle(w, MPM_JELLY, 0.65f, 0.8f, 0.08f, 4, 0.0f, -5.0f, 3u);
    char why[512];
    long long sub;
    int unstable;
    int ok = run_std(w, frames, 0.0, why, sizeof why, &sub, &unstable);
    mpmStats s;
    mpm_world_get_stats(w, &s);
    mpm_world_destroy(w);
    UNSTABLE_OK("jelly+water");
    snprintf(ctx->detail, sizeof ctx->detail, "jelly E=1e7 beside water K=2e4 (%dx%d, %d frames): %lld substeps, J in [%.3f, %.3f]; %d clean UNSTABLE %s",
             n, n, frames, sub, (double)s.min_j, (double)s.max_j, nunst, notes);
    return 1;
}

/* ---- snow compacted until its plastic J is about 0.3 --------------------------------
 * Strong gravity pushes a snow block into the floor. Plastic J (Jp) is clamped
 * at plastic_j_min = 0.3; the reported J = det(Fe) Jp ~ Jp. */
static int snow_compact(StressCtx *ctx) {
    int n = ctx->long_mode ? 96 : 32, frames = ctx->long_mode ? 120 : 30;
    mpmWorldDef d = small_def(n);
    d.gravity[1] = -10000.0f;
    mpmWorld *w = stress_world(&d);
    if (!w) return 0;
    mpm_particles_fill_rect(w, MPM_SNOW, 0.2f, 0.02f, 0.8f, 0.7f, 4, 0.0f, -10.0f, 4u);
    char why[512];
    long long total = 0, sub;
    int unstable = 0, ok = 1;
    float jmin = 1.0f;
    double budget = stress_budget(w, 0.0);
    for (int f = 0; f < frames && ok && !unstable; f++) {
        ok = stress_run(w, 1, 1.0f / 60.0f, budget, &unstable, &sub, why, sizeof why);
        total += sub;
        mpmStats s;
        mpm_world_get_stats(w, &s);
        if (s.min_j < jmin) jmin = s.min_j;
    }
    mpmStats s;
    mpm_world_get_stats(w, &s);
    mpm_world_destroy(w);
    if (!ok) {
        snprintf(ctx->detail, sizeof ctx->detail, "%s", why);
        return 0;
    }
    int reached = jmin <= 0.35f;
    snprintf(ctx->detail, sizeof ctx->detail, "snow under g=-10000 (%dx%d, %d frames): %lld substeps, min J %.3f (%s 0.3), last substep %.2g s%s%s",
             n, n, frames, total, (double)jmin, reached ? "reached" : "did NOT reach", (double)s.last_substep,
             unstable ? "; ended in a clean MPM_ERR_UNSTABLE: " : "", unstable ? why : "");
    return reached;
}

/* ---- sand pulled in tension -------------------------------------------------------- */
static int sand_tension(StressCtx *ctx) {
    int n = ctx->long_mode ? 128 : 48, frames = ctx->long_mode ? 90 : 30;
    long long total = 0;
    char notes[700] = "";
    int nunst = 0;
    for (int variant = 0; variant < 3; variant++) {
        mpmWorldDef d = small_def(n);
        d.gravity[1] = variant == 2 ? 9.81f : 0.0f; /* variant 2: gravity pulls up */
        if (variant == 1) d.materials[MPM_SAND].cohesion = 2000.0f;
        mpmWorld *w = stress_world(&d);
        if (!w) return 0;
        /* left half moves left, right half moves right, plus a radial expansion */
        mpm_particles_fill_rect(w, MPM_SAND, 0.3f, 0.3f, 0.5f, 0.6f, 4, -3.0f, 0.0f, 1u);
        mpm_particles_fill_rect(w, MPM_SAND, 0.5f, 0.3f, 0.7f, 0.6f, 4, 3.0f, 0.0f, 2u);
        mpm_particles_fill_circle(w, MPM_SAND, 0.5f, 0.8f, 0.08f, 4, 0.0f, 4.0f, 3u);
        char why[512];
        long long sub;
        int unstable;
        int ok = run_std(w, frames, 0.0, why, sizeof why, &sub, &unstable);
        total += sub;
        mpmStats s;
        mpm_world_get_stats(w, &s);
        mpm_world_destroy(w);
        static const char *const vn[3] = {"cohesionless", "cohesive", "gravity up"};
        UNSTABLE_OK(vn[variant]);
        if (!(s.max_j < 1e6f)) {
            snprintf(ctx->detail, sizeof ctx->detail, "variant %d: J grew to %g", variant, (double)s.max_j);
            return 0;
        }
    }
    snprintf(ctx->detail, sizeof ctx->detail, "sand pulled apart at 6 m/s (cohesionless, cohesion 2 kPa, gravity up; %dx%d): %lld substeps, sane; %d clean UNSTABLE %s", n, n, total, nunst, notes);
    return 1;
}

/* ---- a single isolated particle ---------------------------------------------------- */
static int single_particle(StressCtx *ctx) {
    int frames = ctx->long_mode ? 600 : 180;
    long long total = 0;
    char notes[700] = "";
    int nunst = 0;
    for (int m = 0; m < 4; m++) {
        mpmWorldDef d = small_def(64);
        mpmWorld *w = stress_world(&d);
        if (!w) return 0;
        float xy[2] = {0.5f, 0.5f}, v[2] = {1.5f, 2.0f};
        mpm_particles_add(w, m, 1, xy, v);
        char why[512];
        long long sub;
        int unstable;
        int ok = run_std(w, frames, 0.0, why, sizeof why, &sub, &unstable);
        total += sub;
        float J;
        mpm_particles_get_j(w, &J, 1);
        mpm_world_destroy(w);
        UNSTABLE_OK(mat_names[m]);
        if (!(J > 0.0f && J < 1e3f)) {
            snprintf(ctx->detail, sizeof ctx->detail, "%s: J %g after the run", mat_names[m], (double)J);
            return 0;
        }
    }
    snprintf(ctx->detail, sizeof ctx->detail, "one particle of each material, thrown, %d frames: %lld substeps, sane, J finite; %d clean UNSTABLE %s", frames, total, nunst, notes);
    return 1;
}

/* ---- all water driven into a corner at v = (-10, -10) ------------------------------- */
static int water_corner(StressCtx *ctx) {
    int n = ctx->long_mode ? 128 : 48, frames = ctx->long_mode ? 120 : 30;
    char notes[700] = "";
    int nunst = 0;
    mpmWorldDef d = small_def(n);
    mpmWorld *w = stress_world(&d);
    if (!w) return 0;
    /* the whole interior, full of water, moving into the lower-left corner */
    int added = mpm_particles_fill_rect(w, MPM_WATER, 0.0f, 0.0f, 1.0f, 1.0f, 4, -10.0f, -10.0f, 1u);
    char why[512];
    long long sub;
    int unstable;
    int ok = run_std(w, frames, 0.0, why, sizeof why, &sub, &unstable);
    mpmStats s;
    mpm_world_get_stats(w, &s);
    mpm_world_destroy(w);
    UNSTABLE_OK("corner");
    snprintf(ctx->detail, sizeof ctx->detail, "%d water particles filling %dx%d at (-10,-10): %lld substeps, J in [%.3f, %.3f], KE %.3g; %d clean UNSTABLE %s", added,
             n, n, sub, (double)s.min_j, (double)s.max_j, s.kinetic_energy, nunst, notes);
    return 1;
}

/* ---- every material at 10x and 0.1x its default stiffness ------------------------ */
static int stiffness(StressCtx *ctx) {
    int n = ctx->long_mode ? 96 : 32, frames = ctx->long_mode ? 90 : 20;
    long long total = 0;
    char notes[700] = "";
    int nunst = 0;
    const float scale[2] = {10.0f, 0.1f};
    for (int m = 0; m < 4; m++)
        for (int s = 0; s < 2; s++) {
            mpmWorldDef d = small_def(n);
            mpmMaterialDef *md = &d.materials[m];
            if (md->model == MPM_MODEL_FLUID) md->bulk_modulus *= scale[s];
            else md->youngs_modulus *= scale[s];
            mpmWorld *w = stress_world(&d);
            if (!w) return 0;
            mpm_particles_fill_rect(w, m, 0.2f, 0.05f, 0.5f, 0.5f, 4, 0.0f, 0.0f, 1u);
            mpm_particles_fill_circle(w, m, 0.7f, 0.5f, 0.1f, 4, -2.0f, -6.0f, 2u);
            char why[512];
            long long sub;
            int unstable;
            int ok = run_std(w, frames, 0.0, why, sizeof why, &sub, &unstable);
            total += sub;
            mpm_world_destroy(w);
            char label[64];
            snprintf(label, sizeof label, "%s %gx", mat_names[m], (double)scale[s]);
            UNSTABLE_OK(label);
        }
    snprintf(ctx->detail, sizeof ctx->detail, "4 materials x {10x, 0.1x} stiffness (%dx%d, %d frames): %lld substeps, sane; %d clean UNSTABLE %s", n, n, frames, total, nunst, notes);
    return 1;
}

const StressCase stress_cases_numeric[] = {
    {"cfl-adaptive", "CFL 0.1..1.0 with adaptivity on, all materials; >1 refused", cfl_adaptive, 0},
    {"drop-20ms", "20 m/s drop onto the floor and a one-cell ledge, all materials", drop20, 0},
    {"jelly-beside-water", "stiff jelly (E 1e7) beside soft water (K 2e4)", jelly_water, 0},
    {"snow-compaction", "snow compacted until plastic J ~ 0.3", snow_compact, 0},
    {"sand-tension", "sand pulled apart (cohesionless, cohesive, gravity up)", sand_tension, 0},
    {"single-particle", "a single isolated particle of each material", single_particle, 0},
    {"water-corner", "all-water domain driven into a corner at (-10,-10)", water_corner, 0},
    {"stiffness-10x-0.1x", "every material at 10x and 0.1x default stiffness", stiffness, 0},
    {NULL, NULL, NULL, 0}};
