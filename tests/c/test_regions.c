/* The region oracle: random rectangles and disks, from 1e-6 m to 1e30 m,
 * inside, across and far outside the domain, given to every call that takes a
 * region, each answer checked against a brute-force count in double precision
 * (the membership rule mpm.h states: closed rectangles, and disks with
 * (x - cx)^2 + (y - cy)^2 <= r^2, both evaluated in double).
 *
 * Positions are read back as floats; no test here steps a world, so every
 * position is a float exactly and the oracle sees what the library sees. */
#include "mpm.h"
#include "tests.h"

#include <check.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Check records the location of every ck_assert (a write to its pipe), far
 * too slow for the inner loops here: they test plainly and abort on failure. */
#define REQUIRE(cond, ...) do { if (!(cond)) ck_abort_msg(__VA_ARGS__); } while (0)

#define GRID 48
/* Regions per call type: 10 000 (fewer under the sanitizers, MPM_TEST_SCALE). */
#define REGIONS 10000

typedef struct Rng { uint64_t s; } Rng;
static uint64_t next(Rng *r) {
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static double uni(Rng *r) { return (double)(next(r) >> 11) * (1.0 / 9007199254740992.0); }

/* A region: a rectangle (x0, y0, x1, y1) or a disk (x0, y0, r = x1). */
typedef struct Region {
    int circle;
    float x0, y0, x1, y1;
} Region;

static float clampf(double v) { return v > FLT_MAX ? FLT_MAX : v < -FLT_MAX ? -FLT_MAX : (float)v; }

/* Sizes log-uniform in 1e-6..1e30 m; centres inside the domain (side L),
 * across its edge, or 1..1e30 m outside; one in 50 at the float extremes. */
static Region random_region(Rng *g, double L, int circle) {
    Region q = {circle, 0, 0, 0, 0};
    double size = pow(10.0, -6.0 + 36.0 * uni(g)), cx, cy;
    int where = (int)(next(g) % 3);
    if (where == 0) {
        cx = L * uni(g);
        cy = L * uni(g);
    } else if (where == 1) {
        cx = (next(g) & 1) ? L * uni(g) : (next(g) & 1 ? 0.0 : L) + L * 0.05 * (uni(g) - 0.5);
        cy = (next(g) & 1) ? (next(g) & 1 ? 0.0 : L) + L * 0.05 * (uni(g) - 0.5) : L * uni(g);
    } else {
        double d = pow(10.0, 30.0 * uni(g)), a = 6.283185307179586 * uni(g);
        cx = 0.5 * L + d * cos(a);
        cy = 0.5 * L + d * sin(a);
    }
    if (next(g) % 50 == 0) {
        cx = (next(g) & 1 ? 1.0 : -1.0) * FLT_MAX * uni(g);
        cy = (next(g) & 1 ? 1.0 : -1.0) * FLT_MAX * uni(g);
        size = FLT_MAX * uni(g);
    }
    if (circle) {
        q.x0 = clampf(cx);
        q.y0 = clampf(cy);
        q.x1 = clampf(size);
    } else {
        double hx = size * (0.2 + uni(g)), hy = size * (0.2 + uni(g));
        q.x0 = clampf(cx - hx);
        q.x1 = clampf(cx + hx);
        q.y0 = clampf(cy - hy);
        q.y1 = clampf(cy + hy);
    }
    return q;
}

static int valid(const Region *q) {
    if (q->circle) return q->x1 > 0.0f;
    return q->x0 < q->x1 && q->y0 < q->y1;
}

static int inside(const Region *q, double x, double y) {
    if (q->circle) {
        double dx = x - q->x0, dy = y - q->y0, r = q->x1;
        return dx * dx + dy * dy <= r * r;
    }
    return x >= q->x0 && x <= q->x1 && y >= q->y0 && y <= q->y1;
}

/* Is the axis-aligned box [a0, a1] x [b0, b1] disjoint from the region (a
 * sound test: only boxes that certainly miss it)? Is it certainly inside? */
static int box_misses(const Region *q, double a0, double b0, double a1, double b1) {
    if (q->circle) {
        double px = q->x0 < a0 ? a0 : q->x0 > a1 ? a1 : q->x0, py = q->y0 < b0 ? b0 : q->y0 > b1 ? b1 : q->y0;
        double dx = px - q->x0, dy = py - q->y0, r = q->x1;
        return dx * dx + dy * dy > r * r * (1.0 + 1e-9) + 1e-300;
    }
    return a1 < q->x0 || a0 > q->x1 || b1 < q->y0 || b0 > q->y1;
}
static int box_inside(const Region *q, double a0, double b0, double a1, double b1) {
    return inside(q, a0, b0) && inside(q, a1, b0) && inside(q, a0, b1) && inside(q, a1, b1);
}

typedef struct Snap {
    int n;
    float *xy;
    uint8_t *mat;
} Snap;

static void snap(const mpmWorld *w, Snap *s) {
    s->n = mpm_particles_count(w, MPM_MASK_ALL);
    s->xy = realloc(s->xy, sizeof(float) * 2 * (size_t)(s->n + 1));
    s->mat = realloc(s->mat, (size_t)s->n + 1);
    REQUIRE((mpm_particles_get_positions(w, s->xy, s->n)) == (s->n), "mpm_particles_get_positions(w, s->xy, s->n) != s->n");
    REQUIRE((mpm_particles_get_materials(w, s->mat, s->n)) == (s->n), "mpm_particles_get_materials(w, s->mat, s->n) != s->n");
}

static mpmWorld *oracle_world(int capacity) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = GRID;
    d.cell_size = 1.0f / GRID;
    d.capacity = capacity;
    d.threads = 1;
    mpmWorld *w = NULL;
    REQUIRE((mpm_world_create(&d, &w)) == (MPM_OK), "mpm_world_create(&d, &w) != MPM_OK");
    REQUIRE((mpm_solid_set_rect(w, 0.3f, 0.0f, 0.4f, 0.25f, 2, MPM_SOLID_ANY)) > 0, "no region edit");
    REQUIRE((mpm_solid_set_circle(w, 0.75f, 0.6f, 0.08f, 3, MPM_SOLID_ANY)) > 0, "no region edit");
    return w;
}

