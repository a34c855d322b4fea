/* Which builds carry a second copy of the batch kernels compiled for AVX2
 * (kernels.h, kernels_avx2.c): GCC or clang for x86-64 without AVX2 in the
 * baseline. No includes, so kernels_avx2.c can test it before its target
 * pragma and any system header. */
#ifndef MPM_ISA_H
#define MPM_ISA_H
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__AVX2__)
#define MPM_AVX2_VARIANT 1
#endif
#endif
