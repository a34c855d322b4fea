/* libmpm stress suite: runner and shared checks. See stress.h.
 *
 *   build/stress            short versions (make test-stress)
 *   build/stress --long     long versions and the soak (make stress)
 *   build/stress NAME...    only the named cases (prefix match)
 *   build/stress --list     list the cases
 *   STRESS_STRICT=1         count the known failures (open library bugs) as failures
 *   STRESS_THREADS=n        threads of worlds whose def says 0
 *
 * Prints one line per case and ends with "N passed, N failed". */
#define _POSIX_C_SOURCE 200809L
#include "stress.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

double stress_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void rng_seed(StressRng *r, uint64_t seed) { r->s = seed * 0x9E3779B97F4A7C15ull + 0x2545F4914F6CDD1Dull; }
float rng_unit(StressRng *r) {
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return (float)((r->s * 0x2545F4914F6CDD1Dull) >> 40) * (1.0f / 16777216.0f);
}
float rng_range(StressRng *r, float a, float b) { return a + (b - a) * rng_unit(r); }

int stress_threads = 1;

mpmWorld *stress_world(const mpmWorldDef *def) {
    mpmWorld *w = NULL;
    mpmWorldDef d = *def;
    if (d.threads == 0) d.threads = stress_threads;
    int st = mpm_world_create(&d, &w);
    if (st != MPM_OK) {
        fprintf(stderr, "  world create failed: %s\n", mpm_status_string(st));
        return NULL;
    }
    return w;
}

static int finite_f(float v) { return isfinite(v) != 0; }

int stress_sane(const mpmWorld *w, double budget, char *why, size_t n) {
    mpmWorldDef d;
    mpm_world_get_def(w, &d);
    mpmStats s;
    mpm_world_get_stats(w, &s);
    int count = s.particle_count;
    if (count != mpm_particles_count(w, MPM_MASK_ALL)) {
        snprintf(why, n, "stats count %d != count %d", count, mpm_particles_count(w, MPM_MASK_ALL));
        return 0;
    }
    if (count == 0) return 1;
    float *x = malloc(sizeof(float) * 2 * (size_t)count), *v = malloc(sizeof(float) * 2 * (size_t)count);
    float *F = malloc(sizeof(float) * 4 * (size_t)count), *J = malloc(sizeof(float) * (size_t)count);
    int ok = 1;
    if (!x || !v || !F || !J) {
        snprintf(why, n, "out of memory in the checker");
        ok = 0;
        goto done;
    }
    if (mpm_particles_get_positions(w, x, count) != count || mpm_particles_get_velocities(w, v, count) != count ||
        mpm_particles_get_deformation(w, F, count) != count || mpm_particles_get_j(w, J, count) != count) {
        snprintf(why, n, "query failed: %s", mpm_world_last_error(w));
        ok = 0;
        goto done;
    }
    float lo = d.cell_size, hix = (float)(d.grid_width - 1) * d.cell_size, hiy = (float)(d.grid_height - 1) * d.cell_size;
    for (int i = 0; i < count && ok; i++) {
        float px = x[2 * i], py = x[2 * i + 1];
        if (!finite_f(px) || !finite_f(py) || !finite_f(v[2 * i]) || !finite_f(v[2 * i + 1])) {
            snprintf(why, n, "particle %d has a non-finite position or velocity", i);
            ok = 0;
        } else if (!finite_f(F[4 * i]) || !finite_f(F[4 * i + 1]) || !finite_f(F[4 * i + 2]) ||
                   !finite_f(F[4 * i + 3]) || !finite_f(J[i])) {
            snprintf(why, n, "particle %d has a non-finite F or J", i);
            ok = 0;
        } else if (!(px >= lo && py >= lo && px < hix && py < hiy)) {
            snprintf(why, n, "particle %d at (%g, %g) is outside the domain interior", i, (double)px, (double)py);
            ok = 0;
        } else if (mpm_solid_get(w, px, py) != 0) {
            snprintf(why, n, "particle %d at (%g, %g) is inside a solid cell (tag %d)", i, (double)px, (double)py,
                     mpm_solid_get(w, px, py));
            ok = 0;
        }
    }
    if (ok && !(isfinite(s.kinetic_energy) && isfinite(s.total_mass) && finite_f(s.max_speed))) {
        snprintf(why, n, "stats not finite (KE %g, mass %g)", s.kinetic_energy, s.total_mass);
        ok = 0;
    }
    if (ok && budget > 0.0 && s.kinetic_energy > budget) {
        snprintf(why, n, "kinetic energy %.4g J/m over the budget %.4g (max speed %.3g m/s)", s.kinetic_energy, budget,
                 (double)s.max_speed);
        ok = 0;
    }
done:
    free(x);
    free(v);
    free(F);
    free(J);
    return ok;
}

