/* Particle store: adding (bulk and fills), erasing, converting and queries. */
#include "particles.h"
#include "materials.h"
#include "region.h"
#include "sleep.h"
#include "solid.h"
#include "stats.h"
#include "stencil.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- validation helpers ---------------------------------------------------- */

static int check_material(mpmWorld *w, int material) {
    if (material < 0 || material >= MPM_MAX_MATERIALS)
        return mpm__fail(w, MPM_ERR_MATERIAL, "material id %d outside 0..%d", material, MPM_MAX_MATERIALS - 1);
    if (w->def.materials[material].model == MPM_MODEL_NONE)
        return mpm__fail(w, MPM_ERR_MATERIAL, "material slot %d is unused (model NONE)", material);
    return MPM_OK;
}

/* A particle may sit anywhere in a non-solid cell; the border ring is solid,
 * so this also keeps it in [dx, (n-1) dx). */
int mpm__point_free(const mpmWorld *w, double x, double y) {
    if (!(x >= 0.0 && y >= 0.0 && x < (double)w->nx * w->dx && y < (double)w->ny * w->dx)) return 0;
    /* the border ring is solid; as in the step, the float value must be free too */
    return !mpm__cell_solid(w, x, y) && !mpm__cell_solid(w, (float)x, (float)y);
}

/* A velocity the stats can describe: finite, with a speed |v| (in double) that
 * is a finite float. Faster particles would make stats.max_speed +Inf. */
static int velocity_ok(float vx, float vy) {
    if (!mpm__finite(vx) || !mpm__finite(vy)) return 0;
    return (double)vx * vx + (double)vy * vy <= (double)FLT_MAX * (double)FLT_MAX;
}

/* ---- adding ------------------------------------------------------------------ */

void mpm__particle_init_state(mpmWorld *w, int i, int material, float x, float y, float vx, float vy, float vol) {
    mpmParticles *p = &w->p;
    p->x[i] = x; p->y[i] = y;
    p->vx[i] = vx; p->vy[i] = vy;
    p->c00[i] = p->c01[i] = p->c10[i] = p->c11[i] = 0.0f;
    p->f00[i] = 1.0f; p->f01[i] = 0.0f; p->f10[i] = 0.0f; p->f11[i] = 1.0f;
    p->j[i] = 1.0f;
    p->vol[i] = vol;
    p->mat[i] = (uint8_t)material;
    p->id[i] = (uint32_t)w->next_id++;
}

/* MPM_OK if count more particles fit in the capacity and get ids of their own
 * (ids count up from 0 and end at UINT32_MAX: a world gives at most 2^32). */
static int check_room(mpmWorld *w, long long count) {
    if (count > w->p.capacity - w->p.count)
        return mpm__fail(w, MPM_ERR_CAPACITY, "adding %lld particles to %d exceeds the capacity %d", count, w->p.count,
                         w->p.capacity);
    if ((uint64_t)count > (UINT64_C(1) << 32) - w->next_id)
        return mpm__fail(w, MPM_ERR_CAPACITY, "adding %lld particles exceeds the 2^32 particle ids a world gives (%llu given)",
                         count, (unsigned long long)w->next_id);
    return MPM_OK;
}

static void after_change(mpmWorld *w) {
    w->drift = MPM_ORDER_INVALID; /* the block order is stale */
    mpm__refresh_stats(w);
    mpm__ok(w);
}

/* The adds: count particles at xy with velocities vxy (NULL: at rest), of
 * materials mats (NULL: all of material) and volumes vols (NULL: all of
 * volume). Everything is checked before anything is added. */
