/* Core tests of libmpm (Check). Each test builds its own world. The runner
 * does not fork (see tests/c/main.c), so every test frees what it makes. */
#include "materials.h"
#include "stats.h"
#include "stencil.h"
#include "step.h"
#include "linalg.h"
#include "mpm.h"
#include "tests.h"

#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static double urand(unsigned *s) {
    *s = *s * 1664525u + 1013904223u;
    return (double)(*s >> 8) / 16777216.0;
}

static mpmWorld *make_world(mpmWorldDef *d) {
    mpmWorld *w = NULL;
    ck_assert_int_eq(mpm_world_create(d, &w), MPM_OK);
    ck_assert_ptr_nonnull(w);
    return w;
}

/* ---- B-spline weights ---------------------------------------------------------- */

START_TEST(test_weights_partition_and_linear) {
    unsigned s = 7;
    for (int k = 0; k < 10000; k++) {
        float x = (float)(1.0 + 100.0 * urand(&s)); /* position in cells */
        int base = (int)(x - 1.0f);
        float fx = x - 0.5f - (float)base, w[3];
        ck_assert(fx >= 0.5f && fx < 1.5f);
        mpm__weights(fx, &w[0], &w[1], &w[2]); /* MPM_WEIGHTS, what the batch kernels use */
        double sum = 0, lin = 0;
        for (int a = 0; a < 3; a++) {
            ck_assert(w[a] >= 0.0f);
            sum += w[a];
            lin += w[a] * ((double)(base + a) + 0.5); /* node position in cells */
        }
        ck_assert_double_eq_tol(sum, 1.0, 1e-6);
        ck_assert_double_eq_tol(lin, (double)x, 1e-5);
    }
}
END_TEST

/* ---- P2G conservation ------------------------------------------------------------ */

START_TEST(test_p2g_conserves_mass_and_momentum) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = make_world(&d);
    ck_assert_int_gt(mpm_particles_fill_circle(w, MPM_JELLY, 0.4f, 0.5f, 0.15f, 4, 0.0f, 0.0f, 1), 0);
    ck_assert_int_gt(mpm_particles_fill_rect(w, MPM_WATER, 0.6f, 0.2f, 0.8f, 0.5f, 4, 0.0f, 0.0f, 2), 0);
    /* random velocities, affine fields and deformation so every P2G term is exercised */
    unsigned s = 3;
    mpmParticles *p = &w->p;
    for (int i = 0; i < p->count; i++) {
        p->vx[i] = (float)(urand(&s) - 0.5);
        p->vy[i] = (float)(urand(&s) - 0.5);
        p->c00[i] = (float)(urand(&s) - 0.5) * 20.0f;
        p->c01[i] = (float)(urand(&s) - 0.5) * 20.0f;
        p->c10[i] = (float)(urand(&s) - 0.5) * 20.0f;
        p->c11[i] = (float)(urand(&s) - 0.5) * 20.0f;
        p->f00[i] = 1.0f + (float)(urand(&s) - 0.5) * 0.1f;
        p->f01[i] = (float)(urand(&s) - 0.5) * 0.1f;
        p->j[i] = 1.0f + (float)(urand(&s) - 0.5) * 0.1f;
    }
    double m = 0, px = 0, py = 0, scale = 0;
    for (int i = 0; i < p->count; i++) {
        double mi = (double)p->vol[i] * d.materials[p->mat[i]].density;
        m += mi;
        px += mi * p->vx[i];
        py += mi * p->vy[i];
        scale += mi * (fabs(p->vx[i]) + fabs(p->vy[i]));
    }
    mpm__stage_p2g(w, 1e-4f);
    double gm = 0, gpx = 0, gpy = 0;
    for (int k = 0; k < w->nx * w->ny; k++) {
        gm += w->grid[k].m;
        gpx += w->grid[k].px;
        gpy += w->grid[k].py;
    }
    ck_assert_double_eq_tol(gm, m, 1e-6 * m);
    ck_assert_double_eq_tol(gpx, px, 1e-5 * scale);
    ck_assert_double_eq_tol(gpy, py, 1e-5 * scale);
    mpm_world_destroy(w);
}
END_TEST

/* ---- free fall ----------------------------------------------------------------------- */

