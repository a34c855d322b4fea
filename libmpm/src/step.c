/* The MLS-MPM substep (Hu et al. 2018, "A Moving Least Squares Material Point
 * Method with Displacement Discontinuity and Two-Way Rigid Body Coupling"),
 * in its four stages:
 *
 *   1. p2g_team / p2g_batch      particles to grid: mass, momentum with the affine
 *                                matrix C and the MLS stress term (eq. 29)
 *   2. grid_update_team          momentum to velocity, gravity, solid boundaries
 *   3. g2p_update_batch (first)  grid to particles: velocity and C (APIC, eq. 8-10)
 *   4. g2p_update_batch (rest)   position, F (or J), plasticity, wall contact
 *
 * plus the substep controller mpm_world_step that picks each substep from the
 * CFL bound. Stages 3 and 4 run in one pass over the particles (each particle's
 * update needs only its own g2p result), which saves a sweep of memory.
 *
 * Threads: mpm_world_step opens one OpenMP parallel region for all its
 * substeps. The domain's occupied blocks are split into one contiguous run
 * per thread (partition, balanced on measured time), and every stage works on
 * its thread's run, so data stays in one core's cache; a thread that finishes
 * its run early takes work from the end of another's (next_chunk). Called
 * outside a parallel region the stage functions run on one thread. A substep
 * costs two barriers, after the grid update (no particle moves before every
 * grid velocity is known finite) and after the particle pass (the next
 * substep's length needs every particle's speed). Every thread runs the
 * controller itself on the same inputs, so it needs no `single`; and between
 * the scatter and the grid update, a block waits only for the tiles that
 * cover it. Which thread does what never changes a result: the step is
 * bit-identical for any thread count.
 *
 * Quadratic B-splines; grid node (i, j) sits at the centre of cell (i, j). A
 * particle at x (metres) has base node floor(x/dx - 1) and the 3x3 nodes
 * base + (0..2); its offset to node base+a is (a - fx) dx with
 * fx = x/dx - 0.5 - base in [0.5, 1.5).
 */
#if defined(__unix__) || defined(__APPLE__)
#define _POSIX_C_SOURCE 200112L /* sched_yield, nanosleep */
#include <sched.h>
#include <time.h>
#define MPM_YIELD() sched_yield()
#define MPM_NAP()                                \
    do {                                         \
        struct timespec ts_ = {0, 20000};        \
        nanosleep(&ts_, NULL);                   \
    } while (0)
#else
#define MPM_YIELD() ((void)0)
#define MPM_NAP() ((void)0)
#endif
#include "internal.h"
#include "linalg.h"

#include <float.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MPM_MAX_THREADS_SPLIT 256 /* largest team a step uses */
static int world_threads(const mpmWorld *w) { return w->def.threads > 0 ? w->def.threads : omp_get_max_threads(); }

#if defined(__AVX__)
#include <immintrin.h>
#define MPM_AVX 1
#define MPM_SSE 1
#elif defined(__SSE2__)
#include <emmintrin.h>
#define MPM_SSE 1
#endif

/* One round of a spin-wait: a pause, and after about a thousand rounds
 * (tens of microseconds) a yield, so that a waiter does not hold the core
 * that the thread it waits for needs (more threads than cores, a busy
 * machine). With OMP_WAIT_POLICY=passive (nap set: waiting threads should
 * not use the processor) a 20 us sleep instead: on an oversubscribed machine
 * a yield hands the core to another process for its whole time slice, a
 * short sleep does not; on an idle machine a yield reacts sooner. */
static inline void mpm__spin(int *rounds, int nap) {
    if (++*rounds > 1024) {
        if (nap) MPM_NAP();
        else MPM_YIELD();
        return;
    }
#ifdef MPM_SSE
    _mm_pause();
#endif
}

/* The barrier of the substep loop and the sort, on the team of one step: a
 * generation count that the last thread to arrive bumps, and the others spin
 * on (mpm__spin). GNU OpenMP's barrier makes a futex_wake system call at every
 * barrier, waiters or not, which costs more than spinning on a shared
 * line while the waits are short, as they are between substeps. A thread reads the generation before it arrives, so the last one's reset of
 * the count happens before any thread can arrive at the next barrier. */
typedef struct TeamBarrier {
    unsigned arrived, gen;
    char pad[64 - 2 * sizeof(unsigned)]; /* a line of its own */
} TeamBarrier;

#ifndef MPM_AVX2_TU /* once, in the baseline copy (see internal.h) */
/* Whether OMP_WAIT_POLICY asks for passive waiting (the variable's value is
 * case-insensitive; OpenMP offers no call that reports it). Read when a world
 * is created. */
static int wait_passive(void) {
    const char *v = getenv("OMP_WAIT_POLICY"), *want = "passive";
    if (!v) return 0;
    for (; *want; v++, want++)
        if ((*v | 0x20) != *want) return 0;
    return *v == '\0';
}
#endif

/* ---- step scratch: sparse blocks, tiles, the parallel sort -------------------------
 * The grid is row-major nx*ny nodes, seen as MPM_BLOCK x MPM_BLOCK blocks. After
 * each sort the blocks that hold particles ("occupied") and their 8 neighbours
 * ("active") are listed: a particle drifts less than MAX_DRIFT (3) cells from its
 * block before the next sort and its stencil reaches 1 node further, so every node
 * it can touch lies in the 3x3 blocks around its own. Only active blocks are merged, updated
 * and read; every other node stays zero (a block leaving the active set is zeroed
 * once), so the grid's cost follows the occupied blocks, not the domain.
 *
 * Scatter without atomics: each occupied block owns a private tile of
 * TILE x TILE nodes starting 4 nodes before the block (a particle that has
 * drifted less than 3 cells lies in cells -3 .. 10 of the block, so its stencil
 * in nodes -4 .. 11: the tile exactly; the drift bound is a sum of max |v| dt,
 * an upper bound of any displacement, kept 0.1 cell short of 3). Blocks
 * scatter into their own tiles in parallel; then each active block sums the
 * tiles that cover it, in one fixed order (the 3x3 neighbours, row by row).
 * Every node therefore sums its contributions in an order that does not depend
 * on the threads: the step is bit-identical for any thread count. */
#define MAX_DRIFT 2.9f /* cells a particle may move between sorts (see TILE) */
#define NFLOAT MPM_NFLOAT
#define TILE 16
#define TILE_ORIGIN 4
#define TILE_FLOATS (TILE * TILE * 4)
/* Largest particle speed and wave speed. The wave speed of a particle depends
 * only on its material and, monotonically, on its j field (mpm__wave_speed_j),
 * so its maximum over the particles is reached at the smallest or the largest j
 * of some material: tracking those extremes gives exactly the per-particle max. */
typedef struct Extremes {
    float v2;
    float jlo[MPM_MAX_MATERIALS], jhi[MPM_MAX_MATERIALS];
} Extremes;

/* Thread t's share of the work (see partition): its run of occupied blocks
 * to scatter and whose particles it moves (occ[occ0] up to share[t+1].occ0),
 * and of active blocks to merge and update (active[act0] ..); entry T holds
 * the ends. Each
 * substep the runs are loaded into claim[] and taken in chunks, by the owner
 * from the front and, once a thread has finished its own run, by it from the
 * back of another's (see next_chunk). Each thread writes its own busy times,
 * claims and extremes every substep: a Share per four cache lines. */
enum { PHASE_SCATTER, PHASE_GRID, PHASE_MOVE, PHASES };
typedef struct Share {
    unsigned long long claim[PHASES]; /* this substep's untaken items [front, back), packed */
    double done;         /* model cost of the scatter and particle items this thread has run since the split */
    double busy;         /* seconds it has spent on them */
    double stolen;       /* the part of done it took from others' runs */
    double wpp;          /* the run's model cost per particle (the particle pass's cost of a chunk) */
    int occ0, act0;      /* first occupied and first active block of the run */
    int key;             /* the run's first block key (nkeys if empty) */
    Extremes ext;        /* this thread's speed and J extremes of the last particle pass */
    char pad[256 - 7 * 8 - 3 * sizeof(int) - sizeof(Extremes)];
} Share;
typedef char mpm__share_is_256_bytes[sizeof(Share) == 256 ? 1 : -1];
/* What a tile's last scatter left: the substep (epoch) it holds, and the
 * nodes [box[0], box[1]) x [box[2], box[3]) it touched; the tile is zero
 * outside them. */
typedef struct TileMark {
    unsigned ep;
    uint8_t box[4];
} TileMark;

struct mpmStepScratch {
    TeamBarrier bar;      /* the team's barrier: substep loop and sort (first: calloc aligns it to 16 bytes, and the pad keeps it alone) */
    int nap;              /* OMP_WAIT_POLICY=passive: long waits sleep (mpm__spin) */
    int avx2;             /* mpm_world_step runs the AVX2 copy (MPM_AVX2_VARIANT) */
    int nkeys;
    int *occ;             /* occupied blocks, ascending */
    int nocc;
    int *tile_of;         /* per block: its tile in tiles (the index in occ), or -1 */
    float *tiles;         /* tile_cap tiles of TILE_FLOATS: {m, px, py, mu} per node */
    TileMark *mark;       /* per tile: what its last scatter left (TileMark) */
    unsigned epoch;       /* the last epoch a substep used */
    int tile_cap;
    int nomem;            /* a tile allocation failed: the step reports MPM_ERR_NOMEM */
    int *active;          /* active blocks, ascending */
    int nactive;
    int obox[4];          /* the occupied blocks' bounding box [bx0, bx1) x [by0, by1) */
    int sort_outside;     /* this sort found a particle outside its region */
    uint8_t *flag;        /* per block: bit 0 = active */
    int *sbase;           /* per particle: stencil base node, and its offsets (grid */
    float *sfx, *sfy;     /* units), from this substep's P2G, reused by its G2P */
    float *gvx, *gvy;     /* grid velocity after the grid update, nx*ny (+ 4 padding)
                           * each (valid in active blocks): separate arrays, so a
                           * stencil row of one component is 3 consecutive floats */
    int *hist;            /* hist_threads * nkeys: per-thread histograms of the sort */
    float *whist;         /* the same, of model cost (partition) */
    int hist_threads;
    Share *share;         /* hist_threads + 1: the team's split of the work (partition) */
    int split_for;        /* the team size share was split for (0: none) */
    int since_split;      /* substeps since the last split */
    double *cost;         /* nkeys + 1: running costs of blocks (partition) */
    double *base_occ;     /* nkeys: model cost of each occupied block (partition) */
    /* spare particle arrays: the sort gathers into these and swaps them with w->p's */
    double *x, *y;
    float *f[NFLOAT];
    uint8_t *mat;
};

/* The team's barrier (TeamBarrier) for a team of T threads. */
static void team_barrier(mpmStepScratch *s, int T) {
    TeamBarrier *b = &s->bar;
    unsigned g = __atomic_load_n(&b->gen, __ATOMIC_ACQUIRE);
    if (__atomic_add_fetch(&b->arrived, 1u, __ATOMIC_ACQ_REL) == (unsigned)T) {
        __atomic_store_n(&b->arrived, 0u, __ATOMIC_RELAXED);
        __atomic_store_n(&b->gen, g + 1u, __ATOMIC_RELEASE); /* after every thread's writes before the barrier */
    } else {
        for (int rounds = 0; __atomic_load_n(&b->gen, __ATOMIC_ACQUIRE) == g;) mpm__spin(&rounds, s->nap);
    }
}

