/* libFuzzer target: random sequences of libmpm API calls.
 *
 * The input is a byte program: a world definition (grid, cell size, gravity,
 * capacity, CFL, substep limits, boundary, friction and material slots, each
 * picked from valid values and from NaN, Inf, huge, zero and negative ones;
 * or a huge but valid world, up to 8195 x 8194 cells with capacity 2^20,
 * where 32-bit sizes overflow), then up to 48 operations: add, add with volume, fill rect/circle, erase,
 * convert, solid rect/circle/map edits, set material, set gravity, step,
 * snapshot and restore, and
 * every query, with random arguments of the same kinds and NULL pointers.
 *
 * Oracles, checked after every operation (a violation traps, so libFuzzer
 * records a crash; ASan and UBSan check memory and undefined behaviour):
 *   - a call that returns an error changes nothing: same hash, same count,
 *     same solid map, and it leaves a last-error message;
 *   - every particle is finite and inside a free cell of the domain interior;
 *   - the count never exceeds the capacity; counts agree between queries;
 *   - a step returns substeps >= 0 or an error; after MPM_ERR_UNSTABLE (or
 *     MPM_ERR_STOPPED, by a progress callback) the state is still finite and
 *     inside;
 *   - a snapshot restores to the same hash, and a restore of edited or cut
 *     bytes either fails and changes nothing or gives a world that passes
 *     every oracle above;
 *   - the region oracle: every count, erase and convert returns the number a
 *     brute-force double-precision test of each particle gives (the rule in
 *     mpm.h), every particle a fill adds lies in its region, a region that
 *     misses the domain changes nothing, and (in small worlds) a solid edit
 *     changes exactly the cells whose centre the brute force finds inside.
 * Coordinates range from the domain's scale to +-FLT_MAX, log-uniformly.
 *
 * Build: make fuzz (clang, -fsanitize=fuzzer,address,undefined). */
#include "mpm.h"

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const uint8_t *p;
    size_t n;
} In;

static unsigned u8(In *in) {
    if (!in->n) return 0;
    in->n--;
    return *in->p++;
}
static unsigned u16(In *in) { return u8(in) | (u8(in) << 8); }
static uint32_t u32(In *in) { return (uint32_t)u16(in) | ((uint32_t)u16(in) << 16); }

static const float special[] = {0.0f, -0.0f, 1.0f, -1.0f, 0.5f, 1e-6f, -1e-6f, 1e-38f, 1e-45f, 1e6f, -1e6f,
                                1e30f, -1e30f, FLT_MAX, -FLT_MAX, 2.0f, 100.0f, 1.0f / 60.0f};

/* A float: mostly from [lo, hi], sometimes special (NaN, Inf, huge, ...). */
static float fval(In *in, float lo, float hi) {
    unsigned k = u8(in);
    if (k < 160) return lo + (hi - lo) * (float)u16(in) / 65535.0f;
    if (k < 170) return NAN;
    if (k < 176) return INFINITY;
    if (k < 180) return -INFINITY;
    return special[(k - 180) % (sizeof special / sizeof special[0])];
}

static int ival(In *in, int lo, int hi) {
    unsigned k = u8(in);
    if (k < 200) return lo + (int)(u16(in) % (unsigned)(hi - lo + 1));
    static const int sp[] = {0, -1, 1, INT_MAX, INT_MIN, 1 << 28, (1 << 28) + 1, 65, 16, 17, -100, 1 << 20};
    return sp[(k - 200) % (sizeof sp / sizeof sp[0])];
}