static int add(mpmWorld *w, int count, const float *xy, const float *vxy, int material, const uint8_t *mats, float volume,
               const float *vols) {
    if (count < 0) return mpm__fail(w, MPM_ERR_INVALID, "count must be >= 0 (got %d)", count);
    if (count == 0) { mpm__ok(w); return 0; }
    if (!xy) return mpm__fail(w, MPM_ERR_NULL, "positions are NULL");
    int st = check_room(w, count);
    if (st != MPM_OK) return st;
    for (int k = 0; k < count; k++) {
        float x = xy[2 * k], y = xy[2 * k + 1];
        const int m = mats ? mats[k] : material;
        const float v = vols ? vols[k] : volume;
        if (mats && (st = check_material(w, m)) != MPM_OK)
            return mpm__fail(w, st, "particle %d: material %d is %s", k, m, m >= MPM_MAX_MATERIALS ? "out of range" : "unused");
        if (vols && (!mpm__finite(v) || v <= 0.0f)) return mpm__fail(w, MPM_ERR_INVALID, "volume %d must be finite and > 0", k);
        if ((mats || vols) && !mpm__finite(v * w->def.materials[m].density))
            return mpm__fail(w, MPM_ERR_INVALID, "particle %d: volume x density (the particle mass) overflows", k);
        if (!mpm__finite(x) || !mpm__finite(y))
            return mpm__fail(w, MPM_ERR_INVALID, "position %d is not finite", k);
        if (!mpm__point_free(w, x, y))
            return mpm__fail(w, MPM_ERR_OUT_OF_DOMAIN, "position %d (%g, %g) is outside the domain interior or in a solid cell",
                             k, (double)x, (double)y);
        if (vxy && !velocity_ok(vxy[2 * k], vxy[2 * k + 1]))
            return mpm__fail(w, MPM_ERR_INVALID, "velocity %d (%g, %g) is not finite or its speed exceeds FLT_MAX m/s", k,
                             (double)vxy[2 * k], (double)vxy[2 * k + 1]);
    }
    int base = w->p.count;
    float lo[2] = {xy[0], xy[1]}, hi[2] = {xy[0], xy[1]};
    for (int k = 0; k < 2 * count; k++) {
        lo[k & 1] = xy[k] < lo[k & 1] ? xy[k] : lo[k & 1];
        hi[k & 1] = xy[k] > hi[k & 1] ? xy[k] : hi[k & 1];
    }
    mpm__sleep_wake_box(w, lo[0], lo[1], hi[0], hi[1]);
    for (int k = 0; k < count; k++)
        mpm__particle_init_state(w, base + k, mats ? mats[k] : material, xy[2 * k], xy[2 * k + 1], vxy ? vxy[2 * k] : 0.0f,
                                 vxy ? vxy[2 * k + 1] : 0.0f, vols ? vols[k] : volume);
    w->p.count += count;
    after_change(w);
    return count;
}

int mpm_particles_add_with_volume(mpmWorld *w, int material, int count, const float *xy, const float *vxy,
                                  float volume) {
    if (!w) return MPM_ERR_NULL;
    int st = check_material(w, material);
    if (st != MPM_OK) return st;
    if (count < 0) return mpm__fail(w, MPM_ERR_INVALID, "count must be >= 0 (got %d)", count);
    if (!mpm__finite(volume) || volume <= 0.0f) return mpm__fail(w, MPM_ERR_INVALID, "volume must be finite and > 0");
    if (!mpm__finite(volume * w->def.materials[material].density))
        return mpm__fail(w, MPM_ERR_INVALID, "volume x density (the particle mass) overflows");
    return add(w, count, xy, vxy, material, NULL, volume, NULL);
}

int mpm_particles_add(mpmWorld *w, int material, int count, const float *xy, const float *vxy) {
    if (!w) return MPM_ERR_NULL;
    return mpm_particles_add_with_volume(w, material, count, xy, vxy, 0.25f * w->dx * w->dx);
}

int mpm_particles_add_each(mpmWorld *w, int count, const float *xy, const float *vxy, const uint8_t *materials,
                           const float *volumes) {
    if (!w) return MPM_ERR_NULL;
    if (!materials && count > 0) return mpm__fail(w, MPM_ERR_NULL, "materials are NULL");
    return add(w, count, xy, vxy, 0, materials, 0.25f * w->dx * w->dx, volumes);
}

