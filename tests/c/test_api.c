/* API contract tests: bad input gets its own status and changes nothing;
 * worlds are independent; results do not depend on the thread count. */
#include "mpm.h"
#include "tests.h"

#include <check.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

static mpmWorld *scene(int threads) {
    mpmWorldDef d = mpm_world_default();
    d.threads = threads;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    ck_assert_int_gt(mpm_particles_fill_rect(w, MPM_WATER, 0.05f, 0.05f, 0.3f, 0.5f, 4, 0, 0, 1), 0);
    ck_assert_int_gt(mpm_particles_fill_rect(w, MPM_SAND, 0.6f, 0.05f, 0.8f, 0.3f, 4, 0, 0, 2), 0);
    ck_assert_int_gt(mpm_particles_fill_circle(w, MPM_JELLY, 0.45f, 0.7f, 0.08f, 4, 0, -1, 3), 0);
    ck_assert_int_gt(mpm_particles_fill_circle(w, MPM_SNOW, 0.75f, 0.7f, 0.07f, 4, 0, -1, 4), 0);
    ck_assert_int_gt(mpm_solid_set_rect(w, 0.4f, 0.0f, 0.45f, 0.2f, 1, MPM_SOLID_ANY), 0);
    return w;
}

START_TEST(test_create_rejects_bad_defs) {
    mpmWorld *w = (mpmWorld *)&w; /* must be reset to NULL on failure */
    ck_assert_int_eq(mpm_world_create(NULL, &w), MPM_ERR_NULL);
    mpmWorldDef d = mpm_world_default();
    ck_assert_int_eq(mpm_world_create(&d, NULL), MPM_ERR_NULL);
    mpmWorldDef defs[16];
    for (int k = 0; k < 16; k++) defs[k] = mpm_world_default();
    defs[0].grid_width = 0;
    defs[1].grid_height = -5;
    defs[2].cell_size = 0.0f;
    defs[3].cell_size = NAN;
    defs[4].capacity = 0;
    defs[5].cfl = 1.5f;
    defs[6].cfl = -0.1f;
    defs[7].gravity[1] = INFINITY;
    defs[8].materials[0].density = -1.0f;
    defs[9].materials[1].friction_angle = 95.0f;
    defs[10].materials[2].poisson_ratio = 0.5f;
    defs[11].materials[5].model = (mpmModel)42;
    defs[12].materials[1].friction_delta = -0.1f; /* mu(I): the rise must be in [0, 1) */
    defs[13].materials[1].friction_delta = 1.0f;
    defs[14].materials[1].grain_diameter = NAN;
    defs[15].materials[1].friction_i0 = 0.0f; /* a rise needs I0 > 0 */
    for (int k = 0; k < 16; k++) {
        w = (mpmWorld *)&w;
        ck_assert_msg(mpm_world_create(&defs[k], &w) == MPM_ERR_INVALID, "def %d accepted", k);
        ck_assert_ptr_null(w);
        char why[256] = "";
        ck_assert_int_eq(mpm_world_def_check(&defs[k], why, sizeof why), MPM_ERR_INVALID);
        ck_assert_msg(strlen(why) > 0, "def %d: no reason given", k);
    }
    char why[64] = "x";
    ck_assert_int_eq(mpm_world_def_check(&d, why, sizeof why), MPM_OK);
    ck_assert_str_eq(why, "");
}
END_TEST

