/* The vector types of the batch kernels, written once over four
 * implementations chosen when the kernel is compiled: AVX-512, AVX (256-bit),
 * SSE2 and plain C. Every implementation does the same IEEE operations in the
 * same order lane by lane, so the kernels give bit-identical results on all
 * of them (the step's hash does not depend on the instruction set).
 *
 *   mpmF4   4 floats: one grid node {m, px, py, mu}, or one stencil row of a
 *           velocity component (3 nodes and one read past the end)
 *   mpmF8   8 floats as two halves: the x and y rows of one stencil
 *   mpmRow  12 floats: one stencil row of 3 nodes {m, px, py, mu} of a tile
 *
 * The AVX2 copy of the kernels in a build whose baseline lacks AVX2
 * (kernels_avx2.c) defines MPM_KERNELS_AVX2_COPY before this header. */
#ifndef MPM_SIMD_H
#define MPM_SIMD_H

#include "core.h"

/* MPM_SIMD_LEVEL: 0 plain C, 1 SSE2, 2 AVX, 3 AVX-512, at most what the
 * compiler targets. Without it, the widest the target has, but AVX rather
 * than AVX-512: a 512-bit row costs the core more clock than it saves on
 * Skylake-SP (bench/README.md, "Vector implementations"), so AVX-512 is
 * chosen only by asking for level 3. */
#ifndef MPM_SIMD_LEVEL
#if defined(__AVX__) || defined(MPM_KERNELS_AVX2_COPY)
#define MPM_SIMD_LEVEL 2
#elif defined(__SSE2__) || defined(_M_X64)
#define MPM_SIMD_LEVEL 1
#else
#define MPM_SIMD_LEVEL 0
#endif
#endif

#if MPM_SIMD_LEVEL >= 3 && defined(__AVX512F__) && defined(__AVX512VL__)
#define MPM_SIMD_AVX512 1
#define MPM_SIMD_AVX 1
#define MPM_SIMD_SSE 1
#define MPM_SIMD_NAME "avx512"
#elif MPM_SIMD_LEVEL >= 2 && (defined(__AVX__) || defined(MPM_KERNELS_AVX2_COPY))
#define MPM_SIMD_AVX 1
#define MPM_SIMD_SSE 1
#define MPM_SIMD_NAME "avx"
#elif MPM_SIMD_LEVEL >= 1 && (defined(__SSE2__) || defined(_M_X64))
#define MPM_SIMD_SSE 1
#define MPM_SIMD_NAME "sse2"
#else
#define MPM_SIMD_NAME "scalar"
#endif

#if defined(MPM_SIMD_AVX)
#include <immintrin.h>
#elif defined(MPM_SIMD_SSE)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif

/* ---- mpmF4 ------------------------------------------------------------------ */
#if defined(MPM_SIMD_SSE)
typedef __m128 mpmF4;
MPM_INLINE mpmF4 mpm_f4_load(const float *p) { return _mm_loadu_ps(p); }
MPM_INLINE void mpm_f4_store(float *p, mpmF4 a) { _mm_storeu_ps(p, a); }
MPM_INLINE mpmF4 mpm_f4_set1(float a) { return _mm_set1_ps(a); }
MPM_INLINE mpmF4 mpm_f4_add(mpmF4 a, mpmF4 b) { return _mm_add_ps(a, b); }
MPM_INLINE mpmF4 mpm_f4_mul(mpmF4 a, mpmF4 b) { return _mm_mul_ps(a, b); }
#else
typedef struct mpmF4 { float v[4]; } mpmF4;
MPM_INLINE mpmF4 mpm_f4_load(const float *p) {
    mpmF4 r;
    for (int k = 0; k < 4; k++) r.v[k] = p[k];
    return r;
}
MPM_INLINE void mpm_f4_store(float *p, mpmF4 a) {
    for (int k = 0; k < 4; k++) p[k] = a.v[k];
}
MPM_INLINE mpmF4 mpm_f4_set1(float a) {
    mpmF4 r;
    for (int k = 0; k < 4; k++) r.v[k] = a;
    return r;
}
MPM_INLINE mpmF4 mpm_f4_add(mpmF4 a, mpmF4 b) {
    for (int k = 0; k < 4; k++) a.v[k] += b.v[k];
    return a;
}
MPM_INLINE mpmF4 mpm_f4_mul(mpmF4 a, mpmF4 b) {
    for (int k = 0; k < 4; k++) a.v[k] *= b.v[k];
    return a;
}
#endif