/* Counter-based hash (a splitmix64 finaliser): the jitter of a fill depends only
 * on (world seed, call seed, cell, sample), so fills are reproducible and
 * independent of call order. */
static uint64_t mix(uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static float unit(uint64_t h) { return (float)(h >> 40) * (1.0f / 16777216.0f); }

/* Generate the fill samples of shape s; with out == NULL only count them.
 * Counts in 64 bits and stops at limit + 1 once the count passes limit: a fill of the
 * largest grid (2^28 cells) at 64 per cell needs 2^34 samples, beyond int. */
static long long fill_samples(const mpmWorld *w, const mpmShape *s, int per_cell, uint32_t seed, float *out,
                              long long limit) {
    int rows[2], r[2];
    mpm__shape_rows(w, s, rows);
    /* Stratified: the cell is cut into sx x sy sub-cells and per_cell of them
     * (chosen by the hash when sx*sy > per_cell) get one jittered sample each. */
    int sx = (int)ceilf(sqrtf((float)per_cell));
    int sy = (per_cell + sx - 1) / sx;
    long long n = 0;
    uint64_t key = ((uint64_t)w->def.seed << 32) ^ seed;
    for (int cy = rows[0]; cy <= rows[1]; cy++)
        for (int cx = (mpm__shape_span(w, s, cy, r), r[0]); cx <= r[1]; cx++) {
            if (w->solid[(size_t)cy * w->nx + cx]) continue;
            uint64_t ch = mix(key ^ mix(((uint64_t)(uint32_t)cy << 32) | (uint32_t)cx));
            /* Pick per_cell distinct sub-cells: a partial Fisher-Yates shuffle. */
            int ns = sx * sy, idx[64];
            for (int k = 0; k < ns; k++) idx[k] = k;
            for (int t = 0; t < per_cell && ns > per_cell; t++) {
                int q = t + (int)(mix(ch + 1000u + (uint64_t)t) % (uint64_t)(ns - t));
                int tmp = idx[t]; idx[t] = idx[q]; idx[q] = tmp;
            }
            for (int t = 0; t < per_cell; t++) {
                int k = idx[t];
                uint64_t h = mix(ch + (uint64_t)k);
                float x = ((float)cx + ((float)(k % sx) + unit(h)) / (float)sx) * w->dx;
                float y = ((float)cy + ((float)(k / sx) + unit(mix(h))) / (float)sy) * w->dx;
                if (!mpm__shape_contains(s, x, y) || !mpm__point_free(w, x, y)) continue;
                if (n == limit) return limit + 1; /* out never takes more than limit samples */
                if (out) { out[2 * n] = x; out[2 * n + 1] = y; }
                n++;
            }
        }
    return n;
}

static int fill(mpmWorld *w, int material, const mpmShape *s, int per_cell, float vx, float vy, uint32_t seed) {
    if (!w) return MPM_ERR_NULL;
    int st = check_material(w, material);
    if (st != MPM_OK) return st;
    if ((st = mpm__shape_check(w, s)) != MPM_OK) return st;
    if (per_cell < 1 || per_cell > 64) return mpm__fail(w, MPM_ERR_INVALID, "per_cell must be in 1..64 (got %d)", per_cell);
    if (!velocity_ok(vx, vy))
        return mpm__fail(w, MPM_ERR_INVALID, "velocity must be finite with a speed up to FLT_MAX m/s");
    const int room = w->p.capacity - w->p.count;
    const long long need = fill_samples(w, s, per_cell, seed, NULL, room);
    if (need > room)
        return mpm__fail(w, MPM_ERR_CAPACITY, "fill needs more than the %d particles free of the capacity %d", room,
                         w->p.capacity);
    if ((st = check_room(w, need)) != MPM_OK) return st;
    const int n = (int)need;
    if (n == 0) { mpm__ok(w); return 0; }
    float *xy = malloc(mpm__bytes((size_t)n, 2 * sizeof(float)));
    if (!xy) return mpm__fail(w, MPM_ERR_NOMEM, "out of memory for %d fill samples", n);
    fill_samples(w, s, per_cell, seed, xy, n);
    float vol = w->dx * w->dx / (float)per_cell;
    int base = w->p.count;
    for (int k = 0; k < n; k++) mpm__particle_init_state(w, base + k, material, xy[2 * k], xy[2 * k + 1], vx, vy, vol);
    w->p.count += n;
    free(xy);
    after_change(w);
    return n;
}

int mpm_particles_fill_rect(mpmWorld *w, int material, float x0, float y0, float x1, float y1, int per_cell,
                            float vx, float vy, uint32_t seed) {
    mpmShape s = {0, x0, y0, x1, y1};
    return fill(w, material, &s, per_cell, vx, vy, seed);
}

int mpm_particles_fill_circle(mpmWorld *w, int material, float cx, float cy, float r, int per_cell, float vx,
                              float vy, uint32_t seed) {
    mpmShape s = {1, cx, cy, r, 0.0f};
    return fill(w, material, &s, per_cell, vx, vy, seed);
}

/* ---- erasing and converting -------------------------------------------------- */

/* Stable compaction: survivors keep their relative order (and so replays and
 * hashes stay reproducible). */
void mpm__particles_remove(mpmWorld *w, const uint8_t *kill) {
    mpmParticles *p = &w->p;
#define MPM_FLOAT_ARRAY_(name, hashed) p->name,
    float *f[] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_ARRAY_)};
