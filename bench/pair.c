/* bench/pair.c - paired A/B timing of two builds of libmpm (or of one build at
 * two thread counts), frame by frame.
 *
 *   build/pair A.so B.so threadsA threadsB rounds [domain | mixed]
 *
 * Loads both shared libraries side by side (dlopen, RTLD_LOCAL) and steps the
 * water128 scene of bench.c (8192 water particles in [0.2, 0.6]^2, v = (0, -1)
 * m/s, cells of 1/128 m; domain cells per side, default 128), or with "mixed"
 * bench.c's mixed scene (water, jelly, snow and sand blocks of 3000), in one
 * world of each, alternating: one 1/60 s frame of A, one of B, and so on. Each round is
 * a fresh pair of worlds, 3 untimed frames, then 12 timed frames each. Prints
 * A's time over B's, as the ratio of the sums and as the median (and
 * quartiles) of the per-frame ratios.
 *
 * Why: on a shared machine the speed drifts from second to second, and two
 * builds timed in separate runs (as bench.c's runs are) differ by that drift
 * as much as by their code. Alternating frames puts both under the same spell
 * within milliseconds, which resolves differences of about half a per cent
 * in 20 rounds. The order within a pair can bias the ratio by about as much
 * (the build that runs first tends to be slower), so compare both orders
 * (A B, then B A) and take the geometric mean.
 * Linux/POSIX only (dlopen); not part of `make test`. */
#define _POSIX_C_SOURCE 200809L
#include "mpm.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct Lib {
    mpmWorldDef (*world_default)(void);
    int (*world_create)(const mpmWorldDef *, mpmWorld **);
    int (*particles_add)(mpmWorld *, int, int, const float *, const float *);
    int (*world_step)(mpmWorld *, float);
    void (*world_destroy)(mpmWorld *);
} Lib;

/* dlsym returns void *; POSIX guarantees it converts to a function pointer. */
#define LOAD(h, l, name, field)                                        \
    do {                                                               \
        void *f_ = dlsym(h, name);                                     \
        if (!f_) {                                                     \
            fprintf(stderr, "pair: %s has no %s\n", path, name);       \
            return 0;                                                  \
        }                                                              \
        *(void **)&(l)->field = f_;                                    \
    } while (0)

static int load(Lib *l, const char *path) {
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fprintf(stderr, "pair: %s\n", dlerror());
        return 0;
    }
    LOAD(h, l, "mpm_world_default", world_default);
    LOAD(h, l, "mpm_world_create", world_create);
    LOAD(h, l, "mpm_particles_add", particles_add);
    LOAD(h, l, "mpm_world_step", world_step);
    LOAD(h, l, "mpm_world_destroy", world_destroy);
    return 1;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static float rng_unit(unsigned *s) {
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return (float)(*s >> 8) / 16777216.0f;
}

/* A uniformly random square block of n particles of material m (bench.c's add_block). */
static int add_block(const Lib *l, mpmWorld *w, int m, int n, float x0, float y0, float side, float vx, float vy,
                     unsigned s) {
    static float xy[2 * 8192], v[2 * 8192];
    if (n > 8192) return 0;
    for (int i = 0; i < n; i++) {
        xy[2 * i] = x0 + side * rng_unit(&s);
        xy[2 * i + 1] = y0 + side * rng_unit(&s);
        v[2 * i] = vx;
        v[2 * i + 1] = vy;
    }
    return l->particles_add(w, m, n, xy, v) == n; /* returns the count added, or an error */
}

/* water128 (domain cells per side), or with domain 0 bench.c's mixed scene:
 * mpm99's three blocks plus sand at the left, on the default 128^2 cells. */
static mpmWorld *scene(const Lib *l, int threads, int domain) {
    const int mixed = domain == 0;
    mpmWorldDef d = l->world_default();
    if (!mixed) {
        d.grid_width = d.grid_height = domain;
        d.cell_size = 1.0f / 128.0f;
    }
    d.capacity = mixed ? 12000 : 8192;
    d.threads = threads;
    mpmWorld *w = NULL;
    int st = l->world_create(&d, &w);
    if (st != MPM_OK) {
        fprintf(stderr, "pair: mpm_world_create: status %d\n", st);
        return NULL;
    }
    int ok = mixed ? add_block(l, w, MPM_WATER, 3000, 0.30f, 0.05f, 0.2f, 0.0f, 0.0f, 11u) &&
                         add_block(l, w, MPM_JELLY, 3000, 0.40f, 0.37f, 0.2f, 0.0f, 0.0f, 12u) &&
                         add_block(l, w, MPM_SNOW, 3000, 0.50f, 0.69f, 0.2f, 0.0f, 0.0f, 13u) &&
                         add_block(l, w, MPM_SAND, 3000, 0.05f, 0.05f, 0.2f, 0.0f, 0.0f, 14u)
                   : add_block(l, w, MPM_WATER, 8192, 0.2f, 0.2f, 0.4f, 0.0f, -1.0f, 0x1234567u);
    if (!ok) {
        l->world_destroy(w);
        return NULL;
    }
    return w;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: %s A.so B.so threadsA threadsB rounds [domain | mixed]\n", argv[0]);
        return 2;
    }
    Lib a, b;
    if (!load(&a, argv[1]) || !load(&b, argv[2])) return 1;
    int ta = atoi(argv[3]), tb = atoi(argv[4]), rounds = atoi(argv[5]), domain = argc > 6 ? atoi(argv[6]) : 128;
    if (argc > 6 && !strcmp(argv[6], "mixed")) domain = 0; /* scene() builds the mixed scene */
    if (rounds < 1 || (domain != 0 && domain < 128)) {
        fprintf(stderr, "pair: rounds must be >= 1 and domain >= 128 (or mixed)\n");
        return 2;
    }
    enum { WARM = 3, FRAMES = 12 };
    double *ratio = malloc(sizeof(double) * (size_t)rounds * FRAMES), sa = 0.0, sb = 0.0;
    if (!ratio) return 1;
    int k = 0;
    for (int r = 0; r < rounds; r++) {
        mpmWorld *wa = scene(&a, ta, domain), *wb = scene(&b, tb, domain);
        if (!wa || !wb) {
            fprintf(stderr, "pair: cannot build the scene\n");
            return 1;
        }
        for (int f = 0; f < WARM; f++) {
            a.world_step(wa, 1.0f / 60.0f);
            b.world_step(wb, 1.0f / 60.0f);
        }
        for (int f = 0; f < FRAMES; f++) {
            double t0 = now();
            int sta = a.world_step(wa, 1.0f / 60.0f);
            double t1 = now();
            int stb = b.world_step(wb, 1.0f / 60.0f);
            double t2 = now();
            if (sta < 0 || stb < 0) {
                fprintf(stderr, "pair: a step failed (%d, %d)\n", sta, stb);
                return 1;
            }
            sa += t1 - t0;
            sb += t2 - t1;
            ratio[k++] = (t1 - t0) / (t2 - t1);
        }
        a.world_destroy(wa);
        b.world_destroy(wb);
    }
    qsort(ratio, (size_t)k, sizeof(double), cmp);
    printf("A/B time: sum ratio %.4f, median frame ratio %.4f (quartiles %.4f %.4f), %d frames; A %.3f s, B %.3f s\n",
           sa / sb, ratio[k / 2], ratio[k / 4], ratio[3 * k / 4], k, sa, sb);
    free(ratio);
    return 0;
}