START_TEST(test_bad_input_changes_nothing) {
    mpmWorld *w = scene(0);
    int n0 = mpm_particles_count(w, MPM_MASK_ALL);
    uint64_t h0 = mpm_world_hash(w);
    uint8_t *map0 = malloc(128 * 128), *map1 = malloc(128 * 128);
    ck_assert_int_eq(mpm_solid_get_map(w, map0, 128 * 128), MPM_OK);
    float good[4] = {0.5f, 0.5f, 0.55f, 0.55f};
    float nanp[4] = {0.5f, 0.5f, NAN, 0.5f};
    float infp[4] = {0.5f, 0.5f, 0.5f, INFINITY};
    float outp[4] = {0.5f, 0.5f, 1.5f, 0.5f};
    float negp[4] = {0.5f, 0.5f, -0.1f, 0.5f};
    float wall[4] = {0.5f, 0.5f, 0.42f, 0.1f}; /* second point is in the rock */
    float edge[4] = {0.5f, 0.5f, 0.001f, 0.5f}; /* in the border ring */
    float nanv[4] = {0.0f, 0.0f, NAN, 0.0f};
    struct { int got, want; const char *what; } c[] = {
        {mpm_particles_add(NULL, 0, 2, good, NULL), MPM_ERR_NULL, "NULL world"},
        {mpm_particles_add(w, 0, 2, NULL, NULL), MPM_ERR_NULL, "NULL positions"},
        {mpm_particles_add(w, 0, 2, nanp, NULL), MPM_ERR_INVALID, "NaN position"},
        {mpm_particles_add(w, 0, 2, infp, NULL), MPM_ERR_INVALID, "Inf position"},
        {mpm_particles_add(w, 0, 2, outp, NULL), MPM_ERR_OUT_OF_DOMAIN, "outside"},
        {mpm_particles_add(w, 0, 2, negp, NULL), MPM_ERR_OUT_OF_DOMAIN, "negative"},
        {mpm_particles_add(w, 0, 2, wall, NULL), MPM_ERR_OUT_OF_DOMAIN, "in rock"},
        {mpm_particles_add(w, 0, 2, edge, NULL), MPM_ERR_OUT_OF_DOMAIN, "in border"},
        {mpm_particles_add(w, 0, 2, good, nanv), MPM_ERR_INVALID, "NaN velocity"},
        {mpm_particles_add(w, 0, -1, good, NULL), MPM_ERR_INVALID, "negative count"},
        {mpm_particles_add(w, 0, 1 << 20, good, NULL), MPM_ERR_CAPACITY, "over capacity"},
        {mpm_particles_add(w, 16, 2, good, NULL), MPM_ERR_MATERIAL, "material 16"},
        {mpm_particles_add(w, -1, 2, good, NULL), MPM_ERR_MATERIAL, "material -1"},
        {mpm_particles_add(w, 7, 2, good, NULL), MPM_ERR_MATERIAL, "unused slot"},
        {mpm_particles_add_with_volume(w, 0, 2, good, NULL, 0.0f), MPM_ERR_INVALID, "zero volume"},
        {mpm_particles_fill_rect(w, 0, 0.5f, 0.5f, 0.4f, 0.6f, 4, 0, 0, 1), MPM_ERR_INVALID, "inverted rect"},
        {mpm_particles_fill_rect(w, 0, 0.5f, 0.5f, 0.5f, 0.6f, 4, 0, 0, 1), MPM_ERR_INVALID, "zero-width rect"},
        {mpm_particles_fill_rect(w, 0, 0.5f, 0.5f, 0.6f, 0.6f, 0, 0, 0, 1), MPM_ERR_INVALID, "per_cell 0"},
        {mpm_particles_fill_rect(w, 0, 0.5f, 0.5f, 0.6f, 0.6f, 65, 0, 0, 1), MPM_ERR_INVALID, "per_cell 65"},
        {mpm_particles_fill_rect(w, 0, 0.5f, 0.5f, 0.6f, NAN, 4, 0, 0, 1), MPM_ERR_INVALID, "NaN rect"},
        {mpm_particles_fill_rect(w, 0, 0.05f, 0.05f, 0.95f, 0.95f, 64, 0, 0, 1), MPM_ERR_CAPACITY, "fill over capacity"},
        {mpm_particles_fill_circle(w, 0, 0.5f, 0.5f, -0.1f, 4, 0, 0, 1), MPM_ERR_INVALID, "negative radius"},
        {mpm_particles_fill_circle(w, 0, 0.5f, 0.5f, 0.1f, 4, INFINITY, 0, 1), MPM_ERR_INVALID, "Inf velocity"},
        {mpm_particles_fill_circle(w, 9, 0.5f, 0.5f, 0.1f, 4, 0, 0, 1), MPM_ERR_MATERIAL, "fill unused slot"},
        {mpm_particles_erase_circle(w, NAN, 0.5f, 0.1f, MPM_MASK_ALL), MPM_ERR_INVALID, "erase NaN"},
        {mpm_particles_erase_circle(w, 0.5f, 0.5f, 0.0f, MPM_MASK_ALL), MPM_ERR_INVALID, "erase zero radius"},
        {mpm_particles_erase_rect(w, 0.5f, 0.5f, 0.4f, 0.4f, MPM_MASK_ALL), MPM_ERR_INVALID, "erase inverted"},
        {mpm_particles_convert_circle(w, 0.2f, 0.2f, 0.1f, MPM_MASK_ALL, 12), MPM_ERR_MATERIAL, "convert unused"},
        {mpm_particles_count_in_rect(w, 0.5f, 0.5f, 0.4f, 0.6f, MPM_MASK_ALL), MPM_ERR_INVALID, "count inverted"},
        {mpm_particles_count_in_circle(NULL, 0.5f, 0.5f, 0.1f, MPM_MASK_ALL), MPM_ERR_NULL, "count NULL"},
        {mpm_particles_get_positions(w, NULL, 1 << 20), MPM_ERR_NULL, "get NULL buffer"},
        {mpm_particles_get_positions(w, good, 2), MPM_ERR_CAPACITY, "get small buffer"},
        {mpm_solid_set_rect(w, 0.1f, 0.1f, 0.2f, 0.2f, 31, MPM_SOLID_ANY), MPM_ERR_INVALID, "border tag"},
        {mpm_solid_set_rect(w, 0.1f, 0.1f, 0.2f, 0.2f, -1, MPM_SOLID_ANY), MPM_ERR_INVALID, "negative tag"},
        {mpm_solid_set_circle(w, 0.1f, 0.1f, -1.0f, 1, MPM_SOLID_ANY), MPM_ERR_INVALID, "solid negative radius"},
        {mpm_solid_set_map(w, map0, 100), MPM_ERR_INVALID, "solid map size"},
        {mpm_solid_set_map(w, NULL, 128 * 128), MPM_ERR_NULL, "solid map NULL"},
        {mpm_solid_get(w, 2.0f, 0.5f), MPM_ERR_OUT_OF_DOMAIN, "solid get outside"},
        {mpm_grid_mass(w, MPM_MASK_ALL, (float *)map1, 10), MPM_ERR_CAPACITY, "grid mass small"},
        {mpm_world_step(w, 0.0f), MPM_ERR_INVALID, "dt 0"},
        {mpm_world_step(w, -1.0f), MPM_ERR_INVALID, "dt < 0"},
        {mpm_world_step(w, NAN), MPM_ERR_INVALID, "dt NaN"},
        {mpm_world_step(NULL, 0.01f), MPM_ERR_NULL, "step NULL"},
        {mpm_world_set_gravity(w, NAN, 0.0f), MPM_ERR_INVALID, "gravity NaN"},
        {mpm_world_set_material(w, 20, NULL), MPM_ERR_NULL, "material NULL"},
    };
    for (size_t k = 0; k < sizeof c / sizeof c[0]; k++) {
        ck_assert_msg(c[k].got == c[k].want, "%s: got %d (%s), want %d", c[k].what, c[k].got,
                      mpm_status_string(c[k].got), c[k].want);
        ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), n0);
        ck_assert_msg(mpm_world_hash(w) == h0, "%s changed the state", c[k].what);
    }
    ck_assert_int_eq(mpm_solid_get_map(w, map1, 128 * 128), MPM_OK);
    ck_assert(memcmp(map0, map1, 128 * 128) == 0);
    /* a failed call leaves a message; a bad material change too */
    ck_assert_int_eq(mpm_particles_add(w, 0, 2, nanp, NULL), MPM_ERR_INVALID);
    ck_assert(strlen(mpm_world_last_error(w)) > 0);
    mpmMaterialDef snow_as_fluid = mpm_material_water();
    ck_assert_int_eq(mpm_world_set_material(w, MPM_SNOW, &snow_as_fluid), MPM_ERR_MATERIAL);
    mpmMaterialDef broken = mpm_material_jelly();
    broken.youngs_modulus = NAN;
    ck_assert_int_eq(mpm_world_set_material(w, MPM_JELLY, &broken), MPM_ERR_INVALID);
    mpmWorldDef d;
    mpm_world_get_def(w, &d);
    ck_assert_float_eq(d.materials[MPM_JELLY].youngs_modulus, mpm_material_jelly().youngs_modulus);
    /* and the world still steps normally after all that */
    ck_assert_int_gt(mpm_world_step(w, 1.0f / 60.0f), 0);
    ck_assert_str_eq(mpm_world_last_error(w), "");
    free(map0); free(map1);
    mpm_world_destroy(w);
}
END_TEST