START_TEST(test_free_fall_closed_form) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = make_world(&d);
    const float v0x = 0.2f, v0y = 0.5f, dt = 1e-4f, g = d.gravity[1];
    int n = mpm_particles_fill_rect(w, MPM_JELLY, 0.25f, 0.75f, 0.35f, 0.85f, 4, v0x, v0y, 5);
    ck_assert_int_gt(n, 100);
    float *x0 = malloc(sizeof(float) * 2 * (size_t)n), *x = malloc(sizeof(float) * 2 * (size_t)n);
    float *F = malloc(sizeof(float) * 4 * (size_t)n);
    ck_assert_int_eq(mpm_particles_get_positions(w, x0, n), n);
    const int steps = 3000;
    for (int s = 0; s < steps; s++) ck_assert_int_eq(mpm_world_step(w, dt), 1);
    ck_assert_int_eq(mpm_particles_get_positions(w, x, n), n);
    ck_assert_int_eq(mpm_particles_get_deformation(w, F, n), n);
    double t = (double)steps * dt;
    double ex = v0x * t, ey = v0y * t + 0.5 * g * t * t + 0.5 * g * t * dt;
    /* the store is re-sorted by block, so match particles through the order-free
     * sums of positions and check every particle's F */
    double sx0 = 0, sy0 = 0, sx = 0, sy = 0;
    for (int i = 0; i < n; i++) {
        sx0 += x0[2 * i]; sy0 += x0[2 * i + 1];
        sx += x[2 * i]; sy += x[2 * i + 1];
        ck_assert_float_eq_tol(F[4 * i], 1.0f, 1e-5f);
        ck_assert_float_eq_tol(F[4 * i + 1], 0.0f, 1e-5f);
        ck_assert_float_eq_tol(F[4 * i + 2], 0.0f, 1e-5f);
        ck_assert_float_eq_tol(F[4 * i + 3], 1.0f, 1e-5f);
    }
    double cx = sx / n, cy = sy / n, ecx = sx0 / n + ex, ecy = sy0 / n + ey;
    ck_assert_double_eq_tol(cx, ecx, 1e-5 * fabs(ecx));
    ck_assert_double_eq_tol(cy, ecy, 1e-5 * fabs(ecy));
    /* and every particle individually: the block moves rigidly, so the sorted
     * bounding box must be the initial one shifted by the closed form */
    float minx0 = 1e9f, miny0 = 1e9f, minx = 1e9f, miny = 1e9f;
    for (int i = 0; i < n; i++) {
        minx0 = fminf(minx0, x0[2 * i]); miny0 = fminf(miny0, x0[2 * i + 1]);
        minx = fminf(minx, x[2 * i]); miny = fminf(miny, x[2 * i + 1]);
    }
    ck_assert_double_eq_tol(minx, minx0 + ex, 1e-5 * (minx0 + ex));
    ck_assert_double_eq_tol(miny, miny0 + ey, 1e-5 * (miny0 + ey));
    mpmStats st;
    mpm_world_get_stats(w, &st);
    ck_assert_double_eq_tol(st.max_speed, sqrt(v0x * v0x + (v0y + g * t) * (v0y + g * t)), 1e-4);
    free(x0); free(x); free(F);
    mpm_world_destroy(w);
}
END_TEST

/* ---- angular momentum --------------------------------------------------------------- */

static double angular_momentum(const mpmWorld *w) {
    const mpmParticles *p = &w->p;
    double L = 0;
    for (int i = 0; i < p->count; i++) {
        double m = (double)p->vol[i] * w->def.materials[p->mat[i]].density;
        /* APIC carries angular momentum in its affine part too (Jiang et al.
         * 2015, sec. 5.3): L_p = x_p x m v_p + m D (C_p)^T : eps, D = dx^2/4 I. */
        L += m * ((double)p->x[i] * p->vy[i] - (double)p->y[i] * p->vx[i]);
        L += m * 0.25 * (double)w->dx * w->dx * ((double)p->c10[i] - p->c01[i]);
    }
    return L;
}

START_TEST(test_spinning_disk_angular_momentum) {
    mpmWorldDef d = mpm_world_default();
    d.gravity[1] = 0.0f;
    mpmWorld *w = make_world(&d);
    const float cx = 0.5f, cy = 0.5f, omega = 4.0f;
    int n = mpm_particles_fill_circle(w, MPM_JELLY, cx, cy, 0.15f, 4, 0.0f, 0.0f, 9);
    ck_assert_int_gt(n, 1000);
    for (int i = 0; i < n; i++) { /* rigid rotation about the centre */
        w->p.vx[i] = -omega * (w->p.y[i] - cy);
        w->p.vy[i] = omega * (w->p.x[i] - cx);
    }
    double L0 = angular_momentum(w);
    ck_assert(fabs(L0) > 0.0);
    for (int s = 0; s < 1000; s++) ck_assert_int_gt(mpm_world_step(w, 2e-4f), 0);
    double L1 = angular_momentum(w);
    ck_assert_double_eq_tol(L1, L0, 1e-4 * fabs(L0));
    mpm_world_destroy(w);
}
END_TEST

