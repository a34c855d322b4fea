/* Snapshots, stable particle ids, per-particle adds and the step's progress
 * callback: a restored world
 * steps bit-identically to the original (at any thread count); bad, truncated
 * or inconsistent bytes give MPM_ERR_INVALID and change nothing; an id stays
 * with its particle through sorts and erases; an add of mixed materials and
 * volumes is all or nothing. */
#include "core.h"
#include "world.h"
#include "mpm.h"
#include "tests.h"

#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Every material, a solid ledge and a hole cut in it, moving: the world the
 * snapshot tests take apart. */
static mpmWorld *scene(int threads) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = 64;
    d.grid_height = 48;
    d.cell_size = 1.0f / 64.0f;
    d.threads = threads;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    ck_assert_int_gt(mpm_solid_set_rect(w, 0.2f, 0.2f, 0.7f, 0.25f, 2, MPM_SOLID_ANY), 0);
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.3f, 0.3f, 0.6f, 4, 0.5f, 0.0f, 1) > 0, 1);
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_SAND, 0.35f, 0.3f, 0.5f, 0.5f, 4, 0.0f, 0.0f, 2) > 0, 1);
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_JELLY, 0.55f, 0.3f, 0.65f, 0.4f, 4, -0.5f, 0.0f, 3) > 0, 1);
    ck_assert_int_eq(mpm_particles_fill_circle(w, MPM_SNOW, 0.8f, 0.5f, 0.06f, 4, 0.0f, -1.0f, 4) > 0, 1);
    return w;
}

static unsigned char *snap(const mpmWorld *w, size_t *n) {
    *n = mpm_world_snapshot_size(w);
    unsigned char *b = malloc(*n);
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(mpm_world_snapshot(w, b, *n), MPM_OK);
    return b;
}

/* Snapshot after some frames (so the particles are sorted and have drifted),
 * restore, then step both: the same hash and the same ids every frame. */
static void round_trip(int threads) {
    mpmWorld *a = scene(threads);
    for (int f = 0; f < 20; f++) ck_assert_int_ge(mpm_world_step(a, 1.0f / 60.0f), 0);
    ck_assert_int_eq(mpm_particles_erase_circle(a, 0.2f, 0.35f, 0.03f, MPM_MASK_ALL) >= 0, 1);
    for (int f = 0; f < 3; f++) ck_assert_int_ge(mpm_world_step(a, 1.0f / 60.0f), 0);
    size_t n;
    unsigned char *b = snap(a, &n);
    mpmWorld *c = NULL;
    ck_assert_int_eq(mpm_world_create_from_snapshot(b, n, &c), MPM_OK);
    ck_assert_uint_eq(mpm_world_hash(c), mpm_world_hash(a));
    const int count = mpm_particles_count(a, MPM_MASK_ALL);
    uint32_t *ia = malloc(sizeof(uint32_t) * (size_t)count), *ic = malloc(sizeof(uint32_t) * (size_t)count);
    for (int f = 0; f < 40; f++) {
        int sa = mpm_world_step(a, 1.0f / 60.0f), sc = mpm_world_step(c, 1.0f / 60.0f);
        ck_assert_int_eq(sa, sc);
        if (mpm_world_hash(a) != mpm_world_hash(c)) ck_abort_msg("frame %d after the restore: the hashes differ", f);
    }
    ck_assert_int_eq(mpm_particles_get_ids(a, ia, count), count);
    ck_assert_int_eq(mpm_particles_get_ids(c, ic, count), count);
    ck_assert_int_eq(memcmp(ia, ic, sizeof(uint32_t) * (size_t)count), 0);
    mpmStats sa, sc;
    mpm_world_get_stats(a, &sa);
    mpm_world_get_stats(c, &sc);
    ck_assert(sa.time == sc.time && sa.total_substeps == sc.total_substeps);
    free(ia);
    free(ic);
    free(b);
    mpm_world_destroy(a);
    mpm_world_destroy(c);
}

START_TEST(test_snapshot_round_trip_one_thread) { round_trip(1); }
END_TEST

START_TEST(test_snapshot_round_trip_two_threads) { round_trip(2); }
END_TEST

