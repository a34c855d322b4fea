/* The kernel table (kernels.h): the baseline copy, compiled for the build's
 * own instruction set, and in builds that carry one (isa.h) the AVX2 copy
 * (kernels_avx2.c), chosen once per world by what the CPU runs. */
#include "kernels.h"
#include "scratch.h"
#include "simd.h"
#include "step.h"

#include <stdlib.h>

static const mpmKernels kernels_base = {MPM_SIMD_NAME, mpm__p2g_block, mpm__g2p_run, mpm__kernel_stress,
                                        mpm__kernel_plasticity};
#ifdef MPM_AVX2_VARIANT
static const mpmKernels kernels_avx2 = {"avx", mpm__p2g_block_avx2, mpm__g2p_run_avx2, mpm__kernel_stress_avx2,
                                        mpm__kernel_plasticity_avx2};
#endif

const mpmKernels *mpm__kernels_select(void) {
#ifdef MPM_AVX2_VARIANT
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && !getenv("MPM_NO_AVX2")) return &kernels_avx2;
#endif
    return &kernels_base;
}

void mpm__stress(const mpmWorld *w, int i, float tau[4]) { w->ss->kern->stress(w, i, tau); }
void mpm__plasticity(mpmWorld *w, int id, int i0, int n, const int *on, float dt) {
    w->ss->kern->plasticity(w, id, i0, n, on, dt);
}
