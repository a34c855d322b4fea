/* The batch kernels (p2g_batch.c, g2p_batch.c, and the models they inline)
 * compiled again for AVX2, in builds whose baseline lacks it (isa.h):
 * kernels.c runs this copy when the CPU has AVX2, where the 8-lane loops are
 * much faster than SSE2's. Every function of this file is compiled for AVX2
 * (GCC's target pragma, clang's attribute pragma); simd.h then uses its AVX
 * implementation (MPM_KERNELS_AVX2_COPY), and MPM_KERNEL gives the kernels an _avx2
 * suffix. Nothing else of the library is compiled twice. */
#include "isa.h"
#ifdef MPM_AVX2_VARIANT
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#else
#pragma GCC target("avx2")
#endif
#define MPM_KERNELS_AVX2_COPY 1
#include "p2g_batch.c"
#include "g2p_batch.c"
#if defined(__clang__)
#pragma clang attribute pop
#endif
#else
typedef int mpm__kernels_avx2_unused; /* ISO C wants a declaration in every file */
#endif
