/* libmpm benchmark, through the public API only.
 *
 *   build/bench [-r runs] [-t t1,t2,...] [-s scene,...] [-l level] [-o out.csv] [-p]
 *
 * -p: instead, the machine's own two-core ceiling for each scene: one
 * single-threaded world alone against two single-threaded worlds stepped at the
 * same time from two threads (no sharing at all between them), runs
 * interleaved; prints their combined throughput over the lone one's, and (on
 * Linux) the lone world's throughput pinned to CPU 0 and to CPU 1: on a
 * shared virtual machine the two cores need not be equally fast, and a
 * 2-thread speedup cannot exceed (cpu0 + cpu1) / max(cpu0, cpu1).
 *
 * Scenes:
 *   water128  the mpm88 scene: 8192 water particles in a square block
 *             [0.2, 0.6]^2 falling at (0, -1) m/s, 128x128 cells of 1/128 m
 *   water256  the same with 32768 particles on 256x256 cells of 1/256 m
 *   mixed     mpm99-like: water, jelly and snow blocks (3000 each) plus a
 *             3000-particle sand block, 128x128
 *   sparse    water128 placed in the corner of a 1024x1024 domain (same cells,
 *             same particles); compared against water128
 *   game      a large TaiCro level (bench/flood.level by default), with the
 *             game's materials, after the scene has settled: most sand at rest
 *   settled   matter at rest: 59944 sand particles in a layer across a basin
 *             of 256x128 cells of 1/128 m with 20320 water particles on it,
 *             settled for 8 s, and a thin trickle of water (8 particles a
 *             frame) poured in on the left
 *
 * Every scene runs with sleeping blocks on and off (mpm_world_set_sleep),
 * interleaved, each warmed up in its own mode (the settled scene: both from
 * the same settled state); the table gives the time with sleep on over off. A library without sleep (MPM_HAS_SLEEP
 * undefined: an older revision under make bench-pair) runs with it off only.
 *
 * Every measurement starts from a fresh world, warms up, then times a fixed
 * number of steps with omp_get_wtime; the reported figure is the median of the
 * runs. Throughput is particles x substeps / wall time (M particle-substeps/s).
 * The final state hash of every run is compared across thread counts: the
 * library promises bit-identical results for any thread count.
 * On a shared machine wall time suffers from other load; the process CPU time
 * (CLOCK_PROCESS_CPUTIME_ID, all threads, spin-waits included) is reported as
 * well, and the fastest run ("best"): a 1-thread CPU figure is load-independent.
 */
#define _GNU_SOURCE /* clock_gettime; sched_setaffinity for -p */
#include "mpm.h"
#include "play.h" /* the game scene: game/level.h, game/play.h */

#ifdef __linux__
#include <sched.h>
#endif

#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_RUNS 31
#define MAX_THREADS 8
#ifdef MPM_HAS_SLEEP
#define SLEEP_FIRST 0 /* sleep modes run: on (0) and off (1) */
#else
#define SLEEP_FIRST 1 /* off only */
#endif

typedef struct Scene {
    const char *name;
    const char *what;
    int (*build)(mpmWorld **w, int threads, const char *level);
    float frame_dt;   /* seconds per step call */
    int warm_frames;  /* untimed steps first */
    int frames;       /* timed steps */
    void (*frame)(mpmWorld *w, int f); /* what the scene does before frame f (or NULL) */
} Scene;

/* ---- small helpers ---------------------------------------------------------- */

static uint32_t rng_next(uint32_t *s) {
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return *s;
}
static float rng_unit(uint32_t *s) { return (float)(rng_next(s) >> 8) * (1.0f / 16777216.0f); }

static int check(int rc, const char *what, mpmWorld *w) {
    if (rc < 0) {
        fprintf(stderr, "bench: %s failed: %s (%s)\n", what, mpm_status_string(rc), w ? mpm_world_last_error(w) : "");
        exit(1);
    }
    return rc;
}

