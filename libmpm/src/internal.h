/* Internal types of libmpm: the world, its particle store and grid. Not installed. */
#ifndef MPM_INTERNAL_H
#define MPM_INTERNAL_H

#include "mpm.h"
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

/* Run-time ISA dispatch. A GCC build for x86-64 without AVX2 in its baseline
 * (the Python bindings build for plain x86-64, so that the extension runs on
 * any x86-64 CPU) also compiles step.c and the constitutive models of
 * materials.c for AVX2 (step_avx2.c, materials_avx2.c, under
 * `#pragma GCC target`); mpm_world_step runs that copy when the CPU has AVX2.
 * Both copies do the same arithmetic in the same order (no FMA contraction
 * under -std=c99), so they give bit-identical results. In the AVX2 copy
 * (MPM_AVX2_TU) the functions it defines carry an _avx2 suffix. */
#include "isa.h" /* MPM_AVX2_VARIANT */
#ifdef MPM_AVX2_TU
#define mpm__world_step mpm__world_step_avx2
#define mpm__stress mpm__stress_avx2
#define mpm__stress_batch mpm__stress_batch_avx2
#define mpm__plasticity_batch mpm__plasticity_batch_avx2
#endif

/* Particles are stored as structure-of-arrays so each pass streams only the
 * fields it needs (a fluid never touches F). Besides x, y (double) and mat
 * (bytes), the float arrays are listed once, in MPM_PARTICLE_FLOATS, which
 * allocation, hashing, sorting and erasing iterate: X(name, hashed), where
 * hashed says whether mpm_world_hash covers the array (the rest volume does
 * not change in a step, so it is left out). */
#define MPM_PARTICLE_FLOATS(X)                                                                    \
    X(vx, 1) X(vy, 1) X(c00, 1) X(c01, 1) X(c10, 1) X(c11, 1) X(f00, 1) X(f01, 1) X(f10, 1) X(f11, 1) \
    X(j, 1) X(vol, 0)
#define MPM_COUNT_FLOAT_(name, hashed) +1
enum { MPM_NFLOAT = 0 MPM_PARTICLE_FLOATS(MPM_COUNT_FLOAT_) }; /* how many float arrays */

typedef struct mpmParticles {
    int count, capacity;
    double *x, *y;         /* position, m: double, so that long flights accumulate no
                            * float rounding bias (x += dt v in float drifts ~1e-5) */
    float *vx, *vy;        /* velocity, m/s */
    float *c00, *c01, *c10, *c11; /* APIC/MLS affine velocity field C, 1/s */
    float *f00, *f01, *f10, *f11; /* deformation gradient F (identity for fluids) */
    float *j;              /* fluid: volume ratio J; snow: plastic Jp; others: det F (cache) */
    float *vol;            /* rest volume, m^2 */
    uint8_t *mat;          /* material id */
} mpmParticles;

/* Grid node (i, j) sits at the centre of cell (i, j): ((i+0.5) dx, (j+0.5) dx). */
typedef struct mpmGridNode {
    float m, px, py; /* mass, then momentum (P2G) or velocity (after the grid update) */
    float mu;        /* mass-weighted wall friction coefficient (sum of w m mu_material) */
} mpmGridNode;

/* Lame parameters and derived constants of one material slot, cached at set time. */
typedef struct mpmMaterialCache {
    float mu, lambda;      /* Lame parameters, Pa */
    float wave_speed;      /* P-wave speed sqrt((lambda + 2 mu)/rho), m/s, before hardening */
    float stable_speed;    /* sqrt(2 (lambda + mu)/rho), m/s, before hardening: the explicit
                              substep is stable only while dt < dx / stable_speed */
    float dp_alpha;        /* Drucker-Prager slope (SAND) */
    float dp_k;            /* Drucker-Prager cohesion term (SAND), Pa */
} mpmMaterialCache;

/* Side of a grid block in cells: particles are sorted by block, the scatter
 * is colored by block, and the grid is cleared and updated block by block. */
