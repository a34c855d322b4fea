/* World snapshots: the whole state of a world as bytes, and a world made
 * from them that steps bit-identically to the original.
 *
 * Layout (native byte order and float format; the header records both, and a
 * snapshot from another format is refused):
 *   header  magic "LIBMPMSN", format version, header bytes, payload bytes,
 *           FNV-1a 64 checksum of the payload, the sizes of mpmWorldDef and
 *           mpmStats, MPM_MAX_MATERIALS, the float array count, 0x01020304
 *   payload the definition, the stats, the next particle id, the drift since
 *           the last sort, the particle count, the sleep phase's schedule; the solid tags (one per cell);
 *           the sort's block offsets; per block its sleep state (asleep,
 *           seconds at rest, the last pass's largest motion, the particles it
 *           fell asleep with: sleep.h); then per particle x, y (double), the
 *           float arrays of MPM_PARTICLE_FLOATS in their order, the material
 *           ids and the ids.
 * The block offsets and the drift are what make the restored step identical:
 * they say which particles the next substeps scatter from which block, and
 * when the next sort comes (a sort reorders the particles, and the order of
 * the sums on the grid follows the order of the particles).
 *
 * A snapshot is checked whole before a world is made: every size, the
 * checksum, the definition (as mpm_world_create checks it), the counters of
 * the stats (what the particles determine is computed again), the solid map
 * (border solid, tags in range) and every particle (a used material, finite
 * state, a free cell, a positive volume, an id below the next, no id twice,
 * and within the drift of the block the offsets put it in). */
#include "core.h"
#include "materials.h"
#include "particles.h"
#include "scratch.h"
#include "sleep.h"
#include "solid.h"
#include "stats.h"
#include "step.h"

#include <stdlib.h>
#include <string.h>

#define SNAP_MAGIC "LIBMPMSN"
#define SNAP_VERSION 2u

typedef struct SnapHeader {
    char magic[8];
    uint32_t version, header_bytes;
    uint64_t payload_bytes, checksum;
    uint32_t def_bytes, stats_bytes, materials, nfloat, order_mark, pad;
} SnapHeader;

typedef struct SnapScalars {
    uint64_t next_id;
    float drift;
    int32_t count;
    int32_t since_phase; /* the sleep phase's schedule (sleep.h) */
    float phase_time;
} SnapScalars;

/* Payload bytes for a world of this definition and particle count (saturating). */
static size_t payload_bytes(const mpmWorldDef *d, int count) {
    size_t cells = (size_t)d->grid_width * (size_t)d->grid_height;
    size_t keys = (size_t)((d->grid_width + MPM_BLOCK - 1) / MPM_BLOCK) * (size_t)((d->grid_height + MPM_BLOCK - 1) / MPM_BLOCK);
    size_t per = 2 * sizeof(double) + MPM_NFLOAT * sizeof(float) + 1 + sizeof(uint32_t);
    size_t n = sizeof(mpmWorldDef) + sizeof(mpmStats) + sizeof(SnapScalars);
    size_t parts[4] = {cells, mpm__bytes(keys + 1, sizeof(int32_t)), mpm__bytes(keys, 1 + sizeof(float) + 2 * sizeof(uint32_t)),
                       mpm__bytes((size_t)count, per)};
    for (int k = 0; k < 4; k++) n = parts[k] > MPM_SIZE_LIMIT - n ? MPM_SIZE_LIMIT : n + parts[k];
    return n;
}

size_t mpm_world_snapshot_size(const mpmWorld *w) {
    return w ? sizeof(SnapHeader) + payload_bytes(&w->def, w->p.count) : 0;
}

/* A cursor over the payload, writing into it (a snapshot) or reading from it
 * (a restore): the one list of the arrays, state_arrays, serves both. */
typedef struct Cursor {
    unsigned char *p;
    int writing;
} Cursor;
static void move(Cursor *c, void *mem, size_t n) {
    if (c->writing) memcpy(c->p, mem, n);
    else memcpy(mem, c->p, n);
    c->p += n;
}

