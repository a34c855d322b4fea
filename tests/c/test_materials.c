/* Material behaviour: every model stays finite and inside the domain, and the
 * models differ the way they must (sand piles, water spreads, jelly rebounds). */
#include "mpm.h"
#include "tests.h"

#include <check.h>
#include <math.h>
#include <stdlib.h>

static int cmp_float(const void *a, const void *b) {
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* Drop a block of one material onto the floor; return how far right the
 * front got (m; the 95th percentile of x, so a few grains of spray don't
 * count), after checking the state every frame. */
static float drop_block(int material, float seconds, float *min_y_out) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    int n = mpm_particles_fill_rect(w, material, 0.02f, 0.02f, 0.22f, 0.32f, 4, 0, 0, 7);
    ck_assert_int_gt(n, 500);
    mpmStats s0;
    mpm_world_get_stats(w, &s0);
    float *xy = malloc(sizeof(float) * 2 * (size_t)n), *xs = malloc(sizeof(float) * (size_t)n);
    float ymin = 1.0f;
    int frames = (int)(seconds * 60.0f);
    for (int f = 0; f < frames; f++) {
        int k = mpm_world_step(w, 1.0f / 60.0f);
        ck_assert_msg(k > 0, "material %d frame %d: %s", material, f, mpm_world_last_error(w));
        mpmStats st;
        mpm_world_get_stats(w, &st);
        ck_assert_int_eq(st.particle_count, n);
        ck_assert_double_eq_tol(st.total_mass, s0.total_mass, 1e-9 * s0.total_mass);
        ck_assert(isfinite(st.kinetic_energy) && st.kinetic_energy < 1e3);
        ck_assert(st.min_j > 0.0f && isfinite(st.max_j));
    }
    ck_assert_int_eq(mpm_particles_get_positions(w, xy, n), n);
    for (int i = 0; i < n; i++) {
        float x = xy[2 * i], y = xy[2 * i + 1];
        ck_assert(isfinite(x) && isfinite(y));
        ck_assert(x >= d.cell_size && x < 1.0f - d.cell_size && y >= d.cell_size && y < 1.0f - d.cell_size);
        xs[i] = x;
        ymin = fminf(ymin, y);
    }
    qsort(xs, (size_t)n, sizeof(float), cmp_float);
    float front = xs[n * 95 / 100];
    if (min_y_out) *min_y_out = ymin;
    free(xy);
    free(xs);
    mpm_world_destroy(w);
    return front;
}

/* A 0.2 m x 0.3 m column: water runs across the 1 m floor, sand slumps to a
 * pile, jelly barely spreads. Two tests, so that make test-asan runs them in
 * parallel (see add_material_tests); sand's front above JELLY_FRONT_MAX and
 * jelly's below it keep the order jelly < sand that one test checked. */
#define JELLY_FRONT_MAX 0.35f

START_TEST(test_water_and_sand_spread) {
    float water = drop_block(MPM_WATER, 1.5f, NULL);
    float sand = drop_block(MPM_SAND, 1.5f, NULL);
    ck_assert_msg(water > 0.7f, "water front %g", water);
    ck_assert_msg(sand > JELLY_FRONT_MAX && sand < 0.75f && sand < water - 0.15f, "sand front %g", sand);
}
END_TEST

START_TEST(test_jelly_and_snow_hold) {
    float jelly = drop_block(MPM_JELLY, 1.5f, NULL);
    float snow = drop_block(MPM_SNOW, 1.0f, NULL);
    ck_assert_msg(jelly < JELLY_FRONT_MAX, "jelly front %g", jelly);
    ck_assert_msg(snow < 0.6f, "snow front %g", snow);
}
END_TEST

START_TEST(test_adaptive_substeps) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    ck_assert_int_gt(mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.3f, 0.3f, 4, 0, 0, 1), 0);
    float h = mpm_world_stable_substep(w);
    /* water at rest: the bound is cfl dx / c with c = sqrt(K / rho) */
    float c = sqrtf(d.materials[0].bulk_modulus / d.materials[0].density);
    ck_assert_float_eq_tol(h, d.cfl * d.cell_size / c, 1e-6f);
    int k = mpm_world_step(w, 0.05f);
    ck_assert_int_ge(k, (int)ceilf(0.05f / h));
    mpmStats st;
    mpm_world_get_stats(w, &st);
    ck_assert_int_eq(st.substeps, k);
    ck_assert_double_eq_tol(st.time, 0.05, 1e-6);
    /* a step needing more than max_substeps fails up front and changes nothing */
    mpmWorldDef d2 = d;
    d2.max_substeps = 3;
    mpmWorld *w2 = NULL;
    ck_assert_int_eq(mpm_world_create(&d2, &w2), MPM_OK);
    ck_assert_int_gt(mpm_particles_fill_rect(w2, MPM_WATER, 0.1f, 0.1f, 0.3f, 0.3f, 4, 0, 0, 1), 0);
    uint64_t h0 = mpm_world_hash(w2);
    ck_assert_int_eq(mpm_world_step(w2, 0.05f), MPM_ERR_UNSTABLE);
    ck_assert_uint_eq(mpm_world_hash(w2), h0);
    mpm_world_destroy(w2);
    mpm_world_destroy(w);
}
END_TEST