/* Fresh tiles hold garbage: mark them as touched everywhere, so that their
 * first scatter zeroes them whole, and as holding epoch 0, which no substep
 * uses. */
static void marks_fresh(TileMark *mark, int from, int to) {
    for (int o = from; o < to; o++) {
        mark[o].ep = 0;
        mark[o].box[0] = mark[o].box[2] = 0;
        mark[o].box[1] = mark[o].box[3] = TILE;
    }
}

#ifndef MPM_AVX2_TU /* once, in the baseline copy (see internal.h) */
void mpm__step_free(mpmWorld *w) {
    mpmStepScratch *s = w->ss;
    if (!s) return;
    free(s->occ); free(s->tile_of); free(s->share); free(s->cost); free(s->base_occ); free(s->tiles); free(s->mark); free(s->active); free(s->flag); free(s->hist); free(s->whist); free(s->gvx); free(s->gvy);
    free(s);
    w->ss = NULL;
}

int mpm__step_alloc(mpmWorld *w) {
    mpmStepScratch *s = calloc(1, sizeof *s);
    if (!s) return MPM_ERR_NOMEM;
    w->ss = s;
    s->nap = wait_passive();
#ifdef MPM_AVX2_VARIANT
    __builtin_cpu_init();
    s->avx2 = __builtin_cpu_supports("avx2") && !getenv("MPM_NO_AVX2");
#endif
    s->nkeys = w->nbands * w->nbx;
    s->occ = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->tile_of = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    /* Tiles for as many blocks as the particles can occupy (each occupied
     * block holds at least one particle), so a running world's heap does not
     * grow; capped at 16384 tiles (64 MiB, touched only as far as used),
     * beyond which update_blocks grows the pool. */
    s->tile_cap = s->nkeys < w->def.capacity ? s->nkeys : w->def.capacity;
    if (s->tile_cap > 16384) s->tile_cap = 16384;
    if (s->tile_cap < 1) s->tile_cap = 1;
    s->tiles = malloc(mpm__bytes((size_t)s->tile_cap, sizeof(float) * TILE_FLOATS));
    s->mark = malloc(mpm__bytes((size_t)s->tile_cap, sizeof *s->mark));
    if (s->mark) marks_fresh(s->mark, 0, s->tile_cap);
    s->active = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->flag = calloc((size_t)s->nkeys, 1);
    s->hist = malloc(mpm__bytes((size_t)s->nkeys, sizeof(int)));
    s->whist = malloc(mpm__bytes((size_t)s->nkeys, sizeof(float)));
    s->hist_threads = 1;
    s->share = calloc(2, sizeof(Share));
    s->cost = malloc(mpm__bytes((size_t)s->nkeys + 1, sizeof(double)));
    s->base_occ = malloc(mpm__bytes((size_t)s->nkeys, sizeof(double)));
    /* 4 floats of padding: batch_columns reads one node past a stencil row */
    s->gvx = calloc((size_t)w->nx * (size_t)w->ny + 4, sizeof(float));
    s->gvy = calloc((size_t)w->nx * (size_t)w->ny + 4, sizeof(float));
    int ok = s->share && s->cost && s->base_occ && s->occ && s->tile_of && s->tiles && s->mark && s->active && s->flag && s->hist && s->whist && s->gvx && s->gvy;
    if (!ok) {
        mpm__step_free(w);
        return MPM_ERR_NOMEM;
    }
    return MPM_OK;
}

/* The per-particle arrays of the step (see mpmLanes). */
void mpm__step_lanes(mpmWorld *w, mpmLanes *l) {
    mpmStepScratch *s = w->ss;
    size_t cap = (size_t)w->def.capacity;
    s->sbase = mpm__lanes_take(l, sizeof(int) * cap);
    s->sfx = mpm__lanes_take(l, sizeof(float) * cap);
    s->sfy = mpm__lanes_take(l, sizeof(float) * cap);
    s->x = mpm__lanes_take(l, sizeof(double) * cap);
    s->y = mpm__lanes_take(l, sizeof(double) * cap);
    for (int k = 0; k < NFLOAT; k++) s->f[k] = mpm__lanes_take(l, sizeof(float) * cap);
    s->mat = mpm__lanes_take(l, cap);
}
#endif

static void zero_block(mpmWorld *w, int k) {
    int bx = k % w->nbx, by = k / w->nbx;
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    int x1 = x0 + MPM_BLOCK < w->nx ? x0 + MPM_BLOCK : w->nx, y1 = y0 + MPM_BLOCK < w->ny ? y0 + MPM_BLOCK : w->ny;
    for (int y = y0; y < y1; y++) memset(w->grid + (size_t)y * w->nx + x0, 0, sizeof(mpmGridNode) * (size_t)(x1 - x0));
}

/* Rebuild the occupied and active block lists from the sort's block offsets,
 * and give every occupied block a tile. Only the blocks of region r (see
 * sort_region) are looked at: it holds every occupied block, old and new,
 * and their neighbours, and outside it every block is neither. */
static void update_blocks(mpmWorld *w, const int r[4]) {
    mpmStepScratch *s = w->ss;
    const int *start = w->block_count;
    int nbx = w->nbx, nby = w->nbands;
    for (int a = 0; a < s->nactive; a++) s->flag[s->active[a]] = 2; /* was active */
    s->nocc = 0;
    s->obox[0] = nbx; s->obox[1] = 0; s->obox[2] = nby; s->obox[3] = 0;
    for (int by = r[2]; by < r[3]; by++)
        for (int bx = r[0]; bx < r[1]; bx++) {
            int k = by * nbx + bx;
            s->tile_of[k] = -1;
            if (start[k + 1] == start[k]) continue;
            s->tile_of[k] = s->nocc;
            s->occ[s->nocc++] = k;
            if (bx < s->obox[0]) s->obox[0] = bx;
            if (bx + 1 > s->obox[1]) s->obox[1] = bx + 1;
            if (by < s->obox[2]) s->obox[2] = by;
            if (by + 1 > s->obox[3]) s->obox[3] = by + 1;
            for (int y = by - 1; y <= by + 1; y++)
                for (int x = bx - 1; x <= bx + 1; x++)
                    if (x >= 0 && y >= 0 && x < nbx && y < nby) s->flag[y * nbx + x] |= 1;
        }
    s->nactive = 0;
    for (int by = r[2]; by < r[3]; by++)
        for (int bx = r[0]; bx < r[1]; bx++) {
            int k = by * nbx + bx;
            if (s->flag[k] & 1) s->active[s->nactive++] = k;
            else if (s->flag[k] == 2) zero_block(w, k);
            s->flag[k] &= 1;
        }
    if (s->nocc > s->tile_cap) {
        int cap = s->nocc > 2 * s->tile_cap ? s->nocc : 2 * s->tile_cap;
        float *t = realloc(s->tiles, mpm__bytes((size_t)cap, sizeof(float) * TILE_FLOATS));
        if (t) s->tiles = t;
        TileMark *m = t ? realloc(s->mark, mpm__bytes((size_t)cap, sizeof *s->mark)) : NULL;
        if (m) s->mark = m;
        if (t && m) {
            marks_fresh(s->mark, s->tile_cap, cap);
            s->tile_cap = cap;
        } else {
            s->nomem = 1;
        }
    }
}

/* The first particle of occupied block o (the particle count for o = nocc). */
static int run_particle(const mpmWorld *w, int o) {
    return o < w->ss->nocc ? w->block_count[w->ss->occ[o]] : w->p.count;
}

/* Split items 0 .. n-1 with running costs cost[0 .. n] into T contiguous runs
 * of about equal cost: run t starts at first[t]; first[T] = n. */
static void split_runs(const double *cost, int n, int T, int *first) {
    int o = 0;
    for (int t = 0; t < T; t++) {
        double target = cost[n] * t / T;
        while (o < n && cost[o] < target) o++;
        /* the boundary nearest the target, never before the previous one */
        if (t > 0 && o > first[t - 1] && target - cost[o - 1] < cost[o] - target) o--;
        first[t] = t == 0 ? 0 : o;
    }
    first[T] = n;
}

/* A particle's cost by model (mpmModelTraits.cost): the sort sums it per
 * block into base_occ; partition corrects it by each thread's measured rate. */
static float model_cost(const mpmMaterialDef *md) { return mpm__model_traits(md).cost; }

/* Split the work of a team of T threads (T <= hist_threads) into contiguous
 * runs of blocks of about equal cost. Thread t scatters the occupied blocks of
 * its run and moves their particles, and merges and updates the active blocks
 * between its run's first key and the next's, so each thread works on one
 * region of the domain in every phase and substep: the particles, tiles and
 * grid nodes it touches stay in its own core's cache (with dynamic schedules
 * they migrated between cores every stage, and the scatter barely gained from
 * a second thread). A block's cost is its particles
 * weighted by model, times the time per unit of that cost its last owner
 * measured in the scatter and particle pass: the split follows the measured
 * load (splashes take the wall test, resting sand is cheap, a shared machine
 * slows one core). What is left uneven within a phase is evened out by work
 * stealing (next_chunk). Particle and summation order do not depend on the
 * split, so results stay bit-identical whatever it is. */
static void partition(mpmWorld *w, int T) {
    mpmStepScratch *s = w->ss;
    Share *sh = s->share;
    /* each thread's measured time per unit of cost (over what it ran, its own
     * or stolen) */
    double rate[MPM_MAX_THREADS_SPLIT];
    int measured = s->split_for == T;
    for (int t = 0; measured && t < T; t++) {
        rate[t] = sh[t].done > 0.0 ? sh[t].busy / sh[t].done : 0.0;
        measured = rate[t] > 0.0;
    }
    double *cost = s->cost;
    cost[0] = 0.0;
    for (int o = 0, owner = 0; o < s->nocc; o++) {
        double c = s->base_occ[o];
        if (measured) {
            while (owner + 1 < T && s->occ[o] >= sh[owner + 1].key) owner++;
            c *= rate[owner];
        }
        cost[o + 1] = cost[o] + c;
    }
    int first[MPM_MAX_THREADS_SPLIT + 1];
    split_runs(cost, s->nocc, T, first);
    for (int t = 0, a = 0; t <= T; t++) {
        sh[t].key = first[t] < s->nocc ? s->occ[first[t]] : s->nkeys;
        sh[t].occ0 = first[t];
        while (a < s->nactive && s->active[a] < sh[t].key) a++;
        sh[t].act0 = t == 0 ? 0 : t == T ? s->nactive : a;
        sh[t].done = sh[t].busy = sh[t].stolen = 0.0;
        double c = 0.0;
        for (int o = first[t]; t < T && o < first[t + 1]; o++) c += s->base_occ[o];
        int np = t < T ? run_particle(w, first[t + 1]) - run_particle(w, first[t]) : 0;
        sh[t].wpp = np > 0 ? c / np : 0.0;
    }
    s->split_for = T;
    s->since_split = 0;
}