static void populate(mpmWorld *w, uint32_t seed) {
    REQUIRE((mpm_particles_fill_rect(w, MPM_WATER, 0.0f, 0.0f, 0.5f, 0.6f, 2, 0, 0, seed)) >= 0, "fill failed");
    REQUIRE((mpm_particles_fill_rect(w, MPM_SAND, 0.5f, 0.0f, 1.0f, 0.5f, 2, 0, 0, seed + 1)) >= 0, "fill failed");
    REQUIRE((mpm_particles_fill_circle(w, MPM_JELLY, 0.5f, 0.75f, 0.2f, 2, 0, 0, seed + 2)) >= 0, "fill failed");
}

static uint32_t random_mask(Rng *g) {
    uint32_t m = (uint32_t)next(g);
    return (next(g) & 3) == 0 ? MPM_MASK_ALL : m;
}

/* count_in_rect / count_in_circle */
static void oracle_count(int circle) {
    const int regions = test_loops(REGIONS, 2000);
    mpmWorld *w = oracle_world(1 << 16);
    populate(w, 7);
    Snap s = {0, NULL, NULL};
    snap(w, &s);
    Rng g = {11u + (unsigned)circle};
    const double L = 1.0;
    for (int k = 0; k < regions; k++) {
        Region q = random_region(&g, L, circle);
        uint32_t mask = random_mask(&g);
        int got = circle ? mpm_particles_count_in_circle(w, q.x0, q.y0, q.x1, mask)
                         : mpm_particles_count_in_rect(w, q.x0, q.y0, q.x1, q.y1, mask);
        if (!valid(&q)) {
            REQUIRE(got == MPM_ERR_INVALID, "got != MPM_ERR_INVALID");
            continue;
        }
        int want = 0;
        for (int i = 0; i < s.n; i++) want += ((mask >> s.mat[i]) & 1u) && inside(&q, s.xy[2 * i], s.xy[2 * i + 1]);
        REQUIRE(got == want, "count %s %d: (%g, %g, %g, %g) mask %x: %d, oracle %d", circle ? "disk" : "rect", k,
                      (double)q.x0, (double)q.y0, (double)q.x1, (double)q.y1, mask, got, want);
    }
    free(s.xy);
    free(s.mat);
    mpm_world_destroy(w);
}

