/* step.c compiled again for AVX2, for builds whose baseline lacks it (see
 * MPM_AVX2_VARIANT in internal.h): mpm_world_step runs this copy when the CPU
 * has AVX2, where the 8-lane scatter and the vectorised batch loops are much
 * faster than SSE2's. GCC only (its target pragma); otherwise this file is
 * empty. */
#include "isa.h"
#ifdef MPM_AVX2_VARIANT
#pragma GCC target("avx2")
#define MPM_AVX2_TU 1
#include "step.c"
#else
typedef int mpm__step_avx2_unused; /* ISO C wants a declaration in every file */
#endif
