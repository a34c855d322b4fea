/* Soak of a game-like level: the map of a TaiCro level file (read by a
 * small parser of its own for the "map:" section, so the stress suite does not
 * depend on the game's code), built into a world the way game/play.c does it
 * (2x2 cells per map character, dx 1 cm, soft game materials), with a digging
 * brush for the first seconds, then left to run. Checked every 50 frames:
 * sanity (finite, inside, energy within budget), and mass exact: the count of
 * every material changes only by what the brush erased and the total mass
 * equals count x particle mass.
 *
 * Short mode (make test-stress): >= 4 000 substeps. Long mode: >= 100 000. */
#include "stress.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAP_W 96
#define MAP_H 54
#define CPC 2
#define DX 0.01f

enum { S_WATER = 0, S_SAND = 1, S_POISON = 2 };

static int read_map(const char *path, char map[MAP_H][MAP_W]) {
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    char line[512];
    int in_map = 0, row = 0;
    memset(map, ' ', MAP_H * MAP_W);
    while (fgets(line, sizeof line, f) && row < MAP_H) {
        if (!in_map) {
            if (strncmp(line, "map:", 4) == 0) in_map = 1;
            continue;
        }
        for (int c = 0; c < MAP_W && line[c] && line[c] != '\n' && line[c] != '\r'; c++) map[row][c] = line[c];
        row++;
    }
    fclose(f);
    return row == MAP_H;
}

static mpmMaterialDef soft(mpmMaterialDef m, float c) {
    if (m.model == MPM_MODEL_FLUID) m.bulk_modulus = m.density * c * c;
    else {
        float nu = m.poisson_ratio;
        m.youngs_modulus = m.density * c * c * (1 + nu) * (1 - 2 * nu) / (1 - nu);
    }
    return m;
}