/* Whether to split again: the team changed, or some thread has had to steal
 * more than 3 % of the scatter and particle work (the load moved). Reads
 * only what no thread writes between the particle pass's barrier and the
 * next scatter, so every thread of the team decides alike. */
static int needs_split(const mpmWorld *w, int T) {
    const mpmStepScratch *s = w->ss;
    if (s->split_for != T) return 1;
    if (T < 2 || s->since_split < 8) return 0;
    double done = 0.0;
    for (int t = 0; t < T; t++) done += s->share[t].done;
    for (int t = 0; t < T; t++)
        if (s->share[t].stolen > 0.03 * done / T) return 1;
    return 0;
}

/* ---- work claiming ---------------------------------------------------------------
 * Each thread's run of a phase is loaded into its claim word as [front, back).
 * The owner takes chunks from the front (in order: its own region, its own
 * cache); a thread that has finished its run takes chunks from the back of
 * another's, so a thread slowed down (a busy machine, an uneven substep) is
 * helped instead of waited for at the phase's barrier. Which thread runs an
 * item never changes a result: every item writes only its own outputs. */
static unsigned long long claim_pack(int front, int back) {
    return ((unsigned long long)(unsigned)front << 32) | (unsigned)back;
}

/* Load thread t's runs for the coming substep. Each thread loads its own
 * after the particle pass's barrier: every claim word is empty by then (a
 * phase ends only when no thread finds work left), so a thread that looks
 * at another's word before it is loaded merely finds nothing to take. */
static void claims_load(const mpmWorld *w, int t) {
    Share *a = &w->ss->share[t], *b = &w->ss->share[t + 1];
    __atomic_store_n(&a->claim[PHASE_SCATTER], claim_pack(a->occ0, b->occ0), __ATOMIC_RELAXED);
    __atomic_store_n(&a->claim[PHASE_GRID], claim_pack(a->act0, b->act0), __ATOMIC_RELAXED);
    /* the particle pass claims particles: its items are independent */
    __atomic_store_n(&a->claim[PHASE_MOVE], claim_pack(run_particle(w, a->occ0), run_particle(w, b->occ0)), __ATOMIC_RELAXED);
}

/* Load every thread's runs (inside a single, before the barrier ending it). */
static void claims_reset(const mpmWorld *w, int T) {
    for (int t = 0; t < T; t++) claims_load(w, t);
}

/* Take items [*lo, *hi) of a claim word, from its front or back. */
static int claim_take(unsigned long long *word, int unit, int from_back, int *lo, int *hi) {
    unsigned long long old = __atomic_load_n(word, __ATOMIC_RELAXED);
    for (;;) {
        int f = (int)(old >> 32), b = (int)(unsigned)(old & 0xffffffffu);
        if (f >= b) return 0;
        /* a quarter of what is left, in whole units: few claims while there
         * is much to do, small ones at the end, so the team finishes a phase
         * within about one unit of each other */
        int chunk = ((b - f) / 4 + unit - 1) / unit * unit;
        if (chunk < unit) chunk = unit;
        int nf = f, nb = b;
        if (from_back) nb = b - chunk > f ? b - chunk : f;
        else nf = f + chunk < b ? f + chunk : b;
        if (__atomic_compare_exchange_n(word, &old, claim_pack(nf, nb), 0, __ATOMIC_ACQ_REL, __ATOMIC_RELAXED)) {
            *lo = from_back ? nb : f;
            *hi = from_back ? b : nf;
            return 1;
        }
    }
}

/* The next chunk of phase ph for thread me (a multiple of unit items unless
 * at a run's end): from its own run (returns 1), then stolen from thread
 * *from's (returns 2); 0 when every run is done. */
static int next_chunk(mpmStepScratch *s, int me, int ph, int unit, int *lo, int *hi, int *from) {
    const int T = omp_get_num_threads();
    *from = me;
    if (claim_take(&s->share[me].claim[ph], unit, 0, lo, hi)) return 1;
    for (int d = 1; d < T; d++)
        if (claim_take(&s->share[*from = (me + d) % T].claim[ph], unit, 1, lo, hi)) return 2;
    return 0;
}

/* ---- particle order ------------------------------------------------------------
 * Particles are kept in a stable counting sort by 8x8-cell block, row of blocks
 * major, so each block's particles are one contiguous range. The sort runs on
 * the whole team: per-thread histograms of contiguous particle ranges, merged
 * in thread order, give exactly the serial stable order for any thread count. */


/* Make room for the per-thread sort histograms of a team of nt threads;
 * returns the team size that fits. */
static int sort_reserve(mpmWorld *w, int nt) {
    mpmStepScratch *s = w->ss;
    if (nt > MPM_MAX_THREADS_SPLIT) nt = MPM_MAX_THREADS_SPLIT;
    if (nt > s->hist_threads) {
        int *h = realloc(s->hist, mpm__bytes(mpm__bytes((size_t)s->nkeys, (size_t)nt), sizeof(int)));
        if (!h) return s->hist_threads;
        s->hist = h;
        float *wh = realloc(s->whist, mpm__bytes(mpm__bytes((size_t)s->nkeys, (size_t)nt), sizeof(float)));
        if (!wh) return s->hist_threads;
        s->whist = wh;
        Share *sh = calloc((size_t)nt + 1, sizeof(Share));
        if (!sh) return s->hist_threads;
        free(s->share);
        s->share = sh;
        s->split_for = 0;
        s->hist_threads = nt;
    }
    return nt;
}

/* The blocks a sort looks at, [r0, r1) x [r2, r3): while the particles have
 * moved less than a block since the last sort (the drift bound), each is at
 * most one block from the old occupied blocks' bounding box, so the box
 * grown by 2 blocks holds every block that is or was occupied or active;
 * otherwise (and after particles were added or removed) the whole domain.
 * So a sort's cost follows the occupied blocks, not the domain. */
static void sort_region(const mpmWorld *w, float drift, int r[4]) {
    const mpmStepScratch *s = w->ss;
    if (s->nocc > 0 && drift < (float)MPM_BLOCK && !s->sort_outside) {
        r[0] = s->obox[0] - 2 > 0 ? s->obox[0] - 2 : 0;
        r[1] = s->obox[1] + 2 < w->nbx ? s->obox[1] + 2 : w->nbx;
        r[2] = s->obox[2] - 2 > 0 ? s->obox[2] - 2 : 0;
        r[3] = s->obox[3] + 2 < w->nbands ? s->obox[3] + 2 : w->nbands;
    } else {
        r[0] = r[2] = 0;
        r[1] = w->nbx;
        r[3] = w->nbands;
    }
}

/* The sort, called by every thread of the team (or outside a parallel region),
 * after the particles moved at most drift cells since the last. */
static void sort_team(mpmWorld *w, float drift) {
    mpmParticles *p = &w->p;
    mpmStepScratch *s = w->ss;
    int n = p->count, nkeys = s->nkeys, nbx = w->nbx;
    int *start = w->block_count;
    int T = omp_get_num_threads(), t = omp_get_thread_num();
    int lo = (int)((long long)n * t / T), hi = (int)((long long)n * (t + 1) / T);
    int *h = s->hist + (size_t)t * nkeys;
    float *wh = s->whist + (size_t)t * nkeys;
    float cost[MPM_MAX_MATERIALS];
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) cost[m] = model_cost(&w->def.materials[m]);
    int r[4];
    /* a second pass only if the first found a particle outside its region
     * (never expected: a guard); sort_region then gives the whole domain */
    for (int pass = 0; pass < 2; pass++) {
        sort_region(w, drift, r); /* the same on every thread: reads only what the last sort left */
        for (int by = r[2]; by < r[3]; by++) {
            memset(h + by * nbx + r[0], 0, sizeof(int) * (size_t)(r[1] - r[0]));
            memset(wh + by * nbx + r[0], 0, sizeof(float) * (size_t)(r[1] - r[0]));
        }
        int out = 0;
        const double inv_dx = (double)w->inv_dx;
        const double *px = p->x, *py = p->y; /* hoisted: read through p each time, they compiled to gathers */
        int *key = w->key;
#pragma omp simd reduction(| : out)
        for (int i = lo; i < hi; i++) {
            int bx = (int)(px[i] * inv_dx) / MPM_BLOCK, by = (int)(py[i] * inv_dx) / MPM_BLOCK;
            out |= (bx < r[0]) | (bx >= r[1]) | (by < r[2]) | (by >= r[3]);
            key[i] = by * nbx + bx;
        }
        /* Counted run by run: the particles are still nearly in key order, and
         * a count kept in a register does not wait on its own store, as h[k]++
         * on the same k does particle after particle. */
        for (int i = lo, j; i < hi; i = j) {
            const int k = w->key[i];
            float c = 0.0f;
            for (j = i; j < hi && w->key[j] == k; j++) c += cost[p->mat[j]];
            h[k] += j - i;
            wh[k] += c;
        }
        if (out) __atomic_store_n(&s->sort_outside, 1, __ATOMIC_RELAXED);
        team_barrier(s, T);
        if (!__atomic_load_n(&s->sort_outside, __ATOMIC_RELAXED)) break;
    }
    if (t == 0) {
        /* per block and thread, in this order: the serial stable order */
        int run = 0;
        for (int by = r[2]; by < r[3]; by++) {
            for (int bx = r[0]; bx < r[1]; bx++) {
                int k = by * nbx + bx;
                start[k] = run;
                for (int u = 0; u < T; u++) {
                    int *c = s->hist + (size_t)u * nkeys + k;
                    int v = *c;
                    *c = run;
                    run += v;
                }
            }
            start[by * nbx + r[1]] = run; /* the end of the row's last block (or the next row's first) */
        }
        start[nkeys] = run;
        /* the new block lists and split now, so that each thread gathers the
         * particles of its own run into its own cache */
        update_blocks(w, r);
        for (int o = 0; o < s->nocc; o++) {
            double c = 0.0;
            for (int u = 0; u < T; u++) c += s->whist[(size_t)u * nkeys + s->occ[o]];
            s->base_occ[o] = c;
        }
        partition(w, T);
        claims_reset(w, T);
    }
    team_barrier(s, T);
    for (int i = lo, j; i < hi; i = j) { /* perm[new] = old, stable; run by run as above */
        const int k = w->key[i];
        int at = h[k];
        for (j = i; j < hi && w->key[j] == k; j++) w->perm[at++] = j;
        h[k] = at;
    }
    team_barrier(s, T);
#define MPM_FLOAT_ARRAY_(name, hashed) p->name,
    float *src[NFLOAT] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_ARRAY_)};