#undef MPM_FLOAT_ARRAY_
    int n = 0;
    for (int i = 0; i < p->count; i++) {
        if (kill[i]) continue;
        if (n != i) {
            p->x[n] = p->x[i];
            p->y[n] = p->y[i];
            for (size_t k = 0; k < sizeof f / sizeof f[0]; k++) f[k][n] = f[k][i];
            p->mat[n] = p->mat[i];
            p->id[n] = p->id[i];
        }
        n++;
    }
    p->count = n;
}

/* Wake the sleeping blocks an edit of region s reaches (sleep.h). */
static void shape_wake(mpmWorld *w, const mpmShape *s) {
    if (s->circle) mpm__sleep_wake_box(w, (double)s->x0 - s->x1, (double)s->y0 - s->x1, (double)s->x0 + s->x1, (double)s->y0 + s->x1);
    else mpm__sleep_wake_box(w, fmin(s->x0, s->x1), fmin(s->y0, s->y1), fmax(s->x0, s->x1), fmax(s->y0, s->y1));
}

static int erase(mpmWorld *w, const mpmShape *s, uint32_t mask) {
    if (!w) return MPM_ERR_NULL;
    int st = mpm__shape_check(w, s);
    if (st != MPM_OK) return st;
    const mpmParticles *p = &w->p;
    int n = 0;
    for (int i = 0; i < p->count; i++) n += ((mask >> p->mat[i]) & 1u) && mpm__shape_contains(s, p->x[i], p->y[i]);
    if (n > 0) {
        uint8_t *kill = malloc((size_t)p->count);
        if (!kill) return mpm__fail(w, MPM_ERR_NOMEM, "out of memory");
        for (int i = 0; i < p->count; i++)
            kill[i] = ((mask >> p->mat[i]) & 1u) && mpm__shape_contains(s, p->x[i], p->y[i]);
        mpm__particles_remove(w, kill);
        free(kill);
        shape_wake(w, s);
        after_change(w);
    } else {
        mpm__ok(w);
    }
    return n;
}

int mpm_particles_erase_circle(mpmWorld *w, float cx, float cy, float r, uint32_t mask) {
    mpmShape s = {1, cx, cy, r, 0.0f};
    return erase(w, &s, mask);
}

int mpm_particles_erase_rect(mpmWorld *w, float x0, float y0, float x1, float y1, uint32_t mask) {
    mpmShape s = {0, x0, y0, x1, y1};
    return erase(w, &s, mask);
}