/* mpm_world_restore into a world of another definition: afterwards it is the
 * snapshot's world; bad bytes leave it as it was. */
START_TEST(test_snapshot_restore_and_bad_bytes) {
    mpmWorld *a = scene(1);
    for (int f = 0; f < 10; f++) ck_assert_int_ge(mpm_world_step(a, 1.0f / 60.0f), 0);
    size_t n;
    unsigned char *b = snap(a, &n);
    mpmWorldDef d = mpm_world_default();
    d.threads = 1;
    mpmWorld *c = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &c), MPM_OK);
    ck_assert_int_eq(mpm_particles_fill_rect(c, MPM_WATER, 0.3f, 0.3f, 0.5f, 0.5f, 4, 0.0f, 0.0f, 9) > 0, 1);
    const uint64_t h0 = mpm_world_hash(c);
    const int n0 = mpm_particles_count(c, MPM_MASK_ALL);
    /* truncated, grown, a flipped payload byte, a flipped header byte, nothing */
    unsigned char *bad = malloc(n + 1);
    memcpy(bad, b, n);
    bad[n] = 0;
    ck_assert_int_eq(mpm_world_restore(c, bad, n - 1), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_world_restore(c, bad, n + 1), MPM_ERR_INVALID);
    bad[n / 2] ^= 0x10;
    ck_assert_int_eq(mpm_world_restore(c, bad, n), MPM_ERR_INVALID);
    bad[n / 2] ^= 0x10;
    bad[3] ^= 1;
    ck_assert_int_eq(mpm_world_restore(c, bad, n), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_world_restore(c, bad, 0), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_world_restore(c, NULL, n), MPM_ERR_NULL);
    ck_assert_ptr_nonnull(strstr(mpm_world_last_error(c), "snapshot"));
    ck_assert_uint_eq(mpm_world_hash(c), h0);
    ck_assert_int_eq(mpm_particles_count(c, MPM_MASK_ALL), n0);
    ck_assert_int_eq(mpm_world_restore(c, b, n), MPM_OK);
    ck_assert_uint_eq(mpm_world_hash(c), mpm_world_hash(a));
    mpmWorldDef got;
    ck_assert_int_eq(mpm_world_get_def(c, &got), MPM_OK);
    ck_assert_int_eq(got.grid_width, 64);
    for (int f = 0; f < 10; f++) {
        ck_assert_int_ge(mpm_world_step(a, 1.0f / 60.0f), 0);
        ck_assert_int_ge(mpm_world_step(c, 1.0f / 60.0f), 0);
    }
    ck_assert_uint_eq(mpm_world_hash(c), mpm_world_hash(a));
    mpmWorld *none = (mpmWorld *)&got; /* never written on failure */
    ck_assert_int_eq(mpm_world_create_from_snapshot(bad, n, &none), MPM_ERR_INVALID);
    ck_assert_ptr_null(none);
    free(bad);
    free(b);
    mpm_world_destroy(a);
    mpm_world_destroy(c);
}
END_TEST

/* Bytes with a valid checksum but a state no call could make: each is refused. */
static void edit(const unsigned char *b, size_t n, size_t at, const void *v, size_t len, int expect) {
    unsigned char *e = malloc(n);
    memcpy(e, b, n);
    memcpy(e + at, v, len);
    const size_t hdr = 56; /* the header's size: its checksum at byte 24 */
    uint64_t sum = mpm__fnv(14695981039346656037ull, e + hdr, n - hdr);
    memcpy(e + 24, &sum, sizeof sum);
    mpmWorld *c = NULL;
    ck_assert_int_eq(mpm_world_create_from_snapshot(e, n, &c), expect);
    ck_assert(expect == MPM_OK ? c != NULL : c == NULL);
    mpm_world_destroy(c);
    free(e);
}
#define REFUSE(at, v, len) edit(b, n, at, v, len, MPM_ERR_INVALID)

