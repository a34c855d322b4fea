/* World lifetime: definition defaults and checks, creation (every array of a
 * world is allocated here), the material table and gravity. */
#include "materials.h"
#include "sleep.h"
#include "solid.h"
#include "stats.h"
#include "step.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

mpmWorldDef mpm_world_default(void) {
    mpmWorldDef d;
    memset(&d, 0, sizeof d);
    d.grid_width = 128;
    d.grid_height = 128;
    d.cell_size = 1.0f / 128.0f;
    d.gravity[0] = 0.0f;
    d.gravity[1] = -9.81f;
    d.capacity = 1 << 16;
    d.cfl = 0.5f;
    d.max_substep = 1e-3f;
    d.max_substeps = 100000;
    d.threads = 0;
    d.boundary = MPM_BOUNDARY_SEPARATE;
    d.friction = 0.0f;
    d.seed = 0x9E3779B9u;
    d.materials[MPM_WATER] = mpm_material_water();
    d.materials[MPM_SAND] = mpm_material_sand();
    d.materials[MPM_JELLY] = mpm_material_jelly();
    d.materials[MPM_SNOW] = mpm_material_snow();
    d.sleep = 0;
    d.sleep_speed = 0.0f;
    d.sleep_time = 0.5f;
    return d;
}

static int check_def(const mpmWorldDef *d, char *why, size_t n) {
    if (d->grid_width < 8 || d->grid_height < 8 || d->grid_width > 16384 || d->grid_height > 16384 ||
        (long long)d->grid_width * d->grid_height > (1LL << 28)) {
        snprintf(why, n, "grid must be 8..16384 cells a side and at most 2^28 cells (got %d x %d)", d->grid_width,
                 d->grid_height);
        return MPM_ERR_INVALID;
    }
    if (!mpm__finite(d->cell_size) || d->cell_size <= 0.0f) {
        snprintf(why, n, "cell_size must be finite and > 0");
        return MPM_ERR_INVALID;
    }
    /* particle volumes are cell_size^2 / per_cell and masses volume x density, in float */
    if (!(mpm__finite(d->cell_size * d->cell_size) && d->cell_size * d->cell_size >= FLT_MIN)) {
        snprintf(why, n, "cell_size^2 (the particle volume scale) must be a normal float (got cell_size %g)",
                 (double)d->cell_size);
        return MPM_ERR_INVALID;
    }
    if (!mpm__finite(d->gravity[0]) || !mpm__finite(d->gravity[1])) {
        snprintf(why, n, "gravity must be finite");
        return MPM_ERR_INVALID;
    }
    if (d->capacity <= 0 || d->capacity > (1 << 28)) {
        snprintf(why, n, "capacity must be in 1..2^28 (got %d)", d->capacity);
        return MPM_ERR_INVALID;
    }
    if (!mpm__finite(d->cfl) || d->cfl <= 0.0f || d->cfl > 1.0f) {
        snprintf(why, n, "cfl must be in (0, 1] (got %g)", (double)d->cfl);
        return MPM_ERR_INVALID;
    }
    if (!mpm__finite(d->max_substep) || d->max_substep <= 0.0f) {
        snprintf(why, n, "max_substep must be finite and > 0");
        return MPM_ERR_INVALID;
    }
    if (d->max_substeps <= 0) {
        snprintf(why, n, "max_substeps must be > 0");
        return MPM_ERR_INVALID;
    }
    if (d->threads < 0 || d->threads > 1024) {
        snprintf(why, n, "threads must be in 0..1024");
        return MPM_ERR_INVALID;
    }
    if (d->boundary < MPM_BOUNDARY_SLIP || d->boundary > MPM_BOUNDARY_SEPARATE) {
        snprintf(why, n, "unknown boundary %d", (int)d->boundary);
        return MPM_ERR_INVALID;
    }
    if (!mpm__finite(d->friction) || d->friction < 0.0f) {
        snprintf(why, n, "friction must be finite and >= 0");
        return MPM_ERR_INVALID;
    }
    if (d->sleep != 0 && d->sleep != 1) {
        snprintf(why, n, "sleep must be 0 or 1 (got %d)", d->sleep);
        return MPM_ERR_INVALID;
    }
    if (!mpm__finite(d->sleep_speed) || d->sleep_speed < 0.0f) {
        snprintf(why, n, "sleep_speed must be finite and >= 0");
        return MPM_ERR_INVALID;
    }
    if (!mpm__finite(d->sleep_time) || d->sleep_time <= 0.0f) {
        snprintf(why, n, "sleep_time must be finite and > 0");
        return MPM_ERR_INVALID;
    }
    for (int i = 0; i < MPM_MAX_MATERIALS; i++) {
        char sub[160];
        if (mpm__material_check(&d->materials[i], sub, sizeof sub) != MPM_OK) {
            snprintf(why, n, "material %d: %s", i, sub);
            return MPM_ERR_INVALID;
        }
        if (d->materials[i].model != MPM_MODEL_NONE && !mpm__finite(d->cell_size * d->cell_size * d->materials[i].density)) {
            snprintf(why, n, "material %d: density x cell_size^2 (the particle mass scale) overflows", i);
            return MPM_ERR_INVALID;
        }
    }
    return MPM_OK;
}