/* ---- mpmF8: two halves of 4 ------------------------------------------------- */
#if defined(MPM_SIMD_AVX)
typedef __m256 mpmF8;
MPM_INLINE mpmF8 mpm_f8_halves(mpmF4 lo, mpmF4 hi) { return _mm256_insertf128_ps(_mm256_castps128_ps256(lo), hi, 1); }
MPM_INLINE mpmF4 mpm_f8_lo(mpmF8 a) { return _mm256_castps256_ps128(a); }
MPM_INLINE mpmF4 mpm_f8_hi(mpmF8 a) { return _mm256_extractf128_ps(a, 1); }
MPM_INLINE mpmF8 mpm_f8_set1(float a) { return _mm256_set1_ps(a); }
MPM_INLINE mpmF8 mpm_f8_add(mpmF8 a, mpmF8 b) { return _mm256_add_ps(a, b); }
MPM_INLINE mpmF8 mpm_f8_mul(mpmF8 a, mpmF8 b) { return _mm256_mul_ps(a, b); }
/* t[q] = element q of v[0], v[1], v[2], v[3], within each half, for q < 3 */
MPM_INLINE void mpm_f8_transpose3(const mpmF8 v[4], mpmF8 t[3]) {
    const __m256 a = _mm256_unpacklo_ps(v[0], v[1]), b = _mm256_unpacklo_ps(v[2], v[3]);
    const __m256 c = _mm256_unpackhi_ps(v[0], v[1]), d = _mm256_unpackhi_ps(v[2], v[3]);
    t[0] = _mm256_shuffle_ps(a, b, 0x44);
    t[1] = _mm256_shuffle_ps(a, b, 0xEE);
    t[2] = _mm256_shuffle_ps(c, d, 0x44);
}
#else
typedef struct mpmF8 { mpmF4 lo, hi; } mpmF8;
MPM_INLINE mpmF8 mpm_f8_halves(mpmF4 lo, mpmF4 hi) {
    mpmF8 r = {lo, hi};
    return r;
}
MPM_INLINE mpmF4 mpm_f8_lo(mpmF8 a) { return a.lo; }
MPM_INLINE mpmF4 mpm_f8_hi(mpmF8 a) { return a.hi; }
MPM_INLINE mpmF8 mpm_f8_set1(float a) { return mpm_f8_halves(mpm_f4_set1(a), mpm_f4_set1(a)); }
MPM_INLINE mpmF8 mpm_f8_add(mpmF8 a, mpmF8 b) { return mpm_f8_halves(mpm_f4_add(a.lo, b.lo), mpm_f4_add(a.hi, b.hi)); }
MPM_INLINE mpmF8 mpm_f8_mul(mpmF8 a, mpmF8 b) { return mpm_f8_halves(mpm_f4_mul(a.lo, b.lo), mpm_f4_mul(a.hi, b.hi)); }
#if defined(MPM_SIMD_SSE)
MPM_INLINE void mpm_f8_transpose3(const mpmF8 v[4], mpmF8 t[3]) {
    __m128 l0 = v[0].lo, l1 = v[1].lo, l2 = v[2].lo, l3 = v[3].lo;
    __m128 h0 = v[0].hi, h1 = v[1].hi, h2 = v[2].hi, h3 = v[3].hi;
    _MM_TRANSPOSE4_PS(l0, l1, l2, l3);
    _MM_TRANSPOSE4_PS(h0, h1, h2, h3);
    t[0] = mpm_f8_halves(l0, h0);
    t[1] = mpm_f8_halves(l1, h1);
    t[2] = mpm_f8_halves(l2, h2);
}
#else
MPM_INLINE void mpm_f8_transpose3(const mpmF8 v[4], mpmF8 t[3]) {
    for (int q = 0; q < 3; q++)
        for (int j = 0; j < 4; j++) {
            t[q].lo.v[j] = v[j].lo.v[q];
            t[q].hi.v[j] = v[j].hi.v[q];
        }
}
#endif
#endif

/* ---- mpmRow: 3 nodes of 4 ---------------------------------------------------
 * AVX-512 holds a row in one register and reads and writes its 12 floats
 * with a mask; AVX as 8 + 4, SSE2 as 3 x 4, plain C as 12 floats. */
