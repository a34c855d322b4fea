/* The fast step against the scalar reference step (libmpm/src/reference.c).
 *
 * Each substep starts both from the same state: the test copies the fast
 * world's particles into a second world with the same solids, puts them in the
 * order the fast step's sort gives them (stable, by 8x8 block), makes the fast
 * step sort, takes one substep of the stable size in each, and compares every
 * particle. They differ only by float against double rounding and summation
 * order, so the bounds below are relative to each field's scale in the scene:
 * positions 1e-5 of a cell, velocities 1e-6 of the largest speed plus 1e-3 of
 * g dt, C 1e-3 of its largest entry plus 1e-3/s, F and J 1e-5 (the worst
 * seen is about a third of a bound, a C entry of a colliding snow particle).
 * A broken stage (a weight, the pressure law, hardening, plasticity, a
 * boundary mode, gravity) moves some field of some particle past its bound. */
#include "materials.h"
#include "stats.h"
#include "stencil.h"
#include "step.h"
#include "mpm.h"
#include "tests.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FAIL_IF(cond, ...) do { if (cond) ck_abort_msg(__VA_ARGS__); } while (0)

/* The order the fast step's sort gives (stable, by 8x8 block, block rows major). */
static void sort_by_block(mpmWorld *w) {
    mpmParticles *p = &w->p;
    const int n = p->count, nk = w->nbands * w->nbx;
    int *key = malloc(sizeof(int) * (size_t)(n + 1)), *at = calloc((size_t)nk + 1, sizeof(int)), *perm = malloc(sizeof(int) * (size_t)(n + 1));
    for (int i = 0; i < n; i++) {
        key[i] = ((int)(p->y[i] * (double)w->inv_dx) / MPM_BLOCK) * w->nbx + (int)(p->x[i] * (double)w->inv_dx) / MPM_BLOCK;
        at[key[i] + 1]++;
    }
    for (int k = 0; k < nk; k++) at[k + 1] += at[k];
    for (int i = 0; i < n; i++) perm[at[key[i]]++] = i;
    double *dx = malloc(sizeof(double) * (size_t)(n + 1));
    float *df = malloc(sizeof(float) * (size_t)(n + 1));
    uint8_t *dm = malloc((size_t)n + 1);
    double *dv[] = {p->x, p->y};
    for (int k = 0; k < 2; k++) {
        for (int i = 0; i < n; i++) dx[i] = dv[k][perm[i]];
        memcpy(dv[k], dx, sizeof(double) * (size_t)n);
    }
#define FLOAT_ARRAY(name, hashed) p->name,
    float *fv[] = {MPM_PARTICLE_FLOATS(FLOAT_ARRAY)};
#undef FLOAT_ARRAY
    for (size_t k = 0; k < sizeof fv / sizeof fv[0]; k++) {
        for (int i = 0; i < n; i++) df[i] = fv[k][perm[i]];
        memcpy(fv[k], df, sizeof(float) * (size_t)n);
    }
    for (int i = 0; i < n; i++) dm[i] = p->mat[perm[i]];
    memcpy(p->mat, dm, (size_t)n);
    free(key); free(at); free(perm); free(dx); free(df); free(dm);
}

/* The particles and the solids (tags and wall normals) of src into dst. */
static void copy_state(mpmWorld *dst, const mpmWorld *src) {
    const size_t cells = (size_t)src->nx * (size_t)src->ny;
    memcpy(dst->solid, src->solid, cells);
    memcpy(dst->normal, src->normal, 2 * cells * sizeof(float));
    const mpmParticles *s = &src->p;
    mpmParticles *d = &dst->p;
    const size_t n = (size_t)s->count;
    d->count = s->count;
    memcpy(d->x, s->x, n * sizeof(double));
    memcpy(d->y, s->y, n * sizeof(double));
#define FLOAT_ARRAY(name, hashed) s->name,
    const float *sf[] = {MPM_PARTICLE_FLOATS(FLOAT_ARRAY)};
#undef FLOAT_ARRAY
#define FLOAT_ARRAY(name, hashed) d->name,
    float *df[] = {MPM_PARTICLE_FLOATS(FLOAT_ARRAY)};
#undef FLOAT_ARRAY
    for (size_t k = 0; k < sizeof sf / sizeof sf[0]; k++) memcpy(df[k], sf[k], n * sizeof(float));
    memcpy(d->mat, s->mat, n);
}

