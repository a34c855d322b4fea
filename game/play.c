/* TaiCro gameplay over libmpm, see play.h. */
#define _POSIX_C_SOURCE 199309L
#include "play.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

static int play_threads = 0;
void play_set_threads(int threads) { play_threads = threads > 0 ? threads : 0; }

float play_to_mx(float lx) { return lx * CELLS_PER_CHAR * SIM_DX; }
float play_to_my(float ly) { return (LEVEL_H - ly) * CELLS_PER_CHAR * SIM_DX; }
float play_to_lx(float mx) { return mx / (CELLS_PER_CHAR * SIM_DX); }
float play_to_ly(float my) { return LEVEL_H - my / (CELLS_PER_CHAR * SIM_DX); }

static uint32_t rng_next(uint32_t *s)
{
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return *s = x ? x : 0x9E3779B9u;
}

static float rng_unit(uint32_t *s) { return (rng_next(s) >> 8) * (1.0f / 16777216.0f); }

/* The game's materials: soft enough that the wave speed is SIM_WAVE_CELLS. */
static mpmMaterialDef game_water(void)
{
    mpmMaterialDef m = mpm_material_water();
    float c = SIM_WAVE_CELLS * SIM_DX;
    m.model = MPM_MODEL_FLUID;
    m.density = 1000.0f;
    m.bulk_modulus = m.density * c * c;
    m.viscosity = 0.0f;
    return m;
}

static mpmMaterialDef game_poison(void)
{
    mpmMaterialDef m = game_water();
    m.density = 1000.0f; /* same as water, so the two mix instead of layering */
    return m;
}

/* Jelly: a fixed-corotated solid, a little denser than water so that it
 * sinks, with the wave speed of water and sand: it sags and wobbles but keeps
 * its shape under a pool. */
#define JELLY_DENSITY 1200.0f
static mpmMaterialDef game_jelly(void)
{
    mpmMaterialDef m = mpm_material_jelly();
    float c = SIM_WAVE_CELLS * SIM_DX;
    m.model = MPM_MODEL_ELASTIC;
    m.density = JELLY_DENSITY;
    m.poisson_ratio = 0.3f;
    float nu = m.poisson_ratio;
    m.youngs_modulus = m.density * c * c * (1 + nu) * (1 - 2 * nu) / (1 - nu);
    return m;
}

static mpmMaterialDef game_sand(void)
{
    mpmMaterialDef m = mpm_material_sand();
    float c = SIM_WAVE_CELLS * SIM_DX;
    m.model = MPM_MODEL_SAND;
    m.density = 1500.0f;
    m.poisson_ratio = 0.3f;
    /* P-wave modulus lambda + 2 mu = E (1 - nu) / ((1 + nu)(1 - 2 nu)) = rho c^2 */
    float nu = m.poisson_ratio;
    m.youngs_modulus = m.density * c * c * (1 + nu) * (1 - 2 * nu) / (1 - nu);
    m.friction_angle = 35.0f;
    m.cohesion = 0.0f;
    return m;
}

/* "what failed: status (the world's last error)" into dst; returns rc if it is a
 * status (< 0), else -1. */
static int lib_error(char *dst, size_t len, mpmWorld *world, const char *what, int rc)
{
    snprintf(dst, len, "%s failed: %s (%s)", what, mpm_status_string(rc), world ? mpm_world_last_error(world) : "");
    return rc < 0 ? rc : -1;
}

static int fail_lib(Play *p, const char *what, int rc)
{
    return lib_error(p->error, sizeof p->error, p->world, what, rc);
}

static int tag_of(char c)
{
    switch (c) {
    case MAP_ROCK: return TAG_ROCK;
    case MAP_DIRT: return TAG_DIRT;
    case MAP_PIPE: return TAG_PIPE;
    default: return LEVEL_GATE_OF(c) ? TAG_GATE + LEVEL_GATE_OF(c) - 1 : 0;
    }
}