/* Water slammed into the floor at 20 m/s (Mach 1.4 for the preset, c ~ 14 m/s)
 * must neither stop the step nor stay crushed: the fluid's pressure
 * K (1/J - 1) grows without bound as J -> 0 (materials.c). A pressure that
 * stays bounded as J -> 0, such as K (1 - J), lets this impact crush the
 * water towards J = 0 and end the step in MPM_ERR_UNSTABLE. */
START_TEST(test_water_hard_impact_recovers) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = 32;
    d.cell_size = 1.0f / 32.0f;
    d.capacity = 16 * 32 * 32;
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    int n = mpm_particles_fill_rect(w, MPM_WATER, 0.3f, 0.2f, 0.7f, 0.5f, 4, 0.0f, -20.0f, 1);
    ck_assert_int_gt(n, 400);
    mpmStats st;
    for (int f = 0; f < 20; f++) {
        int k = mpm_world_step(w, 1.0f / 60.0f);
        ck_assert_msg(k > 0, "frame %d: %s", f, mpm_world_last_error(w));
        mpm_world_get_stats(w, &st);
        ck_assert(st.min_j > 0.0f && isfinite(st.max_j));
    }
    /* a third of a second after the impact every particle has its volume back
     * to within a factor 2 */
    ck_assert_msg(st.min_j > 0.5f, "min J %g after the impact", (double)st.min_j);
    mpm_world_destroy(w);
}
END_TEST

START_TEST(test_snow_plastic_j_clamped) {
    mpmWorldDef d = mpm_world_default();
    d.gravity[1] = -30.0f; /* squash it hard */
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    int n = mpm_particles_fill_rect(w, MPM_SNOW, 0.3f, 0.02f, 0.5f, 0.2f, 4, 0, -3.0f, 2);
    ck_assert_int_gt(n, 0);
    for (int f = 0; f < 20; f++) ck_assert_int_gt(mpm_world_step(w, 1.0f / 60.0f), 0);
    float *J = malloc(sizeof(float) * (size_t)n);
    ck_assert_int_eq(mpm_particles_get_j(w, J, n), n);
    float jmin = 10.0f;
    for (int i = 0; i < n; i++) jmin = fminf(jmin, J[i]);
    /* compacted: J < 1, but never below the clamp times the elastic limit */
    ck_assert(jmin < 0.99f);
    ck_assert(jmin >= d.materials[MPM_SNOW].plastic_j_min * (1.0f - d.materials[MPM_SNOW].critical_compression) *
                           (1.0f - d.materials[MPM_SNOW].critical_compression) - 1e-4f);
    free(J);
    mpm_world_destroy(w);
}
END_TEST

START_TEST(test_convert_changes_material) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(&d, &w), MPM_OK);
    int n = mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.3f, 0.3f, 4, 0, 0, 1);
    int in = mpm_particles_count_in_circle(w, 0.2f, 0.2f, 0.05f, MPM_MASK_ALL);
    ck_assert_int_eq(mpm_particles_convert_circle(w, 0.2f, 0.2f, 0.05f, 1u << MPM_WATER, MPM_JELLY), in);
    ck_assert_int_eq(mpm_particles_count(w, 1u << MPM_JELLY), in);
    ck_assert_int_eq(mpm_particles_count(w, 1u << MPM_WATER), n - in);
    ck_assert_int_gt(mpm_world_step(w, 1.0f / 60.0f), 0);
    mpm_world_destroy(w);
}
END_TEST

void add_material_tests(Suite *s) {
    /* Three cases: `make test-asan` runs each case in a process of its own, in
     * parallel, and the four drops are most of this file's time. Two drops per
     * case (water and sand, jelly and snow: about equal time) let those
     * processes finish with the others instead of leaving a core idle. */
    TCase *tc = tcase_create("materials");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, test_water_and_sand_spread);
    suite_add_tcase(s, tc);
    tc = tcase_create("materials_solid");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, test_jelly_and_snow_hold);
    suite_add_tcase(s, tc);
    tc = tcase_create("materials_more");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, test_adaptive_substeps);
    tcase_add_test(tc, test_water_hard_impact_recovers);
    tcase_add_test(tc, test_snow_plastic_j_clamped);
    tcase_add_test(tc, test_convert_changes_material);
    suite_add_tcase(s, tc);
}