#undef MPM_FLOAT_ARRAY_
    const int g0 = run_particle(w, s->share[t].occ0), g1 = run_particle(w, s->share[t + 1].occ0);
    for (int i = g0, n; i < g1; i += n) {
        /* mostly runs of particles that kept their order: copied as ranges */
        const int o = w->perm[i];
        for (n = 1; i + n < g1 && w->perm[i + n] == o + n;) n++;
        if (n >= 8) {
            memcpy(s->x + i, p->x + o, sizeof(double) * (size_t)n);
            memcpy(s->y + i, p->y + o, sizeof(double) * (size_t)n);
            for (int k = 0; k < NFLOAT; k++) memcpy(s->f[k] + i, src[k] + o, sizeof(float) * (size_t)n);
            memcpy(s->mat + i, p->mat + o, (size_t)n);
            continue;
        }
        for (int a = 0; a < n; a++) {
            s->x[i + a] = p->x[o + a];
            s->y[i + a] = p->y[o + a];
            for (int k = 0; k < NFLOAT; k++) s->f[k][i + a] = src[k][o + a];
            s->mat[i + a] = p->mat[o + a];
        }
    }
    team_barrier(s, T);
    /* swap the sorted copies in */
    if (t == 0) {
        double *d = p->x; p->x = s->x; s->x = d;
        d = p->y; p->y = s->y; s->y = d;
        uint8_t *m = p->mat; p->mat = s->mat; s->mat = m;
#define MPM_FLOAT_LANE_(name, hashed) &p->name,
        float **f[NFLOAT] = {MPM_PARTICLE_FLOATS(MPM_FLOAT_LANE_)};
#undef MPM_FLOAT_LANE_
        for (int k = 0; k < NFLOAT; k++) {
            float *tmp = *f[k];
            *f[k] = s->f[k];
            s->f[k] = tmp;
        }
        s->sort_outside = 0;
        w->drift = 0.0f;
    }
    team_barrier(s, T);
}

/* ---- batches ------------------------------------------------------------------
 * Both particle passes work on batches of MPM_BATCH consecutive particles: the
 * per-particle arithmetic (stencil, weights, stress, affine terms, the J and
 * position updates) runs across the batch in `omp simd` loops, so it vectorises
 * over particles, while the scatter to the 3x3 nodes stays one particle at a
 * time (neighbouring particles share nodes). Every lane does exactly the
 * arithmetic of the one-particle code (no FMA contraction under -std=c99), so
 * the results do not depend on the batching or on the vector width. */


typedef struct Batch {
    int base[MPM_BATCH];                    /* index of the stencil's base node */
    int tbase[MPM_BATCH];                   /* the same node in the block's tile (P2G) */
    float fx[MPM_BATCH], fy[MPM_BATCH];     /* offsets from the base node, grid units */
    float wx[3][MPM_BATCH], wy[3][MPM_BATCH];
    uint8_t mat[MPM_BATCH];
} Batch;

/* Per-material constants the vector loops look up by material id. */
typedef struct MatTable {
    float density[MPM_MAX_MATERIALS], mu[MPM_MAX_MATERIALS], bulk[MPM_MAX_MATERIALS];
    int inviscid_fluid[MPM_MAX_MATERIALS]; /* stress = mpm__fluid_tau: no F, no SVD */
    int fluid[MPM_MAX_MATERIALS];          /* J-only particle update */
    int solid_model[MPM_MAX_MATERIALS];    /* elastic, snow or sand: mpm__stress_batch */
    int plastic[MPM_MAX_MATERIALS];        /* snow or sand: mpm__plasticity_batch */
} MatTable;

static void mat_table(const mpmWorld *w, MatTable *t) {
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        const mpmMaterialDef *md = &w->def.materials[m];
        t->density[m] = md->density;
        t->mu[m] = md->wall_friction;
        t->bulk[m] = w->cache[m].lambda;
        const mpmModelTraits tr = mpm__model_traits(md);
        t->fluid[m] = tr.fluid;
        t->inviscid_fluid[m] = tr.inviscid;
        t->plastic[m] = tr.plastic;
        t->solid_model[m] = tr.uses_f;
    }
}

/* Quadratic B-spline weights as mpm__weights, one lane of a batch. */
#define BATCH_WEIGHTS(W, l, f)                        \
    do {                                              \
        float a_ = 1.5f - (f), c_ = (f) - 0.5f;       \
        float w0_ = 0.5f * a_ * a_, w2_ = 0.5f * c_ * c_; \
        (W)[0][l] = w0_;                              \
        (W)[1][l] = 1.0f - w0_ - w2_;                 \
        (W)[2][l] = w2_;                              \
    } while (0)

/* The stencils of particles i0 .. i0+n-1 (mpm__stencil, across the batch),
 * kept for this substep's g2p (the particles do not move in between), and
 * their base nodes in the tile whose first node is (ox, oy). */
MPM_INLINE void batch_stencil(const mpmWorld *w, int i0, int n, int ox, int oy, Batch *b, int box[4][MPM_BATCH]) {
    const double *X = w->p.x + i0, *Y = w->p.y + i0;
    const uint8_t *M = w->p.mat + i0;
    int *sbase = w->ss->sbase + i0;
    float *sfx = w->ss->sfx + i0, *sfy = w->ss->sfy + i0;
    const double inv_dx = (double)w->inv_dx;
    const int nx = w->nx;
#pragma omp simd
    for (int l = 0; l < n; l++) {
        double gx = X[l] * inv_dx, gy = Y[l] * inv_dx;
        int bx = (int)(gx - 1.0), by = (int)(gy - 1.0);
        float fx = (float)(gx - 0.5 - bx), fy = (float)(gy - 0.5 - by);
        BATCH_WEIGHTS(b->wx, l, fx);
        BATCH_WEIGHTS(b->wy, l, fy);
        b->fx[l] = sfx[l] = fx;
        b->fy[l] = sfy[l] = fy;
        b->base[l] = sbase[l] = by * nx + bx;
        /* The drift bound keeps the stencil inside the tile (see TILE); the
         * clamp only makes that memory-safe by construction. */
        int tx = bx - ox, ty = by - oy;
        tx = tx < 0 ? 0 : tx > TILE - 3 ? TILE - 3 : tx;
        ty = ty < 0 ? 0 : ty > TILE - 3 ? TILE - 3 : ty;
        b->tbase[l] = ty * TILE + tx;
        b->mat[l] = M[l];
        /* the tile nodes touched, per lane (reduced once per block) */
        box[0][l] = tx < box[0][l] ? tx : box[0][l];
        box[1][l] = tx > box[1][l] ? tx : box[1][l];
        box[2][l] = ty < box[2][l] ? ty : box[2][l];
        box[3][l] = ty > box[3][l] ? ty : box[3][l];
    }
}

/* 1 if every lane of the batch holds the same material. */
MPM_INLINE int batch_one_material(const Batch *b, int n) {
#if MPM_BATCH == 16
    if (n == MPM_BATCH) { /* the 16 ids as two words, not a byte loop */
        const uint64_t one = UINT64_C(0x0101010101010101) * b->mat[0];
        uint64_t lo, hi;
        memcpy(&lo, b->mat, 8);
        memcpy(&hi, b->mat + 8, 8);
        return (lo == one) & (hi == one);
    }
#endif
    int same = 1;
    for (int l = 1; l < n; l++) same &= b->mat[l] == b->mat[0];
    return same;
}

/* The stencils batch_stencil kept in this substep's P2G. */
MPM_INLINE void batch_stencil_kept(const mpmWorld *w, int i0, int n, Batch *b) {
    const uint8_t *M = w->p.mat + i0;
    const int *sbase = w->ss->sbase + i0;
    const float *sfx = w->ss->sfx + i0, *sfy = w->ss->sfy + i0;
#pragma omp simd
    for (int l = 0; l < n; l++) {
        float fx = sfx[l], fy = sfy[l];
        BATCH_WEIGHTS(b->wx, l, fx);
        BATCH_WEIGHTS(b->wy, l, fy);
        b->fx[l] = fx;
        b->fy[l] = fy;
        b->base[l] = sbase[l];
        b->mat[l] = M[l];
    }
}

/* ---- 1. particles to grid ------------------------------------------------------ */

/* Scatter particles i0 .. i0+n-1 (a batch of one block) into the block's
 * tile, whose first node is (ox, oy). */