/* erase_* (op 0) and convert_* (op 1): the returned count and every particle
 * afterwards against the oracle; erased particles are put back (at the end). */
static void oracle_edit(int circle, int op) {
    const int regions = test_loops(REGIONS, 2000);
    mpmWorld *w = oracle_world(1 << 16);
    populate(w, 9);
    Snap s = {0, NULL, NULL}, t = {0, NULL, NULL};
    Rng g = {101u + (unsigned)(2 * op + circle)};
    float vol = (1.0f / GRID) * (1.0f / GRID) / 2.0f;
    snap(w, &s);
    float *back = malloc(sizeof(float) * 2 * (size_t)s.n);
    for (int k = 0; k < regions; k++) {
        snap(w, &s);
        Region q = random_region(&g, 1.0, circle);
        uint32_t mask = random_mask(&g);
        int to = (int)(next(&g) % 4);
        int got;
        if (op == 0)
            got = circle ? mpm_particles_erase_circle(w, q.x0, q.y0, q.x1, mask)
                         : mpm_particles_erase_rect(w, q.x0, q.y0, q.x1, q.y1, mask);
        else
            got = circle ? mpm_particles_convert_circle(w, q.x0, q.y0, q.x1, mask, to)
                         : mpm_particles_convert_rect(w, q.x0, q.y0, q.x1, q.y1, mask, to);
        snap(w, &t);
        if (!valid(&q)) {
            REQUIRE(got == MPM_ERR_INVALID, "got != MPM_ERR_INVALID");
            REQUIRE(t.n == s.n, "t.n != s.n");
            continue;
        }
        int want = 0, kept = 0;
        for (int i = 0; i < s.n; i++) {
            int hit = ((mask >> s.mat[i]) & 1u) && inside(&q, s.xy[2 * i], s.xy[2 * i + 1]);
            if (op == 0) {
                want += hit;
                if (hit) continue;
                REQUIRE(kept < t.n && t.xy[2 * kept] == s.xy[2 * i] && t.xy[2 * kept + 1] == s.xy[2 * i + 1] &&
                                  t.mat[kept] == s.mat[i],
                              "erase %d: survivor %d differs from the oracle", k, i);
                kept++;
            } else {
                want += hit && s.mat[i] != to;
                REQUIRE(t.mat[i] == (hit ? to : s.mat[i]), "convert %d: particle %d has material %d", k, i,
                              (int)t.mat[i]);
            }
        }
        REQUIRE(got == want, "%s %s %d: (%g, %g, %g, %g) mask %x: %d, oracle %d", op ? "convert" : "erase",
                      circle ? "disk" : "rect", k, (double)q.x0, (double)q.y0, (double)q.x1, (double)q.y1, mask, got,
                      want);
        if (op == 0 && want > 0) {
            REQUIRE(t.n == s.n - want, "t.n != s.n - want");
            for (int m = 0; m < 4; m++) { /* put the erased ones back, one call per material */
                int n = 0;
                for (int i = 0; i < s.n; i++)
                    if (s.mat[i] == m && ((mask >> m) & 1u) && inside(&q, s.xy[2 * i], s.xy[2 * i + 1])) {
                        back[2 * n] = s.xy[2 * i];
                        back[2 * n + 1] = s.xy[2 * i + 1];
                        n++;
                    }
                REQUIRE(mpm_particles_add_with_volume(w, m, n, back, NULL, vol) == n, "re-adding %d failed", n);
            }
        }
    }
    free(s.xy); free(s.mat); free(t.xy); free(t.mat); free(back);
    mpm_world_destroy(w);
}

/* fill_*: every new particle lies in the region and in a free cell; the count
 * is at most per_cell times the free cells the region touches and at least
 * per_cell times the free cells (with free neighbours) it covers. */