static void world_lanes(mpmWorld *w, mpmLanes *l) {
    mpmParticles *p = &w->p;
    size_t cap = (size_t)w->def.capacity;
    p->x = mpm__lanes_take(l, sizeof(double) * cap);
    p->y = mpm__lanes_take(l, sizeof(double) * cap);
#define MPM_FLOAT_LANE_(name, hashed) &p->name,
    float **f[] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_LANE_)};
#undef MPM_FLOAT_LANE_
    for (size_t k = 0; k < sizeof f / sizeof f[0]; k++) *f[k] = mpm__lanes_take(l, sizeof(float) * cap);
    p->mat = mpm__lanes_take(l, cap);
    w->key = mpm__lanes_take(l, sizeof(int) * cap);
    w->perm = mpm__lanes_take(l, sizeof(int) * cap);
    mpm__step_lanes(w, l);
    p->id = mpm__lanes_take(l, sizeof(uint32_t) * cap); /* last: the ids are read only by the sort */
}

/* Every lane of the world (see mpmLanes), after mpm__step_alloc. */
static int alloc_lanes(mpmWorld *w) {
    mpmLanes l = {NULL, 0, 0};
    world_lanes(w, &l);
    if (l.off == SIZE_MAX) return 0;
    w->lanes = malloc(l.off + 4096);
    if (!w->lanes) return 0;
    l.base = (char *)w->lanes + (4096 - (uintptr_t)w->lanes % 4096) % 4096;
    l.off = 0;
    l.n = 0;
    world_lanes(w, &l);
    w->p.capacity = w->def.capacity;
    w->p.count = 0;
    return 1;
}

int mpm_world_def_check(const mpmWorldDef *def, char *why, size_t n) {
    char buf[256];
    if (!def) {
        if (why && n) snprintf(why, n, "definition is NULL");
        return MPM_ERR_NULL;
    }
    int st = check_def(def, buf, sizeof buf);
    if (why && n) snprintf(why, n, "%s", st == MPM_OK ? "" : buf);
    return st;
}

int mpm_world_create(const mpmWorldDef *def, mpmWorld **out) {
    if (out) *out = NULL;
    if (!def || !out) return MPM_ERR_NULL;
    char why[256];
    int st = check_def(def, why, sizeof why);
    if (st != MPM_OK) return st;
    mpmWorld *w = calloc(1, sizeof *w);
    if (!w) return MPM_ERR_NOMEM;
    w->def = *def;
    w->nx = def->grid_width;
    w->ny = def->grid_height;
    w->dx = def->cell_size;
    w->inv_dx = 1.0f / def->cell_size;
    for (int i = 0; i < MPM_MAX_MATERIALS; i++) mpm__material_cache(&def->materials[i], &w->cache[i]);
    size_t cells = (size_t)w->nx * (size_t)w->ny;
    w->nbands = (w->ny + MPM_BLOCK - 1) / MPM_BLOCK;
    w->grid = calloc(cells, sizeof *w->grid);
    w->solid = calloc(cells, 1);
    w->normal = calloc(cells * 2, sizeof(float));
    w->nbx = (w->nx + MPM_BLOCK - 1) / MPM_BLOCK;
    w->block_count = calloc((size_t)w->nbands * (size_t)w->nbx + 1, sizeof(int));
    if (!w->grid || !w->solid || !w->normal || !w->block_count || mpm__step_alloc(w) != MPM_OK || !alloc_lanes(w)) {
        mpm_world_destroy(w);
        return MPM_ERR_NOMEM;
    }
    /* The outermost ring of cells is always solid: it keeps every particle's
     * 3x3 stencil inside the grid. */
    for (int x = 0; x < w->nx; x++)
        w->solid[x] = w->solid[(size_t)(w->ny - 1) * w->nx + x] = MPM_SOLID_BORDER;
    for (int y = 1; y < w->ny - 1; y++)
        w->solid[(size_t)y * w->nx] = w->solid[(size_t)y * w->nx + w->nx - 1] = MPM_SOLID_BORDER;
    mpm__init_normals(w);
    w->drift = MPM_ORDER_INVALID;
    w->stats.min_j = w->stats.max_j = 1.0f;
    *out = w;
    return MPM_OK;
}

