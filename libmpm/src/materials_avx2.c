/* The constitutive models of materials.c (stress and plastic return mapping)
 * compiled again for AVX2, for step_avx2.c (see MPM_AVX2_VARIANT in
 * internal.h). GCC only; otherwise this file is empty. */
#include "isa.h"
#ifdef MPM_AVX2_VARIANT
#pragma GCC target("avx2")
#define MPM_AVX2_TU 1
#include "materials.c"
#else
typedef int mpm__materials_avx2_unused; /* ISO C wants a declaration in every file */
#endif