static void oracle_fill(int circle) {
    const int regions = test_loops(REGIONS, 2000);
    const int cap = 1 << 15;
    mpmWorld *w = oracle_world(cap);
    Snap s = {0, NULL, NULL};
    uint8_t map[GRID * GRID];
    REQUIRE((mpm_solid_get_map(w, map, sizeof map)) == (MPM_OK), "mpm_solid_get_map(w, map, sizeof map) != MPM_OK");
    Rng g = {201u + (unsigned)circle};
    const double dx = 1.0 / GRID;
    for (int k = 0; k < regions; k++) {
        Region q = random_region(&g, 1.0, circle);
        int pc = 1 + (int)(next(&g) % 4);
        int before = mpm_particles_count(w, MPM_MASK_ALL);
        int got = circle ? mpm_particles_fill_circle(w, MPM_SAND, q.x0, q.y0, q.x1, pc, 0, 0, (uint32_t)k)
                         : mpm_particles_fill_rect(w, MPM_SAND, q.x0, q.y0, q.x1, q.y1, pc, 0, 0, (uint32_t)k);
        int after = mpm_particles_count(w, MPM_MASK_ALL);
        if (!valid(&q)) {
            REQUIRE(got == MPM_ERR_INVALID, "got != MPM_ERR_INVALID");
            REQUIRE(after == before, "after != before");
            continue;
        }
        long long lo = 0, hi = 0;
        for (int cy = 1; cy < GRID - 1; cy++)
            for (int cx = 1; cx < GRID - 1; cx++) {
                if (map[cy * GRID + cx]) continue;
                double a0 = cx * dx, b0 = cy * dx, a1 = (cx + 1) * dx, b1 = (cy + 1) * dx;
                if (box_misses(&q, a0, b0, a1, b1)) continue;
                hi += pc;
                int nb_free = 1;
                for (int j = -1; j <= 1; j++)
                    for (int i = -1; i <= 1; i++) nb_free &= map[(cy + j) * GRID + cx + i] == 0;
                if (nb_free && box_inside(&q, a0, b0, a1, b1)) lo += pc;
            }
        if (got == MPM_ERR_CAPACITY) {
            REQUIRE(after == before, "after != before");
            REQUIRE(hi > cap - before, "fill %d refused for capacity but needs at most %lld of %d free", k, hi,
                          cap - before);
        } else {
            REQUIRE(got >= 0 && after == before + got, "fill %d returned %d (%s)", k, got,
                          mpm_world_last_error(w));
            REQUIRE(got >= lo && got <= hi, "fill %s %d: (%g, %g, %g, %g) x%d added %d, oracle %lld..%lld",
                          circle ? "disk" : "rect", k, (double)q.x0, (double)q.y0, (double)q.x1, (double)q.y1, pc, got,
                          lo, hi);
            snap(w, &s);
            for (int i = before; i < after; i++) {
                REQUIRE(inside(&q, s.xy[2 * i], s.xy[2 * i + 1]), "fill %d: particle %d outside the region", k, i);
                REQUIRE((mpm_solid_get(w, s.xy[2 * i], s.xy[2 * i + 1])) == (0), "mpm_solid_get(w, s.xy[2 * i], s.xy[2 * i + 1]) != 0");
            }
        }
        if (after > cap / 2) { /* start again, with the same solids */
            mpm_world_destroy(w);
            w = oracle_world(cap);
        }
    }
    free(s.xy); free(s.mat);
    mpm_world_destroy(w);
}

/* solid_set_*: the whole map and the count of changed cells against the
 * oracle (cells whose centre is in the region), and the evicted particles. */