START_TEST(test_capacity_full_world_keeps_working) {
    mpmWorldDef d = mpm_world_default();
    d.capacity = 500;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.9f, 0.9f, 4, 0, 0, 1), MPM_ERR_CAPACITY);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), 0);
    float xy[2] = {0.5f, 0.5f};
    for (int k = 0; k < 500; k++) {
        xy[0] = 0.1f + 0.0015f * (float)k;
        ck_assert_int_eq(mpm_particles_add(w, MPM_WATER, 1, xy, NULL), 1);
    }
    ck_assert_int_eq(mpm_particles_add(w, MPM_WATER, 1, xy, NULL), MPM_ERR_CAPACITY);
    ck_assert_int_gt(mpm_world_step(w, 0.01f), 0);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), 500);
    mpm_world_destroy(w);
}
END_TEST

START_TEST(test_same_hash_for_any_thread_count) {
    /* 3 and 4 threads on this 2-core machine: threads are descheduled mid-phase,
     * so others steal their work (step.c's next_chunk) and the split is
     * rebalanced from noisy timings; none of it may change a bit */
    uint64_t h[4];
    int threads[4] = {1, 2, 3, 4};
    const int frames = test_loops(20, 5);
    for (int k = 0; k < 4; k++) {
        mpmWorld *w = scene(threads[k]);
        for (int f = 0; f < frames; f++) ck_assert_int_gt(mpm_world_step(w, 1.0f / 60.0f), 0);
        h[k] = mpm_world_hash(w);
        mpm_world_destroy(w);
    }
    ck_assert_msg(h[0] == h[1] && h[1] == h[2] && h[2] == h[3], "hashes differ: %llx %llx %llx %llx",
                  (unsigned long long)h[0], (unsigned long long)h[1], (unsigned long long)h[2], (unsigned long long)h[3]);
}
END_TEST