#define MPM_FLOAT_ARRAY_(name, hashed) p->name,

/* The solid tags, the block offsets, the blocks' sleep state and the n
 * particles' arrays, in payload order. */
static void state_arrays(Cursor *c, mpmWorld *w, size_t n) {
    mpmParticles *p = &w->p;
    move(c, w->solid, (size_t)w->nx * (size_t)w->ny);
    const size_t keys = (size_t)w->nbands * (size_t)w->nbx;
    move(c, w->block_count, (keys + 1) * sizeof(int));
    move(c, w->ss->asleep, keys);
    move(c, w->ss->rest, keys * sizeof(float));
    move(c, w->ss->motion, keys * sizeof(uint32_t));
    move(c, w->ss->sleep_n, keys * sizeof(int));
    move(c, p->x, n * sizeof(double));
    move(c, p->y, n * sizeof(double));
    float *f[MPM_NFLOAT] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_ARRAY_)};
    for (int k = 0; k < MPM_NFLOAT; k++) move(c, f[k], n * sizeof(float));
    move(c, p->mat, n);
    move(c, p->id, n * sizeof(uint32_t));
}

int mpm_world_snapshot(const mpmWorld *cw, void *buf, size_t size) {
    mpmWorld *w = (mpmWorld *)cw; /* only the error buffer is written */
    if (!w) return MPM_ERR_NULL;
    if (!buf) return mpm__fail(w, MPM_ERR_NULL, "snapshot buffer is NULL");
    const size_t need = mpm_world_snapshot_size(w);
    if (size < need) return mpm__fail(w, MPM_ERR_CAPACITY, "snapshot needs %zu bytes, the buffer holds %zu", need, size);
    SnapHeader h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, SNAP_MAGIC, 8);
    h.version = SNAP_VERSION;
    h.header_bytes = sizeof h;
    h.payload_bytes = need - sizeof h;
    h.def_bytes = sizeof(mpmWorldDef);
    h.stats_bytes = sizeof(mpmStats);
    h.materials = MPM_MAX_MATERIALS;
    h.nfloat = MPM_NFLOAT;
    h.order_mark = 0x01020304u;
    SnapScalars sc;
    memset(&sc, 0, sizeof sc);
    sc.next_id = w->next_id;
    sc.drift = w->drift;
    sc.count = w->p.count;
    sc.since_phase = w->ss->since_phase;
    sc.phase_time = w->ss->phase_time;
    Cursor c = {(unsigned char *)buf + sizeof h, 1};
    move(&c, &w->def, sizeof w->def);
    move(&c, &w->stats, sizeof w->stats);
    move(&c, &sc, sizeof sc);
    state_arrays(&c, w, (size_t)w->p.count);
    h.checksum = mpm__fnv(14695981039346656037ull, (const unsigned char *)buf + sizeof h, (size_t)h.payload_bytes);
    memcpy(buf, &h, sizeof h);
    mpm__ok(w);
    return MPM_OK;
}

static int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

/* Is every particle a state the step accepts? */
static int particles_ok(const mpmWorld *w, uint64_t next_id) {
    const mpmParticles *p = &w->p;
    mpmModelTraits t[MPM_MAX_MATERIALS];
    mpm__traits_table(w, t);
    float *f[MPM_NFLOAT] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_ARRAY_)};
    for (int i = 0; i < p->count; i++) {
        const int m = p->mat[i];
        if (m >= MPM_MAX_MATERIALS || w->def.materials[m].model == MPM_MODEL_NONE) return 0;
        for (int k = 0; k < MPM_NFLOAT; k++)
            if (!mpm__finite(f[k][i])) return 0;
        if (!(p->vol[i] > 0.0f) || !mpm__finite(p->vol[i] * w->def.materials[m].density)) return 0;
        if (!mpm__finite(mpm__model_j(p, i, &t[m])) || (t[m].fluid && !(p->j[i] > 0.0f))) return 0;
        if (!mpm__point_free(w, p->x[i], p->y[i]) || p->id[i] >= next_id) return 0;
    }
    uint32_t *ids = malloc(mpm__bytes((size_t)p->count, sizeof(uint32_t)) + 1);
    if (!ids) return 0;
    memcpy(ids, p->id, sizeof(uint32_t) * (size_t)p->count);
    qsort(ids, (size_t)p->count, sizeof(uint32_t), cmp_u32);
    int unique = 1;
    for (int i = 1; i < p->count && unique; i++) unique = ids[i] != ids[i - 1];
    free(ids);
    return unique;
}