static void oracle_solid(int circle) {
    const int regions = test_loops(REGIONS, 2000);
    mpmWorld *w = oracle_world(1 << 16);
    populate(w, 3);
    Snap s = {0, NULL, NULL}, t = {0, NULL, NULL};
    uint8_t before[GRID * GRID], after[GRID * GRID];
    Rng g = {301u + (unsigned)circle};
    const double dx = 1.0 / GRID;
    for (int k = 0; k < regions; k++) {
        Region q = random_region(&g, 1.0, circle);
        int tag = (int)(next(&g) % 5);
        uint32_t where = (next(&g) & 1) ? MPM_SOLID_ANY : (uint32_t)next(&g);
        REQUIRE((mpm_solid_get_map(w, before, sizeof before)) == (MPM_OK), "mpm_solid_get_map(w, before, sizeof before) != MPM_OK");
        snap(w, &s);
        int got = circle ? mpm_solid_set_circle(w, q.x0, q.y0, q.x1, tag, where)
                         : mpm_solid_set_rect(w, q.x0, q.y0, q.x1, q.y1, tag, where);
        REQUIRE((mpm_solid_get_map(w, after, sizeof after)) == (MPM_OK), "mpm_solid_get_map(w, after, sizeof after) != MPM_OK");
        snap(w, &t);
        if (!valid(&q)) {
            REQUIRE(got == MPM_ERR_INVALID, "got != MPM_ERR_INVALID");
            REQUIRE((memcmp(before, after, sizeof before)) == (0), "memcmp(before, after, sizeof before) != 0");
            continue;
        }
        int want = 0;
        for (int cy = 0; cy < GRID; cy++)
            for (int cx = 0; cx < GRID; cx++) {
                int id = cy * GRID + cx, cur = before[id], border = cx == 0 || cy == 0 || cx == GRID - 1 || cy == GRID - 1;
                int change = !border && cur != tag && ((where >> cur) & 1u) &&
                             inside(&q, ((double)cx + 0.5) * dx, ((double)cy + 0.5) * dx);
                want += change;
                REQUIRE(after[id] == (change ? tag : cur), "solid %d: cell (%d, %d) is %d", k, cx, cy, after[id]);
            }
        REQUIRE(got == want, "solid %s %d: (%g, %g, %g, %g): %d cells, oracle %d", circle ? "disk" : "rect", k,
                      (double)q.x0, (double)q.y0, (double)q.x1, (double)q.y1, got, want);
        int kept = 0;
        for (int i = 0; i < s.n; i++) {
            if (mpm_solid_get(w, s.xy[2 * i], s.xy[2 * i + 1]) != 0) continue;
            REQUIRE(kept < t.n && t.xy[2 * kept] == s.xy[2 * i] && t.xy[2 * kept + 1] == s.xy[2 * i + 1],
                          "solid %d: survivor %d differs", k, i);
            kept++;
        }
        REQUIRE(kept == t.n, "kept != t.n");
        if (t.n < 500) { /* clear the edits and fill again */
            REQUIRE((mpm_solid_set_rect(w, 0.0f, 0.0f, 1.0f, 1.0f, 0, MPM_SOLID_ANY)) >= 0, "clearing the solids failed");
            populate(w, (uint32_t)k);
        }
    }
    free(s.xy); free(s.mat); free(t.xy); free(t.mat);
    mpm_world_destroy(w);
}

START_TEST(test_oracle_count_rect) { oracle_count(0); }
END_TEST
START_TEST(test_oracle_count_circle) { oracle_count(1); }
END_TEST
START_TEST(test_oracle_erase_rect) { oracle_edit(0, 0); }
END_TEST
START_TEST(test_oracle_erase_circle) { oracle_edit(1, 0); }
END_TEST
START_TEST(test_oracle_convert_rect) { oracle_edit(0, 1); }
END_TEST
START_TEST(test_oracle_convert_circle) { oracle_edit(1, 1); }
END_TEST
START_TEST(test_oracle_fill_rect) { oracle_fill(0); }
END_TEST
START_TEST(test_oracle_fill_circle) { oracle_fill(1); }
END_TEST
START_TEST(test_oracle_solid_rect) { oracle_solid(0); }
END_TEST
START_TEST(test_oracle_solid_circle) { oracle_solid(1); }
END_TEST

void add_region_tests(Suite *s) {
    TCase *tc = tcase_create("regions");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, test_oracle_count_rect);
    tcase_add_test(tc, test_oracle_count_circle);
    tcase_add_test(tc, test_oracle_erase_rect);
    tcase_add_test(tc, test_oracle_erase_circle);
    tcase_add_test(tc, test_oracle_convert_rect);
    tcase_add_test(tc, test_oracle_convert_circle);
    suite_add_tcase(s, tc);
    tc = tcase_create("regions_edit");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, test_oracle_fill_rect);
    tcase_add_test(tc, test_oracle_fill_circle);
    tcase_add_test(tc, test_oracle_solid_rect);
    tcase_add_test(tc, test_oracle_solid_circle);
    suite_add_tcase(s, tc);
}