static mpmWorld *create(const mpmWorldDef *d) {
    mpmWorld *w = NULL;
    check(mpm_world_create(d, &w), "mpm_world_create", NULL);
    return w;
}

/* A uniformly random square block of n particles, like mpm88's init(). */
static void add_block(mpmWorld *w, int material, int n, float x0, float y0, float side, float vx, float vy,
                      uint32_t seed) {
    float *xy = malloc(sizeof(float) * 2 * (size_t)n), *v = malloc(sizeof(float) * 2 * (size_t)n);
    if (!xy || !v) {
        fprintf(stderr, "bench: out of memory\n");
        exit(1);
    }
    uint32_t s = seed ? seed : 1;
    for (int i = 0; i < n; i++) {
        xy[2 * i] = x0 + side * rng_unit(&s);
        xy[2 * i + 1] = y0 + side * rng_unit(&s);
        v[2 * i] = vx;
        v[2 * i + 1] = vy;
    }
    check(mpm_particles_add(w, material, n, xy, v), "mpm_particles_add", w);
    free(xy);
    free(v);
}

/* ---- scenes ------------------------------------------------------------------ */

/* mpm88: 8192 particles per 128^2 cells in [0.2, 0.6]^2 of a unit domain. The
 * block is given in cells so that the sparse scene keeps the very same cells. */
static int build_water(mpmWorld **out, int threads, int cells, int domain, int n) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = domain;
    d.cell_size = 1.0f / (float)cells;
    d.capacity = n;
    d.threads = threads;
    mpmWorld *w = create(&d);
    add_block(w, MPM_WATER, n, 0.2f, 0.2f, 0.4f, 0.0f, -1.0f, 0x1234567u);
    *out = w;
    return n;
}
static int build_water128(mpmWorld **w, int t, const char *l) { (void)l; return build_water(w, t, 128, 128, 8192); }
static int build_water256(mpmWorld **w, int t, const char *l) { (void)l; return build_water(w, t, 256, 256, 32768); }
static int build_sparse(mpmWorld **w, int t, const char *l) { (void)l; return build_water(w, t, 128, 1024, 8192); }

/* mpm99's three blocks (water low, jelly above, snow on top) plus sand at the left. */
static int build_mixed(mpmWorld **out, int threads, const char *level) {
    (void)level;
    mpmWorldDef d = mpm_world_default();
    d.capacity = 12000;
    d.threads = threads;
    mpmWorld *w = create(&d);
    add_block(w, MPM_WATER, 3000, 0.30f, 0.05f, 0.2f, 0.0f, 0.0f, 11u);
    add_block(w, MPM_JELLY, 3000, 0.40f, 0.37f, 0.2f, 0.0f, 0.0f, 12u);
    add_block(w, MPM_SNOW, 3000, 0.50f, 0.69f, 0.2f, 0.0f, 0.0f, 13u);
    add_block(w, MPM_SAND, 3000, 0.05f, 0.05f, 0.2f, 0.0f, 0.0f, 14u);
    *out = w;
    return 12000;
}

/* The game: a TaiCro level read by the game's own loader (game/level.c) and
 * turned into the world the game starts it with (play_world_create, game/play.c:
 * the game's grid, gravity, CFL number, wall friction, materials, terrain and
 * particles), so the scene follows the game when either changes. */
static int build_game(mpmWorld **out, int threads, const char *path) {
    Level lvl;
    char err[256];
    uint32_t rng;
    if (level_load(path, &lvl, err, sizeof err) != 0) {
        fprintf(stderr, "bench: %s\n", err);
        return -1;
    }
    if (play_world_create(&lvl, threads, out, &rng, err, sizeof err) != 0) {
        fprintf(stderr, "bench: %s\n", err);
        exit(1);
    }
    return check(mpm_particles_count(*out, MPM_MASK_ALL), "mpm_particles_count", *out);
}