/* Are the block offsets a sort's, for particles that moved at most drift cells
 * since (each within drift cells of its block)? */
static int order_ok(const mpmWorld *w, float drift) {
    const int keys = w->nbands * w->nbx, *start = w->block_count;
    if (start[0] != 0 || start[keys] != w->p.count) return 0;
    for (int k = 0; k < keys; k++) {
        if (start[k + 1] < start[k]) return 0;
        const double bx = (double)(k % w->nbx * MPM_BLOCK), by = (double)(k / w->nbx * MPM_BLOCK);
        for (int i = start[k]; i < start[k + 1]; i++) {
            double gx = w->p.x[i] * (double)w->inv_dx, gy = w->p.y[i] * (double)w->inv_dx;
            double ox = gx < bx ? bx - gx : gx > bx + MPM_BLOCK ? gx - bx - MPM_BLOCK : 0.0;
            double oy = gy < by ? by - gy : gy > by + MPM_BLOCK ? gy - by - MPM_BLOCK : 0.0;
            if (ox > (double)drift || oy > (double)drift) return 0;
        }
    }
    return 1;
}

/* Is every block's sleep state one a step leaves? */
static int sleep_ok(const mpmWorld *w) {
    const mpmStepScratch *s = w->ss;
    for (int k = 0; k < s->nkeys; k++) {
        float m;
        memcpy(&m, &s->motion[k], sizeof m);
        if (s->asleep[k] > 1 || !(s->rest[k] >= 0.0f && mpm__finite(s->rest[k])) || !(m >= 0.0f && m <= 3.0e38f) ||
            s->sleep_n[k] < 0 || (s->asleep[k] && !w->def.sleep))
            return 0;
    }
    return 1;
}

