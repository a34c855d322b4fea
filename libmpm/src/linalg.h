/* 2x2 linear algebra for the constitutive models. Matrices are row-major
 * float[4] = {a00, a01, a10, a11}. Everything is closed form, branch-light and
 * finite for every finite input (zero, rank-1, reflected, repeated singular
 * values), so a degenerate F can never inject NaN (cf. taichi-dev/taichi#8260). */
#ifndef MPM_LINALG_H
#define MPM_LINALG_H

#include "core.h"

#include <math.h>
#include <stdint.h>

/* max and min that vectorise (fmaxf/fminf are library calls on x86): like
 * fmaxf(a, b) and fminf(a, b) for any a, including NaN (then b), when b is
 * not NaN. */
static inline float mpm__maxf(float a, float b) { return a > b ? a : b; }
static inline float mpm__minf(float a, float b) { return a < b ? a : b; }

/* Closest rotation R to F (polar decomposition F = R S). In 2D the rotation
 * angle is atan2(f10 - f01, f00 + f11); we form cos/sin by normalising that
 * vector instead of calling trig functions. For F = 0 the angle is undefined
 * and we return the identity. */
MPM_INLINE void mpm__polar_r(const float F[4], float R[4]) {
    float a = F[0] + F[3], b = F[2] - F[1];
    float n = sqrtf(a * a + b * b);
    /* selects, not branches, so the batch loops that call this vectorise */
    int ok = n > 1e-30f;
    float nn = ok ? n : 1.0f; /* divide unconditionally: selects may not trap */
    float c = ok ? a / nn : 1.0f, s = ok ? b / nn : 0.0f;
    R[0] = c; R[1] = -s;
    R[2] = s; R[3] = c;
}

/* Signed SVD F = U diag(sig) V^T with U, V proper rotations (det +1); sig[1]
 * carries the sign of det F, so a reflected F gives sig[1] < 0 instead of a
 * reflection in U or V (the convention MPM plasticity wants: McAdams et al.
 * 2011). Route: polar F = R S, then a Jacobi rotation V diagonalises the
 * symmetric S, and U = R V. */
MPM_INLINE void mpm__svd(const float F[4], float U[4], float sig[2], float V[4]) {
    float R[4];
    mpm__polar_r(F, R);
    /* S = R^T F, symmetric up to round-off: symmetrise. */
    float s00 = R[0] * F[0] + R[2] * F[2];
    float s01 = 0.5f * ((R[0] * F[1] + R[2] * F[3]) + (R[1] * F[0] + R[3] * F[2]));
    float s11 = R[1] * F[1] + R[3] * F[3];
    /* Jacobi rotation (Golub & Van Loan, Alg. 8.4.1), overflow-safe for tiny
     * s01; skipped (by selects, so batch loops vectorise) when S is diagonal. */
    int rot = (fabsf(s01) > 1e-30f * (fabsf(s00) + fabsf(s11))) & (s01 != 0.0f);
    float tau = (s11 - s00) / (2.0f * (rot ? s01 : 1.0f));
    float t = (tau >= 0.0f ? 1.0f : -1.0f) / (fabsf(tau) + sqrtf(1.0f + mpm__minf(tau * tau, 1e30f)));
    t = rot ? t : 0.0f;
    float c = 1.0f / sqrtf(1.0f + t * t); /* exactly 1 for t = 0 */
    float s = rot ? t * c : 0.0f;
    sig[0] = rot ? s00 - t * s01 : s00;
    sig[1] = rot ? s11 + t * s01 : s11;
    /* V = [[c, s], [-s, c]] gives V^T S V = diag(sig). */
    V[0] = c; V[1] = s;
    V[2] = -s; V[3] = c;
    U[0] = R[0] * V[0] + R[1] * V[2];
    U[1] = R[0] * V[1] + R[1] * V[3];
    U[2] = R[2] * V[0] + R[3] * V[2];
    U[3] = R[2] * V[1] + R[3] * V[3];
}