START_TEST(test_snapshot_refuses_inconsistent_state) {
    mpmWorld *a = scene(1);
    for (int f = 0; f < 5; f++) ck_assert_int_ge(mpm_world_step(a, 1.0f / 60.0f), 0);
    size_t n;
    unsigned char *b = snap(a, &n);
    ck_assert_uint_eq(n, 56 + sizeof(mpmWorldDef) + sizeof(mpmStats) + 24 + 64 * 48 + sizeof(int) * (8 * 6 + 1) +
                             8 * 6 * 13 + (size_t)a->p.count * (16 + 4 * MPM_NFLOAT + 1 + 4));
    /* the layout is what the test assumes: a re-checksummed copy restores */
    edit(b, n, 0, "LIBMPMSN", 8, MPM_OK);
    REFUSE(0, "LIBMPMSX", 8);
    const size_t scal = 56 + sizeof(mpmWorldDef) + sizeof(mpmStats), solid = scal + 24;
    const size_t blocks = solid + 64 * 48, sleep = blocks + sizeof(int) * (8 * 6 + 1);
    const size_t rest = sleep + 8 * 6, px = sleep + 8 * 6 * 13;
    const size_t count = (size_t)a->p.count;
    const size_t vol = px + 16 * count + 11 * 4 * count, mat = px + 16 * count + 12 * 4 * count, ids = mat + count;
    const double in_border = 0.001, nan = NAN;
    const float zero = 0.0f;
    const uint8_t unused = 7, border_free = 0, half_asleep = 2;
    const float minus = -1.0f;
    const int32_t huge = 1 << 30;
    const uint32_t big_id = 0xfffffff0u;
    REFUSE(px, &in_border, sizeof in_border); /* particle 0 in the solid border */
    REFUSE(px, &nan, sizeof nan);             /* a NaN position */
    REFUSE(vol, &zero, sizeof zero);          /* a zero volume */
    REFUSE(mat, &unused, 1);                  /* an unused material slot */
    REFUSE(ids + 4, b + ids, 4);              /* an id twice */
    REFUSE(ids, &big_id, 4);                  /* an id never given */
    REFUSE(solid, &border_free, 1);           /* a hole in the border ring */
    REFUSE(blocks + 4, &huge, 4);             /* block offsets that are not a sort's */
    REFUSE(sleep + 3, &half_asleep, 1);       /* a block neither awake nor asleep */
    REFUSE(rest + 8, &minus, 4);              /* a negative time at rest */
    REFUSE(scal + 12, &huge, 4);              /* a count above the capacity */
    REFUSE(scal + 16, &huge, 4);              /* a sleep phase schedule no step leaves */
    free(b);
    mpm_world_destroy(a);
}
END_TEST

/* An id stays with its particle: through 30 frames (sorts reorder the
 * particles) each id's particle moves continuously, and an erase takes exactly
 * the ids of the particles it removes. */
START_TEST(test_ids_follow_particles) {
    mpmWorld *w = scene(2);
    const int n = mpm_particles_count(w, MPM_MASK_ALL);
    uint32_t *id = malloc(sizeof(uint32_t) * (size_t)n);
    float *xy = malloc(sizeof(float) * 2 * (size_t)n), *prev = malloc(sizeof(float) * 2 * (size_t)n);
    ck_assert_int_eq(mpm_particles_get_ids(w, id, n), n);
    for (int i = 0; i < n; i++) ck_assert_uint_eq(id[i], (uint32_t)i); /* in add order before any step */
    ck_assert_int_eq(mpm_particles_get_positions(w, prev, n), n);
    for (int f = 0; f < 30; f++) {
        ck_assert_int_ge(mpm_world_step(w, 1.0f / 60.0f), 0);
        ck_assert_int_eq(mpm_particles_get_ids(w, id, n), n);
        ck_assert_int_eq(mpm_particles_get_positions(w, xy, n), n);
        char *seen = calloc((size_t)n, 1);
        for (int i = 0; i < n; i++) {
            if (id[i] >= (uint32_t)n || seen[id[i]]) ck_abort_msg("frame %d: id %u out of range or twice", f, id[i]);
            seen[id[i]] = 1;
            /* at most a few cells per frame: the substeps keep |v| dt under a cell */
            float dx = xy[2 * i] - prev[2 * id[i]], dy = xy[2 * i + 1] - prev[2 * id[i] + 1];
            if (dx * dx + dy * dy > 0.1f * 0.1f) ck_abort_msg("frame %d: id %u jumped %g m", f, id[i], sqrt(dx * dx + dy * dy));
        }
        free(seen);
        for (int i = 0; i < n; i++) {
            prev[2 * id[i]] = xy[2 * i];
            prev[2 * id[i] + 1] = xy[2 * i + 1];
        }
    }
    /* the ids an erase removes are those of the particles in its disk */
    int inside = 0;
    char *gone = calloc((size_t)n, 1);
    for (int i = 0; i < n; i++) {
        float dx = xy[2 * i] - 0.4f, dy = xy[2 * i + 1] - 0.32f;
        if (dx * dx + dy * dy <= 0.05f * 0.05f) gone[id[i]] = 1, inside++;
    }
    ck_assert_int_gt(inside, 0);
    ck_assert_int_eq(mpm_particles_erase_circle(w, 0.4f, 0.32f, 0.05f, MPM_MASK_ALL), inside);
    const int m = mpm_particles_get_ids(w, id, n);
    ck_assert_int_eq(m, n - inside);
    for (int i = 0; i < m; i++) ck_assert(!gone[id[i]]);
    /* a new particle gets the next id, never a freed one */
    const float p[2] = {0.9f, 0.6f};
    ck_assert_int_eq(mpm_particles_add(w, MPM_WATER, 1, p, NULL), 1);
    ck_assert_int_eq(mpm_particles_get_ids(w, id, n), m + 1);
    ck_assert_uint_eq(id[m], (uint32_t)n);
    free(gone);
    free(id);
    free(xy);
    free(prev);
    mpm_world_destroy(w);
}
END_TEST