/* ---- SVD ----------------------------------------------------------------------------- */

static void check_svd(const float F[4]) {
    float U[4], s[2], V[4], R[4];
    mpm__svd(F, U, s, V);
    for (int k = 0; k < 4; k++) {
        ck_assert(isfinite(U[k]) && isfinite(V[k]));
    }
    ck_assert(isfinite(s[0]) && isfinite(s[1]));
    ck_assert_float_eq_tol(U[0] * U[3] - U[1] * U[2], 1.0f, 1e-5f); /* rotations */
    ck_assert_float_eq_tol(V[0] * V[3] - V[1] * V[2], 1.0f, 1e-5f);
    ck_assert_float_eq_tol(U[0] * U[0] + U[2] * U[2], 1.0f, 1e-5f);
    ck_assert_float_eq_tol(V[0] * V[0] + V[2] * V[2], 1.0f, 1e-5f);
    mpm__usv(U, s, V, R);
    float norm = fabsf(F[0]) + fabsf(F[1]) + fabsf(F[2]) + fabsf(F[3]);
    for (int k = 0; k < 4; k++) ck_assert_float_eq_tol(R[k], F[k], 1e-5f * fmaxf(norm, 1e-30f));
}

START_TEST(test_svd_edge_cases) {
    const float cases[][4] = {
        {0, 0, 0, 0},             /* zero */
        {1, 0, 0, 1},             /* identity */
        {1, 2, 2, 4},             /* rank 1 */
        {0, 0, 0, 3},             /* rank 1, axis */
        {1, 0, 0, -1},            /* reflection */
        {-1, 0, 0, 1},            /* reflection */
        {0, 1, 1, 0},             /* reflection (swap) */
        {-2, 0, 0, -2},           /* rotation by pi */
        {1.0f, 1e-7f, 0.0f, 1.0f + 1e-7f}, /* near-equal singular values */
        {1e-20f, 0, 0, 1e-20f},   /* tiny */
        {1e15f, 3e14f, -2e14f, 1e15f}, /* huge */
        {0.6f, -0.8f, 0.8f, 0.6f},  /* pure rotation */
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) check_svd(cases[k]);
    unsigned s = 11;
    for (int k = 0; k < 20000; k++) {
        float F[4];
        for (int a = 0; a < 4; a++) F[a] = (float)(urand(&s) * 4.0 - 2.0);
        check_svd(F);
    }
}
END_TEST

/* The batch loops' own log and exp (linalg.h) against libm in double: within
 * 2 ulp of the exact value over the ranges the models use; log_abs floors |x|
 * at 1e-6, and exp clamps to a finite float. */
START_TEST(test_log_exp_against_libm) {
    for (double x = 1e-6; x < 1e30; x *= 1.001) {
        float f = (float)x;
        double ref = log((double)f);
        double ulp = (double)nextafterf((float)fabs(ref), INFINITY) - fabs((float)ref);
        if (fabs(ref) > 1e-3) ck_assert_msg(fabs(mpm__log_abs(f) - ref) <= 2.0 * ulp, "log(%g)", x);
        else ck_assert_msg(fabs(mpm__log_abs(f) - ref) <= 1e-9, "log(%g) near 1", x);
        ck_assert(mpm__log_abs(-f) == mpm__log_abs(f));
    }
    ck_assert(mpm__log_abs(0.0f) == mpm__log_abs(1e-6f));
    ck_assert(mpm__log_abs(1e-9f) == mpm__log_abs(1e-6f));
    ck_assert(mpm__log_abs(1.0f) == 0.0f);
    for (double x = -87.0; x < 88.5; x += 1e-3) {
        float f = (float)x;
        double ref = exp((double)f);
        double ulp = (double)nextafterf((float)ref, INFINITY) - (float)ref;
        ck_assert_msg(fabs(mpm__expf(f) - ref) <= 2.0 * ulp, "exp(%g)", x);
    }
    ck_assert(mpm__expf(0.0f) == 1.0f);
    ck_assert(isfinite(mpm__expf(1e30f)) && mpm__expf(1e30f) > 1e38f);
    ck_assert(mpm__expf(-1e30f) >= 0.0f && mpm__expf(-1e30f) < 2e-38f);
}
END_TEST

/* ---- erase ------------------------------------------------------------------------------- */