/* Matter at rest: a sand layer wall to wall across the basin, water on it. */
static int build_settled(mpmWorld **out, int threads, const char *level) {
    (void)level;
    mpmWorldDef d = mpm_world_default();
    d.grid_width = 256;
    d.grid_height = 128;
    d.cell_size = 1.0f / 128.0f;
    d.capacity = 90000;
    d.friction = 0.6f;
    d.threads = threads;
    mpmWorld *w = create(&d);
    const float dx = d.cell_size;
    /* 254 x 59 cells of sand and 254 x 20 of water, 4 a cell: 59944 and 20320 */
    check(mpm_particles_fill_rect(w, MPM_SAND, dx, dx, 255.0f * dx, 60.0f * dx, 4, 0.0f, 0.0f, 21u), "mpm_particles_fill_rect", w);
    check(mpm_particles_fill_rect(w, MPM_WATER, dx, 60.0f * dx, 255.0f * dx, 80.0f * dx, 4, 0.0f, 0.0f, 22u), "mpm_particles_fill_rect", w);
    *out = w;
    return check(mpm_particles_count(w, MPM_MASK_ALL), "mpm_particles_count", w);
}

/* The trickle: 8 water particles a frame into the basin's left end. */
static void settled_frame(mpmWorld *w, int f) {
    float xy[16], v[16];
    for (int k = 0; k < 8; k++) {
        xy[2 * k] = 0.05f + 0.004f * (float)k;
        xy[2 * k + 1] = 0.8f;
        v[2 * k] = 0.0f;
        v[2 * k + 1] = -1.0f;
    }
    (void)f;
    check(mpm_particles_add(w, MPM_WATER, 8, xy, v), "mpm_particles_add", w);
}

static const Scene scenes[] = {
    {"water128", "mpm88 water, 8192 p, 128^2", build_water128, 1.0f / 60.0f, 3, 12, NULL},
    {"water256", "mpm88 water, 32768 p, 256^2", build_water256, 1.0f / 60.0f, 2, 3, NULL},
    {"mixed", "water+jelly+snow+sand, 12000 p, 128^2", build_mixed, 1.0f / 60.0f, 3, 8, NULL},
    {"sparse", "water128 in a 1024^2 domain", build_sparse, 1.0f / 60.0f, 3, 12, NULL},
    {"game", "largest game level, settled", build_game, 1.0f / 60.0f, 90, 60, NULL},
    {"settled", "sand and water at rest, a trickle", build_settled, 1.0f / 60.0f, 480, 60, settled_frame},
};
#define NSCENES ((int)(sizeof scenes / sizeof scenes[0]))

/* ---- measurement --------------------------------------------------------------- */

/* A scene's world for a run of the given threads, warmed up, with sleep on or
 * off: built and warmed in the run's own mode, except the settled scene,
 * whose long settling (with sleep on) is done once per process and kept as a
 * snapshot that every run restores, so both modes start from the same state.
 * Returns the particle count, or -1 if the scene cannot be built. */