/* Natural logarithm and exponential in plain arithmetic (no libm call), so the
 * batch loops that use them vectorise, and results do not depend on the libm
 * version. Range reduction and minimax polynomials of S. L. Moshier's Cephes
 * library (logf, expf): x = 2^e m with m in [sqrt(1/2), sqrt(2)) for the log,
 * x = n ln 2 + r with |r| <= ln(2)/2 for the exponential; both within about
 * 2 ulp of the correctly rounded result over the ranges used here (tested in
 * tests/c against libm). mpm__log_abs(x) is log(max(|x|, 1e-6)) for finite
 * x (the Hencky strain of a singular value); mpm__expf clamps x to [-87.3, 88.7] (the range of a finite,
 * normal float result). */
static inline float mpm__log_abs(float x) {
    /* |x| floored at 1e-6 on the bits (integer max: no float compare, which
     * GCC would turn into branches that keep the loop from vectorising) */
    union { float f; int32_t i; } b = {x};
    int32_t u = b.i & 0x7fffffff, floor_bits = 0x358637bd; /* 1e-6f */
    u = u > floor_bits ? u : floor_bits;
    float fe = (float)((u >> 23) - 126); /* |x| = m 2^e, m in [0.5, 1) */
    b.i = (u & 0x007fffff) | 0x3f000000;
    float m = b.f;
    int lo = m < 0.707106781f;
    fe -= lo ? 1.0f : 0.0f;
    float f = (lo ? m + m : m) - 1.0f, z = f * f;
    float y = 7.0376836292e-2f;
    y = y * f - 1.1514610310e-1f;
    y = y * f + 1.1676998740e-1f;
    y = y * f - 1.2420140846e-1f;
    y = y * f + 1.4249322787e-1f;
    y = y * f - 1.6668057665e-1f;
    y = y * f + 2.0000714765e-1f;
    y = y * f - 2.4999993993e-1f;
    y = y * f + 3.3333331174e-1f;
    y = y * f * z;
    y += -2.12194440e-4f * fe;
    y += -0.5f * z;
    return f + y + 0.693359375f * fe;
}

/* c ? a : b on the bits (c is 0 or 1), with both a and b computed. For the
 * batch loops: `x[l] = ok ? y : x[l]` is a conditional store to GCC, which it
 * vectorises only with masked stores (AVX, AVX-512), and `c ? f(v) : 1` keeps
 * f inside the branch; either leaves the loop scalar in an SSE2 build (the
 * Python bindings). This is an unconditional store of an and/andnot/or. */
static inline float mpm__select_bits(int c, float a, float b) {
    union { float f; int32_t i; } ua = {a}, ub = {b}, r;
    const int32_t m = -(int32_t)c;
    r.i = (ua.i & m) | (ub.i & ~m);
    return r.f;
}

static inline float mpm__expf(float x) {
    float xc = mpm__minf(mpm__maxf(x, -87.3f), 88.7f);
    /* n = round(x / ln 2) without a float-to-int conversion (which keeps the
     * loop from vectorising): adding 1.5 * 2^23 rounds to an integer and
     * leaves it in the low mantissa bits */
    union { float f; int32_t i; } mg = {xc * 1.44269504f + 12582912.0f}, m0 = {12582912.0f};
    int n = mg.i - m0.i;
    float fn = mg.f - 12582912.0f;
    float r = xc - fn * 0.693359375f + fn * 2.12194440e-4f;
    float y = 1.9875691500e-4f;
    y = y * r + 1.3981999507e-3f;
    y = y * r + 8.3334519073e-3f;
    y = y * r + 4.1665795894e-2f;
    y = y * r + 1.6666665459e-1f;
    y = y * r + 5.0000001201e-1f;
    y = y * r * r + r + 1.0f;
    /* y 2^n as y 2^(n/2) 2^(n - n/2): both factors are normal floats */
    int n1 = n >> 1, n2 = n - n1;
    union { float f; uint32_t u; } b1, b2;
    b1.u = (uint32_t)(n1 + 127) << 23;
    b2.u = (uint32_t)(n2 + 127) << 23;
    return y * b1.f * b2.f;
}

/* M = U diag(d) V^T */
static inline void mpm__usv(const float U[4], const float d[2], const float V[4], float M[4]) {
    M[0] = U[0] * d[0] * V[0] + U[1] * d[1] * V[1];
    M[1] = U[0] * d[0] * V[2] + U[1] * d[1] * V[3];
    M[2] = U[2] * d[0] * V[0] + U[3] * d[1] * V[1];
    M[3] = U[2] * d[0] * V[2] + U[3] * d[1] * V[3];
}

#endif