double stress_budget(const mpmWorld *w, double extra) {
    mpmWorldDef d;
    mpm_world_get_def(w, &d);
    mpmStats s;
    mpm_world_get_stats(w, &s);
    double g = sqrt((double)d.gravity[0] * d.gravity[0] + (double)d.gravity[1] * d.gravity[1]);
    double L = hypot((double)d.grid_width, (double)d.grid_height) * d.cell_size;
    return 1.25 * (s.kinetic_energy + s.total_mass * g * L) + extra + 1e-9;
}

int stress_run(mpmWorld *w, int frames, float dt, double budget, int *unstable, long long *substeps, char *why,
               size_t n) {
    *unstable = 0;
    *substeps = 0;
    for (int f = 0; f < frames; f++) {
        int r = mpm_world_step(w, dt);
        if (r >= 0) *substeps += r;
        if (r == MPM_ERR_UNSTABLE) {
            mpmStats s;
            mpm_world_get_stats(w, &s);
            *substeps += s.substeps;
            const char *msg = mpm_world_last_error(w);
            if (!msg || !*msg) {
                snprintf(why, n, "frame %d: MPM_ERR_UNSTABLE without a message", f);
                return 0;
            }
            char sub[256];
            if (!stress_sane(w, 0.0, sub, sizeof sub)) {
                snprintf(why, n, "frame %d: MPM_ERR_UNSTABLE (%s) left a bad state: %s", f, msg, sub);
                return 0;
            }
            *unstable = 1;
            snprintf(why, n, "clean MPM_ERR_UNSTABLE at frame %d: %s", f, msg);
            return 1;
        }
        if (r < 0) {
            snprintf(why, n, "frame %d: step returned %s: %s", f, mpm_status_string(r), mpm_world_last_error(w));
            return 0;
        }
        char sub[400];
        if (!stress_sane(w, budget, sub, sizeof sub)) {
            snprintf(why, n, "frame %d: %s", f, sub);
            return 0;
        }
    }
    return 1;
}

int stress_block(mpmWorld *w, int material, float x0, float y0, float x1, float y1, int per_cell, float vx, float vy,
                 float amp, uint64_t seed) {
    mpmWorldDef d;
    mpm_world_get_def(w, &d);
    float dx = d.cell_size;
    int side = (int)ceilf(sqrtf((float)per_cell));
    float h = dx / (float)side;
    int nx = (int)floorf((x1 - x0) / h + 0.5f), ny = (int)floorf((y1 - y0) / h + 0.5f);
    if (nx <= 0 || ny <= 0) return 0;
    float *xy = malloc(sizeof(float) * 2 * (size_t)nx * (size_t)ny), *v = malloc(sizeof(float) * 2 * (size_t)nx * (size_t)ny);
    StressRng r;
    rng_seed(&r, seed);
    int k = 0;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            float px = x0 + ((float)i + rng_range(&r, 0.25f, 0.75f)) * h;
            float py = y0 + ((float)j + rng_range(&r, 0.25f, 0.75f)) * h;
            if (mpm_solid_get(w, px, py) != 0) continue;
            xy[2 * k] = px;
            xy[2 * k + 1] = py;
            v[2 * k] = vx + amp * rng_range(&r, -1.0f, 1.0f);
            v[2 * k + 1] = vy + amp * rng_range(&r, -1.0f, 1.0f);
            k++;
        }
    int st = mpm_particles_add_with_volume(w, material, k, xy, v, h * h);
    free(xy);
    free(v);
    return st;
}