MPM_INLINE void p2g_batch(mpmWorld *w, const MatTable *t, int i0, int n, float dt, float *tile, int ox, int oy,
                          int box[4][MPM_BATCH]) {
    const mpmParticles *p = &w->p;
    const float dx = w->dx, inv_dx = w->inv_dx;
    Batch b;
    batch_stencil(w, i0, n, ox, oy, &b, box);
    float mass[MPM_BATCH], mvx[MPM_BATCH], mvy[MPM_BATCH], mmu[MPM_BATCH], s[MPM_BATCH];
    float tau[4][MPM_BATCH], a[4][MPM_BATCH];
    const float *vol = p->vol + i0, *J = p->j + i0, *VX = p->vx + i0, *VY = p->vy + i0;
    /* the material constants per lane: broadcast for one material (a table
     * lookup per lane compiles to a gather, see batch_columns) */
    float dens[MPM_BATCH], mu[MPM_BATCH], bulk[MPM_BATCH];
    const int same = batch_one_material(&b, n);
    int other = 0;
    if (same) {
        const int m = b.mat[0];
        for (int l = 0; l < n; l++) dens[l] = t->density[m], mu[l] = t->mu[m], bulk[l] = t->bulk[m];
        other = !t->inviscid_fluid[m];
    } else {
        for (int l = 0; l < n; l++) {
            const int m = b.mat[l];
            dens[l] = t->density[m], mu[l] = t->mu[m], bulk[l] = t->bulk[m];
            other += !t->inviscid_fluid[m];
        }
    }
#pragma omp simd
    for (int l = 0; l < n; l++) {
        mass[l] = vol[l] * dens[l];
        mvx[l] = mass[l] * VX[l];
        mvy[l] = mass[l] * VY[l];
        mmu[l] = mass[l] * mu[l];
        /* inviscid fluid: tau = mpm__fluid_tau (J only); other models below */
        tau[0][l] = tau[3][l] = mpm__fluid_tau(bulk[l], J[l]);
        tau[1][l] = tau[2][l] = 0.0f;
        s[l] = -dt * vol[l] * 4.0f * inv_dx * inv_dx;
    }
    if (other) {
        if (same && t->solid_model[b.mat[0]]) {
            mpm__stress_batch(w, b.mat[0], i0, n, tau); /* one material: across the batch */
        } else {
            for (int l = 0; l < n; l++) {
                if (t->inviscid_fluid[b.mat[l]]) continue;
                float tl[4];
                mpm__stress(w, i0 + l, tl);
                for (int k = 0; k < 4; k++) tau[k][l] = tl[k];
            }
        }
    }
    /* MLS-MPM fuses the stress divergence into the affine momentum (Hu et al.
     * 2018, eq. 29): A = -dt V0 M^-1 tau + m C, with M^-1 = 4/dx^2 for quadratic
     * B-splines, so node momentum gains w (m v + A (x_i - x_p)). */
    const float *c00 = p->c00 + i0, *c01 = p->c01 + i0, *c10 = p->c10 + i0, *c11 = p->c11 + i0;
#pragma omp simd
    for (int l = 0; l < n; l++) {
        a[0][l] = s[l] * tau[0][l] + mass[l] * c00[l];
        a[1][l] = s[l] * tau[1][l] + mass[l] * c01[l];
        a[2][l] = s[l] * tau[2][l] + mass[l] * c10[l];
        a[3][l] = s[l] * tau[3][l] + mass[l] * c11[l];
    }
    /* the weight products and node offsets of every lane, across the batch, so
     * the per-particle scatter below only broadcasts them from memory */
    float W[3][3][MPM_BATCH], ox_[3][MPM_BATCH], oy_[3][MPM_BATCH];
    /* and each lane's node update terms as {m, px, py, mu} vectors: Q, Dx, Dy */
    float QA[MPM_BATCH][4], DXA[MPM_BATCH][4], DYA[MPM_BATCH][4];
#pragma omp simd
    for (int l = 0; l < n; l++) {
        for (int q = 0; q < 3; q++) {
            ox_[q][l] = ((float)q - b.fx[l]) * dx;
            oy_[q][l] = ((float)q - b.fy[l]) * dx;
            for (int r = 0; r < 3; r++) W[r][q][l] = b.wx[q][l] * b.wy[r][l];
        }
        QA[l][0] = mass[l]; QA[l][1] = mvx[l]; QA[l][2] = mvy[l]; QA[l][3] = mmu[l];
        DXA[l][0] = 0.0f; DXA[l][1] = a[0][l]; DXA[l][2] = a[2][l]; DXA[l][3] = 0.0f;
        DYA[l][0] = 0.0f; DYA[l][1] = a[1][l]; DYA[l][2] = a[3][l]; DYA[l][3] = 0.0f;
    }
    const int nx = TILE; /* row stride of the tile */
    for (int l = 0; l < n; l++) {
        float *base = tile + 4 * (size_t)b.tbase[l];
#ifdef MPM_SSE
        /* one node = {m, px, py, mu}: node += w (Q + dxp Dx + dy Dy), 4 lanes at once */
        const __m128 Q = _mm_loadu_ps(QA[l]), Dx = _mm_loadu_ps(DXA[l]), Dy = _mm_loadu_ps(DYA[l]);
        __m128 E[3];
        for (int q = 0; q < 3; q++) E[q] = _mm_add_ps(Q, _mm_mul_ps(_mm_set1_ps(ox_[q][l]), Dx));
#ifdef MPM_AVX
        /* nodes 0 and 1 of a row as one 8-lane vector, node 2 as 4 lanes */
        const __m256 E01 = _mm256_insertf128_ps(_mm256_castps128_ps256(E[0]), E[1], 1);
        for (int r = 0; r < 3; r++) {
            __m128 dy = _mm_mul_ps(_mm_set1_ps(oy_[r][l]), Dy);
            float *row = base + 4 * (size_t)r * nx;
            __m256 w01 = _mm256_insertf128_ps(_mm256_set1_ps(W[r][0][l]), _mm_set1_ps(W[r][1][l]), 1);
            __m256 c01 = _mm256_mul_ps(w01, _mm256_add_ps(E01, _mm256_insertf128_ps(_mm256_castps128_ps256(dy), dy, 1)));
            __m128 c2 = _mm_mul_ps(_mm_set1_ps(W[r][2][l]), _mm_add_ps(E[2], dy));
            _mm256_storeu_ps(row, _mm256_add_ps(_mm256_loadu_ps(row), c01));
            _mm_storeu_ps(row + 8, _mm_add_ps(_mm_loadu_ps(row + 8), c2));
        }
#else
        for (int r = 0; r < 3; r++) {
            __m128 dy = _mm_set1_ps(oy_[r][l]);
            float *row = base + 4 * (size_t)r * nx;
            for (int q = 0; q < 3; q++) {
                __m128 c = _mm_mul_ps(_mm_set1_ps(W[r][q][l]), _mm_add_ps(E[q], _mm_mul_ps(dy, Dy)));
                _mm_storeu_ps(row + 4 * q, _mm_add_ps(_mm_loadu_ps(row + 4 * q), c));
            }
        }
#endif
#else
        for (int r = 0; r < 3; r++) {
            float dy = oy_[r][l];
            float *row = base + 4 * (size_t)r * nx;
            for (int q = 0; q < 3; q++) {
                float dxp = ox_[q][l];
                float wt = W[r][q][l];
                row[4 * q + 0] += wt * (mass[l] + dxp * 0.0f + dy * 0.0f);
                row[4 * q + 1] += wt * ((mvx[l] + dxp * a[0][l]) + dy * a[1][l]);
                row[4 * q + 2] += wt * ((mvy[l] + dxp * a[2][l]) + dy * a[3][l]);
                row[4 * q + 3] += wt * (mmu[l] + dxp * 0.0f + dy * 0.0f);
            }
        }
#endif
    }
}

/* What a thread ran in the scatter and particle pass of a substep: published
 * in its Share at the end of the particle pass (see needs_split). */
typedef struct Tally {
    double busy, done, stolen;
} Tally;

/* Stage 1a: every occupied block scatters its particles into its own tile
 * (this thread's blocks: see partition) and marks it done for epoch ep. No
 * barrier follows: the grid update of a block waits only for the tiles that
 * cover it (p2g_merge_block), so a thread that finishes its scatter early
 * starts on its grid blocks instead of idling. */
static void p2g_scatter(mpmWorld *w, const MatTable *t, float dt, unsigned ep, Tally *tally) {
    mpmStepScratch *s = w->ss;
    const int me = omp_get_thread_num();
    const double t0 = omp_get_wtime();
    double done = 0.0, stolen = 0.0;
    for (int o0, o1, got, from; (got = next_chunk(s, me, PHASE_SCATTER, 1, &o0, &o1, &from));) {
        for (int o = o0; o < o1; o++) {
            int k = s->occ[o];
            done += s->base_occ[o];
            if (got == 2) stolen += s->base_occ[o];
            int ox = (k % w->nbx) * MPM_BLOCK - TILE_ORIGIN, oy = (k / w->nbx) * MPM_BLOCK - TILE_ORIGIN;
            float *tile = s->tiles + (size_t)o * TILE_FLOATS;
            /* Zero only what the tile's last scatter touched, and track what this
             * one touches: the merge then reads only those nodes. A block's
             * particles mostly lie in its own cells (nodes -1 .. 8 of the 16), so
             * this skips most of the margin that the neighbours' merges would
             * otherwise read, often from the other core's cache. */
            uint8_t *tb = s->mark[o].box;
            for (int y = tb[2]; y < tb[3]; y++)
                memset(tile + 4 * ((size_t)y * TILE + tb[0]), 0, sizeof(float) * 4 * (size_t)(tb[1] - tb[0]));
            int box[4][MPM_BATCH];
            for (int l = 0; l < MPM_BATCH; l++) {
                box[0][l] = box[2][l] = TILE;
                box[1][l] = box[3][l] = -3;
            }
            for (int i = w->block_count[k]; i < w->block_count[k + 1]; i += MPM_BATCH) {
                int n = w->block_count[k + 1] - i;
                /* a full batch as its own copy: constant trip counts, no vector epilogues */
                if (n >= MPM_BATCH) p2g_batch(w, t, i, MPM_BATCH, dt, tile, ox, oy, box);
                else p2g_batch(w, t, i, n, dt, tile, ox, oy, box);
            }
            int x0 = TILE, x1 = -3, y0 = TILE, y1 = -3;
            for (int l = 0; l < MPM_BATCH; l++) {
                x0 = box[0][l] < x0 ? box[0][l] : x0;
                x1 = box[1][l] > x1 ? box[1][l] : x1;
                y0 = box[2][l] < y0 ? box[2][l] : y0;
                y1 = box[3][l] > y1 ? box[3][l] : y1;
            }
            tb[0] = (uint8_t)x0; tb[1] = (uint8_t)(x1 + 3); tb[2] = (uint8_t)y0; tb[3] = (uint8_t)(y1 + 3);
            __atomic_store_n(&s->mark[o].ep, ep, __ATOMIC_RELEASE); /* after the tile and its box */
        }
    }
    tally->busy += omp_get_wtime() - t0;
    tally->done += done;
    tally->stolen += stolen;
}

/* Stage 1b for active block k: its nodes = the sum of the tiles that cover it,
 * in a fixed order (neighbour blocks row by row), as {m, px, py, mu} per node
 * into out (the block's first node; rows ostride nodes apart). Only the nodes
 * some tile touched are written: they lie in the block-local rectangle
 * [r[0], r[1]) x [r[2], r[3]) it returns (empty if nothing reached the block);
 * every other node of the block has no mass. */
static void p2g_merge_block(const mpmWorld *w, int k, unsigned ep, float *out, size_t ostride, int r[4]) {
    const mpmStepScratch *s = w->ss;
    int bx = k % w->nbx, by = k / w->nbx;
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    int x1 = x0 + MPM_BLOCK < w->nx ? x0 + MPM_BLOCK : w->nx, y1 = y0 + MPM_BLOCK < w->ny ? y0 + MPM_BLOCK : w->ny;
    int src[9][7], n = 0; /* each covering tile: o, its nodes in the block [xa, xb) x [ya, yb), its origin */
    r[0] = r[2] = MPM_BLOCK;
    r[1] = r[3] = 0;
    for (int ny = by - 1; ny <= by + 1; ny++) {
        for (int nx = bx - 1; nx <= bx + 1; nx++) {
            if (nx < 0 || ny < 0 || nx >= w->nbx || ny >= w->nbands) continue;
            int o = s->tile_of[ny * w->nbx + nx];
            if (o < 0) continue;
            /* Wait for the tile's scatter: it was claimed before this thread
             * left the scatter (every claim was taken), and a scatter waits
             * for nothing, so this ends. */
            for (int rounds = 0; __atomic_load_n(&s->mark[o].ep, __ATOMIC_ACQUIRE) != ep;) mpm__spin(&rounds, s->nap);
            const uint8_t *tb = s->mark[o].box; /* the tile is zero outside */
            int ox = nx * MPM_BLOCK - TILE_ORIGIN, oy = ny * MPM_BLOCK - TILE_ORIGIN;
            int xa = x0 > ox + tb[0] ? x0 : ox + tb[0], xb = x1 < ox + tb[1] ? x1 : ox + tb[1];
            int ya = y0 > oy + tb[2] ? y0 : oy + tb[2], yb = y1 < oy + tb[3] ? y1 : oy + tb[3];
            if (xa >= xb || ya >= yb) continue;
            int *q = src[n++];
            q[0] = o; q[1] = xa; q[2] = xb; q[3] = ya; q[4] = yb; q[5] = ox; q[6] = oy;
            if (xa - x0 < r[0]) r[0] = xa - x0;
            if (xb - x0 > r[1]) r[1] = xb - x0;
            if (ya - y0 < r[2]) r[2] = ya - y0;
            if (yb - y0 > r[3]) r[3] = yb - y0;
        }
    }
    for (int y = r[2]; y < r[3]; y++) memset(out + 4 * ((size_t)y * ostride + (size_t)r[0]), 0, sizeof(float) * 4 * (size_t)(r[1] - r[0]));
    for (int c = 0; c < n; c++) {
        const int *q = src[c], ox = q[5], oy = q[6];
        const float *tile = s->tiles + (size_t)q[0] * TILE_FLOATS;
        for (int y = q[3]; y < q[4]; y++) {
            float *g = out + 4 * ((size_t)(y - y0) * ostride + (size_t)(q[1] - x0));
            const float *tr = tile + 4 * ((size_t)(y - oy) * TILE + (size_t)(q[1] - ox));
            for (int j = 0; j < 4 * (q[2] - q[1]); j++) g[j] += tr[j];
        }
    }
}