static int convert(mpmWorld *w, const mpmShape *s, uint32_t mask, int material) {
    if (!w) return MPM_ERR_NULL;
    int st = mpm__shape_check(w, s);
    if (st != MPM_OK) return st;
    if ((st = check_material(w, material)) != MPM_OK) return st;
    mpmParticles *p = &w->p;
    const mpmModel to = w->def.materials[material].model;
    mpmModelTraits traits[MPM_MAX_MATERIALS];
    mpm__traits_table(w, traits);
    const mpmModelTraits tt = traits[material];
    int n = 0;
    for (int i = 0; i < p->count; i++) {
        if (!((mask >> p->mat[i]) & 1u) || !mpm__shape_contains(s, p->x[i], p->y[i]) || p->mat[i] == material) continue;
        const mpmMaterialDef *from = &w->def.materials[p->mat[i]];
        if (from->model != to) {
            /* Keep the volume ratio across the change of model; the shape
             * (deviatoric F) and the plastic history restart. */
            float J = mpm__model_j(p, i, &traits[p->mat[i]]);
            if (!(J > 0.0f)) J = 1.0f;
            float r = tt.uses_f ? sqrtf(J) : 1.0f;
            p->f00[i] = r; p->f01[i] = 0.0f; p->f10[i] = 0.0f; p->f11[i] = r;
            p->j[i] = tt.uses_f ? 1.0f : J;
        }
        p->mat[i] = (uint8_t)material;
        n++;
    }
    if (n > 0) shape_wake(w, s);
    after_change(w);
    return n;
}

int mpm_particles_convert_circle(mpmWorld *w, float cx, float cy, float r, uint32_t mask, int material) {
    mpmShape s = {1, cx, cy, r, 0.0f};
    return convert(w, &s, mask, material);
}

int mpm_particles_convert_rect(mpmWorld *w, float x0, float y0, float x1, float y1, uint32_t mask, int material) {
    mpmShape s = {0, x0, y0, x1, y1};
    return convert(w, &s, mask, material);
}

/* ---- queries ----------------------------------------------------------------- */

int mpm_particles_count(const mpmWorld *w, uint32_t mask) {
    if (!w) return MPM_ERR_NULL;
    int n = 0;
    for (int i = 0; i < w->p.count; i++) n += (mask >> w->p.mat[i]) & 1u;
    return n;
}

static int count_in(const mpmWorld *cw, const mpmShape *s, uint32_t mask) {
    mpmWorld *w = (mpmWorld *)cw; /* only the error buffer is written */
    if (!w) return MPM_ERR_NULL;
    int st = mpm__shape_check(w, s);
    if (st != MPM_OK) return st;
    int n = 0;
    for (int i = 0; i < w->p.count; i++)
        n += ((mask >> w->p.mat[i]) & 1u) && mpm__shape_contains(s, w->p.x[i], w->p.y[i]);
    return n;
}

int mpm_particles_count_in_rect(const mpmWorld *w, float x0, float y0, float x1, float y1, uint32_t mask) {
    mpmShape s = {0, x0, y0, x1, y1};
    return count_in(w, &s, mask);
}

int mpm_particles_count_in_circle(const mpmWorld *w, float cx, float cy, float r, uint32_t mask) {
    mpmShape s = {1, cx, cy, r, 0.0f};
    return count_in(w, &s, mask);
}

static int check_out(const mpmWorld *cw, const void *out, int max) {
    mpmWorld *w = (mpmWorld *)cw;
    if (!w) return MPM_ERR_NULL;
    if (!out) return mpm__fail(w, MPM_ERR_NULL, "output buffer is NULL");
    if (max < w->p.count)
        return mpm__fail(w, MPM_ERR_CAPACITY, "buffer holds %d particles but the world has %d", max, w->p.count);
    return MPM_OK;
}