/* ---- runner ------------------------------------------------------------------ */

static const StressCase *const tables[] = {stress_cases_numeric, stress_cases_internal, stress_cases_taichi,
                                           stress_cases_api, stress_cases_soak};

/* Open library bugs these cases expose (docs/RELIABILITY.md). Their failure is
 * printed as KNOWN and not counted unless STRESS_STRICT=1; when one starts to
 * pass, the runner says so and the entry should be removed. */
static const struct {
    const char *name, *bug;
} known[] = {
    {NULL, NULL}, /* none open */
};

static const char *known_bug(const char *name) {
    for (size_t k = 0; k < sizeof known / sizeof known[0]; k++)
        if (known[k].name && strcmp(known[k].name, name) == 0) return known[k].bug;
    return NULL;
}

static int selected(const char *name, int argc, char **argv, int first) {
    if (first >= argc) return 1;
    for (int a = first; a < argc; a++)
        if (strncmp(name, argv[a], strlen(argv[a])) == 0) return 1;
    return 0;
}

int main(int argc, char **argv) {
    int long_mode = 0, first = 1;
    if (argc > 1 && strcmp(argv[1], "--long") == 0) long_mode = 1, first = 2;
    if (argc > first && strcmp(argv[first], "--list") == 0) {
        for (size_t t = 0; t < sizeof tables / sizeof tables[0]; t++)
            for (const StressCase *c = tables[t]; c->name; c++)
                printf("%-26s %s%s\n", c->name, c->what, c->long_only ? " [long only]" : "");
        return 0;
    }
    /* Small scenes step faster on one thread (and a loaded machine makes OpenMP
     * barriers costly); STRESS_THREADS overrides, 0 = OpenMP default. */
    stress_threads = long_mode ? 0 : 1;
    if (getenv("STRESS_THREADS")) stress_threads = atoi(getenv("STRESS_THREADS"));
    printf("libmpm stress suite (%s), libmpm %s, threads %d (0 = OpenMP default)\n", long_mode ? "long" : "short",
           mpm_version(), stress_threads);
    fflush(stdout);
    int passed = 0, failed = 0, nknown = 0;
    int strict = getenv("STRESS_STRICT") && atoi(getenv("STRESS_STRICT")) != 0;
    double t_all = stress_now();
    for (size_t t = 0; t < sizeof tables / sizeof tables[0]; t++)
        for (const StressCase *c = tables[t]; c->name; c++) {
            if (c->long_only && !long_mode) continue;
            if (!selected(c->name, argc, argv, first)) continue;
            StressCtx ctx;
            memset(&ctx, 0, sizeof ctx);
            ctx.long_mode = long_mode;
            double t0 = stress_now(), c0 = cpu_now();
            int ok = c->fn(&ctx);
            double el = stress_now() - t0, cpu = cpu_now() - c0;
            const char *bug = known_bug(c->name);
            const char *tag = ok ? "PASS" : (bug && !strict) ? "KNOWN" : "FAIL";
            printf("%-5s %-26s %7.2f s wall %7.2f s cpu  %s\n", tag, c->name, el, cpu, ctx.detail);
            if (bug && !ok) printf("      known open bug: %s\n", bug);
            if (bug && ok) printf("      %s is marked as a known failure but passed: remove its entry in tests/stress/harness.c\n", c->name);
            fflush(stdout);
            if (ok) passed++;
            else if (bug && !strict) nknown++;
            else failed++;
        }
    printf("total %.1f s wall, %.1f s cpu\n", stress_now() - t_all, cpu_now());
    if (nknown) printf("%d known failures not counted (STRESS_STRICT=1 counts them)\n", nknown);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}

void stress_note(char *notes, size_t n, const char *label, const char *why) {
    size_t len = strlen(notes);
    if (len + 8 >= n) return;
    snprintf(notes + len, n - len, "%s[%s: %s]", len ? " " : "", label, why);
}
