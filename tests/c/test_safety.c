/* Hostile input: sizes that overflow 32 bits, regions whose float arithmetic
 * overflows, fields a model ignores, NULL outputs and speeds at the edge of
 * float. Each test names the promise of mpm.h it holds the library to. */
#include "mpm.h"
#include "tests.h"

#include <check.h>
#include <float.h>
#include <math.h>
#include <string.h>

/* A world of 8195 x 8194 cells filled at 64 per cell needs 64 x 8193 x 8192 =
 * 2^32 + 2^19 samples: counted in 32 bits that wraps to 2^19, under the
 * capacity 2^20. The fill must say MPM_ERR_CAPACITY and add nothing. The world
 * is large in address space only: creation touches the border ring, and the
 * refused fill stops counting once the capacity is passed. */
START_TEST(test_fill_count_beyond_int_is_capacity) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = 8195;
    d.grid_height = 8194;
    d.capacity = 1 << 20;
    d.threads = 1;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    const float X = 8195 * d.cell_size, Y = 8194 * d.cell_size;
    uint64_t h = mpm_world_hash(w);
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_WATER, 0.0f, 0.0f, X, Y, 64, 0, 0, 1), MPM_ERR_CAPACITY);
    ck_assert_int_eq(mpm_particles_fill_circle(w, MPM_WATER, 0.5f * X, 0.5f * Y, X, 64, 0, 0, 1), MPM_ERR_CAPACITY);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), 0);
    ck_assert_uint_eq(mpm_world_hash(w), h);
    ck_assert_ptr_nonnull(strstr(mpm_world_last_error(w), "capacity"));
    /* a fill that fits still works in the same world */
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_WATER, 1.0f, 1.0f, 1.0f + 4 * d.cell_size,
                                             1.0f + 4 * d.cell_size, 4, 0, 0, 1) > 0, 1);
    mpm_world_destroy(w);
}
END_TEST

/* A disk centred at (-1e20, -1e20) with r = 1.2e20 lies 2.1e19 m from the
 * domain: it holds nothing. In float, both sides of the inside test overflow
 * to +Inf and every point would count. */
START_TEST(test_far_disk_holds_nothing) {
    mpmWorldDef d = mpm_world_default();
    d.threads = 1;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    int n = mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.9f, 0.5f, 4, 0, 0, 1);
    ck_assert_int_gt(n, 0);
    uint8_t map0[128 * 128], map1[128 * 128];
    ck_assert_int_eq(mpm_solid_get_map(w, map0, sizeof map0), MPM_OK);
    const float c = -1e20f, r = 1.2e20f;
    ck_assert_int_eq(mpm_particles_count_in_circle(w, c, c, r, MPM_MASK_ALL), 0);
    ck_assert_int_eq(mpm_particles_erase_circle(w, c, c, r, MPM_MASK_ALL), 0);
    ck_assert_int_eq(mpm_particles_convert_circle(w, c, c, r, MPM_MASK_ALL, MPM_SAND), 0);
    ck_assert_int_eq(mpm_solid_set_circle(w, c, c, r, 1, MPM_SOLID_ANY), 0);
    ck_assert_int_eq(mpm_particles_fill_circle(w, MPM_SAND, c, c, r, 4, 0, 0, 2), 0);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), n);
    ck_assert_int_eq(mpm_particles_count(w, 1u << MPM_WATER), n);
    ck_assert_int_eq(mpm_solid_get_map(w, map1, sizeof map1), MPM_OK);
    ck_assert_int_eq(memcmp(map0, map1, sizeof map0), 0);
    /* and one around the domain, as large, holds everything */
    ck_assert_int_eq(mpm_particles_count_in_circle(w, 0.5f, 0.5f, r, MPM_MASK_ALL), n);
    ck_assert_int_eq(mpm_particles_count_in_circle(w, -FLT_MAX, FLT_MAX, FLT_MAX, MPM_MASK_ALL), 0);
    ck_assert_int_eq(mpm_particles_count_in_rect(w, -FLT_MAX, -FLT_MAX, FLT_MAX, FLT_MAX, MPM_MASK_ALL), n);
    mpm_world_destroy(w);
}
END_TEST

/* mpm.h: "Fields a model does not use are ignored"; an unused slot (model
 * NONE) uses none of them, density included. */
START_TEST(test_unused_slot_ignores_its_fields) {
    mpmWorldDef d = mpm_world_default();
    mpmMaterialDef junk;
    memset(&junk, 0, sizeof junk);
    junk.model = MPM_MODEL_NONE;
    junk.density = NAN;
    junk.youngs_modulus = -INFINITY;
    junk.bulk_modulus = NAN;
    junk.friction_angle = 1e30f;
    junk.wall_friction = NAN;
    d.materials[7] = junk;
    char why[256] = "x";
    ck_assert_int_eq(mpm_world_def_check(&d, why, sizeof why), MPM_OK);
    ck_assert_str_eq(why, "");
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    ck_assert_int_eq(mpm_world_set_material(w, 9, &junk), MPM_OK);
    ck_assert_int_eq(mpm_particles_fill_rect(w, 9, 0.1f, 0.1f, 0.2f, 0.2f, 4, 0, 0, 1), MPM_ERR_MATERIAL);
    ck_assert_int_gt(mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.3f, 0.3f, 4, 0, 0, 1), 0);
    ck_assert_int_gt(mpm_world_step(w, 1.0f / 60.0f), 0);
    mpmStats st;
    ck_assert_int_eq(mpm_world_get_stats(w, &st), MPM_OK);
    ck_assert(isfinite(st.kinetic_energy) && isfinite(st.total_mass));
    /* a used slot still refuses a NaN density */
    mpmMaterialDef bad = mpm_material_sand();
    bad.density = NAN;
    ck_assert_int_eq(mpm_world_set_material(w, 5, &bad), MPM_ERR_INVALID);
    mpm_world_destroy(w);
}
END_TEST