static double maxabs(const float *a, int n) {
    double m = 0.0;
    for (int i = 0; i < n; i++) m = fmax(m, fabs((double)a[i]));
    return m;
}

/* Largest difference of any field over its bound (<= 1 passes), and where. */
static double disagreement(const mpmWorld *a, const mpmWorld *b, float dt, char *where, size_t len) {
    const mpmParticles *p = &a->p, *q = &b->p;
    const int n = p->count;
    double vs = 1e-6 * fmax(maxabs(q->vx, n), maxabs(q->vy, n)) + 1e-3 * 9.81 * dt;
    double cs = 1e-3 * fmax(fmax(maxabs(q->c00, n), maxabs(q->c01, n)), fmax(maxabs(q->c10, n), maxabs(q->c11, n))) + 1e-3;
    const float *fa[] = {p->vx, p->vy, p->c00, p->c01, p->c10, p->c11, p->f00, p->f01, p->f10, p->f11, p->j};
    const float *fb[] = {q->vx, q->vy, q->c00, q->c01, q->c10, q->c11, q->f00, q->f01, q->f10, q->f11, q->j};
    const double scale[] = {vs, vs, cs, cs, cs, cs, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5};
    static const char *name[] = {"vx", "vy", "c00", "c01", "c10", "c11", "f00", "f01", "f10", "f11", "J"};
    double worst = 0.0;
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < 2; k++) {
            double u = k ? p->y[i] : p->x[i], v = k ? q->y[i] : q->x[i], e = fabs(u - v) / (1e-5 * a->dx);
            if (!(e <= worst)) {
                worst = isnan(e) ? INFINITY : e;
                snprintf(where, len, "particle %d (material %d) %s: fast %.9g, reference %.9g", i, p->mat[i],
                         k ? "y" : "x", u, v);
            }
        }
        for (int k = 0; k < 11; k++) {
            double e = fabs((double)fa[k][i] - fb[k][i]) / scale[k];
            if (!(e <= worst)) {
                worst = isnan(e) ? INFINITY : e;
                snprintf(where, len, "particle %d (material %d) %s: fast %.9g, reference %.9g", i, p->mat[i], name[k],
                         (double)fa[k][i], (double)fb[k][i]);
            }
        }
    }
    return worst;
}

/* Step `fast` substep by substep, each against the reference from the same
 * state; edit(k) may change the world before substep k. Returns the worst
 * disagreement seen. */
static double compare_run(mpmWorld *fast, mpmWorld *ref, int substeps, void (*edit)(mpmWorld *, int)) {
    double worst = 0.0;
    char where[256] = "";
    for (int k = 0; k < substeps; k++) {
        if (edit) edit(fast, k);
        copy_state(ref, fast);
        sort_by_block(ref);
        fast->drift = MPM_ORDER_INVALID; /* sort first, as the reference order assumes */
        float h = mpm_world_stable_substep(fast);
        FAIL_IF(mpm_world_step(fast, h) != 1, "substep %d: %s", k, mpm_world_last_error(fast));
        FAIL_IF(mpm__reference_step(ref, h) != MPM_OK, "reference substep %d failed", k);
        char here[256];
        double d = disagreement(fast, ref, h, here, sizeof here);
        FAIL_IF(!(d <= 1.0), "substep %d (dt %g s): disagreement %.3g x the bound at %s", k, (double)h, d, here);
        if (d > worst) worst = d, memcpy(where, here, sizeof where);
    }
    if (getenv("MPM_TEST_VERBOSE")) printf("  worst at %s\n", where);
    return worst;
}

static void make_pair(mpmWorldDef *d, mpmWorld **a, mpmWorld **b) {
    d->threads = 2;
    FAIL_IF(mpm_world_create(d, a) != MPM_OK, "create");
    FAIL_IF(mpm_world_create(d, b) != MPM_OK, "create");
}