#if defined(MPM_SIMD_AVX512)
typedef __m512 mpmRow;
#define MPM_ROW_MASK ((__mmask16)0x0fff)
MPM_INLINE mpmRow mpm_row_of(mpmF4 a, mpmF4 b, mpmF4 c) {
    return _mm512_insertf32x4(_mm512_insertf32x4(_mm512_castps128_ps512(a), b, 1), c, 2);
}
MPM_INLINE mpmRow mpm_row_splat4(mpmF4 a) { return _mm512_broadcast_f32x4(a); }
MPM_INLINE mpmRow mpm_row_weights(float a, float b, float c) {
    return _mm512_mask_mov_ps(_mm512_mask_mov_ps(_mm512_set1_ps(a), 0x00f0, _mm512_set1_ps(b)), 0x0f00, _mm512_set1_ps(c));
}
MPM_INLINE mpmRow mpm_row_add(mpmRow a, mpmRow b) { return _mm512_add_ps(a, b); }
MPM_INLINE mpmRow mpm_row_mul(mpmRow a, mpmRow b) { return _mm512_mul_ps(a, b); }
/* p[0..11] += a */
MPM_INLINE void mpm_row_accumulate(float *p, mpmRow a) {
    _mm512_mask_storeu_ps(p, MPM_ROW_MASK, _mm512_add_ps(_mm512_maskz_loadu_ps(MPM_ROW_MASK, p), a));
}
#elif defined(MPM_SIMD_AVX)
typedef struct mpmRow { __m256 n01; __m128 n2; } mpmRow;
MPM_INLINE mpmRow mpm_row_of(mpmF4 a, mpmF4 b, mpmF4 c) {
    mpmRow r = {mpm_f8_halves(a, b), c};
    return r;
}
MPM_INLINE mpmRow mpm_row_splat4(mpmF4 a) {
    mpmRow r = {mpm_f8_halves(a, a), a};
    return r;
}
MPM_INLINE mpmRow mpm_row_weights(float a, float b, float c) {
    mpmRow r = {mpm_f8_halves(_mm_set1_ps(a), _mm_set1_ps(b)), _mm_set1_ps(c)};
    return r;
}
MPM_INLINE mpmRow mpm_row_add(mpmRow a, mpmRow b) {
    mpmRow r = {_mm256_add_ps(a.n01, b.n01), _mm_add_ps(a.n2, b.n2)};
    return r;
}
MPM_INLINE mpmRow mpm_row_mul(mpmRow a, mpmRow b) {
    mpmRow r = {_mm256_mul_ps(a.n01, b.n01), _mm_mul_ps(a.n2, b.n2)};
    return r;
}
MPM_INLINE void mpm_row_accumulate(float *p, mpmRow a) {
    _mm256_storeu_ps(p, _mm256_add_ps(_mm256_loadu_ps(p), a.n01));
    _mm_storeu_ps(p + 8, _mm_add_ps(_mm_loadu_ps(p + 8), a.n2));
}
#else
typedef struct mpmRow { mpmF4 n[3]; } mpmRow;
MPM_INLINE mpmRow mpm_row_of(mpmF4 a, mpmF4 b, mpmF4 c) {
    mpmRow r = {{a, b, c}};
    return r;
}
MPM_INLINE mpmRow mpm_row_splat4(mpmF4 a) { return mpm_row_of(a, a, a); }
MPM_INLINE mpmRow mpm_row_weights(float a, float b, float c) {
    return mpm_row_of(mpm_f4_set1(a), mpm_f4_set1(b), mpm_f4_set1(c));
}
MPM_INLINE mpmRow mpm_row_add(mpmRow a, mpmRow b) {
    for (int k = 0; k < 3; k++) a.n[k] = mpm_f4_add(a.n[k], b.n[k]);
    return a;
}
MPM_INLINE mpmRow mpm_row_mul(mpmRow a, mpmRow b) {
    for (int k = 0; k < 3; k++) a.n[k] = mpm_f4_mul(a.n[k], b.n[k]);
    return a;
}
MPM_INLINE void mpm_row_accumulate(float *p, mpmRow a) {
    for (int k = 0; k < 3; k++) mpm_f4_store(p + 4 * k, mpm_f4_add(mpm_f4_load(p + 4 * k), a.n[k]));
}
#endif

/* A spin-wait's pause: tells the core a thread is spinning (team.c). */
MPM_INLINE void mpm_pause(void) {
#if defined(MPM_SIMD_SSE)
    _mm_pause();
#endif
}

#endif