static mpmMaterialDef random_material(In *in) {
    mpmMaterialDef m;
    switch (u8(in) % 5) {
    case 0: m = mpm_material_water(); break;
    case 1: m = mpm_material_sand(); break;
    case 2: m = mpm_material_jelly(); break;
    case 3: m = mpm_material_snow(); break;
    default: memset(&m, 0, sizeof m); break;
    }
    unsigned edits = u8(in) % 4;
    for (unsigned e = 0; e < edits; e++) {
        switch (u8(in) % 14) {
        case 0: m.model = (mpmModel)ival(in, -1, 5); break;
        case 1: m.density = fval(in, 1.0f, 3000.0f); break;
        case 2: m.youngs_modulus = fval(in, 1.0f, 1e8f); break;
        case 3: m.poisson_ratio = fval(in, 0.0f, 0.6f); break;
        case 4: m.bulk_modulus = fval(in, 1.0f, 1e8f); break;
        case 5: m.viscosity = fval(in, 0.0f, 10.0f); break;
        case 6: m.critical_compression = fval(in, 0.0f, 1.0f); break;
        case 7: m.critical_stretch = fval(in, 0.0f, 0.1f); break;
        case 8: m.hardening = fval(in, 0.0f, 60.0f); break;
        case 9: m.plastic_j_min = fval(in, 0.0f, 1.2f); break;
        case 10: m.plastic_j_max = fval(in, 0.8f, 10.0f); break;
        case 11: m.friction_angle = fval(in, 0.0f, 95.0f); break;
        case 12: m.cohesion = fval(in, 0.0f, 1e4f); break;
        default: m.wall_friction = fval(in, 0.0f, 2.0f); break;
        }
    }
    return m;
}