START_TEST(test_erase_counts_exact) {
    mpmWorldDef d = mpm_world_default();
    mpmWorld *w = make_world(&d);
    int nw = mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.5f, 0.5f, 4, 0, 0, 1);
    int ns = mpm_particles_fill_rect(w, MPM_SAND, 0.3f, 0.3f, 0.7f, 0.7f, 4, 0, 0, 2);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), nw + ns);
    int in_c = mpm_particles_count_in_circle(w, 0.4f, 0.4f, 0.1f, 1u << MPM_SAND);
    int in_all = mpm_particles_count_in_circle(w, 0.4f, 0.4f, 0.1f, MPM_MASK_ALL);
    ck_assert_int_gt(in_c, 0);
    ck_assert_int_gt(in_all, in_c);
    ck_assert_int_eq(mpm_particles_erase_circle(w, 0.4f, 0.4f, 0.1f, 1u << MPM_SAND), in_c);
    ck_assert_int_eq(mpm_particles_count(w, 1u << MPM_SAND), ns - in_c);
    ck_assert_int_eq(mpm_particles_count(w, 1u << MPM_WATER), nw);
    ck_assert_int_eq(mpm_particles_count_in_circle(w, 0.4f, 0.4f, 0.1f, 1u << MPM_SAND), 0);
    ck_assert_int_eq(mpm_particles_erase_circle(w, 0.4f, 0.4f, 0.1f, 1u << MPM_SAND), 0);
    int in_r = mpm_particles_count_in_rect(w, 0.0f, 0.0f, 0.2f, 1.0f, MPM_MASK_ALL);
    ck_assert_int_gt(in_r, 0);
    ck_assert_int_eq(mpm_particles_erase_rect(w, 0.0f, 0.0f, 0.2f, 1.0f, MPM_MASK_ALL), in_r);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), nw + ns - in_c - in_r);
    mpmStats st;
    mpm_world_get_stats(w, &st);
    ck_assert_int_eq(st.particle_count, nw + ns - in_c - in_r);
    /* every remaining particle really is outside the erased regions */
    int n = st.particle_count;
    float *xy = malloc(sizeof(float) * 2 * (size_t)n);
    uint8_t *m = malloc((size_t)n);
    mpm_particles_get_positions(w, xy, n);
    mpm_particles_get_materials(w, m, n);
    for (int i = 0; i < n; i++) {
        float dx = xy[2 * i] - 0.4f, dy = xy[2 * i + 1] - 0.4f;
        ck_assert(!(m[i] == MPM_SAND && dx * dx + dy * dy <= 0.01f));
        ck_assert(xy[2 * i] > 0.2f);
    }
    free(xy); free(m);
    mpm_world_destroy(w);
}
END_TEST

/* ---- wall -------------------------------------------------------------------------------- */

START_TEST(test_water_behind_one_cell_wall) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = 64;
    d.cell_size = 1.0f / 64.0f;
    mpmWorld *w = make_world(&d);
    const float dx = d.cell_size;
    /* a one-cell rock wall at cell column 20, full height */
    ck_assert_int_eq(mpm_solid_set_rect(w, 20.2f * dx, 0.0f, 20.8f * dx, 1.0f, 1, MPM_SOLID_ANY), 62);
    int n = mpm_particles_fill_rect(w, MPM_WATER, dx, dx, 20.0f * dx, 50.0f * dx, 4, 0, 0, 3);
    ck_assert_int_gt(n, 1000);
    float *xy = malloc(sizeof(float) * 2 * (size_t)n);
    /* 10 s, checked every 1 s (shorter runs: 10 checks, at least 2 s) */
    const int frames = test_loops(600, 120), every = frames / 10;
    for (int f = 0; f < frames; f++) {
        ck_assert_int_gt(mpm_world_step(w, 1.0f / 60.0f), 0);
        if (f % every == every - 1) {
            ck_assert_int_eq(mpm_particles_get_positions(w, xy, n), n);
            for (int i = 0; i < n; i++) {
                ck_assert(xy[2 * i] < 20.0f * dx);
                ck_assert(isfinite(xy[2 * i + 1]) && xy[2 * i + 1] >= dx);
            }
        }
    }
    ck_assert_int_eq(mpm_particles_count_in_rect(w, 20.0f * dx, 0.0f, 1.0f, 1.0f, MPM_MASK_ALL), 0);
    ck_assert_int_eq(mpm_particles_count(w, MPM_MASK_ALL), n);
    free(xy);
    mpm_world_destroy(w);
}
END_TEST

void add_core_tests(Suite *s) {
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_weights_partition_and_linear);
    tcase_add_test(tc, test_p2g_conserves_mass_and_momentum);
    tcase_add_test(tc, test_free_fall_closed_form);
    tcase_add_test(tc, test_spinning_disk_angular_momentum);
    tcase_add_test(tc, test_svd_edge_cases);
    tcase_add_test(tc, test_log_exp_against_libm);
    tcase_add_test(tc, test_erase_counts_exact);
    tcase_add_test(tc, test_water_behind_one_cell_wall);
    suite_add_tcase(s, tc);
}