#define MPM_BAND 8
#define MPM_BLOCK MPM_BAND

typedef struct mpmStepScratch mpmStepScratch; /* defined in step.c */

/* A world's drift after particles were added, removed or reordered outside a
 * step: larger than any bound, so the next substep re-sorts before it scatters. */
#define MPM_ORDER_INVALID 1e30f

struct mpmWorld {
    mpmWorldDef def;
    mpmMaterialCache cache[MPM_MAX_MATERIALS];
    int nx, ny;            /* grid size in cells (= nodes) */
    float dx, inv_dx;
    mpmParticles p;
    mpmGridNode *grid;     /* nx*ny nodes */
    uint8_t *solid;        /* nx*ny tags, 0 = empty */
    float *normal;         /* 2*nx*ny outward wall normals at solid nodes (0 if none) */
    /* scatter order: particles are kept sorted by 8x8 block, block rows ("bands") major */
    int nbands, nbx;       /* bands (block rows) and blocks per band */
    int *block_count;      /* nbands * nbx + 1: after a sort, block k holds particles
                            * block_count[k] .. block_count[k+1]-1 (block = 8x8 cells) */
    int *key;              /* block key of each particle, capacity */
    int *perm;             /* scratch for the sort, capacity */
    float drift;           /* largest displacement since the last sort, cells, or
                            * MPM_ORDER_INVALID */
    mpmStepScratch *ss;    /* step.c's sparse-block and sort state (mpm__step_alloc) */
    void *lanes;           /* the one block every per-particle array is carved from (mpmLanes) */
    mpmStats stats;
    char error[256];
};

/* ---- sizes ---- */
/* n * size bytes, saturating at PTRDIFF_MAX (the largest object C allows): a
 * request that would overflow then fails in malloc (MPM_ERR_NOMEM) instead of
 * allocating a wrapped, too-small block. Every allocation sized by a product
 * goes through it (calloc checks its own product). docs/RELIABILITY.md lists
 * each size and its bound. */
#define MPM_SIZE_LIMIT ((size_t)PTRDIFF_MAX)
static inline size_t mpm__bytes(size_t n, size_t size) {
    return size != 0 && n > MPM_SIZE_LIMIT / size ? MPM_SIZE_LIMIT : n * size;
}