static int prepare(const Scene *sc, int threads, int sleep, const char *level, mpmWorld **out) {
#ifdef MPM_HAS_SLEEP
    static void *snap[8];
    static size_t snap_bytes[8];
    const int k = (int)(sc - scenes);
    if (sc->build == build_settled && k < 8) {
        if (!snap[k]) {
            mpmWorld *w = NULL;
            if (sc->build(&w, threads, level) < 0) return -1;
            for (int f = 0; f < sc->warm_frames; f++) check(mpm_world_step(w, sc->frame_dt), "mpm_world_step", w);
            snap_bytes[k] = mpm_world_snapshot_size(w);
            snap[k] = malloc(snap_bytes[k]);
            if (!snap[k]) exit(1);
            check(mpm_world_snapshot(w, snap[k], snap_bytes[k]), "mpm_world_snapshot", w);
            mpm_world_destroy(w);
        }
        check(mpm_world_create_from_snapshot(snap[k], snap_bytes[k], out), "mpm_world_create_from_snapshot", NULL);
        check(mpm_world_set_threads(*out, threads), "mpm_world_set_threads", *out);
        check(mpm_world_set_sleep(*out, sleep), "mpm_world_set_sleep", *out);
        return check(mpm_particles_count(*out, MPM_MASK_ALL), "mpm_particles_count", *out);
    }
#endif
    int n = sc->build(out, threads, level);
    if (n < 0) return -1;
#ifdef MPM_HAS_SLEEP
    check(mpm_world_set_sleep(*out, sleep), "mpm_world_set_sleep", *out);
#else
    (void)sleep;
#endif
    for (int f = 0; f < sc->warm_frames; f++) check(mpm_world_step(*out, sc->frame_dt), "mpm_world_step", *out);
    return n;
}

/* One timed frame f of a scene. */
static void frame(const Scene *sc, mpmWorld *w, int f) {
    if (sc->frame) sc->frame(w, f);
    check(mpm_world_step(w, sc->frame_dt), "mpm_world_step", w);
}

typedef struct Result {
    int ok, particles;
    double seconds;      /* median wall time of the timed steps */
    double best;         /* fastest run, wall */
    double cpu;          /* median process CPU time of the timed steps */
    long long substeps;  /* substeps in the timed steps */
    uint64_t hash;       /* final state hash (same for every run) */
    int hash_stable;     /* every run ended in the same state */
    int sleeping;        /* particles asleep at the end */
} Result;