/* A world gives at most 2^32 ids: the add that would need more is refused. */
START_TEST(test_ids_run_out_cleanly) {
    mpmWorldDef d = mpm_world_default();
    d.threads = 1;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    w->next_id = UINT64_C(0xffffffff) - 1; /* two ids left */
    const float p[6] = {0.5f, 0.5f, 0.51f, 0.5f, 0.52f, 0.5f};
    ck_assert_int_eq(mpm_particles_add(w, MPM_WATER, 3, p, NULL), MPM_ERR_CAPACITY);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), 0);
    ck_assert_ptr_nonnull(strstr(mpm_world_last_error(w), "ids"));
    ck_assert_int_eq(mpm_particles_add(w, MPM_WATER, 2, p, NULL), 2);
    uint32_t id[2];
    ck_assert_int_eq(mpm_particles_get_ids(w, id, 2), 2);
    ck_assert_uint_eq(id[1], 0xffffffffu);
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_WATER, 0.3f, 0.3f, 0.4f, 0.4f, 4, 0, 0, 1), MPM_ERR_CAPACITY);
    mpm_world_destroy(w);
}
END_TEST

/* mpm_particles_add_each: per-particle materials and volumes, all or nothing. */
START_TEST(test_add_each) {
    mpmWorldDef d = mpm_world_default();
    d.threads = 1;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    const float xy[8] = {0.3f, 0.3f, 0.4f, 0.3f, 0.5f, 0.3f, 0.6f, 0.3f};
    const uint8_t mats[4] = {MPM_WATER, MPM_SAND, MPM_JELLY, MPM_SNOW};
    const float vols[4] = {1e-5f, 2e-5f, 3e-5f, 4e-5f};
    uint8_t bad_mats[4] = {MPM_WATER, MPM_SAND, 9, MPM_SNOW};
    float bad_vols[4] = {1e-5f, -1.0f, 3e-5f, 4e-5f};
    ck_assert_int_eq(mpm_particles_add_each(w, 4, xy, NULL, bad_mats, vols), MPM_ERR_MATERIAL);
    ck_assert_int_eq(mpm_particles_add_each(w, 4, xy, NULL, mats, bad_vols), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_particles_add_each(w, 4, xy, NULL, NULL, vols), MPM_ERR_NULL);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), 0);
    ck_assert_int_eq(mpm_particles_add_each(w, 4, xy, NULL, mats, vols), 4);
    ck_assert_int_eq(mpm_particles_add_each(w, 0, NULL, NULL, NULL, NULL), 0);
    uint8_t got[4];
    ck_assert_int_eq(mpm_particles_get_materials(w, got, 4), 4);
    ck_assert_int_eq(memcmp(got, mats, 4), 0);
    mpmStats st;
    mpm_world_get_stats(w, &st);
    const double mass = 1e-5 * 1000 + 2e-5 * 1600 + 3e-5 * 1000 + 4e-5 * 400;
    ck_assert(fabs(st.total_mass - mass) < 1e-6 * mass);
    /* volumes NULL: one cell / 4 each, as mpm_particles_add */
    ck_assert_int_eq(mpm_particles_add_each(w, 1, xy, NULL, mats, NULL), 1);
    mpm_world_get_stats(w, &st);
    ck_assert(fabs(st.total_mass - mass - 0.25 * d.cell_size * d.cell_size * 1000) < 1e-6 * mass);
    mpm_world_destroy(w);
}
END_TEST