void play_free(Play *p)
{
    if (!p)
        return;
    mpm_world_destroy(p->world);
    free(p->mass_water);
    free(p->mass_poison);
    free(p->mass_sand);
    free(p->mass_jelly);
    free(p->solid);
    free(p->pos);
    free(p->mat);
    free(p->algae);
    memset(p, 0, sizeof *p);
}

/* Add particles for every map character c, 4 per cell on a jittered 2x2 sub-grid.
 * Returns the number added, or < 0 with a message in err. */
static int add_map_particles(const Level *L, mpmWorld *world, uint32_t *rng, char c, int material, float *buf,
                             int bufcap, char *err, size_t errlen)
{
    int n = 0;
    for (int r = 0; r < LEVEL_H; r++)
        for (int col = 0; col < LEVEL_W; col++) {
            if (L->map[r][col] != c)
                continue;
            for (int sy = 0; sy < CELLS_PER_CHAR; sy++)
                for (int sx = 0; sx < CELLS_PER_CHAR; sx++) {
                    int gx = col * CELLS_PER_CHAR + sx;
                    int gy = (LEVEL_H - 1 - r) * CELLS_PER_CHAR + sy;
                    if (gx <= 0 || gy <= 0 || gx >= SIM_W - 1 || gy >= SIM_H - 1)
                        continue; /* the border ring is always solid */
                    for (int k = 0; k < SIM_PER_CELL; k++) {
                        float fx = (k % 2 + 0.15f + 0.7f * rng_unit(rng)) * 0.5f;
                        float fy = (k / 2 + 0.15f + 0.7f * rng_unit(rng)) * 0.5f;
                        if (n >= bufcap) {
                            snprintf(err, errlen, "too many particles");
                            return -1;
                        }
                        buf[2 * n] = (gx + fx) * SIM_DX;
                        buf[2 * n + 1] = (gy + fy) * SIM_DX;
                        n++;
                    }
                }
        }
    if (n == 0)
        return 0;
    int rc = mpm_particles_add(world, material, n, buf, NULL);
    return rc < 0 ? lib_error(err, errlen, world, "mpm_particles_add", rc) : n;
}

static void refresh_fields(Play *p)
{
    size_t cells = (size_t)SIM_W * SIM_H;
    float inv_w = 1.0f / (1000.0f * SIM_DX * SIM_DX), inv_s = 1.0f / (1500.0f * SIM_DX * SIM_DX);
    float inv_j = 1.0f / (JELLY_DENSITY * SIM_DX * SIM_DX);
    mpm_grid_mass(p->world, MASK_WATER, p->mass_water, cells);
    mpm_grid_mass(p->world, MASK_POISON, p->mass_poison, cells);
    mpm_grid_mass(p->world, MASK_SAND, p->mass_sand, cells);
    if (p->lvl->count_jelly)
        mpm_grid_mass(p->world, MASK_JELLY, p->mass_jelly, cells);
    for (size_t i = 0; i < cells; i++) {
        p->mass_water[i] *= inv_w;
        p->mass_poison[i] *= inv_w;
        p->mass_sand[i] *= inv_s;
        p->mass_jelly[i] *= inv_j;
    }
}

/* Room for the map's particles, every spout's and 1024 to spare. */
static int world_capacity(const Level *lvl)
{
    long spout_total = 0;
    for (int i = 0; i < lvl->spout_count; i++)
        spout_total += lvl->spouts[i].total;
    long cap = (long)(lvl->count_water + lvl->count_sand + lvl->count_poison + lvl->count_jelly) *
                   LEVEL_PARTICLES_PER_CHAR +
               spout_total + 1024;
    return (int)cap;
}