void mpm_world_destroy(mpmWorld *w) {
    if (!w) return;
    free(w->lanes);
    free(w->grid);
    free(w->solid);
    free(w->normal);
    free(w->block_count);
    mpm__step_free(w);
    free(w);
}

int mpm_world_get_def(const mpmWorld *cw, mpmWorldDef *out) {
    mpmWorld *w = (mpmWorld *)cw; /* only the error buffer is written */
    if (!w) return MPM_ERR_NULL;
    if (!out) return mpm__fail(w, MPM_ERR_NULL, "output definition is NULL");
    *out = w->def; /* a query: leaves the last error of the last call that changed the world */
    return MPM_OK;
}

int mpm_world_set_material(mpmWorld *w, int id, const mpmMaterialDef *m) {
    if (!w) return MPM_ERR_NULL;
    if (!m) return mpm__fail(w, MPM_ERR_NULL, "material is NULL");
    if (id < 0 || id >= MPM_MAX_MATERIALS)
        return mpm__fail(w, MPM_ERR_MATERIAL, "material id %d outside 0..%d", id, MPM_MAX_MATERIALS - 1);
    char why[160];
    if (mpm__material_check(m, why, sizeof why) != MPM_OK)
        return mpm__fail(w, MPM_ERR_INVALID, "material %d: %s", id, why);
    if (m->model != MPM_MODEL_NONE && !mpm__finite(w->dx * w->dx * m->density))
        return mpm__fail(w, MPM_ERR_INVALID, "material %d: density x cell_size^2 (the particle mass scale) overflows", id);
    if (m->model != w->def.materials[id].model && mpm_particles_count(w, 1u << id) > 0)
        return mpm__fail(w, MPM_ERR_MATERIAL, "material %d is in use by particles and cannot change model", id);
    w->def.materials[id] = *m;
    mpm__material_cache(m, &w->cache[id]);
    mpm__sleep_wake_all(w);
    mpm__ok(w);
    return MPM_OK;
}

int mpm_world_set_threads(mpmWorld *w, int threads) {
    if (!w) return MPM_ERR_NULL;
    if (threads < 0 || threads > 1024) return mpm__fail(w, MPM_ERR_INVALID, "threads must be in 0..1024 (got %d)", threads);
    w->def.threads = threads;
    mpm__ok(w);
    return MPM_OK;
}

int mpm_world_set_sleep(mpmWorld *w, int on) {
    if (!w) return MPM_ERR_NULL;
    if (on != 0 && on != 1) return mpm__fail(w, MPM_ERR_INVALID, "sleep must be 0 or 1 (got %d)", on);
    if (!on) mpm__sleep_wake_all(w);
    w->def.sleep = on;
    w->ss->sleep_on = on;
    mpm__ok(w);
    return MPM_OK;
}

int mpm_world_set_gravity(mpmWorld *w, float gx, float gy) {
    if (!w) return MPM_ERR_NULL;
    if (!mpm__finite(gx) || !mpm__finite(gy)) return mpm__fail(w, MPM_ERR_INVALID, "gravity must be finite");
    if (gx != w->def.gravity[0] || gy != w->def.gravity[1]) mpm__sleep_wake_all(w);
    w->def.gravity[0] = gx;
    w->def.gravity[1] = gy;
    mpm__ok(w);
    return MPM_OK;
}