/* Stage 1 on the team: sort if the particles drifted (drift cells since the
 * last sort), then scatter (no barrier after it: see p2g_scatter). The merge
 * of the tiles runs block by block inside stage 2. */
static void p2g_team(mpmWorld *w, const MatTable *t, float dt, int sort_now, float drift, unsigned ep, Tally *tally) {
    if (sort_now) sort_team(w, drift);
    if (w->ss->nomem) return;
    p2g_scatter(w, t, dt, ep, tally);
}

#ifndef MPM_AVX2_TU /* once, in the baseline copy */
/* Stage 1 alone, for the conservation tests: the merged mass and momentum
 * land in w->grid. */
void mpm__stage_p2g(mpmWorld *w, float dt) {
    MatTable t;
    mat_table(w, &t);
    int nt = sort_reserve(w, w->p.count < 2048 ? 1 : world_threads(w)), sort_now = w->drift > MAX_DRIFT;
#pragma omp parallel num_threads(nt)
    {
#pragma omp single
        if (!sort_now) {
            if (w->ss->split_for != omp_get_num_threads()) partition(w, omp_get_num_threads());
            claims_reset(w, omp_get_num_threads());
        }
        Tally tally = {0.0, 0.0, 0.0};
        const unsigned ep = w->ss->epoch + 1;
        p2g_team(w, &t, dt, sort_now, w->drift, ep, &tally);
#pragma omp barrier
        const mpmStepScratch *s = w->ss;
        const int me = omp_get_thread_num();
        for (int a = s->share[me].act0; !s->nomem && a < s->share[me + 1].act0; a++) {
            int k = s->active[a], r[4];
            zero_block(w, k); /* the merge writes only the nodes that have mass */
            p2g_merge_block(w, k, ep, (float *)(w->grid + (size_t)(k / w->nbx) * MPM_BLOCK * w->nx + (size_t)(k % w->nbx) * MPM_BLOCK),
                            (size_t)w->nx, r);
        }
    }
    w->ss->epoch++;
}
#endif

/* ---- 2. grid update ---------------------------------------------------------------- */

/* Boundary condition at a solid node with outward normal n (n = 0: inside the
 * solid or a thin wall: sticky). */
static void boundary(const mpmWorld *w, float n0, float n1, float mu, float *vx, float *vy) {
    if (w->def.boundary == MPM_BOUNDARY_STICKY || (n0 == 0.0f && n1 == 0.0f)) {
        *vx = *vy = 0.0f;
        return;
    }
    float vn = *vx * n0 + *vy * n1;
    if (w->def.boundary == MPM_BOUNDARY_SLIP || vn < 0.0f) {
        float tx = *vx - vn * n0, ty = *vy - vn * n1;
        if (w->def.boundary == MPM_BOUNDARY_SEPARATE && mu > 0.0f) {
            /* Coulomb: the tangential speed drops by mu |vn|, and not past zero. */
            float vt = sqrtf(tx * tx + ty * ty);
            float k = vt > 0.0f ? fmaxf(0.0f, 1.0f + mu * vn / vt) : 0.0f;
            tx *= k;
            ty *= k;
        }
        *vx = tx;
        *vy = ty;
    }
}

/* Stage 2 for active block k: merge its tiles (stage 1b) into a block-sized
 * buffer, then momentum to velocity, gravity and the solid boundaries, into
 * gvx/gvy. Returns its count of nodes whose velocity is not finite. */
static int grid_update_block(mpmWorld *w, int k, unsigned ep, float gx, float gy) {
    mpmStepScratch *s = w->ss;
    mpmGridNode merged[MPM_BLOCK * MPM_BLOCK];
    int bx = k % w->nbx, by = k / w->nbx, bad = 0, r[4];
    int x0 = bx * MPM_BLOCK, y0 = by * MPM_BLOCK;
    p2g_merge_block(w, k, ep, (float *)merged, MPM_BLOCK, r);
    /* Only the nodes with mass: g2p reads a node only if one of its
     * particles scattered to it this substep (the same stencil), so a node
     * without mass is never read and its velocity is left as it was. */
    for (int y = y0 + r[2]; y < y0 + r[3]; y++) {
        for (int x = x0 + r[0]; x < x0 + r[1]; x++) {
            const mpmGridNode *g = merged + (y - y0) * MPM_BLOCK + (x - x0);
            size_t id = (size_t)y * w->nx + x;
            if (g->m <= 0.0f) {
                s->gvx[id] = s->gvy[id] = 0.0f;
                continue;
            }
            float vx = g->px / g->m + gx, vy = g->py / g->m + gy;
            if (w->solid[id] || w->normal[2 * id] != 0.0f || w->normal[2 * id + 1] != 0.0f)
                boundary(w, w->normal[2 * id], w->normal[2 * id + 1], w->def.friction + g->mu / g->m, &vx, &vy);
            bad += !(mpm__finite(vx) && mpm__finite(vy));
            s->gvx[id] = vx;
            s->gvy[id] = vy;
        }
    }
    return bad;
}

/* Stage 2 on the team: the active blocks, in chunks (see next_chunk).
 * Returns this thread's count of nodes whose velocity is not finite. */
static int grid_update_team(mpmWorld *w, float dt, unsigned ep) {
    const float gx = dt * w->def.gravity[0], gy = dt * w->def.gravity[1];
    mpmStepScratch *s = w->ss;
    const int me = omp_get_thread_num();
    int bad = 0;
    for (int q0, q1, from; next_chunk(s, me, PHASE_GRID, 1, &q0, &q1, &from);)
        for (int q = q0; q < q1; q++) bad += grid_update_block(w, s->active[q], ep, gx, gy);
    return bad;
}

/* ---- 3. grid to particles and 4. particle update ---------------------------------
 * One pass over the particles (each particle's update needs only its own g2p
 * result): g2p_update_batch below, after the helpers of stage 4. */

/* A position is blocked if it, or its float rounding (what the API reports),
 * lies in a solid cell: a particle just below a wall must not be reported
 * on it. */
static int blocked(const mpmWorld *w, double x, double y) {
    return mpm__cell_solid(w, x, y) || mpm__cell_solid(w, (float)x, (float)y);
}

/* Move particle i, which leaves its cell, by dt v, never into a solid cell: a
 * blocked axis is dropped (the particle slides along the wall) and its velocity
 * component zeroed. The corner test stops a diagonal step between two solid
 * cells. Since the CFL bound keeps a step below one cell, nothing tunnels
 * through a one-cell wall. */
static void advect(mpmWorld *w, int i, float dt, float v[2]) {
    mpmParticles *p = &w->p;
    double x = p->x[i], y = p->y[i];
    double nx = x + (double)dt * v[0], ny = y + (double)dt * v[1];
    if (!blocked(w, nx, ny) && !(blocked(w, nx, y) && blocked(w, x, ny))) {
        p->x[i] = nx;
        p->y[i] = ny;
        return;
    }
    if (!blocked(w, nx, y)) {
        p->x[i] = nx;
        v[1] = 0.0f;
    } else if (!blocked(w, x, ny)) {
        p->y[i] = ny;
        v[0] = 0.0f;
    } else {
        v[0] = v[1] = 0.0f;
    }
}

/* Stage 4's F update for particles i0 .. i0+n-1 (elastic or plastic models),
 * with their C in c00 .. c11: F^{n+1} = (I + dt C) F^n (Hu et al. 2018, eq. 17
 * with grad v = C). A non-finite result (or det) keeps the old F and clears
 * on[l] (no plasticity then). Returns the count of such particles. */
static int update_f(mpmWorld *w, int i0, int n, const float *c00, const float *c01, const float *c10, const float *c11,
                    float dt, int *on) {
    float *restrict f00 = w->p.f00 + i0, *restrict f01 = w->p.f01 + i0, *restrict f10 = w->p.f10 + i0,
                   *restrict f11 = w->p.f11 + i0;
    int bad = 0;
    for (int l = 0; l < n; l++) {
        float a00 = 1.0f + dt * c00[l], a01 = dt * c01[l], a10 = dt * c10[l], a11 = 1.0f + dt * c11[l];
        float g00 = a00 * f00[l] + a01 * f10[l], g01 = a00 * f01[l] + a01 * f11[l];
        float g10 = a10 * f00[l] + a11 * f10[l], g11 = a10 * f01[l] + a11 * f11[l];
        /* finite entries and a finite det F (what mpm_particles_get_j reports): a
         * blown-up F of ~1e21 has finite entries but no representable J */
        int ok = mpm__finite(g00) & mpm__finite(g01) & mpm__finite(g10) & mpm__finite(g11) &
                 mpm__finite(g00 * g11 - g01 * g10);
        /* selects on the bits: as conditional stores these loops vectorise only with masked stores */
        f00[l] = mpm__select_bits(ok, g00, f00[l]); f01[l] = mpm__select_bits(ok, g01, f01[l]);
        f10[l] = mpm__select_bits(ok, g10, f10[l]); f11[l] = mpm__select_bits(ok, g11, f11[l]);
        on[l] = ok;
        bad += !ok;
    }
    return bad;
}


static void extremes_init(Extremes *e) {
    e->v2 = 0.0f;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        e->jlo[m] = INFINITY;
        e->jhi[m] = -INFINITY;
    }
}

static inline void extremes_add(Extremes *e, int m, float v2, float j) {
    if (v2 > e->v2) e->v2 = v2;
    if (j < e->jlo[m]) e->jlo[m] = j;
    if (j > e->jhi[m]) e->jhi[m] = j;
}

static void extremes_merge(Extremes *into, const Extremes *e) {
    if (e->v2 > into->v2) into->v2 = e->v2;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        if (e->jlo[m] < into->jlo[m]) into->jlo[m] = e->jlo[m];
        if (e->jhi[m] > into->jhi[m]) into->jhi[m] = e->jhi[m];
    }
}

static void extremes_speeds(const mpmWorld *w, const Extremes *e, float *vmax, float *cmax) {
    float c = 0.0f;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        if (!(e->jlo[m] <= e->jhi[m])) continue; /* no particle of this material */
        c = fmaxf(c, mpm__wave_speed_j(w, m, e->jlo[m]));
        c = fmaxf(c, mpm__wave_speed_j(w, m, e->jhi[m]));
    }
    *vmax = sqrtf(e->v2);
    *cmax = c;
}

/* The separable g2p's column sums of lanes 0 .. n-1 of a batch (see
 * g2p_update_batch): S_q = sum_r wy_r v(q, r) and U_q = sum_r r wy_r v(q, r)
 * for q = 0, 1, 2, each as (wy0 v0 + wy1 v1) + wy2 v2 and (wy1 v1 + wy2 v2)
 * + wy2 v2, the order of the one-particle code. One lane's stencil row
 * v(0..2, r) is three consecutive floats: with SSE/AVX it is read as one
 * 4-lane load (the fourth node is read and discarded; gvx/gvy have padding
 * for it), the sums run across q, and 4x4 transposes turn 4 lanes' rows into
 * the per-q arrays the batch loop reads. Reading the stencil across the
 * batch instead compiles to 18 gathers per 8 particles, and a gather is
 * slow on CPUs with the Gather Data Sampling microcode mitigation (Skylake
 * to Tiger Lake). */