#define ORACLE(c)                                                                                   \
    do {                                                                                            \
        if (!(c)) {                                                                                 \
            fprintf(stderr, "fuzz_api oracle failed: %s (line %d, op %d)\n", #c, __LINE__, op);    \
            __builtin_trap();                                                                       \
        }                                                                                           \
    } while (0)

/* A step's progress callback that asks to stop at its calls[1]-th call. */
static int stop_progress(void *user, double done, double total) {
    int *calls = user;
    if (!(done > 0.0 && done <= total)) {
        fprintf(stderr, "fuzz_api oracle failed: progress done %g of %g\n", done, total);
        __builtin_trap();
    }
    return ++calls[0] >= calls[1];
}

/* Scratch buffers, sized per input by the world's capacity and grid. */
#define MAXCAP 4096  /* capacity of the small worlds */
#define STEP_BUDGET 200000LL /* particle-substeps an input may step (see the op loop) */
#define MAXGRID 64   /* side of the small worlds */
#define HUGECAP (1 << 20)
static float *fbuf;  /* 4 floats per particle, or a grid's cells */
static double *dbuf; /* 2 doubles per particle */
static uint8_t *bbuf, *mats; /* a byte per particle or cell */
static float pts[2 * 40], vel[2 * 40];

/* The region rule of mpm.h, by brute force. */
typedef struct {
    int circle;
    float x0, y0, x1, y1;
} Region;
static int region_ok(const Region *q) {
    if (!isfinite(q->x0) || !isfinite(q->y0) || !isfinite(q->x1) || (!q->circle && !isfinite(q->y1))) return 0;
    return q->circle ? q->x1 > 0.0f : q->x0 < q->x1 && q->y0 < q->y1;
}
static int inside(const Region *q, double x, double y) {
    if (q->circle) {
        double dx = x - q->x0, dy = y - q->y0, r = q->x1;
        return dx * dx + dy * dy <= r * r;
    }
    return x >= q->x0 && x <= q->x1 && y >= q->y0 && y <= q->y1;
}
/* Does the region certainly miss the box [0, W] x [0, H]? */
static int misses(const Region *q, double W, double H) {
    if (q->circle) {
        double px = q->x0 < 0.0 ? 0.0 : q->x0 > W ? W : q->x0, py = q->y0 < 0.0 ? 0.0 : q->y0 > H ? H : q->y0;
        double dx = px - q->x0, dy = py - q->y0, r = q->x1;
        return dx * dx + dy * dy > r * r * (1.0 + 1e-9);
    }
    return q->x1 < 0.0 || q->x0 > W || q->y1 < 0.0 || q->y0 > H;
}
/* Particles of mask in the region (to < 0), or those that converting to
 * material to would change. */
static int brute_count(const mpmWorld *w, const Region *q, uint32_t mask, int to) {
    int n = mpm_particles_count(w, MPM_MASK_ALL), c = 0;
    if (mpm_particles_get_positions_f64(w, dbuf, n) != n || mpm_particles_get_materials(w, mats, n) != n) return -1;
    for (int i = 0; i < n; i++)
        c += ((mask >> mats[i]) & 1u) && inside(q, dbuf[2 * i], dbuf[2 * i + 1]) && mats[i] != to;
    return c;
}

static void check_state(mpmWorld *w, const mpmWorldDef *d, int op) {
    int n = mpm_particles_count(w, MPM_MASK_ALL);
    ORACLE(n >= 0 && n <= d->capacity);
    mpmStats s;
    ORACLE(mpm_world_get_stats(w, &s) == MPM_OK);
    ORACLE(s.particle_count == n);
    ORACLE(s.awake_count >= 0 && s.sleeping_count >= 0 && s.awake_count + s.sleeping_count == n);
    ORACLE(mpm_particles_get_positions(w, fbuf, n) == n);
    float xmax = (float)(d->grid_width - 1) * d->cell_size, ymax = (float)(d->grid_height - 1) * d->cell_size;
    for (int i = 0; i < n; i++) {
        float x = fbuf[2 * i], y = fbuf[2 * i + 1];
        ORACLE(isfinite(x) && isfinite(y));
        ORACLE(x >= d->cell_size && y >= d->cell_size && x < xmax && y < ymax);
        ORACLE(mpm_solid_get(w, x, y) == 0);
    }
    ORACLE(mpm_particles_get_velocities(w, fbuf, n) == n);
    for (int i = 0; i < 2 * n; i++) ORACLE(isfinite(fbuf[i]));
    ORACLE(mpm_particles_get_deformation(w, fbuf, n) == n);
    for (int i = 0; i < 4 * n; i++) ORACLE(isfinite(fbuf[i]));
    ORACLE(isfinite(s.kinetic_energy) && isfinite(s.total_mass));
}

/* Per-op arguments: a coordinate somewhere around the domain. */
static float coord(In *in, float size) {
    if (in->n && in->p[0] >= 248) { /* +-10^(-3..38.5): from a cell to the float extremes */
        u8(in);
        unsigned k = u16(in);
        float v = (float)fmin(pow(10.0, -3.0 + 41.5 * (double)(k >> 1) / 32767.0), FLT_MAX);
        return k & 1 ? -v : v;
    }
    return fval(in, -0.1f * size, 1.1f * size);
}
static float radius(In *in, float size) {
    if (in->n && in->p[0] >= 248) return fabsf(coord(in, size));
    return fval(in, -0.1f * size, 0.6f * size);
}

/* After a fill of region q that returned r from n0 particles: the count
 * grew by r, every new particle lies in q, and a region missing the domain
 * added none. */
static void check_fill(const mpmWorld *w, const Region *q, int r, int n0, float W, float H, int op) {
    if (r < 0) return;
    int n = mpm_particles_count(w, MPM_MASK_ALL);
    ORACLE(n == n0 + r);
    ORACLE(region_ok(q));
    if (misses(q, W, H)) ORACLE(r == 0);
    ORACLE(mpm_particles_get_positions_f64(w, dbuf, n) == n);
    for (int i = n0; i < n; i++) ORACLE(inside(q, dbuf[2 * i], dbuf[2 * i + 1]));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    In in = {data, size};
    int op = -1;
    mpmWorldDef d = mpm_world_default();
    static const int grids[] = {8, 9, 12, 16, 24, 32, 48, 64, 0, -1, 7, 16385, 4096, 8194, 8195, 16384};
    static const float cells[] = {1.0f / 32.0f, 1.0f / 16.0f, 0.01f, 1.0f, 1e-4f, 100.0f, 1e-20f, 1e20f, 0.0f, -0.1f, NAN, INFINITY};
    static const int caps[] = {1, 2, 16, 100, 1000, 4096, 0, -1, (1 << 28) + 1, INT_MIN, HUGECAP, 65536};
    d.grid_width = grids[u8(&in) % 16];
    d.grid_height = grids[u8(&in) % 16];
    d.cell_size = cells[u8(&in) % 12];
    d.capacity = caps[u8(&in) % 12];
    /* Huge worlds stay within 8195 x 8194 cells (a 1 GiB grid, under
     * libFuzzer's malloc limit) and capacity 2^20; small ones within
     * MAXGRID^2 cells and MAXCAP particles. */
    const int huge = (d.grid_width > MAXGRID && d.grid_width <= 16384) || (d.grid_height > MAXGRID && d.grid_height <= 16384);
    if (huge && (long long)d.grid_width * d.grid_height > 8195LL * 8194) d.grid_height = 4096;
    if (d.capacity > (huge ? HUGECAP : MAXCAP) && d.capacity <= (1 << 28)) d.capacity = huge ? HUGECAP : MAXCAP;
    d.threads = (int)(u8(&in) % 3); /* 0, 1, 2 */
    unsigned defedits = u8(&in) % 8;
    for (unsigned e = 0; e < defedits; e++) {
        switch (u8(&in) % 11) {
        case 0: d.gravity[0] = fval(&in, -100.0f, 100.0f); break;
        case 1: d.gravity[1] = fval(&in, -100.0f, 100.0f); break;
        case 2: d.cfl = fval(&in, 0.0f, 1.5f); break;
        case 3: d.max_substep = fval(&in, 1e-5f, 0.1f); break;
        case 4: d.max_substeps = ival(&in, 1, 300); break;
        case 5: d.boundary = (mpmBoundary)ival(&in, -1, 3); break;
        case 6: d.friction = fval(&in, 0.0f, 2.0f); break;
        case 7: d.seed = u32(&in); break;
        case 8: d.threads = ival(&in, 0, 2); break;
        case 9: /* sleeping blocks, sometimes an eager rule (they then sleep within inputs), sometimes bad values */
            d.sleep = ival(&in, -1, 2);
            d.sleep_speed = fval(&in, -0.1f, 2.0f);
            d.sleep_time = fval(&in, -0.01f, 0.05f);
            break;
        default: {
            int slot = (int)(u8(&in) % MPM_MAX_MATERIALS);
            d.materials[slot] = random_material(&in);
        }
        }
    }
    if (d.max_substeps > 300) d.max_substeps = 300; /* keep each input fast */
    if (d.threads > 2) d.threads = 2;
    mpmWorld *w = (mpmWorld *)&op;
    int st = mpm_world_create(&d, &w);
    if (st != MPM_OK) {
        ORACLE(st < 0 && w == NULL);
        return 0;
    }
    ORACLE(w != NULL);
    mpmWorldDef got;
    ORACLE(mpm_world_get_def(w, &got) == MPM_OK);
    ORACLE(huge || (got.grid_width <= MAXGRID && got.grid_height <= MAXGRID && got.capacity <= MAXCAP));
    float W = (float)d.grid_width * d.cell_size, H = (float)d.grid_height * d.cell_size;
    size_t cells_n = (size_t)d.grid_width * (size_t)d.grid_height;
    static uint8_t map0[MAXGRID * MAXGRID], map1[MAXGRID * MAXGRID];
    const size_t cap = (size_t)got.capacity;
    fbuf = malloc(sizeof(float) * (4 * cap + (huge ? 0 : cells_n) + 8));
    dbuf = malloc(sizeof(double) * (2 * cap + 8));
    bbuf = malloc(cap + (huge ? 0 : cells_n) + 8);
    mats = malloc(cap + 8);
    ORACLE(fbuf && dbuf && bbuf && mats);

    /* At most STEP_BUDGET particle-substeps per input (the sum of count x
     * substeps over its steps): under ASan and coverage a world of 4096
     * particles at 300 substeps a step costs seconds, and an input's steps
     * past this add time, not coverage; without the bound a loaded machine
     * let single corpus inputs reach libFuzzer's per-input timeout. */
    long long budget = STEP_BUDGET;
    for (op = 0; op < (huge ? 12 : 48) && in.n > 0; op++) {
        uint64_t h0 = mpm_world_hash(w);
        int n0 = mpm_particles_count(w, MPM_MASK_ALL);
        if (!huge) ORACLE(mpm_solid_get_map(w, map0, cells_n) == MPM_OK);
        int r = 0, is_step = 0, mutating = 1;
        unsigned code = u8(&in) % 20;
        switch (code) {
        case 0:
        case 1: { /* add, maybe with velocities, maybe with a volume */
            int mat = ival(&in, -1, 16), cnt = ival(&in, 0, 40);
            int k = cnt > 40 || cnt < 0 ? 40 : cnt;
            for (int i = 0; i < k; i++) {
                pts[2 * i] = coord(&in, W);
                pts[2 * i + 1] = coord(&in, H);
                vel[2 * i] = fval(&in, -50.0f, 50.0f);
                vel[2 * i + 1] = fval(&in, -50.0f, 50.0f);
            }
            unsigned how = u8(&in);
            const float *pp = (how & 3) == 3 ? NULL : pts, *vv = (how & 4) ? NULL : vel;
            if (cnt > 40) cnt = (how & 8) ? cnt : 40; /* a count above the buffer only if capacity catches it */
            if (cnt > 40 && cnt <= got.capacity - n0) cnt = 40;
            if (code == 0 && (how & 16)) { /* a material and a volume per particle (add_each) */
                uint8_t pm[40];
                float pv[40];
                for (int i = 0; i < k; i++) pm[i] = (uint8_t)ival(&in, -1, 16), pv[i] = fval(&in, 1e-8f, 1e-2f);
                r = mpm_particles_add_each(w, cnt, pp, vv, (how & 32) ? NULL : pm, (how & 64) ? NULL : pv);
            } else if (code == 0) {
                r = mpm_particles_add(w, mat, cnt, pp, vv);
            } else {
                r = mpm_particles_add_with_volume(w, mat, cnt, pp, vv, fval(&in, 1e-8f, 1e-2f));
            }
            if (r >= 0) ORACLE(r == cnt && mpm_particles_count(w, MPM_MASK_ALL) == n0 + cnt);
            break;
        }
        case 2: {
            int mat = ival(&in, -1, 16);
            Region q = {0, coord(&in, W), coord(&in, H), coord(&in, W), coord(&in, H)};
            r = mpm_particles_fill_rect(w, mat, q.x0, q.y0, q.x1, q.y1, ival(&in, 0, 65), fval(&in, -20, 20),
                                        fval(&in, -20, 20), u32(&in));
            check_fill(w, &q, r, n0, W, H, op);
            break;
        }
        case 3: {
            int mat = ival(&in, -1, 16);
            Region q = {1, coord(&in, W), coord(&in, H), radius(&in, W), 0.0f};
            r = mpm_particles_fill_circle(w, mat, q.x0, q.y0, q.x1, ival(&in, 0, 65), fval(&in, -20, 20),
                                          fval(&in, -20, 20), u32(&in));
            check_fill(w, &q, r, n0, W, H, op);
            break;
        }
        case 4: {
            Region q = {1, coord(&in, W), coord(&in, H), radius(&in, W), 0.0f};
            uint32_t mask = u32(&in);
            int before = mpm_particles_count_in_circle(w, q.x0, q.y0, q.x1, mask), brute = brute_count(w, &q, mask, -1);
            r = mpm_particles_erase_circle(w, q.x0, q.y0, q.x1, mask);
            ORACLE(region_ok(&q) == (r >= 0));
            if (r >= 0) ORACLE(r == before && r == brute && mpm_particles_count(w, MPM_MASK_ALL) == n0 - r);
            if (r >= 0) ORACLE(brute_count(w, &q, mask, -1) == 0);
            break;
        }
        case 5: {
            Region q = {0, coord(&in, W), coord(&in, H), coord(&in, W), coord(&in, H)};
            uint32_t mask = u32(&in);
            int before = mpm_particles_count_in_rect(w, q.x0, q.y0, q.x1, q.y1, mask), brute = brute_count(w, &q, mask, -1);
            r = mpm_particles_erase_rect(w, q.x0, q.y0, q.x1, q.y1, mask);
            ORACLE(region_ok(&q) == (r >= 0));
            if (r >= 0) ORACLE(r == before && r == brute && mpm_particles_count(w, MPM_MASK_ALL) == n0 - r);
            if (r >= 0) ORACLE(brute_count(w, &q, mask, -1) == 0);
            break;
        }
        case 6:
        case 7: {
            Region q = {code == 6, coord(&in, W), coord(&in, H), 0.0f, 0.0f};
            if (q.circle) q.x1 = radius(&in, W);
            else q.x1 = coord(&in, W), q.y1 = coord(&in, H);
            uint32_t mask = u32(&in);
            int to = ival(&in, -1, 16), brute = brute_count(w, &q, mask, to);
            r = q.circle ? mpm_particles_convert_circle(w, q.x0, q.y0, q.x1, mask, to)
                         : mpm_particles_convert_rect(w, q.x0, q.y0, q.x1, q.y1, mask, to);
            if (r >= 0) ORACLE(r == brute && mpm_particles_count(w, MPM_MASK_ALL) == n0);
            break;
        }
        case 8:
        case 9: {
            Region q = {code == 9, coord(&in, W), coord(&in, H), 0.0f, 0.0f};
            if (q.circle) q.x1 = radius(&in, W);
            else q.x1 = coord(&in, W), q.y1 = coord(&in, H);
            int tag = ival(&in, -1, 32);
            uint32_t where = u32(&in);
            r = q.circle ? mpm_solid_set_circle(w, q.x0, q.y0, q.x1, tag, where)
                         : mpm_solid_set_rect(w, q.x0, q.y0, q.x1, q.y1, tag, where);
            if (r >= 0 && misses(&q, W, H)) ORACLE(r == 0);
            if (r >= 0 && !huge) { /* every cell against the brute force (centres in double) */
                ORACLE(mpm_solid_get_map(w, map1, cells_n) == MPM_OK);
                int want = 0;
                for (int y = 0; y < d.grid_height; y++)
                    for (int x = 0; x < d.grid_width; x++) {
                        size_t c = (size_t)y * (size_t)d.grid_width + (size_t)x;
                        int border = x == 0 || y == 0 || x == d.grid_width - 1 || y == d.grid_height - 1;
                        int ch = !border && map0[c] != tag && ((where >> map0[c]) & 1u) &&
                                 inside(&q, ((double)x + 0.5) * (double)got.cell_size, ((double)y + 0.5) * (double)got.cell_size);
                        want += ch;
                        ORACLE(map1[c] == (ch ? tag : map0[c]));
                    }
                ORACLE(r == want);
            }
            break;
        }
        case 10: { /* whole map (small worlds): random tags, sometimes an invalid one, sometimes a wrong size */
            if (huge) break;
            unsigned pat = u8(&in), bad = u8(&in);
            for (size_t c = 0; c < cells_n; c++) map1[c] = (uint8_t)(((c * 2654435761u) >> (pat % 24)) % 3 == 0 ? (pat % 5) : 0);
            if (bad < 16) map1[(bad * 37u) % cells_n] = (uint8_t)(31 + bad % 3);
            size_t cnt = bad >= 16 && bad < 24 ? cells_n - 1 : cells_n;
            r = mpm_solid_set_map(w, bad == 24 ? NULL : map1, cnt);
            break;
        }
        case 11: {
            mpmMaterialDef m = random_material(&in);
            r = mpm_world_set_material(w, ival(&in, -1, 16), u8(&in) == 7 ? NULL : &m);
            if (r == MPM_OK) ORACLE(mpm_world_get_def(w, &got) == MPM_OK);
            break;
        }
        case 12:
            if (u8(&in) & 1) { /* sleep and threads at run time: no particle changes */
                r = mpm_world_set_sleep(w, ival(&in, -1, 2));
                if (r == MPM_OK) r = mpm_world_set_threads(w, ival(&in, -1, 3));
                if (r == MPM_OK) ORACLE(mpm_world_get_def(w, &got) == MPM_OK && mpm_world_hash(w) == h0);
                break;
            }
            r = mpm_world_set_gravity(w, fval(&in, -100, 100), fval(&in, -100, 100));
            if (r == MPM_OK) ORACLE(mpm_world_get_def(w, &got) == MPM_OK);
            break;
        case 15: { /* snapshot: round trip, then a restore of it, maybe edited (checksum fixed or not) or cut short */
            if (huge) break;
            size_t sn = mpm_world_snapshot_size(w);
            unsigned char *b = malloc(sn);
            ORACLE(b && mpm_world_snapshot(w, b, sn) == MPM_OK && mpm_world_snapshot(w, b, sn - 1) == MPM_ERR_CAPACITY);
            mpmWorld *c = NULL;
            ORACLE(mpm_world_create_from_snapshot(b, sn, &c) == MPM_OK && mpm_world_hash(c) == h0);
            mpm_world_destroy(c);
            /* edits anywhere with the checksum left stale, or past the definition (so that the
             * grid and capacity, which size this harness's buffers, stay) with the checksum fixed */
            unsigned how = u8(&in), edits = how % 4, fix = how & 4;
            const size_t keep = fix ? 56 + sizeof(mpmWorldDef) : 0;
            for (unsigned k = 0; k < edits; k++) b[keep + u32(&in) % (sn - keep)] = u8(&in);
            if (edits && fix) { /* a valid checksum over the edited payload (header: 56 bytes, sum at 24) */
                uint64_t sum = 14695981039346656037ull;
                for (size_t k = 56; k < sn; k++) sum = (sum ^ b[k]) * 1099511628211ull;
                memcpy(b + 24, &sum, sizeof sum);
            }
            size_t len = u8(&in) == 3 ? u32(&in) % (sn + 1) : sn;
            r = mpm_world_restore(w, b, len);
            if (r == MPM_OK) ORACLE(mpm_world_get_def(w, &got) == MPM_OK);
            if (r == MPM_OK && !edits && len == sn) ORACLE(mpm_world_hash(w) == h0);
            free(b);
            break;
        }
        case 13:
        case 14: {
            is_step = 1;
            static const float dts[] = {1.0f / 60.0f, 1e-3f, 1e-5f, 0.1f, 0.0f, -1.0f, NAN, INFINITY, 1e30f, 1e-40f};
            float dt = dts[u8(&in) % 10];
            if (huge && n0 > 20000) break; /* keep each input fast */
            if (budget <= 0) break;
            int stop_after = (int)(u8(&in) % 8); /* 1..7: a progress callback that stops the step */
            if (stop_after) {
                int calls[2] = {0, stop_after};
                r = mpm_world_step_with_progress(w, dt, stop_progress, calls, 0.0);
                if (r == MPM_ERR_STOPPED) ORACLE(calls[0] == stop_after);
                if (r == MPM_ERR_STOPPED) is_step = 2; /* a stopped step keeps its substeps */
            } else {
                r = mpm_world_step(w, dt);
            }
            if (r > 0) budget -= (long long)r * (n0 > 0 ? n0 : 1);
            if (r >= 0) ORACLE(r <= got.max_substeps);
            if (!(dt > 0.0f) || !isfinite(dt)) ORACLE(r == MPM_ERR_INVALID);
            break;
        }
        default: { /* queries: never change anything */
            mutating = 0;
            unsigned q = u8(&in) % 10;
            int max = ival(&in, -1, MAXCAP);
            if (max < 0 || max > MAXCAP) max = MAXCAP;
            uint32_t mask = u32(&in);
            switch (q) {
            case 0: r = mpm_particles_get_positions(w, u8(&in) == 1 ? NULL : fbuf, max); break;
            case 1: r = mpm_particles_get_velocities(w, fbuf, max); break;
            case 2: {
                r = mpm_particles_get_materials(w, bbuf, max);
                if (r >= 0 && u8(&in) & 1) { /* ids: each below the next to give, none twice */
                    uint32_t *ids = malloc(sizeof(uint32_t) * (size_t)(r > 0 ? r : 1));
                    ORACLE(ids && mpm_particles_get_ids(w, ids, r) == r);
                    for (int i = 0; i < r; i++)
                        for (int j2 = i + 1; j2 < r && j2 < i + 64; j2++) ORACLE(ids[i] != ids[j2]);
                    free(ids);
                }
                break;
            }
            case 3: r = mpm_particles_get_j(w, fbuf, max); break;
            case 4: r = mpm_particles_get_deformation(w, fbuf, max / 2); break;
            case 5: r = huge ? 0 : mpm_grid_mass(w, mask, fbuf, (size_t)(u8(&in) < 32 ? 10 : cells_n)); break;
            case 6: r = huge ? 0 : mpm_solid_get_map(w, bbuf, (size_t)(u8(&in) < 32 ? 10 : cells_n)); break;
            case 7: r = mpm_solid_get(w, coord(&in, W), coord(&in, H)); break;
            case 8: {
                int a = mpm_particles_count(w, mask);
                int b = mpm_particles_count_in_rect(w, -1.0f, -1.0f, W + 1.0f, H + 1.0f, mask);
                ORACLE(b < 0 || a == b);
                Region q = {u8(&in) & 1, coord(&in, W), coord(&in, H), 0.0f, 0.0f};
                if (q.circle) q.x1 = radius(&in, W);
                else q.x1 = coord(&in, W), q.y1 = coord(&in, H);
                r = q.circle ? mpm_particles_count_in_circle(w, q.x0, q.y0, q.x1, mask)
                             : mpm_particles_count_in_rect(w, q.x0, q.y0, q.x1, q.y1, mask);
                ORACLE(region_ok(&q) == (r >= 0));
                if (r >= 0) ORACLE(r == brute_count(w, &q, mask, -1));
                if (r >= 0 && misses(&q, W, H)) ORACLE(r == 0);
                break;
            }
            default: {
                float s = mpm_world_stable_substep(w);
                ORACLE(s > 0.0f && isfinite(s));
                r = MPM_OK;
            }
            }
            if (r >= 0 && q == 5 && !huge) {
                for (size_t c = 0; c < cells_n; c++) ORACLE(isfinite(fbuf[c]) && fbuf[c] >= 0.0f);
            }
            break;
        }
        }
        /* failure changes nothing (a failed step may have taken substeps before it failed) */
        if (r < 0 && !(is_step && r == MPM_ERR_UNSTABLE) && is_step != 2) {
            ORACLE(mpm_world_hash(w) == h0);
            ORACLE(mpm_particles_count(w, MPM_MASK_ALL) == n0);
            if (!huge) ORACLE(mpm_solid_get_map(w, map1, cells_n) == MPM_OK && memcmp(map0, map1, cells_n) == 0);
            ORACLE(mpm_world_last_error(w)[0] != '\0' || r == MPM_ERR_NULL);
        }
        if (!mutating) ORACLE(mpm_world_hash(w) == h0);
        check_state(w, &got, op);
    }
    /* NULL handles never crash */
    ORACLE(mpm_world_step(NULL, 0.01f) == MPM_ERR_NULL);
    ORACLE(mpm_particles_count(NULL, MPM_MASK_ALL) == MPM_ERR_NULL);
    ORACLE(mpm_world_get_stats(NULL, NULL) == MPM_ERR_NULL);
    mpm_world_destroy(w);
    mpm_world_destroy(NULL);
    free(fbuf); free(dbuf); free(bbuf); free(mats);
    return 0;
}