int play_world_create(const Level *lvl, int threads, mpmWorld **out, uint32_t *rng, char *err, size_t errlen)
{
    *out = NULL;
    uint32_t seed = 0x2545F491u;
    for (const char *s = lvl->name; *s; s++)
        seed = (seed ^ (uint32_t)(unsigned char)*s) * 16777619u;
    if (!seed)
        seed = 1;

    mpmWorldDef def = mpm_world_default();
    def.grid_width = SIM_W;
    def.grid_height = SIM_H;
    def.cell_size = SIM_DX;
    def.gravity[0] = 0.0f;
    def.gravity[1] = -SIM_GRAVITY_CELLS * SIM_DX;
    def.capacity = world_capacity(lvl);
    def.cfl = SIM_CFL;
    def.max_substep = FRAME_DT;
    def.max_substeps = 200;
    def.threads = threads;
    def.boundary = MPM_BOUNDARY_SEPARATE;
    def.friction = SIM_FRICTION;
    def.seed = seed;
    for (int i = 0; i < MPM_MAX_MATERIALS; i++) {
        memset(&def.materials[i], 0, sizeof def.materials[i]);
        def.materials[i].model = MPM_MODEL_NONE;
    }
    def.materials[MAT_WATER] = game_water();
    def.materials[MAT_SAND] = game_sand();
    def.materials[MAT_POISON] = game_poison();
    def.materials[MAT_JELLY] = game_jelly();

    mpmWorld *world = NULL;
    int rc = mpm_world_create(&def, &world);
    if (rc != MPM_OK) {
        char why[200] = "";
        mpm_world_def_check(&def, why, sizeof why);
        snprintf(err, errlen, "mpm_world_create failed: %s (%s)", mpm_status_string(rc), why);
        return -1;
    }
    size_t cells = (size_t)SIM_W * SIM_H;
    uint8_t *tags = malloc(cells);
    float *buf = malloc(sizeof(float) * 2 * (size_t)def.capacity);
    if (!tags || !buf) {
        snprintf(err, errlen, "out of memory");
        rc = -1;
    }

    /* terrain */
    if (rc == MPM_OK) {
        for (int gy = 0; gy < SIM_H; gy++)
            for (int gx = 0; gx < SIM_W; gx++) {
                int r = LEVEL_H - 1 - gy / CELLS_PER_CHAR, c = gx / CELLS_PER_CHAR;
                tags[(size_t)gy * SIM_W + gx] = (uint8_t)tag_of(lvl->map[r][c]);
            }
        rc = mpm_solid_set_map(world, tags, cells);
        if (rc != MPM_OK)
            lib_error(err, errlen, world, "mpm_solid_set_map", rc);
    }

    /* materials */
    if (rc == MPM_OK &&
        (add_map_particles(lvl, world, &seed, MAP_WATER, MAT_WATER, buf, def.capacity, err, errlen) < 0 ||
         add_map_particles(lvl, world, &seed, MAP_SAND, MAT_SAND, buf, def.capacity, err, errlen) < 0 ||
         add_map_particles(lvl, world, &seed, MAP_POISON, MAT_POISON, buf, def.capacity, err, errlen) < 0 ||
         add_map_particles(lvl, world, &seed, MAP_JELLY, MAT_JELLY, buf, def.capacity, err, errlen) < 0))
        rc = -1;
    free(tags);
    free(buf);
    if (rc != MPM_OK) {
        mpm_world_destroy(world);
        return -1;
    }
    *out = world;
    *rng = seed;
    return 0;
}

