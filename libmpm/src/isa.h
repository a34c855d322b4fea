/* Which builds carry an AVX2 copy of the step (see internal.h): GCC for x86-64
 * without AVX2 in its baseline. No includes, so step_avx2.c and
 * materials_avx2.c can test it before their target pragma and system headers. */
#ifndef MPM_ISA_H
#define MPM_ISA_H
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__)
#define MPM_AVX2_VARIANT 1
#endif
#endif