typedef struct Columns {
    float sx[3][MPM_BATCH], sy[3][MPM_BATCH], ux[3][MPM_BATCH], uy[3][MPM_BATCH];
} Columns;

#if !defined(MPM_SSE) /* the build without SIMD (clang warns of an unused static function) */
MPM_INLINE void batch_columns_scalar(const float *gvx, const float *gvy, int nx, const Batch *b, int l, Columns *o) {
    const int c = b->base[l];
    const float wy0 = b->wy[0][l], wy1 = b->wy[1][l], wy2 = b->wy[2][l];
    for (int q = 0; q < 3; q++) {
        const float px0 = wy0 * gvx[c + q], px1 = wy1 * gvx[c + q + nx], px2 = wy2 * gvx[c + q + 2 * nx];
        const float py0 = wy0 * gvy[c + q], py1 = wy1 * gvy[c + q + nx], py2 = wy2 * gvy[c + q + 2 * nx];
        o->sx[q][l] = (px0 + px1) + px2;
        o->sy[q][l] = (py0 + py1) + py2;
        o->ux[q][l] = (px1 + px2) + px2;
        o->uy[q][l] = (py1 + py2) + py2;
    }
}
#endif

MPM_INLINE void batch_columns(const float *gvx, const float *gvy, int nx, const Batch *b, int n, Columns *o) {
    int l = 0;
#if defined(MPM_AVX)
    /* x in the low 4 lanes, y in the high 4: one 8-lane op does both */
    for (; l < n; l += 4) {
        __m256 S[4], U[4];
        for (int j = 0; j < 4; j++) {
            const int lj = l + j < n ? l + j : n - 1; /* lanes past n: a copy, never read */
            const float *gx = gvx + b->base[lj], *gy = gvy + b->base[lj];
#define ROW_(r) _mm256_mul_ps(_mm256_set1_ps(b->wy[r][lj]), \
                              _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(gx + (r) * nx)), _mm_loadu_ps(gy + (r) * nx), 1))
            const __m256 p0 = ROW_(0), p1 = ROW_(1), p2 = ROW_(2);
#undef ROW_
            S[j] = _mm256_add_ps(_mm256_add_ps(p0, p1), p2);
            U[j] = _mm256_add_ps(_mm256_add_ps(p1, p2), p2);
        }
        /* in-lane 4x4 transposes: t_q holds q of lanes l .. l+3 (x | y) */
#define TRANSPOSE_STORE_(V, OX, OY)                                                                   \
        do {                                                                                          \
            const __m256 a_ = _mm256_unpacklo_ps(V[0], V[1]), b_ = _mm256_unpacklo_ps(V[2], V[3]);    \
            const __m256 c_ = _mm256_unpackhi_ps(V[0], V[1]), d_ = _mm256_unpackhi_ps(V[2], V[3]);    \
            const __m256 t0_ = _mm256_shuffle_ps(a_, b_, 0x44), t1_ = _mm256_shuffle_ps(a_, b_, 0xEE); \
            const __m256 t2_ = _mm256_shuffle_ps(c_, d_, 0x44);                                       \
            _mm_storeu_ps(&OX[0][l], _mm256_castps256_ps128(t0_));                                    \
            _mm_storeu_ps(&OX[1][l], _mm256_castps256_ps128(t1_));                                    \
            _mm_storeu_ps(&OX[2][l], _mm256_castps256_ps128(t2_));                                    \
            _mm_storeu_ps(&OY[0][l], _mm256_extractf128_ps(t0_, 1));                                  \
            _mm_storeu_ps(&OY[1][l], _mm256_extractf128_ps(t1_, 1));                                  \
            _mm_storeu_ps(&OY[2][l], _mm256_extractf128_ps(t2_, 1));                                  \
        } while (0)
        TRANSPOSE_STORE_(S, o->sx, o->sy);
        TRANSPOSE_STORE_(U, o->ux, o->uy);
#undef TRANSPOSE_STORE_
    }
#elif defined(MPM_SSE)
    for (; l < n; l += 4) {
        for (int axis = 0; axis < 2; axis++) {
            const float *g = axis ? gvy : gvx;
            __m128 S[4], U[4];
            for (int j = 0; j < 4; j++) {
                const int lj = l + j < n ? l + j : n - 1; /* lanes past n: a copy, never read */
                const float *gr = g + b->base[lj];
                const __m128 p0 = _mm_mul_ps(_mm_set1_ps(b->wy[0][lj]), _mm_loadu_ps(gr));
                const __m128 p1 = _mm_mul_ps(_mm_set1_ps(b->wy[1][lj]), _mm_loadu_ps(gr + nx));
                const __m128 p2 = _mm_mul_ps(_mm_set1_ps(b->wy[2][lj]), _mm_loadu_ps(gr + 2 * nx));
                S[j] = _mm_add_ps(_mm_add_ps(p0, p1), p2);
                U[j] = _mm_add_ps(_mm_add_ps(p1, p2), p2);
            }
            _MM_TRANSPOSE4_PS(S[0], S[1], S[2], S[3]);
            _MM_TRANSPOSE4_PS(U[0], U[1], U[2], U[3]);
            float(*os)[MPM_BATCH] = axis ? o->sy : o->sx, (*ou)[MPM_BATCH] = axis ? o->uy : o->ux;
            for (int q = 0; q < 3; q++) {
                _mm_storeu_ps(&os[q][l], S[q]);
                _mm_storeu_ps(&ou[q][l], U[q]);
            }
        }
    }
#else
    for (; l < n; l++) batch_columns_scalar(gvx, gvy, nx, b, l, o);
#endif
}

/* Stages 3 and 4 for particles i0 .. i0+n-1: g2p, the J and position
 * updates and the stores across the batch, then per particle only what needs
 * it (a particle that leaves its cell: the wall test; elastic and plastic
 * models: F and plasticity). Returns the count of particles whose F/J would be
 * non-finite (their F/J is kept). */
MPM_INLINE int g2p_update_batch(mpmWorld *w, const MatTable *t, int i0, int n, float dt, Extremes *e) {
    mpmParticles *p = &w->p;
    const float dx = w->dx, inv_dx = w->inv_dx;
    const int nx = w->nx;
    Batch b;
    batch_stencil_kept(w, i0, n, &b);
    Columns cs;
    batch_columns(w->ss->gvx, w->ss->gvy, nx, &b, n, &cs);
    float V[2][MPM_BATCH], C[4][MPM_BATCH];
    int fix[MPM_BATCH]; /* 1: leaves its cell, 2: not a fluid (bits) */
    /* g2p: v = sum w v_i, C = 4/dx^2 sum w v_i (x_i - x_p)^T (APIC, Jiang et al.
     * 2015, eq. 10). Separably: with the column sums S_q = sum_r wy_r v(q, r)
     * and U_q = sum_r r wy_r v(q, r) (batch_columns), and x_i - x_p =
     * dx ((q, r) - (fx, fy)),
     *   v = sum_q wx_q S_q,
     *   sum w v (x_i - x_p) = dx (sum_q q wx_q S_q - fx v),
     *   sum w v (y_i - y_p) = dx (sum_q wx_q U_q - fy v),
     * about 80 operations per particle instead of 120 node by node. */
    const float k = 4.0f * inv_dx * inv_dx;
    double *X = p->x + i0, *Y = p->y + i0;
    float *J = p->j + i0, *VX = p->vx + i0, *VY = p->vy + i0;
    float *C00 = p->c00 + i0, *C01 = p->c01 + i0, *C10 = p->c10 + i0, *C11 = p->c11 + i0;
    const double ddt = (double)dt, dinv = (double)inv_dx;
    /* float rounding moves a position by at most 2^-24 of its value, so by
     * less than 2^-24 of the domain's cells; gm is four times that */
    const double gm = (double)(nx > w->ny ? nx : w->ny) * (1.0 / 4194304.0);
    const int same = batch_one_material(&b, n); /* then F and extremes across the batch */
    /* fluid or not, per lane: broadcast for one material (a table lookup per
     * lane compiles to a gather, see batch_columns) */
    int fl[MPM_BATCH];
    if (same) {
        const int f0 = t->fluid[b.mat[0]];
        for (int l = 0; l < n; l++) fl[l] = f0;
    } else {
        for (int l = 0; l < n; l++) fl[l] = t->fluid[b.mat[l]];
    }
    int bad = 0, nfix = 0;
#pragma omp simd reduction(+ : bad)
    for (int l = 0; l < n; l++) {
        float vx = 0.0f, vy = 0.0f, mx = 0.0f, my = 0.0f, nx_ = 0.0f, ny_ = 0.0f;
        const float fx = b.fx[l], fy = b.fy[l];
#pragma GCC unroll 3
        for (int q = 0; q < 3; q++) {
            const float wq = b.wx[q][l];
            const float sx = wq * cs.sx[q][l], sy = wq * cs.sy[q][l];
            vx += sx;
            vy += sy;
            mx += (float)q * sx;
            my += (float)q * sy;
            nx_ += wq * cs.ux[q][l];
            ny_ += wq * cs.uy[q][l];
        }
        float b00 = dx * (mx - fx * vx), b01 = dx * (nx_ - fy * vx);
        float b10 = dx * (my - fx * vy), b11 = dx * (ny_ - fy * vy);
        float c00 = k * b00, c01 = k * b01, c10 = k * b10, c11 = k * b11;
        V[0][l] = VX[l] = vx;
        V[1][l] = VY[l] = vy;
        C[0][l] = C00[l] = c00; C[1][l] = C01[l] = c01; C[2][l] = C10[l] = c10; C[3][l] = C11[l] = c11;
        /* fluids: dJ/dt = J div v, with div v = tr C (no F), integrated exactly
         * for C constant over the substep, J det exp(dt C) = J exp(dt tr C): it
         * never reaches 0, where the first-order J (1 + dt tr C) could for a
         * fast-collapsing droplet */
        int fluid = fl[l];
        float Jo = J[l], Jn = Jo * mpm__expf(dt * (c00 + c11));
        int ok = mpm__finite(Jn) & (Jn > 0.0f);
        J[l] = mpm__select_bits(fluid & ok, Jn, Jo); /* not a conditional store: see update_f */
        bad += fluid & !ok;
        fix[l] = (!fluid) << 1;
    }
#pragma omp simd reduction(+ : nfix)
    for (int l = 0; l < n; l++) {
        /* Advection fast path: a particle whose new position stays inside its
         * current cell, by more than the float rounding of any position in the
         * domain (gm cells), cannot become blocked: its cell is free, and so
         * is the float rounding the API reports. Range tests on the current
         * cell: the new position is never converted to int, so a huge velocity
         * cannot overflow the conversion; NaN fails every test
         * and takes the slow path, as does any position close to a cell edge. */
        double x = X[l], y = Y[l], nxp = x + ddt * V[0][l], nyp = y + ddt * V[1][l];
        double cx = (double)(int)(x * dinv), cy = (double)(int)(y * dinv);
        double gx = nxp * dinv, gy = nyp * dinv;
        int stay = (gx >= cx + gm) & (gx < cx + (1.0 - gm)) & (gy >= cy + gm) & (gy < cy + (1.0 - gm));
        X[l] = stay ? nxp : x;
        Y[l] = stay ? nyp : y;
        fix[l] |= !stay;
        nfix += fix[l] != 0;
    }
    if (same && !t->fluid[b.mat[0]]) {
        /* one elastic or plastic material: F and plasticity across the batch */
        int on[MPM_BATCH];
        bad += update_f(w, i0, n, C[0], C[1], C[2], C[3], dt, on);
        if (t->plastic[b.mat[0]]) mpm__plasticity_batch(w, b.mat[0], i0, n, on);
        nfix = 0;
        for (int l = 0; l < n; l++) nfix += (fix[l] &= 1) != 0;
    }
    if (nfix) {
        for (int l = 0; l < n; l++) {
            if (!fix[l]) continue;
            int i = i0 + l, m = b.mat[l];
            if (fix[l] & 1) {
                float v[2] = {V[0][l], V[1][l]};
                advect(w, i, dt, v);
                V[0][l] = VX[l] = v[0];
                V[1][l] = VY[l] = v[1];
            }
            if (fix[l] & 2) {
                int on;
                bad += update_f(w, i, 1, &C[0][l], &C[1][l], &C[2][l], &C[3][l], dt, &on);
                if (t->plastic[m]) mpm__plasticity_batch(w, m, i, 1, &on);
            }
            if (!same) extremes_add(e, m, V[0][l] * V[0][l] + V[1][l] * V[1][l], J[l]);
        }
    }
    if (same) {
        float v2 = 0.0f, jlo = INFINITY, jhi = -INFINITY;
#pragma omp simd reduction(max : v2, jhi) reduction(min : jlo)
        for (int l = 0; l < n; l++) {
            float s2 = V[0][l] * V[0][l] + V[1][l] * V[1][l];
            v2 = s2 > v2 ? s2 : v2;
            jlo = J[l] < jlo ? J[l] : jlo;
            jhi = J[l] > jhi ? J[l] : jhi;
        }
        extremes_add(e, b.mat[0], v2, jlo);
        extremes_add(e, b.mat[0], v2, jhi);
    } else {
        for (int l = 0; l < n; l++)
            if (!fix[l]) extremes_add(e, b.mat[l], V[0][l] * V[0][l] + V[1][l] * V[1][l], J[l]);
    }
    return bad;
}