int play_init(Play *p, const Level *lvl, char *err, size_t errlen)
{
    memset(p, 0, sizeof *p);
    p->lvl = lvl;
    if (play_world_create(lvl, play_threads, &p->world, &p->rng, err, errlen) != 0)
        return -1;
    size_t cells = (size_t)SIM_W * SIM_H;
    p->mass_water = calloc(cells, sizeof(float));
    p->mass_poison = calloc(cells, sizeof(float));
    p->mass_sand = calloc(cells, sizeof(float));
    p->mass_jelly = calloc(cells, sizeof(float));
    p->solid = calloc(cells, 1);
    p->cap = world_capacity(lvl);
    p->pos = malloc(sizeof(float) * 2 * (size_t)p->cap);
    p->mat = malloc((size_t)p->cap);
    if (!p->mass_water || !p->mass_poison || !p->mass_sand || !p->mass_jelly || !p->solid || !p->pos || !p->mat) {
        snprintf(err, errlen, "out of memory");
        play_free(p);
        return -1;
    }
    mpm_solid_get_map(p->world, p->solid, cells);
    p->dirty_x0 = 0;
    p->dirty_y0 = 0;
    p->dirty_x1 = SIM_W - 1;
    p->dirty_y1 = SIM_H - 1;
    p->terrain_version = 1;
    p->water_left = mpm_particles_count(p->world, lvl->count_algae ? MASK_WATER | MASK_POISON : MASK_WATER);
    for (int i = 0; i < lvl->spout_count; i++)
        if (lvl->spouts[i].fluid == FLUID_WATER || lvl->count_algae)
            p->water_left += lvl->spouts[i].total;
    mpm_world_get_stats(p->world, &p->stats);
    p->stuck_frame = -1;
    /* the algae as rectangles: runs of 'a' in a row, each merged into the
     * rectangle that ends on the row above with the same columns */
    if (lvl->count_algae > 0) {
        p->algae = malloc(sizeof(float) * 4 * (size_t)lvl->count_algae);
        if (!p->algae) {
            snprintf(err, errlen, "out of memory");
            play_free(p);
            return -1;
        }
        for (int r = 0; r < LEVEL_H; r++) {
            int before = p->algae_count; /* rectangles started on an earlier row */
            for (int c = 0; c < LEVEL_W;) {
                if (lvl->map[r][c] != MAP_ALGAE) {
                    c++;
                    continue;
                }
                int c1 = c;
                while (c1 < LEVEL_W && lvl->map[r][c1] == MAP_ALGAE)
                    c1++;
                float x0 = play_to_mx((float)c), x1 = play_to_mx((float)c1), y0 = play_to_my((float)(r + 1));
                int merged = 0;
                for (int k = 0; k < before; k++) {
                    float *a = p->algae + 4 * k;
                    if (a[0] == x0 && a[2] == x1 && a[1] == play_to_my((float)r)) {
                        a[1] = y0; /* grows down by one row */
                        merged = 1;
                        break;
                    }
                }
                if (!merged) {
                    float *a = p->algae + 4 * p->algae_count++;
                    a[0] = x0;
                    a[1] = y0;
                    a[2] = x1;
                    a[3] = play_to_my((float)r);
                }
                c = c1;
            }
        }
    }
    refresh_fields(p); /* fields for the first frame's drawing */
    return 0;
}

int play_dig(Play *p, float x0, float y0, float x1, float y1)
{
    if (p->state != PLAY_RUNNING || !p->world)
        return 0;
    float r = p->lvl->brush * CELLS_PER_CHAR * SIM_DX;
    float ax = play_to_mx(x0), ay = play_to_my(y0), bx = play_to_mx(x1), by = play_to_my(y1);
    float len = sqrtf((bx - ax) * (bx - ax) + (by - ay) * (by - ay));
    /* samples at most 0.35 r apart, so the union of discs covers the whole stroke
     * with less than 2% of the radius lost between them */
    int steps = (int)ceilf(len / (0.35f * r));
    if (steps < 1)
        steps = 1;
    int changed = 0, erased = 0;
    for (int i = 0; i <= steps; i++) {
        if (len == 0 && i > 0)
            break;
        float t = (float)i / steps;
        float cx = ax + (bx - ax) * t, cy = ay + (by - ay) * t;
        int c = mpm_solid_set_circle(p->world, cx, cy, r, 0, 1u << TAG_DIRT);
        if (c > 0)
            changed += c;
        int e = mpm_particles_erase_circle(p->world, cx, cy, r, MASK_SAND);
        if (e > 0)
            erased += e;
    }
    if (changed > 0) {
        mpm_solid_get_map(p->world, p->solid, (size_t)SIM_W * SIM_H);
        int gx0 = (int)floorf((fminf(ax, bx) - r) / SIM_DX) - 1, gx1 = (int)ceilf((fmaxf(ax, bx) + r) / SIM_DX) + 1;
        int gy0 = (int)floorf((fminf(ay, by) - r) / SIM_DX) - 1, gy1 = (int)ceilf((fmaxf(ay, by) + r) / SIM_DX) + 1;
        if (gx0 < 0) gx0 = 0;
        if (gy0 < 0) gy0 = 0;
        if (gx1 > SIM_W - 1) gx1 = SIM_W - 1;
        if (gy1 > SIM_H - 1) gy1 = SIM_H - 1;
        if (p->dirty_x1 < p->dirty_x0) {
            p->dirty_x0 = gx0;
            p->dirty_y0 = gy0;
            p->dirty_x1 = gx1;
            p->dirty_y1 = gy1;
        } else {
            if (gx0 < p->dirty_x0) p->dirty_x0 = gx0;
            if (gy0 < p->dirty_y0) p->dirty_y0 = gy0;
            if (gx1 > p->dirty_x1) p->dirty_x1 = gx1;
            if (gy1 > p->dirty_y1) p->dirty_y1 = gy1;
        }
        p->terrain_version++;
    }
    if (changed + erased > 0)
        p->quiet_frames = 0;
    p->dug += changed + erased;
    return changed + erased;
}