/* Every material, dropped onto the floor and into each other. */
START_TEST(test_reference_all_materials) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = 64;
    d.cell_size = 1.0f / 64.0f;
    d.materials[4] = mpm_material_water();
    d.materials[4].viscosity = 2.0f; /* the viscous fluid stress too */
    mpmWorld *a, *b;
    make_pair(&d, &a, &b);
    mpmWorld *both[2] = {a, b};
    for (int k = 0; k < 2; k++) {
        mpmWorld *w = both[k];
        FAIL_IF(mpm_particles_fill_rect(w, MPM_WATER, 0.05f, 0.05f, 0.3f, 0.4f, 4, 0.5f, 0, 1) <= 0, "fill");
        FAIL_IF(mpm_particles_fill_rect(w, MPM_SAND, 0.6f, 0.05f, 0.9f, 0.3f, 4, -0.5f, -1, 2) <= 0, "fill");
        FAIL_IF(mpm_particles_fill_circle(w, MPM_JELLY, 0.4f, 0.6f, 0.1f, 4, 0, -2, 3) <= 0, "fill");
        FAIL_IF(mpm_particles_fill_circle(w, MPM_SNOW, 0.7f, 0.6f, 0.1f, 4, 0, -3, 4) <= 0, "fill");
        FAIL_IF(mpm_particles_fill_rect(w, 4, 0.1f, 0.7f, 0.25f, 0.85f, 4, 1, 0, 5) <= 0, "fill");
    }
    double worst = compare_run(a, b, test_loops(300, 60), NULL);
    printf("reference, all materials: worst disagreement %.3g of the bound\n", worst);
    ck_assert(worst <= 1.0);
    mpm_world_destroy(a);
    mpm_world_destroy(b);
}
END_TEST

static void erase_at(mpmWorld *w, int k) {
    if (k == 40) FAIL_IF(mpm_particles_erase_circle(w, 0.5f, 0.15f, 0.08f, MPM_MASK_ALL) <= 0, "erase");
    if (k == 80) FAIL_IF(mpm_solid_set_rect(w, 0.3f, 0.0f, 0.36f, 0.3f, 0, MPM_SOLID_ANY) <= 0, "clear");
}

/* Solids, an erase and a solid edit mid-run, under each boundary mode. */
static void solids_run(mpmBoundary mode, float friction) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = 64;
    d.cell_size = 1.0f / 64.0f;
    d.boundary = mode;
    d.friction = friction;
    mpmWorld *a, *b;
    make_pair(&d, &a, &b);
    mpmWorld *both[2] = {a, b};
    for (int k = 0; k < 2; k++) {
        mpmWorld *w = both[k];
        FAIL_IF(mpm_solid_set_rect(w, 0.3f, 0.0f, 0.36f, 0.3f, 1, MPM_SOLID_ANY) <= 0, "solid");
        FAIL_IF(mpm_solid_set_circle(w, 0.7f, 0.45f, 0.06f, 2, MPM_SOLID_ANY) <= 0, "solid");
        FAIL_IF(mpm_particles_fill_rect(w, MPM_WATER, 0.05f, 0.05f, 0.28f, 0.5f, 4, 1.5f, 0, 1) <= 0, "fill");
        FAIL_IF(mpm_particles_fill_rect(w, MPM_SAND, 0.4f, 0.05f, 0.6f, 0.35f, 4, 0, 0, 2) <= 0, "fill");
        FAIL_IF(mpm_particles_fill_rect(w, MPM_JELLY, 0.6f, 0.6f, 0.8f, 0.75f, 4, 0.5f, -1, 3) <= 0, "fill");
    }
    double worst = compare_run(a, b, test_loops(200, 90), erase_at);
    printf("reference, solids (boundary %d): worst disagreement %.3g of the bound\n", (int)mode, worst);
    ck_assert(worst <= 1.0);
    mpm_world_destroy(a);
    mpm_world_destroy(b);
}

START_TEST(test_reference_solids_separate) { solids_run(MPM_BOUNDARY_SEPARATE, 0.3f); }
END_TEST
START_TEST(test_reference_solids_slip) { solids_run(MPM_BOUNDARY_SLIP, 0.0f); }
END_TEST
START_TEST(test_reference_solids_sticky) { solids_run(MPM_BOUNDARY_STICKY, 0.0f); }
END_TEST

void add_reference_tests(Suite *s) {
    TCase *tc = tcase_create("reference");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, test_reference_all_materials);
    tcase_add_test(tc, test_reference_solids_separate);
    tcase_add_test(tc, test_reference_solids_slip);
    tcase_add_test(tc, test_reference_solids_sticky);
    suite_add_tcase(s, tc);
}