START_TEST(test_two_worlds_in_two_threads) {
    /* the same scene stepped alone, then two copies stepped at once from two
     * OpenMP threads (each world single-threaded inside): all hashes agree */
    const int frames = test_loops(15, 4);
    mpmWorld *ref = scene(1);
    for (int f = 0; f < frames; f++) mpm_world_step(ref, 1.0f / 60.0f);
    uint64_t want = mpm_world_hash(ref);
    mpm_world_destroy(ref);
    uint64_t got[2] = {0, 0};
    mpmWorld *ws[2] = {scene(1), scene(1)};
#pragma omp parallel for num_threads(2)
    for (int k = 0; k < 2; k++) {
        for (int f = 0; f < frames; f++) mpm_world_step(ws[k], 1.0f / 60.0f);
        got[k] = mpm_world_hash(ws[k]);
    }
    ck_assert(got[0] == want && got[1] == want);
    mpm_world_destroy(ws[0]);
    mpm_world_destroy(ws[1]);
}
END_TEST

START_TEST(test_solid_edits) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    const float dx = d.cell_size;
    ck_assert_int_eq(mpm_solid_get(w, 0.5f * dx, 0.5f), MPM_SOLID_BORDER);
    ck_assert_int_eq(mpm_solid_get(w, 0.5f, 0.5f), 0);
    /* 10 x 10 cells of dirt (tag 2), then a rock (tag 1) strip through them */
    ck_assert_int_eq(mpm_solid_set_rect(w, 40 * dx, 40 * dx, 50 * dx, 50 * dx, 2, MPM_SOLID_ANY), 100);
    ck_assert_int_eq(mpm_solid_set_rect(w, 44 * dx, 40 * dx, 46 * dx, 50 * dx, 1, MPM_SOLID_ANY), 20);
    /* digging with where = dirt only clears dirt, never rock */
    int dug = mpm_solid_set_circle(w, 45 * dx, 45 * dx, 20 * dx, 0, 1u << 2);
    ck_assert_int_eq(dug, 80);
    ck_assert_int_eq(mpm_solid_get(w, 45 * dx, 45 * dx), 1);
    ck_assert_int_eq(mpm_solid_get(w, 41.5f * dx, 45 * dx), 0);
    /* the border never changes */
    ck_assert_int_eq(mpm_solid_set_rect(w, 0.0f, 0.0f, 1.0f, 1.0f, 0, MPM_SOLID_ANY), 20);
    ck_assert_int_eq(mpm_solid_get(w, 0.5f * dx, 0.5f), MPM_SOLID_BORDER);
    /* filling solid over particles removes them */
    int n = mpm_particles_fill_rect(w, MPM_SAND, 0.2f, 0.2f, 0.3f, 0.3f, 4, 0, 0, 1);
    ck_assert_int_gt(n, 0);
    int under = mpm_particles_count_in_rect(w, 0.2f, 0.2f, 0.25f, 0.3f, MPM_MASK_ALL);
    mpm_solid_set_rect(w, 0.2f, 0.2f, 0.25f, 0.3f, 1, MPM_SOLID_ANY);
    ck_assert_int_gt(under, 0);
    ck_assert_int_le(mpm_particles_count(w, MPM_MASK_ALL), n - under + 40); /* edge cells may differ */
    ck_assert_int_lt(mpm_particles_count(w, MPM_MASK_ALL), n);
    /* round trip of the bulk map */
    uint8_t *map = malloc(128 * 128);
    ck_assert_int_eq(mpm_solid_get_map(w, map, 128 * 128), MPM_OK);
    map[64 * 128 + 64] = 3;
    ck_assert_int_eq(mpm_solid_set_map(w, map, 128 * 128), MPM_OK);
    ck_assert_int_eq(mpm_solid_get(w, 64.5f * dx, 64.5f * dx), 3);
    free(map);
    mpm_world_destroy(w);
}
END_TEST

START_TEST(test_version_and_strings) {
    ck_assert_str_eq(mpm_version(), "0.2.0");
    ck_assert_str_eq(mpm_status_string(MPM_ERR_UNSTABLE), "simulation unstable");
    ck_assert_str_eq(mpm_status_string(-99), "unknown status");
}
END_TEST

void add_api_tests(Suite *s) {
    TCase *tc = tcase_create("api");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_create_rejects_bad_defs);
    tcase_add_test(tc, test_bad_input_changes_nothing);
    tcase_add_test(tc, test_capacity_full_world_keeps_working);
    tcase_add_test(tc, test_same_hash_for_any_thread_count);
    tcase_add_test(tc, test_two_worlds_in_two_threads);
    tcase_add_test(tc, test_solid_edits);
    tcase_add_test(tc, test_version_and_strings);
    suite_add_tcase(s, tc);
}