static void emit_spouts(Play *p)
{
    const Level *L = p->lvl;
    float t = p->frame * FRAME_DT;
    for (int i = 0; i < L->spout_count; i++) {
        const LevelSpout *s = &L->spouts[i];
        if (t < s->start || p->spout_emitted[i] >= s->total)
            continue;
        if (s->period > 0 && fmodf(t - s->start, s->period) >= s->on) {
            p->spout_accum[i] = 0; /* a timed spout between its bursts */
            continue;
        }
        p->spout_accum[i] += s->rate * FRAME_DT;
        int n = (int)p->spout_accum[i];
        if (n <= 0)
            continue;
        if (n > s->total - p->spout_emitted[i])
            n = s->total - p->spout_emitted[i];
        float cx = play_to_mx(s->x), cy = play_to_my(s->y);
        float vx = s->vx * CELLS_PER_CHAR * SIM_DX, vy = -s->vy * CELLS_PER_CHAR * SIM_DX;
        float sp = sqrtf(vx * vx + vy * vy);
        float ux = vx / sp, uy = vy / sp;
        /* A blocked nozzle (buried in fluid or sand) waits instead of packing
         * particles into the same place. */
        float probe = 1.0f * CELLS_PER_CHAR * SIM_DX;
        int near = mpm_particles_count_in_circle(p->world, cx + ux * probe * 0.5f, cy + uy * probe * 0.5f, probe,
                                                 MPM_MASK_ALL);
        int blocked_at = (int)(3.14159f * CELLS_PER_CHAR * CELLS_PER_CHAR * SIM_PER_CELL * 0.8f);
        if (near > blocked_at) {
            p->spout_accum[i] = 0;
            continue;
        }
        float xy[2 * 64], v[2 * 64];
        int m = 0;
        float width = CELLS_PER_CHAR * SIM_DX; /* one map character wide */
        for (int k = 0; k < n && m < 64; k++) {
            float a = (rng_unit(&p->rng) - 0.5f) * width;
            float b = rng_unit(&p->rng) * sp * FRAME_DT;
            float x = cx - uy * a + ux * b, y = cy + ux * a + uy * b;
            int gx = (int)floorf(x / SIM_DX), gy = (int)floorf(y / SIM_DX);
            if (gx <= 0 || gy <= 0 || gx >= SIM_W - 1 || gy >= SIM_H - 1 || p->solid[(size_t)gy * SIM_W + gx])
                continue;
            xy[2 * m] = x;
            xy[2 * m + 1] = y;
            v[2 * m] = vx;
            v[2 * m + 1] = vy;
            m++;
        }
        p->spout_accum[i] -= n;
        if (m > 0) {
            int rc = mpm_particles_add(p->world, s->fluid == FLUID_POISON ? MAT_POISON : MAT_WATER, m, xy, v);
            if (rc > 0)
                p->spout_emitted[i] += rc;
        }
    }
}

/* Water touching poison turns into poison: at up to POISON_PER_FRAME open cells
 * holding both, convert the water within one cell of the cell centre. */