/* The progress callback: called after every substep with interval 0, with
 * done rising to the step's length; a callback that never stops leaves the
 * step's result bit for bit; one that stops keeps the substeps taken and says
 * MPM_ERR_STOPPED. */
typedef struct Progress {
    int calls, stop_at;
    double last_done, total;
} Progress;

static int on_progress(void *user, double done, double total) {
    Progress *p = user;
    ck_assert(done > p->last_done && done <= total);
    p->last_done = done;
    p->total = total;
    return ++p->calls == p->stop_at;
}

START_TEST(test_step_progress) {
    mpmWorld *a = scene(2), *b = scene(2);
    Progress pr = {0, -1, 0.0, 0.0};
    int sa = mpm_world_step(a, 0.05f);
    int sb = mpm_world_step_with_progress(b, 0.05f, on_progress, &pr, 0.0);
    ck_assert_int_gt(sa, 3);
    ck_assert_int_eq(sb, sa);
    ck_assert_int_eq(pr.calls, sa);
    ck_assert(fabs(pr.last_done - 0.05) < 1e-9 && pr.total == (double)0.05f);
    ck_assert_uint_eq(mpm_world_hash(a), mpm_world_hash(b));
    /* stop after the third substep */
    Progress st = {0, 3, 0.0, 0.0};
    mpmStats s0, s1;
    mpm_world_get_stats(b, &s0);
    ck_assert_int_eq(mpm_world_step_with_progress(b, 0.05f, on_progress, &st, 0.0), MPM_ERR_STOPPED);
    ck_assert_ptr_nonnull(strstr(mpm_world_last_error(b), "stopped"));
    mpm_world_get_stats(b, &s1);
    ck_assert_int_eq(s1.substeps, 3);
    ck_assert_int_eq((int)(s1.total_substeps - s0.total_substeps), 3);
    ck_assert(fabs((s1.time - s0.time) - st.last_done) < 1e-9);
    /* a long interval: no call in a short step; bad arguments */
    Progress none = {0, 1, 0.0, 0.0};
    ck_assert_int_gt(mpm_world_step_with_progress(b, 1e-3f, on_progress, &none, 1e9), 0);
    ck_assert_int_eq(none.calls, 0);
    ck_assert_int_eq(mpm_world_step_with_progress(b, 1e-3f, NULL, NULL, 0.0), MPM_ERR_NULL);
    ck_assert_int_eq(mpm_world_step_with_progress(b, 1e-3f, on_progress, &none, -1.0), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_world_step_with_progress(b, 1e-3f, on_progress, &none, NAN), MPM_ERR_INVALID);
    mpm_world_destroy(a);
    mpm_world_destroy(b);
}
END_TEST

void add_snapshot_tests(Suite *s) {
    TCase *tc = tcase_create("snapshot");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_snapshot_round_trip_one_thread);
    tcase_add_test(tc, test_snapshot_round_trip_two_threads);
    tcase_add_test(tc, test_snapshot_restore_and_bad_bytes);
    tcase_add_test(tc, test_snapshot_refuses_inconsistent_state);
    tcase_add_test(tc, test_ids_follow_particles);
    tcase_add_test(tc, test_ids_run_out_cleanly);
    tcase_add_test(tc, test_add_each);
    tcase_add_test(tc, test_step_progress);
    suite_add_tcase(s, tc);
}