/* ---- core.c: errors ---- */
int mpm__fail(mpmWorld *w, int status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
void mpm__ok(mpmWorld *w);

/* ---- materials.c ---- */
int mpm__material_check(const mpmMaterialDef *m, char *why, size_t n);
void mpm__material_cache(const mpmMaterialDef *m, mpmMaterialCache *c);
/* Kirchhoff stress tau = P F^T of particle i (row-major 2x2), any model. */
void mpm__stress(const mpmWorld *w, int i, float tau[4]);
/* Across a batch of n <= MPM_BATCH particles i0 .. i0+n-1 of one material id:
 * the stress of an elastic, snow or sand model, and the plastic return mapping
 * (snow, sand) after F is updated, for the lanes with on[l] set. Vectorised,
 * one model per loop; the one place each model's maths lives. */
#define MPM_BATCH 16
void mpm__stress_batch(const mpmWorld *w, int id, int i0, int n, float tau[4][MPM_BATCH]);
void mpm__plasticity_batch(mpmWorld *w, int id, int i0, int n, const int *on);
float mpm__wave_speed_j(const mpmWorld *w, int material, float j); /* monotone in j */
/* What the rest of the library needs to know of a material's model, so that
 * only materials.c names the models: adding one means its maths there and its
 * row in mpm__model_traits. */
typedef struct mpmModelTraits {
    int fluid;    /* J-only particle: no F; the stress from J (and C if viscous) */
    int inviscid; /* a fluid whose stress is mpm__fluid_tau(J) alone (the P2G fast path) */
    int uses_f;   /* tracks F; stress by mpm__stress_batch */
    int plastic;  /* has a return mapping (mpm__plasticity_batch) */
    int j_is_jp;  /* the j field is the plastic Jp: the volume ratio is det F Jp */
    float cost;   /* a particle-substep's cost relative to an inviscid fluid's */
} mpmModelTraits;
mpmModelTraits mpm__model_traits(const mpmMaterialDef *m);
/* The traits of every material slot of w, for loops over particles. */
void mpm__traits_table(const mpmWorld *w, mpmModelTraits t[MPM_MAX_MATERIALS]);

/* Volume ratio J of particle i of a model with traits t: det F (times Jp for
 * snow), or the tracked J of a fluid. */
static inline float mpm__model_j(const mpmParticles *p, int i, const mpmModelTraits *t) {
    if (!t->uses_f) return p->j[i];
    float d = p->f00[i] * p->f11[i] - p->f01[i] * p->f10[i];
    return t->j_is_jp ? d * p->j[i] : d;
}

/* ---- particles.c ---- */
void mpm__particles_remove(mpmWorld *w, const uint8_t *kill);
void mpm__particle_init_state(mpmWorld *w, int i, int material, float x, float y, float vx, float vy, float vol);

/* ---- stats.c ---- */
void mpm__refresh_stats(mpmWorld *w); /* after every change of the particles */

/* ---- step.c ---- */
/* Per-particle arrays ("lanes": the particles, key, perm, and step.c's stencil
 * cache and sort spares) are carved from one block, each starting on its own
 * 64-byte line of a 4 KiB page. Allocated one by one, large arrays come from
 * mmap and all start at the same page offset: element i of the ~30 arrays a
 * particle pass or the sort's gather streams then falls in one L1 set (12
 * ways), and loads alias stores 4 KiB apart, which slows the sort's gather
 * severalfold. mpm__lanes_take with base NULL only counts, so that a first
 * pass sizes the block. */
typedef struct mpmLanes {
    char *base; /* page-aligned block, or NULL: count only */
    size_t off; /* bytes used */
    unsigned n; /* lanes taken */
} mpmLanes;
void *mpm__lanes_take(mpmLanes *l, size_t bytes);
void mpm__step_lanes(mpmWorld *w, mpmLanes *l); /* step.c's lanes */
int mpm__step_alloc(mpmWorld *w);   /* called by mpm_world_create; MPM_OK or MPM_ERR_NOMEM */
void mpm__step_free(mpmWorld *w);   /* called by mpm_world_destroy */
void mpm__stage_p2g(mpmWorld *w, float dt); /* stage 1, exposed for the conservation tests */
int mpm__world_step(mpmWorld *w, float dt);  /* mpm_world_step in the build's baseline ISA */
#ifdef MPM_AVX2_VARIANT
int mpm__world_step_avx2(mpmWorld *w, float dt); /* the same, compiled for AVX2 (step_avx2.c) */
#endif

/* ---- reference.c ---- */
/* One substep of dt seconds by the scalar reference step (see reference.c):
 * no sort, no threads; MPM_OK or MPM_ERR_NOMEM. The tests compare it with the
 * fast step. */
int mpm__reference_step(mpmWorld *w, float dt);

/* ---- solid.c ---- */
void mpm__update_normals(mpmWorld *w);
void mpm__init_normals(mpmWorld *w); /* a new world: the border ring only */
/* Is the cell holding (x, y) metres solid? Outside the domain (or NaN/Inf)
 * counts as solid. Inline: the particle update asks it for every particle that
 * leaves its cell. */
static inline int mpm__cell_solid(const mpmWorld *w, double x, double y) {
    double gx = x * (double)w->inv_dx, gy = y * (double)w->inv_dx;
    /* test the range before converting to int */
    if (!(gx >= 0.0 && gy >= 0.0 && gx < (double)w->nx && gy < (double)w->ny)) return 1;
    int cx = (int)gx, cy = (int)gy;
    if (cx >= w->nx || cy >= w->ny) return 1;
    return w->solid[(size_t)cy * w->nx + cx] != 0;
}

/* ---- region.c: the regions of erase, convert, count, fill and solid edits ---- */
typedef struct mpmShape {
    int circle;
    float x0, y0, x1, y1; /* rectangle, or centre (x0, y0) and radius x1 */
} mpmShape;
/* MPM_OK, or MPM_ERR_INVALID (with the message) for a non-finite or empty region. */
int mpm__shape_check(mpmWorld *w, const mpmShape *s);
/* Rows r[0]..r[1] (inclusive, inside the border ring) holding every cell that
 * a point of the region may lie in; empty if r[0] > r[1]. */
void mpm__shape_rows(const mpmWorld *w, const mpmShape *s, int r[2]);
/* The same for the cells of row cy: columns r[0]..r[1], a superset of those
 * with a point of the region. */
void mpm__shape_span(const mpmWorld *w, const mpmShape *s, int cy, int r[2]);
/* Is the point (x, y) metres in the region? Decided in double, exact for any
 * finite region (see region.c). */
static inline int mpm__shape_contains(const mpmShape *s, double x, double y) {
    if (s->circle) {
        double dx = x - (double)s->x0, dy = y - (double)s->y0, r = (double)s->x1;
        return dx * dx + dy * dy <= r * r;
    }
    return x >= (double)s->x0 && x <= (double)s->x1 && y >= (double)s->y0 && y <= (double)s->y1;
}

/* ---- shared small maths ---- */
static inline int mpm__finite(float v) { return v - v == 0.0f; }

/* Isotropic Kirchhoff stress of the weakly compressible fluid, tau = K (J - 1)
 * (energy K (J - 1 - ln J); Cauchy pressure p = -tau/J = K (1/J - 1), which
 * grows without bound as J -> 0). Why this equation of state, and the wave
 * speed it implies: see mpm__stress in materials.c. Shared by mpm__stress and
 * step.c's fluid-only fast path so the two can never disagree. */
static inline float mpm__fluid_tau(float bulk, float J) { return bulk * (J - 1.0f); }

/* Its stiffness J d tau/dJ (= K J), Pa: sets the fluid's stability speed
 * sqrt(2 J (d tau/dJ) / rho0) (mpm__wave_speed_j). Keep it J times the
 * derivative of mpm__fluid_tau; for J <= 1 the wave speed uses the J = 1 value,
 * an upper bound only while this is increasing in J. */
static inline float mpm__fluid_stiffness(float bulk, float J) { return bulk * J; }

/* Quadratic B-spline weights (Hu et al. 2018, eq. 123 of the MPM course notes):
 * fx is the particle position relative to the base node, in [0.5, 1.5). */
static inline void mpm__weights(float fx, float w[3]) {
    float a = 1.5f - fx, c = fx - 0.5f;
    w[0] = 0.5f * a * a;
    w[2] = 0.5f * c * c;
    /* = 0.75 - (fx - 1)^2, written as the complement so the weights sum to 1
     * without a rounding bias (a biased sum slowly drains momentum). */
    w[1] = 1.0f - w[0] - w[2];
}

/* The 3x3 stencil of a particle at (x, y) metres: base node (bx, by) =
 * floor(x/dx - 1), offsets fx, fy in [0.5, 1.5) (grid units, from the base
 * node) and the weights along each axis. Shared by P2G, G2P and the mass splat
 * so that all three see the same nodes and weights. */
typedef struct mpmStencil {
    int bx, by;
    float fx, fy, wx[3], wy[3];
} mpmStencil;

static inline void mpm__stencil(double x, double y, float inv_dx, mpmStencil *s) {
    double gx = x * (double)inv_dx, gy = y * (double)inv_dx;
    s->bx = (int)(gx - 1.0);
    s->by = (int)(gy - 1.0);
    s->fx = (float)(gx - 0.5 - s->bx);
    s->fy = (float)(gy - 0.5 - s->by);
    mpm__weights(s->fx, s->wx);
    mpm__weights(s->fy, s->wy);
}

#endif