#define POISON_PER_FRAME 10
static void spread_poison(Play *p)
{
    size_t cells = (size_t)SIM_W * SIM_H;
    size_t start = ((size_t)p->frame * 7919u) % cells;
    int done = 0;
    for (size_t k = 0; k < cells && done < POISON_PER_FRAME; k++) {
        size_t i = (start + k) % cells;
        if (p->mass_poison[i] < 0.15f || p->mass_water[i] < 0.15f || p->solid[i])
            continue;
        float cx = ((float)(i % SIM_W) + 0.5f) * SIM_DX, cy = ((float)(i / SIM_W) + 0.5f) * SIM_DX;
        mpm_particles_convert_circle(p->world, cx, cy, 1.0f * SIM_DX, MASK_WATER, MAT_POISON);
        done++;
    }
}

int play_step(Play *p)
{
    if (!p->world)
        return -1;
    double t0 = now_ms();
    if (p->state == PLAY_RUNNING)
        emit_spouts(p);
    double t1 = now_ms();
    int rc = mpm_world_step(p->world, FRAME_DT);
    double t2 = now_ms();
    if (rc < 0)
        return fail_lib(p, "mpm_world_step", rc);
    p->substeps = rc;
    p->frame++;

    const Level *L = p->lvl;
    float ix0 = play_to_mx((float)L->inlet_x), ix1 = play_to_mx((float)(L->inlet_x + L->inlet_w));
    float iy1 = play_to_my((float)L->inlet_y), iy0 = play_to_my((float)(L->inlet_y + L->inlet_h));
    /* the pipe swallows whatever enters its mouth; only water counts */
    int w = mpm_particles_count_in_rect(p->world, ix0, iy0, ix1, iy1, MASK_WATER);
    int pz = mpm_particles_count_in_rect(p->world, ix0, iy0, ix1, iy1, MASK_POISON);
    if (w > 0 || pz > 0 || mpm_particles_count_in_rect(p->world, ix0, iy0, ix1, iy1, MASK_SAND | MASK_JELLY) > 0)
        mpm_particles_erase_rect(p->world, ix0, iy0, ix1, iy1, MASK_WATER | MASK_POISON | MASK_SAND | MASK_JELLY);
    p->inflow = p->state == PLAY_RUNNING ? w : 0;
    if (p->state == PLAY_RUNNING) {
        if (w > 0 || pz > 0)
            p->quiet_frames = 0;
        if (w > 0)
            p->collected += w;
        if (pz > 0)
            p->poison_in_pipe += pz;
    }

    /* ducks soak up the water that reaches them; poison spoils them */
    for (int d = 0; d < LEVEL_DUCKS; d++) {
        if (p->duck[d] != DUCK_WAITING || p->state != PLAY_RUNNING)
            continue;
        float cx = play_to_mx(L->duck_x[d]), cy = play_to_my(L->duck_y[d]);
        float r = DUCK_RADIUS * CELLS_PER_CHAR * SIM_DX;
        if (mpm_particles_count_in_circle(p->world, cx, cy, r, MASK_POISON) >= 3) {
            p->duck[d] = DUCK_POISONED;
            p->duck_frame[d] = p->frame;
            continue;
        }
        if (mpm_particles_count_in_circle(p->world, cx, cy, r, MASK_WATER) > 0) {
            int e = mpm_particles_erase_circle(p->world, cx, cy, r, MASK_WATER);
            if (e > 0)
                p->duck_absorbed[d] += e;
            if (p->duck_absorbed[d] >= L->duck_need) {
                p->duck[d] = DUCK_COLLECTED;
                p->duck_frame[d] = p->frame;
            }
        }
    }

    /* algae turn the poison in them into water */
    if (p->algae_count > 0 && mpm_particles_count(p->world, MASK_POISON) > 0)
        for (int k = 0; k < p->algae_count; k++) {
            const float *a = p->algae + 4 * k;
            int n = mpm_particles_convert_rect(p->world, a[0], a[1], a[2], a[3], MASK_POISON, MAT_WATER);
            if (n > 0)
                p->converted += n;
        }
    /* switches: enough water in the rectangle opens the gate for good */
    for (int k = 0; k < L->switch_count; k++) {
        const LevelSwitch *sw = &L->switches[k];
        if (p->gate_open[k])
            continue;
        float x0 = play_to_mx((float)sw->x), x1 = play_to_mx((float)(sw->x + sw->w));
        float y1 = play_to_my((float)sw->y), y0 = play_to_my((float)(sw->y + sw->h));
        p->switch_water[k] = mpm_particles_count_in_rect(p->world, x0, y0, x1, y1, MASK_WATER);
        if (p->switch_water[k] >= sw->need && p->state == PLAY_RUNNING) {
            int n = mpm_solid_set_rect(p->world, 0, 0, SIM_W * SIM_DX, SIM_H * SIM_DX, 0, 1u << (TAG_GATE + k));
            p->gate_open[k] = p->frame;
            p->quiet_frames = 0;
            if (n > 0) {
                mpm_solid_get_map(p->world, p->solid, (size_t)SIM_W * SIM_H);
                p->dirty_x0 = 0; /* redraw all the terrain: gates may be anywhere */
                p->dirty_y0 = 0;
                p->dirty_x1 = SIM_W - 1;
                p->dirty_y1 = SIM_H - 1;
                p->terrain_version++;
            }
        }
    }

    refresh_fields(p);
    if (p->state == PLAY_RUNNING && mpm_particles_count(p->world, MASK_POISON) > 0)
        spread_poison(p);

    /* water still to come; with algae, poison may yet become water */
    int to_come = 0;
    for (int i = 0; i < L->spout_count; i++)
        if (L->spouts[i].fluid == FLUID_WATER || L->count_algae)
            to_come += L->spouts[i].total - p->spout_emitted[i];
    p->water_left = mpm_particles_count(p->world, L->count_algae ? MASK_WATER | MASK_POISON : MASK_WATER) + to_come;
    mpm_world_get_stats(p->world, &p->stats);

    if (p->state == PLAY_RUNNING) {
        if (p->poison_in_pipe > 0) {
            p->state = PLAY_LOST;
            snprintf(p->reason, sizeof p->reason, "Poison got into the pipe!");
        } else if (p->collected >= L->goal) {
            p->state = PLAY_WON;
            snprintf(p->reason, sizeof p->reason, "The bath is full!");
        } else if (p->collected + p->water_left < L->goal) {
            p->state = PLAY_LOST;
            snprintf(p->reason, sizeof p->reason, "Not enough water left.");
        }
        if (p->state != PLAY_RUNNING)
            p->end_frame = p->frame;
    }
    /* stuck: the level runs on, but nothing reaches the pipe, no spout pours,
     * nobody digs and the fluids have come to rest */
    int pouring = 0;
    for (int i = 0; i < L->spout_count; i++)
        if (p->spout_emitted[i] < L->spouts[i].total)
            pouring = 1;
    double rms = p->stats.total_mass > 0 ? sqrt(2 * p->stats.kinetic_energy / p->stats.total_mass) : 0;
    if (p->state != PLAY_RUNNING || pouring || rms >= PLAY_STILL_SPEED)
        p->quiet_frames = 0;
    else
        p->quiet_frames++;
    p->stuck = p->state == PLAY_RUNNING && p->quiet_frames >= PLAY_STUCK_FRAMES &&
               (p->dug > 0 || p->frame >= PLAY_STUCK_IDLE);
    if (p->stuck && p->stuck_frame < 0)
        p->stuck_frame = p->frame;
    double t3 = now_ms();
    p->step_ms = t2 - t1;
    p->logic_ms = (t1 - t0) + (t3 - t2);
    return 0;
}

int play_fetch_particles(Play *p)
{
    int n = mpm_particles_get_positions(p->world, p->pos, p->cap);
    if (n < 0)
        return fail_lib(p, "mpm_particles_get_positions", n);
    int m = mpm_particles_get_materials(p->world, p->mat, p->cap);
    if (m < 0)
        return fail_lib(p, "mpm_particles_get_materials", m);
    p->npart = n;
    return n;
}

int play_ducks(const Play *p)
{
    int n = 0;
    for (int d = 0; d < LEVEL_DUCKS; d++)
        n += p->duck[d] == DUCK_COLLECTED;
    return n;
}