/* Stages 3 and 4 on the team, over every particle. Returns this thread's
 * count of particles whose deformation would have become non-finite; leaves
 * its speed and J extremes (for the next substep's CFL bound) and its tally
 * of the substep in its Share. Ends without a barrier. */
static int g2p_update_team(mpmWorld *w, const MatTable *t, float dt, Tally *tally) {
    mpmStepScratch *s = w->ss;
    Share *sh = s->share;
    const int me = omp_get_thread_num();
    const double t0 = omp_get_wtime();
    double done = 0.0, stolen = 0.0;
    int bad = 0;
    Extremes e;
    extremes_init(&e);
    /* chunks of whole batches of particles (the owner's run costs wpp per particle) */
    for (int i, end, got, from; (got = next_chunk(s, me, PHASE_MOVE, MPM_BATCH, &i, &end, &from));) {
        double c = (end - i) * sh[from].wpp;
        done += c;
        if (got == 2) stolen += c;
        for (int i0 = i; i0 < end; i0 += MPM_BATCH)
            bad += end - i0 >= MPM_BATCH ? g2p_update_batch(w, t, i0, MPM_BATCH, dt, &e) /* constant trip counts */
                                         : g2p_update_batch(w, t, i0, end - i0, dt, &e);
    }
    sh[me].busy += tally->busy + (omp_get_wtime() - t0);
    sh[me].done += tally->done + done;
    sh[me].stolen += tally->stolen + stolen;
    sh[me].ext = e;
    /* counted here, where no thread reads it (see needs_split) */
    if (me == 0) s->since_split++;
    return bad;
}

/* ---- substep control ---------------------------------------------------------------- */

static void speeds(const mpmWorld *w, float *vmax, float *cmax) {
    const mpmParticles *p = &w->p;
    int n = p->count, nt = n < 8192 ? 1 : world_threads(w);
    Extremes all;
    extremes_init(&all);
#pragma omp parallel num_threads(nt)
    {
        Extremes e;
        extremes_init(&e);
#pragma omp for schedule(static) nowait
        for (int i = 0; i < n; i++) extremes_add(&e, p->mat[i], p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i], p->j[i]);
#pragma omp critical(mpm_extremes)
        extremes_merge(&all, &e);
    }
    extremes_speeds(w, &all, vmax, cmax);
}

/* CFL bound of explicit MPM: information may cross at most cfl of a cell per
 * substep, carried by the material (|v|) or by its elastic waves (c), cf. Sun,
 * Shinar & Schroeder 2020 and Fang et al. 2018. */
static float stable_dt(const mpmWorld *w, float vmax, float cmax) {
    float s = vmax + cmax;
    float dt = s > 0.0f ? w->def.cfl * w->dx / s : w->def.max_substep;
    /* An overflowing speed (|v|^2 beyond float) gives dt = 0: report the
     * smallest positive substep instead, so the step refuses it cleanly as
     * needing more than max_substeps (MPM_ERR_UNSTABLE). */
    if (!(dt > 0.0f)) dt = FLT_MIN;
    return fminf(dt, w->def.max_substep);
}

#ifndef MPM_AVX2_TU
float mpm_world_stable_substep(const mpmWorld *w) {
    if (!w) return 0.0f;
    float vmax, cmax;
    speeds(w, &vmax, &cmax);
    return stable_dt(w, vmax, cmax);
}

/* The AVX2 copy of the step where the build has one and the CPU has AVX2
 * (see internal.h; MPM_NO_AVX2 set in the environment when the world was
 * created keeps the baseline copy, for the tests that compare the two). */
int mpm_world_step(mpmWorld *w, float dt) {
#ifdef MPM_AVX2_VARIANT
    if (w && w->ss->avx2) return mpm__world_step_avx2(w, dt);
#endif
    return mpm__world_step(w, dt);
}
#endif

int mpm__world_step(mpmWorld *w, float dt) {
    if (!w) return MPM_ERR_NULL;
    if (!mpm__finite(dt) || dt <= 0.0f) return mpm__fail(w, MPM_ERR_INVALID, "dt must be finite and > 0 (got %g)", (double)dt);
    if (w->p.count == 0) {
        w->stats.substeps = 0;
        w->stats.time += dt;
        mpm__ok(w);
        return 0;
    }
    float vmax, cmax;
    speeds(w, &vmax, &cmax);
    double need = ceil((double)dt / (double)stable_dt(w, vmax, cmax));
    if (need > (double)w->def.max_substeps)
        return mpm__fail(w, MPM_ERR_UNSTABLE, "step of %g s needs %.0f substeps (speed %g m/s, wave speed %g m/s), over max_substeps %d",
                         (double)dt, need, (double)vmax, (double)cmax, w->def.max_substeps);
    MatTable t;
    mat_table(w, &t);
    int nt = sort_reserve(w, w->p.count < 2048 ? 1 : world_threads(w));
    int taken_all = 0, status = MPM_OK, grid_bad = 0, part_bad = 0; /* shared */
    const float drift0 = w->drift;
    const unsigned epoch0 = w->ss->epoch;
#pragma omp parallel num_threads(nt)
    {
        /* Every thread runs the controller itself, on the same shared inputs
         * (the extremes and tallies in the Shares, part_bad), which no thread
         * writes between the particle pass's barrier and the next scatter:
         * all take the same decisions, and a substep needs no `single` of
         * its own. Thread 0 alone writes the world's stats and errors. */
        const int me = omp_get_thread_num(), T = omp_get_num_threads();
        double left = dt, kleft = 1.0;
        int taken = 0, go = 0;
        float h = 0.0f, vm = vmax, cm = cmax, drift = drift0;
        for (;;) {
            if (go) {
                /* the substep just done: its speeds set the next bound */
                Extremes all;
                extremes_init(&all);
                for (int u = 0; u < T; u++) extremes_merge(&all, &w->ss->share[u].ext);
                extremes_speeds(w, &all, &vm, &cm);
                drift += vm * h * w->inv_dx;
                taken++;
                if (me == 0) {
                    w->stats.total_substeps++;
                    w->stats.time += h;
                    w->stats.last_substep = h;
                }
                left = kleft > 1.0 ? left - h : 0.0;
                if (part_bad) {
                    if (me == 0)
                        status = mpm__fail(w, MPM_ERR_UNSTABLE, "deformation of %d particles would overflow; kept their previous F/J",
                                           part_bad);
                    left = 0.0;
                }
            }
            /* equal substeps over what is left, each within the current CFL bound */
            go = 0;
            if (left > 0.0) {
                if (taken >= w->def.max_substeps) {
                    if (me == 0)
                        status = mpm__fail(w, MPM_ERR_UNSTABLE, "max_substeps %d reached with %g s of the step left (speed %g m/s)",
                                           w->def.max_substeps, left, (double)vm);
                } else {
                    double h0 = stable_dt(w, vm, cm);
                    kleft = ceil(left / h0);
                    h = (float)(left / kleft);
                    go = 1;
                }
            }
            if (!go) break;
            int sort_now = drift > MAX_DRIFT;
            const float moved = drift; /* since the last sort */
            Tally tally = {0.0, 0.0, 0.0};
            if (sort_now) {
                drift = 0.0f; /* sort_team splits and loads the claims */
            } else if (needs_split(w, T)) {
                /* every thread has decided before partition changes what
                 * needs_split reads (only on the rare substeps that split) */
                team_barrier(w->ss, T);
                if (me == 0) {
                    partition(w, T);
                    claims_reset(w, T);
                }
                team_barrier(w->ss, T);
            } else {
                claims_load(w, me);
            }
            const unsigned ep = epoch0 + (unsigned)taken + 1u;
            p2g_team(w, &t, h, sort_now, moved, ep, &tally);
            if (w->ss->nomem) break; /* set by sort_team's thread 0 before a barrier: seen by all */
            int bad = grid_update_team(w, h, ep);
            if (bad) {
#pragma omp atomic
                grid_bad += bad;
            }
            team_barrier(w->ss, T);
            if (grid_bad) break;
            bad = g2p_update_team(w, &t, h, &tally);
            if (bad) {
#pragma omp atomic
                part_bad += bad;
            }
            team_barrier(w->ss, T);
        }
        if (me == 0) {
            taken_all = taken;
            w->drift = drift;
        }
    }
    int taken = taken_all;
    w->ss->epoch = epoch0 + (unsigned)taken + 1u; /* past any epoch this step used */
    if (w->ss->nomem) {
        w->ss->nomem = 0;
        w->drift = MPM_ORDER_INVALID; /* the block lists are incomplete: rebuild them next time */
        status = mpm__fail(w, MPM_ERR_NOMEM, "out of memory for the scatter tiles");
    } else if (grid_bad) {
        status = mpm__fail(w, MPM_ERR_UNSTABLE, "grid velocity not finite at %d nodes; particles left unchanged", grid_bad);
    }
    w->stats.substeps = taken;
    mpm__refresh_stats(w);
    if (status != MPM_OK) return status;
    mpm__ok(w);
    return taken;
}