static int soak(StressCtx *ctx) {
    long long target = ctx->long_mode ? 100000 : 4000;
    char map[MAP_H][MAP_W];
    const char *path = "levels/07.level"; /* sand, water and dirt */
    if (!read_map(path, map)) {
        snprintf(ctx->detail, sizeof ctx->detail, "cannot read the map of %s", path);
        return 0;
    }
    mpmWorldDef d = mpm_world_default();
    d.grid_width = MAP_W * CPC;
    d.grid_height = MAP_H * CPC;
    d.cell_size = DX;
    d.gravity[1] = -0.6f;
    d.capacity = 1 << 17;
    d.cfl = 0.5f;
    d.max_substep = 1.0f / 60.0f;
    d.friction = 0.2f;
    for (int i = 0; i < MPM_MAX_MATERIALS; i++) memset(&d.materials[i], 0, sizeof d.materials[i]);
    d.materials[S_WATER] = soft(mpm_material_water(), 1.1f);
    d.materials[S_SAND] = soft(mpm_material_sand(), 1.1f);
    d.materials[S_SAND].density = 1500.0f;
    d.materials[S_SAND].friction_angle = 35.0f;
    d.materials[S_POISON] = d.materials[S_WATER];
    mpmWorld *w = stress_world(&d);
    if (!w) return 0;
    size_t cells = (size_t)d.grid_width * d.grid_height;
    uint8_t *tags = calloc(cells, 1);
    float *xy[3];
    int cnt[3] = {0, 0, 0};
    for (int k = 0; k < 3; k++) xy[k] = malloc(sizeof(float) * 2 * (size_t)MAP_W * MAP_H * CPC * CPC * 4);
    for (int r = 0; r < MAP_H; r++)
        for (int c = 0; c < MAP_W; c++) {
            char ch = map[r][c];
            int k = ch == 'w' ? S_WATER : ch == 's' ? S_SAND : ch == 'p' ? S_POISON : -1;
            for (int sy = 0; sy < CPC; sy++)
                for (int sx = 0; sx < CPC; sx++) {
                    int gx = c * CPC + sx, gy = (MAP_H - 1 - r) * CPC + sy;
                    if (ch == '#' || ch == '=') tags[(size_t)gy * d.grid_width + gx] = 1;
                    if (ch == '.') tags[(size_t)gy * d.grid_width + gx] = 2;
                    if (k < 0) continue;
                    for (int q = 0; q < 4; q++) {
                        xy[k][2 * cnt[k]] = ((float)gx + 0.25f + 0.5f * (float)(q & 1)) * DX;
                        xy[k][2 * cnt[k] + 1] = ((float)gy + 0.25f + 0.5f * (float)(q >> 1)) * DX;
                        cnt[k]++;
                    }
                }
        }
    mpm_solid_set_map(w, tags, cells);
    free(tags);
    for (int k = 0; k < 3; k++) {
        int r = cnt[k] ? mpm_particles_add(w, k, cnt[k], xy[k], NULL) : 0;
        free(xy[k]);
        if (r != cnt[k]) {
            snprintf(ctx->detail, sizeof ctx->detail, "adding material %d failed: %s", k, mpm_world_last_error(w));
            mpm_world_destroy(w);
            return 0;
        }
    }
    double pmass[3];
    /* mass of one particle exactly as the library forms it: float volume dx^2/4, times density, in double */
    for (int k = 0; k < 3; k++) pmass[k] = (double)(0.25f * DX * DX) * (double)d.materials[k].density;
    /* The brush digs from the water pocket down to the pipe over the first 6 s. */
    const float path_pts[4][2] = {{0.30f, 0.70f}, {0.45f, 0.55f}, {0.60f, 0.30f}, {1.30f, 0.18f}};
    long long substeps = 0;
    int frames = 0, erased[3] = {0, 0, 0};
    double budget = stress_budget(w, 0.0);
    double t0 = stress_now();
    float jmin = 1.0f, jmax = 1.0f, vmax = 0.0f;
    while (substeps < target) {
        if (frames < 360) {
            float t = (float)frames / 360.0f * 3.0f;
            int seg = (int)t;
            float u = t - (float)seg;
            float bx = path_pts[seg][0] + u * (path_pts[seg + 1][0] - path_pts[seg][0]);
            float by = path_pts[seg][1] + u * (path_pts[seg + 1][1] - path_pts[seg][1]);
            mpm_solid_set_circle(w, bx, by, 0.04f, 0, 1u << 2); /* clears dirt only, never rock */
            int e = mpm_particles_erase_circle(w, bx, by, 0.04f, 1u << S_SAND);
            if (e < 0) {
                snprintf(ctx->detail, sizeof ctx->detail, "erase failed: %s", mpm_world_last_error(w));
                mpm_world_destroy(w);
                return 0;
            }
            erased[S_SAND] += e;
        }
        int r = mpm_world_step(w, 1.0f / 60.0f);
        if (r < 0) {
            snprintf(ctx->detail, sizeof ctx->detail, "frame %d: step returned %s: %s", frames, mpm_status_string(r),
                     mpm_world_last_error(w));
            mpm_world_destroy(w);
            return 0;
        }
        substeps += r;
        frames++;
        mpmStats s;
        mpm_world_get_stats(w, &s);
        if (s.min_j < jmin) jmin = s.min_j;
        if (s.max_j > jmax) jmax = s.max_j;
        if (s.max_speed > vmax) vmax = s.max_speed;
        if (getenv("STRESS_VERBOSE") && frames % 500 == 0)
            fprintf(stderr, "  soak frame %d: %lld substeps, %d particles, %.1f s\n", frames, substeps, s.particle_count,
                    stress_now() - t0);
        if (frames % 50 == 0 || substeps >= target) {
            char why[400];
            if (!stress_sane(w, budget, why, sizeof why)) {
                snprintf(ctx->detail, sizeof ctx->detail, "frame %d (substep %lld): %s", frames, substeps, why);
                mpm_world_destroy(w);
                return 0;
            }
            double want = 0.0;
            for (int k = 0; k < 3; k++) {
                int now = mpm_particles_count(w, 1u << k), expect = cnt[k] - erased[k];
                if (now != expect) {
                    snprintf(ctx->detail, sizeof ctx->detail, "frame %d: material %d has %d particles, expected %d (mass lost)",
                             frames, k, now, expect);
                    mpm_world_destroy(w);
                    return 0;
                }
                want += (double)now * pmass[k];
            }
            if (fabs(s.total_mass - want) > 1e-9 * want) {
                snprintf(ctx->detail, sizeof ctx->detail, "frame %d: total mass %.17g != %.17g", frames, s.total_mass, want);
                mpm_world_destroy(w);
                return 0;
            }
        }
    }
    mpmStats s;
    mpm_world_get_stats(w, &s);
    mpm_world_destroy(w);
    snprintf(ctx->detail, sizeof ctx->detail,
             "%s (%dx%d cells, %d water + %d sand particles, %d sand dug): %d frames = %.0f s simulated, %lld substeps in %.0f s; "
             "mass exact, sane, max speed %.2f m/s, J in [%.3f, %.3f], KE %.3g <= budget %.3g",
             path, d.grid_width, d.grid_height, cnt[0], cnt[1], erased[1], frames, s.time, substeps, stress_now() - t0,
             (double)vmax, (double)jmin, (double)jmax, s.kinetic_energy, budget);
    return 1;
}

const StressCase stress_cases_soak[] = {
    {"soak-game-level", "game-like level soak (100 000 substeps long, 4 000 short)", soak, 0},
    {NULL, NULL, NULL, 0}};
