/* The world's state: its particle store, grid and solids (world.c creates
 * and destroys it). Every file of the library that reads the state includes
 * this; none of it is installed. */
#ifndef MPM_WORLD_H
#define MPM_WORLD_H

#include "core.h"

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
    uint32_t *id;          /* stable id, given at add (mpm_particles_get_ids) */
} mpmParticles;

/* Grid node (i, j) sits at the centre of cell (i, j): ((i+0.5) dx, (j+0.5) dx). */
typedef struct mpmGridNode {
    float m, px, py; /* mass, then momentum (P2G) or velocity (after the grid update) */
    float mu;        /* mass-weighted wall friction coefficient (sum of w m mu_material) */
} mpmGridNode;

/* Lame parameters and derived constants of one material slot, cached at set time. */
typedef struct mpmMaterialCache {
    float mu, lambda;      /* Lame parameters, Pa (a fluid: lambda = bulk modulus) */
    float wave_speed;      /* P-wave speed sqrt((lambda + 2 mu)/rho), m/s, before hardening */
    float stable_speed;    /* sqrt(2 (lambda + mu)/rho), m/s, before hardening: the explicit
                              substep is stable only while dt < dx / stable_speed */
    float dp_alpha;        /* Drucker-Prager slope (SAND) */
    float dp_k;            /* Drucker-Prager cohesion term (SAND), Pa */
    float dp_rate_alpha;   /* mu(I): the cone slope's growth at large I (SAND; 0 = rate-independent) */
    float dp_rate_q;       /* mu(I): sqrt 2 d sqrt(rho / (lambda + mu)), m s (SAND): I = q dl / (dt sqrt(-tr e)) */
} mpmMaterialCache;

/* Side of a grid block in cells: particles are sorted by block, the scatter
 * is colored by block, and the grid is cleared and updated block by block. */
#define MPM_BLOCK 8

typedef struct mpmStepScratch mpmStepScratch; /* the step's own state (scratch.h) */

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
    mpmStepScratch *ss;    /* the step's sparse-block, sort and team state (scratch.h) */
    void *lanes;           /* the one block every per-particle array is carved from (mpmLanes) */
    uint64_t next_id;      /* the id the next added particle gets; ids end at UINT32_MAX */
    mpmStats stats;
    char error[256];
};

#endif