/* Every failing call sets the last error: no stale message remains. */
START_TEST(test_null_outputs_set_the_error) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    const char *stale = "region coordinates must be finite";
    ck_assert_int_eq(mpm_particles_count_in_rect(w, NAN, 0, 1, 1, MPM_MASK_ALL), MPM_ERR_INVALID);
    ck_assert_str_eq(mpm_world_last_error(w), stale);
    ck_assert_int_eq(mpm_world_get_def(w, NULL), MPM_ERR_NULL);
    ck_assert_str_ne(mpm_world_last_error(w), stale);
    ck_assert_int_gt((int)strlen(mpm_world_last_error(w)), 0);
    ck_assert_int_eq(mpm_particles_count_in_rect(w, NAN, 0, 1, 1, MPM_MASK_ALL), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_world_get_stats(w, NULL), MPM_ERR_NULL);
    ck_assert_str_ne(mpm_world_last_error(w), stale);
    ck_assert_int_gt((int)strlen(mpm_world_last_error(w)), 0);
    /* a query that succeeds leaves the message of the last failure */
    mpmWorldDef got;
    ck_assert_int_eq(mpm_world_step(w, -1.0f), MPM_ERR_INVALID);
    const char *why = "dt must be finite and > 0 (got -1)";
    ck_assert_str_eq(mpm_world_last_error(w), why);
    ck_assert_int_eq(mpm_world_get_def(w, &got), MPM_OK);
    mpmStats st;
    ck_assert_int_eq(mpm_world_get_stats(w, &st), MPM_OK);
    ck_assert_str_eq(mpm_world_last_error(w), why);
    mpm_world_destroy(w);
}
END_TEST

/* A step refused before it starts changes nothing, its stats included. */
START_TEST(test_refused_step_keeps_stats) {
    mpmWorldDef d = mpm_world_default();
    d.threads = 1;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    ck_assert_int_gt(mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.4f, 0.4f, 4, 0, 0, 1), 0);
    int taken = mpm_world_step(w, 1.0f / 60.0f);
    ck_assert_int_gt(taken, 0);
    mpmStats a, b;
    ck_assert_int_eq(mpm_world_get_stats(w, &a), MPM_OK);
    uint64_t h = mpm_world_hash(w);
    ck_assert_int_eq(mpm_world_step(w, 1e30f), MPM_ERR_UNSTABLE);
    ck_assert_int_eq(mpm_world_step(w, -1.0f), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_world_get_stats(w, &b), MPM_OK);
    ck_assert_int_eq(b.substeps, taken);
    ck_assert(memcmp(&a, &b, sizeof a) == 0);
    ck_assert_uint_eq(mpm_world_hash(w), h);
    mpm_world_destroy(w);
}
END_TEST

/* Speeds: a particle whose speed overflows float is refused (its speed would
 * be +Inf in the stats); one just under FLT_MAX is accepted and the stats stay
 * finite. */
START_TEST(test_speed_beyond_float_is_refused) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    const float xy[2] = {0.5f, 0.5f}, fast[2] = {3e38f, 3e38f}, edge[2] = {3e38f, 0.0f};
    ck_assert_int_eq(mpm_particles_add(w, MPM_WATER, 1, xy, fast), MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_particles_fill_rect(w, MPM_WATER, 0.4f, 0.4f, 0.6f, 0.6f, 4, 3e38f, 3e38f, 1),
                     MPM_ERR_INVALID);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), 0);
    ck_assert_int_eq(mpm_particles_add(w, MPM_WATER, 1, xy, edge), 1);
    mpmStats st;
    ck_assert_int_eq(mpm_world_get_stats(w, &st), MPM_OK);
    ck_assert(isfinite(st.max_speed) && isfinite(st.kinetic_energy));
    ck_assert(st.max_speed == 3e38f);
    /* the step cannot resolve it and says so, leaving the state as it was */
    uint64_t h = mpm_world_hash(w);
    ck_assert_int_eq(mpm_world_step(w, 1.0f / 60.0f), MPM_ERR_UNSTABLE);
    ck_assert_uint_eq(mpm_world_hash(w), h);
    mpm_world_destroy(w);
}
END_TEST

void add_safety_tests(Suite *s) {
    TCase *tc = tcase_create("safety");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_fill_count_beyond_int_is_capacity);
    tcase_add_test(tc, test_far_disk_holds_nothing);
    tcase_add_test(tc, test_unused_slot_ignores_its_fields);
    tcase_add_test(tc, test_null_outputs_set_the_error);
    tcase_add_test(tc, test_refused_step_keeps_stats);
    tcase_add_test(tc, test_speed_beyond_float_is_refused);
    suite_add_tcase(s, tc);
}