/* A result's work, M particle-substeps. */
static double result_work(const Result *r) { return (double)r->particles * (double)r->substeps * 1e-6; }

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* sorts v */
static double median(double *v, int n) {
    qsort(v, (size_t)n, sizeof v[0], cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static double cpu_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One run: a fresh world, warm-up, then the timed steps, with sleep on or
 * off. Returns 0 if the scene cannot be built. */
static int run_once(const Scene *sc, int threads, int sleep, const char *level, double *wall, double *cpu, Result *r, int first) {
    mpmWorld *w = NULL;
    int n = prepare(sc, threads, sleep, level, &w);
    if (n < 0) return 0;
    mpmStats st;
    mpm_world_get_stats(w, &st);
    long long s0 = st.total_substeps;
    double c0 = cpu_seconds(), t0 = omp_get_wtime();
    for (int f = 0; f < sc->frames; f++) frame(sc, w, f);
    *wall = omp_get_wtime() - t0;
    *cpu = cpu_seconds() - c0;
    mpm_world_get_stats(w, &st);
    uint64_t h = mpm_world_hash(w);
    if (first) {
        r->hash = h;
        r->hash_stable = 1;
    } else if (h != r->hash) {
        r->hash_stable = 0;
    }
    r->substeps = st.total_substeps - s0;
    r->particles = n;
#ifdef MPM_HAS_SLEEP
    r->sleeping = st.sleeping_count;
#endif
    mpm_world_destroy(w);
    return 1;
}

/* Every thread count's and sleep mode's runs of one scene, interleaved (run k
 * at each thread count with sleep on and off, then run k+1): a slow spell of a
 * shared machine then hits them alike. Result q*2 + z is thread count q with
 * sleep on (z = 0) or off (z = 1); speedup[q] = the median over the runs of
 * the run's 1st-count time / its q-th-count time (sleep off, or on where the
 * library has no sleep); on_off[q] = the median of time on / time off. */
static void measure(const Scene *sc, const int *threads, int nthreads, int runs, const char *level, Result *res,
                    double *speedup, double *on_off) {
    static double t[2 * MAX_THREADS][MAX_RUNS], c[2 * MAX_THREADS][MAX_RUNS];
    double ratio[MAX_RUNS];
    memset(res, 0, sizeof(Result) * 2 * (size_t)nthreads);
    for (int k = 0; k < runs; k++)
        for (int q = 0; q < nthreads; q++)
            for (int z = SLEEP_FIRST; z < 2; z++)
                if (!run_once(sc, threads[q], z == 0, level, &t[2 * q + z][k], &c[2 * q + z][k], &res[2 * q + z], k == 0)) return;
    for (int q = 0; q < nthreads; q++) {
        for (int k = 0; k < runs; k++) ratio[k] = t[1][k] / t[2 * q + 1][k];
        speedup[q] = median(ratio, runs);
        on_off[q] = -1.0;
        if (SLEEP_FIRST == 0) {
            for (int k = 0; k < runs; k++) ratio[k] = t[2 * q][k] / t[2 * q + 1][k];
            on_off[q] = median(ratio, runs);
        }
        for (int z = SLEEP_FIRST; z < 2; z++) {
            Result *r = &res[2 * q + z];
            r->seconds = median(t[2 * q + z], runs);
            r->best = t[2 * q + z][0]; /* median() sorted it */
            r->cpu = median(c[2 * q + z], runs);
            r->ok = 1;
        }
    }
}

/* ---- main ----------------------------------------------------------------------- */

static int wanted(const char *list, const char *name) {
    if (!list) return 1;
    size_t n = strlen(name);
    for (const char *p = list; *p;) {
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (len == n && strncmp(p, name, n) == 0) return 1;
        if (!e) break;
        p = e + 1;
    }
    return 0;
}

/* Two single-threaded worlds of one scene stepped at once, one per thread,
 * timed together after both warmed up: their combined throughput, Mpss. */
static double pair_once(const Scene *sc, const char *level) {
    double work[2] = {0.0, 0.0}, t[2] = {0.0, 0.0};
#pragma omp parallel num_threads(2)
    {
        int me = omp_get_thread_num();
        mpmWorld *w = NULL;
        int n;
#pragma omp critical(bench_prepare)
        n = prepare(sc, 1, 0, level, &w);
#pragma omp barrier
        if (n >= 0) {
            mpmStats st;
            mpm_world_get_stats(w, &st);
            long long s0 = st.total_substeps;
            double t0 = omp_get_wtime();
            for (int f = 0; f < sc->frames; f++) frame(sc, w, f);
            t[me] = omp_get_wtime() - t0;
            mpm_world_get_stats(w, &st);
            work[me] = (double)n * (double)(st.total_substeps - s0) * 1e-6;
            mpm_world_destroy(w);
        }
    }
    double wall = t[0] > t[1] ? t[0] : t[1];
    return wall > 0.0 ? (work[0] + work[1]) / wall : 0.0;
}

/* One run of a scene's 1-thread world with the calling thread pinned to cpu
 * (Linux; elsewhere, or if pinning fails, returns 0). Mpss. */
static double pinned_once(const Scene *sc, const char *level, int cpu, Result *r) {
#ifdef __linux__
    cpu_set_t old, one;
    if (sched_getaffinity(0, sizeof old, &old) != 0) return 0.0;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) return 0.0;
    double wall = 0.0, cpus = 0.0;
    int ok = run_once(sc, 1, 0, level, &wall, &cpus, r, 0);
    sched_setaffinity(0, sizeof old, &old);
    return ok && wall > 0.0 ? result_work(r) / wall : 0.0;
#else
    (void)sc; (void)level; (void)cpu; (void)r;
    return 0.0;
#endif
}

static void pair_ceiling(const char *only, int runs, const char *level) {
    printf("two-core ceiling: one 1-thread world alone vs two 1-thread worlds at once (median of %d interleaved runs);\n"
           "cpu0, cpu1: the lone world pinned to each core\n\n", runs);
    printf("%-9s %12s %14s %8s %10s %10s\n", "scene", "alone Mpss", "two, sum Mpss", "ratio", "cpu0 Mpss", "cpu1 Mpss");
    for (int s = 0; s < NSCENES; s++) {
        const Scene *sc = &scenes[s];
        if (!wanted(only, sc->name)) continue;
        double one[MAX_RUNS], two[MAX_RUNS], ratio[MAX_RUNS], c0[MAX_RUNS], c1[MAX_RUNS];
        Result r;
        memset(&r, 0, sizeof r);
        int k = 0;
        for (; k < runs; k++) {
            double wall, cpu;
            if (!run_once(sc, 1, 0, level, &wall, &cpu, &r, k == 0)) break;
            one[k] = result_work(&r) / wall;
            two[k] = pair_once(sc, level);
            ratio[k] = two[k] / one[k];
            c0[k] = pinned_once(sc, level, 0, &r);
            c1[k] = pinned_once(sc, level, 1, &r);
        }
        if (k < runs) {
            printf("%-9s skipped (cannot read %s)\n", sc->name, level);
            continue;
        }
        double a = median(one, runs), b = median(two, runs), q = median(ratio, runs);
        printf("%-9s %12.2f %14.2f %7.2fx %10.2f %10.2f\n", sc->name, a, b, q, median(c0, runs), median(c1, runs));
        fflush(stdout);
    }
}

/* The serve mode of bench/pair.py (-S scene -t threads): reads commands on
 * stdin, one per line, and answers each on stdout: "new" builds a fresh world
 * of the scene and steps its untimed frames ("ok"); "frame" steps one timed
 * frame and prints its wall time in seconds; "hash" prints the state hash;
 * end of input exits. Two builds serving the same scene can then be stepped
 * frame by frame in turn, so both see the same spell of a shared machine. */
static int serve(const Scene *sc, int threads, int sleep, const char *level) {
    mpmWorld *w = NULL;
    char line[64];
    int f = 0;
    while (fgets(line, sizeof line, stdin)) {
        if (!strncmp(line, "new", 3)) {
            mpm_world_destroy(w);
            w = NULL;
            if (prepare(sc, threads, sleep, level, &w) < 0) return 1;
            f = 0;
            printf("ok\n");
        } else if (!strncmp(line, "frame", 5) && w) {
            double t0 = omp_get_wtime();
            frame(sc, w, f++);
            printf("%.9f\n", omp_get_wtime() - t0);
        } else if (!strncmp(line, "hash", 4) && w) {
            printf("%016llx\n", (unsigned long long)mpm_world_hash(w));
        } else {
            fprintf(stderr, "bench: serve: unknown command or no world: %s", line);
            return 2;
        }
        fflush(stdout);
    }
    mpm_world_destroy(w);
    return 0;
}

int main(int argc, char **argv) {
    int runs = 7, nthreads = 2, threads[MAX_THREADS] = {1, 2}, pair = 0;
    const char *only = NULL, *level = "bench/flood.level", *csv = "build/bench.csv", *served = NULL;
    int serve_sleep = 0;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "-r") && a + 1 < argc) runs = atoi(argv[++a]);
        else if (!strcmp(argv[a], "-s") && a + 1 < argc) only = argv[++a];
        else if (!strcmp(argv[a], "-l") && a + 1 < argc) level = argv[++a];
        else if (!strcmp(argv[a], "-o") && a + 1 < argc) csv = argv[++a];
        else if (!strcmp(argv[a], "-p")) pair = 1;
        else if (!strcmp(argv[a], "-S") && a + 1 < argc) served = argv[++a];
        else if (!strcmp(argv[a], "-z") && a + 1 < argc) serve_sleep = atoi(argv[++a]) != 0;
        else if (!strcmp(argv[a], "-t") && a + 1 < argc) {
            nthreads = 0;
            for (char *p = argv[++a]; *p && nthreads < MAX_THREADS;) {
                threads[nthreads++] = (int)strtol(p, &p, 10);
                if (*p == ',') p++;
                else break;
            }
        } else {
            fprintf(stderr, "usage: %s [-r runs] [-t 1,2] [-s water128,water256,mixed,sparse,game,settled] [-l level] [-o csv] [-p] [-S scene [-z 0|1]]\n",
                    argv[0]);
            return 2;
        }
    }
    if (runs < 1) runs = 1;
    if (runs > MAX_RUNS) runs = MAX_RUNS;
    if (nthreads < 1) return 2;
    if (served) {
        for (int k = 0; k < NSCENES; k++)
            if (!strcmp(scenes[k].name, served)) return serve(&scenes[k], threads[0], SLEEP_FIRST == 0 && serve_sleep, level);
        fprintf(stderr, "bench: no scene %s\n", served);
        return 2;
    }
    if (pair) {
        printf("libmpm %s benchmark (OpenMP max %d, %d procs)\n", mpm_version(), omp_get_max_threads(), omp_get_num_procs());
        pair_ceiling(only, runs, level);
        return 0;
    }

    printf("libmpm %s benchmark: median of %d runs, threads", mpm_version(), runs);
    for (int k = 0; k < nthreads; k++) printf(" %d", threads[k]);
    printf(" (OpenMP max %d, %d procs)\n\n", omp_get_max_threads(), omp_get_num_procs());
    printf("%-9s %6s %3s %5s %8s %9s %8s %8s %8s %8s %7s %7s %5s  %s\n", "scene", "parts", "thr", "sleep", "substeps",
           "ms/frame", "wall s", "Mpss", "best", "cpu", "speedup", "on/off", "det", "notes");
    printf("%-9s %6s %3s %5s %8s %9s %8s %8s %8s %8s %7s %7s %5s\n", "", "", "", "", "", "(median)", "(median)", "(median)",
           "Mpss", "Mpss/cpu", "(wall)", "(time)", "");

    FILE *out = fopen(csv, "w");
    if (out)
        fprintf(out, "scene,particles,threads,substeps,frames,seconds,ms_per_frame,mpss,best_mpss,cpu_seconds,mpss_per_cpu,"
                     "speedup,same_hash_all_threads,note,hash,sleep,sleep_on_off\n");
    else fprintf(stderr, "bench: cannot write %s; table only\n", csv);

    double water128_s[MAX_THREADS] = {0};
    /* what the verdict needs, at the 2-thread entry of -t (if any) */
    int two = -1, one = -1;
    for (int k = 0; k < nthreads; k++) {
        if (threads[k] == 2 && two < 0) two = k;
        if (threads[k] == 1 && one < 0) one = k;
    }
    double t_on_off[NSCENES], t_speedup[NSCENES], t_sparse = -1.0;
    int t_have[NSCENES] = {0};
    int failed = 0;
    for (int s = 0; s < NSCENES; s++) {
        const Scene *sc = &scenes[s];
        if (!wanted(only, sc->name)) continue;
        Result res[2 * MAX_THREADS];
        double speedup[MAX_THREADS], on_off[MAX_THREADS];
        measure(sc, threads, nthreads, runs, level, res, speedup, on_off);
        if (!res[1].ok) {
            printf("%-9s skipped (cannot read %s)\n", sc->name, level);
            continue;
        }
        int det[2] = {1, 1}; /* per sleep mode: the same state at every thread count */
        for (int z = SLEEP_FIRST; z < 2; z++)
            for (int k = 0; k < nthreads; k++) det[z] &= res[2 * k + z].hash_stable && res[2 * k + z].hash == res[z].hash;
        failed |= !det[0] || !det[1];
        for (int k = 0; k < nthreads; k++) {
            for (int z = SLEEP_FIRST; z < 2; z++) {
                const Result *r = &res[2 * k + z];
                double work = result_work(r), mpss = work / r->seconds;
                double msf = 1e3 * r->seconds / sc->frames;
                double best = work / r->best, percpu = work / r->cpu;
                double sp = z == 1 ? speedup[k] : -1.0, oo = z == 0 ? on_off[k] : -1.0;
                char note[96] = "", sps[16] = "", oos[16] = "";
                if (z == 1 && !strcmp(sc->name, "water128")) water128_s[k] = r->seconds;
                if (z == 1 && !strcmp(sc->name, "sparse") && water128_s[k] > 0.0)
                    snprintf(note, sizeof note, "%.2fx the time of water128", r->seconds / water128_s[k]);
                if (z == 0) snprintf(note, sizeof note, "%d asleep at the end", r->sleeping);
                if (sp > 0.0) snprintf(sps, sizeof sps, "%.2fx", sp);
                if (oo > 0.0) snprintf(oos, sizeof oos, "%.3f", oo);
                if (k == two && z == 1) {
                    t_have[s] = 1;
                    t_on_off[s] = on_off[k];
                    t_speedup[s] = one == 0 ? sp : -1.0;
                    if (!strcmp(sc->name, "sparse") && water128_s[k] > 0.0) t_sparse = r->seconds / water128_s[k];
                }
                printf("%-9s %6d %3d %5s %8lld %9.2f %8.3f %8.2f %8.2f %8.2f %7s %7s %5s  %s\n", sc->name, r->particles,
                       threads[k], z ? "off" : "on", r->substeps, msf, r->seconds, mpss, best, percpu, sps, oos,
                       det[z] ? "same" : "DIFF", note);
                if (out)
                    fprintf(out, "%s,%d,%d,%lld,%d,%.6f,%.4f,%.4f,%.4f,%.6f,%.4f,%.4f,%d,%s,%016llx,%s,%.4f\n", sc->name,
                            r->particles, threads[k], r->substeps, sc->frames, r->seconds, msf, mpss, best, r->cpu, percpu,
                            sp, det[z], note, (unsigned long long)r->hash, z ? "off" : "on", oo);
            }
        }
        fflush(stdout);
    }
    if (two >= 0) {
        /* the targets, as ratios of this run's 2-thread medians (they hold on any host) */
        printf("\ntargets, 2 threads (ratios of this run's medians):\n");
        int met = 0, all = 0;
        for (int q = 0; q < NSCENES; q++) {
            if (!t_have[q]) continue;
            const char *nm = scenes[q].name;
            char what[80], got[32];
            int ok;
            double limit = !strcmp(nm, "settled") ? 0.2 : !strcmp(nm, "game") ? 0.5
                         : (!strcmp(nm, "water128") || !strcmp(nm, "water256")) ? 1.03 : -1.0;
            if (limit > 0.0 && t_on_off[q] > 0.0) {
                snprintf(what, sizeof what, "%s time with sleep on / off <= %.2f", nm, limit);
                snprintf(got, sizeof got, "%.3f", t_on_off[q]);
                ok = t_on_off[q] <= limit;
                printf("  %-46s %10s  %s\n", what, got, ok ? "met" : "NOT MET");
                met += ok;
                all++;
            }
            if (!strcmp(nm, "sparse") && t_sparse > 0.0) {
                snprintf(what, sizeof what, "sparse <= 1.3x the time of water128");
                snprintf(got, sizeof got, "%.2fx", t_sparse);
                ok = t_sparse <= 1.3;
                printf("  %-46s %10s  %s\n", what, got, ok ? "met" : "NOT MET");
                met += ok;
                all++;
            }
            if (t_speedup[q] > 0.0)
                printf("  %-46s %10.2fx  (against the two-core ceiling: build/bench -p)\n", "speedup 1 -> 2 threads", t_speedup[q]);
        }
        printf("  %d of %d met\n", met, all);
    }
    if (out) {
        fclose(out);
        printf("\nwrote %s\n", csv);
    }
    if (failed) {
        fprintf(stderr, "bench: final state differs between thread counts or runs\n");
        return 1;
    }
    return 0;
}