int mpm_world_create_from_snapshot(const void *buf, size_t size, mpmWorld **out) {
    if (out) *out = NULL;
    if (!buf || !out) return MPM_ERR_NULL;
    SnapHeader h;
    if (size < sizeof h) return MPM_ERR_INVALID;
    memcpy(&h, buf, sizeof h);
    if (memcmp(h.magic, SNAP_MAGIC, 8) || h.version != SNAP_VERSION || h.header_bytes != sizeof h ||
        h.def_bytes != sizeof(mpmWorldDef) || h.stats_bytes != sizeof(mpmStats) || h.materials != MPM_MAX_MATERIALS ||
        h.nfloat != MPM_NFLOAT || h.order_mark != 0x01020304u || h.payload_bytes != size - sizeof h)
        return MPM_ERR_INVALID;
    const unsigned char *payload = (const unsigned char *)buf + sizeof h;
    if (mpm__fnv(14695981039346656037ull, payload, (size_t)h.payload_bytes) != h.checksum) return MPM_ERR_INVALID;
    Cursor c = {(unsigned char *)payload, 0}; /* reads only */
    mpmWorldDef def;
    mpmStats stats;
    SnapScalars sc;
    if (h.payload_bytes < sizeof def + sizeof stats + sizeof sc) return MPM_ERR_INVALID;
    move(&c, &def, sizeof def);
    move(&c, &stats, sizeof stats);
    move(&c, &sc, sizeof sc);
    if (mpm_world_def_check(&def, NULL, 0) != MPM_OK || sc.count < 0 || sc.count > def.capacity ||
        sc.since_phase < 0 || sc.since_phase > MPM_SLEEP_EVERY || !(sc.phase_time >= 0.0f && mpm__finite(sc.phase_time)) ||
        sc.next_id > (UINT64_C(1) << 32) || (uint64_t)sc.count > sc.next_id ||
        !(sc.drift == MPM_ORDER_INVALID || (sc.drift >= 0.0f && sc.drift <= MPM_MAX_DRIFT)) ||
        payload_bytes(&def, sc.count) != h.payload_bytes || !(stats.time >= 0.0 && stats.time <= 1e300) ||
        stats.total_substeps < 0 || stats.substeps < 0 || !(stats.last_substep >= 0.0f && mpm__finite(stats.last_substep)))
        return MPM_ERR_INVALID;
    mpmWorld *w;
    int st = mpm_world_create(&def, &w);
    if (st != MPM_OK) return st;
    mpmParticles *p = &w->p;
    state_arrays(&c, w, (size_t)sc.count);
    int solid_ok = 1;
    for (int y = 0; y < w->ny; y++)
        for (int x = 0; x < w->nx; x++) {
            const int t = w->solid[(size_t)y * w->nx + x], border = x == 0 || y == 0 || x == w->nx - 1 || y == w->ny - 1;
            solid_ok &= border ? t == MPM_SOLID_BORDER : t < MPM_SOLID_BORDER;
        }
    p->count = sc.count;
    mpm__update_normals(w);
    if (!solid_ok || !sleep_ok(w) || !particles_ok(w, sc.next_id) || (sc.drift != MPM_ORDER_INVALID && !order_ok(w, sc.drift))) {
        mpm_world_destroy(w);
        return MPM_ERR_INVALID;
    }
    w->next_id = sc.next_id;
    w->stats = stats; /* the counters; what the particles determine is computed again (below) */
    w->drift = sc.drift;
    w->ss->since_phase = sc.since_phase;
    w->ss->phase_time = sc.phase_time;
    if (sc.drift != MPM_ORDER_INVALID) {
        /* the block lists and their costs of the snapshot's order, as the last sort left them */
        const int r[4] = {0, w->nbx, 0, w->nbands};
        mpm__update_blocks(w, r, w->ss->epoch + 1u);
        mpmStepScratch *s = w->ss;
        for (int q = 0; q < s->nocc + s->nsocc; q++) {
            const int k = q < s->nocc ? s->occ[q] : s->socc[q - s->nocc];
            double cost = 0.0;
            for (int i = w->block_count[k]; i < w->block_count[k + 1]; i++) cost += mpm__model_traits(&w->def.materials[p->mat[i]]).cost;
            s->kcost[k] = cost;
        }
        for (int o = 0; o < s->nocc; o++) s->base_occ[o] = s->kcost[s->occ[o]];
        if (s->nomem) {
            mpm_world_destroy(w);
            return MPM_ERR_NOMEM;
        }
    }
    mpm__refresh_stats(w);
    *out = w;
    return MPM_OK;
}

int mpm_world_restore(mpmWorld *w, const void *buf, size_t size) {
    if (!w) return MPM_ERR_NULL;
    if (!buf) return mpm__fail(w, MPM_ERR_NULL, "snapshot is NULL");
    mpmWorld *nw;
    int st = mpm_world_create_from_snapshot(buf, size, &nw);
    if (st != MPM_OK)
        return mpm__fail(w, st, st == MPM_ERR_NOMEM ? "out of memory for the restored world"
                                                     : "not a valid snapshot (bad, truncated or of another format)");
    mpmWorld old = *w; /* swap the two worlds' contents: the handle stays the caller's */
    *w = *nw;
    *nw = old;
    mpm_world_destroy(nw);
    mpm__ok(w);
    return MPM_OK;
}