static int get_pair(const mpmWorld *w, const float *a, const float *b, float *out, int max) {
    int st = check_out(w, out, max);
    if (st != MPM_OK) return st;
    for (int i = 0; i < w->p.count; i++) {
        out[2 * i] = a[i];
        out[2 * i + 1] = b[i];
    }
    return w->p.count;
}

int mpm_particles_get_positions(const mpmWorld *w, float *out, int max) {
    int st = check_out(w, out, max);
    if (st != MPM_OK) return st;
    for (int i = 0; i < w->p.count; i++) {
        out[2 * i] = (float)w->p.x[i];
        out[2 * i + 1] = (float)w->p.y[i];
    }
    return w->p.count;
}

int mpm_particles_get_positions_f64(const mpmWorld *w, double *out, int max) {
    int st = check_out(w, out, max);
    if (st != MPM_OK) return st;
    for (int i = 0; i < w->p.count; i++) {
        out[2 * i] = w->p.x[i];
        out[2 * i + 1] = w->p.y[i];
    }
    return w->p.count;
}

int mpm_particles_get_velocities(const mpmWorld *w, float *out, int max) {
    return w ? get_pair(w, w->p.vx, w->p.vy, out, max) : MPM_ERR_NULL;
}

int mpm_particles_get_ids(const mpmWorld *w, uint32_t *out, int max) {
    int st = check_out(w, out, max);
    if (st != MPM_OK) return st;
    memcpy(out, w->p.id, sizeof(uint32_t) * (size_t)w->p.count);
    return w->p.count;
}

int mpm_particles_get_materials(const mpmWorld *w, uint8_t *out, int max) {
    int st = check_out(w, out, max);
    if (st != MPM_OK) return st;
    memcpy(out, w->p.mat, (size_t)w->p.count);
    return w->p.count;
}

int mpm_particles_get_j(const mpmWorld *w, float *out, int max) {
    int st = check_out(w, out, max);
    if (st != MPM_OK) return st;
    mpmModelTraits t[MPM_MAX_MATERIALS];
    mpm__traits_table(w, t);
    for (int i = 0; i < w->p.count; i++) out[i] = mpm__model_j(&w->p, i, &t[w->p.mat[i]]);
    return w->p.count;
}

int mpm_particles_get_deformation(const mpmWorld *w, float *out, int max) {
    int st = check_out(w, out, max);
    if (st != MPM_OK) return st;
    const mpmParticles *p = &w->p;
    for (int i = 0; i < p->count; i++) {
        out[4 * i] = p->f00[i]; out[4 * i + 1] = p->f01[i];
        out[4 * i + 2] = p->f10[i]; out[4 * i + 3] = p->f11[i];
    }
    return p->count;
}

int mpm_grid_mass(const mpmWorld *cw, uint32_t mask, float *out, size_t count) {
    mpmWorld *w = (mpmWorld *)cw;
    if (!w) return MPM_ERR_NULL;
    if (!out) return mpm__fail(w, MPM_ERR_NULL, "output buffer is NULL");
    size_t cells = (size_t)w->nx * (size_t)w->ny;
    if (count < cells) return mpm__fail(w, MPM_ERR_CAPACITY, "buffer holds %zu cells, the grid has %zu", count, cells);
    memset(out, 0, cells * sizeof(float));
    const mpmParticles *p = &w->p;
    for (int i = 0; i < p->count; i++) {
        if (!((mask >> p->mat[i]) & 1u)) continue;
        float m = p->vol[i] * w->def.materials[p->mat[i]].density;
        mpmStencil st;
        mpm__stencil(p->x[i], p->y[i], w->inv_dx, &st);
        const int bx = st.bx, by = st.by;
        const float *wx = st.wx, *wy = st.wy;
        for (int b = 0; b < 3; b++)
            for (int a = 0; a < 3; a++) out[(size_t)(by + b) * w->nx + (size_t)(bx + a)] += m * wx[a] * wy[b];
    }
    return MPM_OK;
}

