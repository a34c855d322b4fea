/* The batch kernels: the hot loops of the step, behind a table of pointers
 * that each world fills once (kernels.c), so that a build for a plain
 * baseline (the Python extension's x86-64) can run a copy compiled for a
 * wider instruction set (kernels_avx2.c) on a CPU that has it. Only these
 * loops exist in more than one copy; the team, the sort and the controller
 * are compiled once. Every copy gives bit-identical results (simd.h). */
#ifndef MPM_KERNELS_H
#define MPM_KERNELS_H

#include "extremes.h"
#include "isa.h"
#include "materials.h"

/* Particles a batch kernel works on at once; the particle pass hands out
 * work in whole batches. */
#define MPM_BATCH 16

typedef struct mpmKernels {
    const char *isa; /* the vector implementation the kernels use (simd.h) */
    /* Stage 1 (p2g_batch.c): scatter particles i0 .. i1-1, one block's, into
     * the block's tile, whose first node is (ox, oy); box = the tile nodes
     * touched, [box[0], box[1]) x [box[2], box[3]). */
    void (*p2g_block)(mpmWorld *w, const mpmMaterialTable *t, int i0, int i1, float dt, float *tile, int ox, int oy,
                      int box[4]);
    /* Stages 3 and 4 (g2p_batch.c) for particles i0 .. i1-1: grid to
     * particles, then the particle update; their speed and J extremes grow e.
     * Returns the count of particles whose F or J would be non-finite (kept). */
    int (*g2p_run)(mpmWorld *w, const mpmMaterialTable *t, int i0, int i1, float dt, mpmExtremes *e);
    /* The models (models.h) as these kernels compile them: the stress of
     * particle i, and the return mapping of a batch of one material. */
    void (*stress)(const mpmWorld *w, int i, float tau[4]);
    void (*plasticity)(mpmWorld *w, int id, int i0, int n, const int *on, float dt);
} mpmKernels;

/* The kernels for this CPU: the widest copy the build has and the CPU runs,
 * unless MPM_NO_AVX2 is set in the environment (the tests compare copies). */
const mpmKernels *mpm__kernels_select(void);

/* The kernel functions of each copy: MPM_KERNEL(name) names this copy's. */
#ifdef MPM_KERNELS_AVX2_COPY
#define MPM_KERNEL(name) mpm__##name##_avx2
#else
#define MPM_KERNEL(name) mpm__##name
#endif
void mpm__p2g_block(mpmWorld *w, const mpmMaterialTable *t, int i0, int i1, float dt, float *tile, int ox, int oy, int box[4]);
int mpm__g2p_run(mpmWorld *w, const mpmMaterialTable *t, int i0, int i1, float dt, mpmExtremes *e);
void mpm__kernel_stress(const mpmWorld *w, int i, float tau[4]);
void mpm__kernel_plasticity(mpmWorld *w, int id, int i0, int n, const int *on, float dt);
#ifdef MPM_AVX2_VARIANT
void mpm__p2g_block_avx2(mpmWorld *w, const mpmMaterialTable *t, int i0, int i1, float dt, float *tile, int ox, int oy,
                         int box[4]);
int mpm__g2p_run_avx2(mpmWorld *w, const mpmMaterialTable *t, int i0, int i1, float dt, mpmExtremes *e);
void mpm__kernel_stress_avx2(const mpmWorld *w, int i, float tau[4]);
void mpm__kernel_plasticity_avx2(mpmWorld *w, int id, int i0, int n, const int *on, float dt);
#endif

#endif
