/* 2x2 linear algebra for the constitutive models. Matrices are row-major
 * float[4] = {a00, a01, a10, a11}. Everything is closed form, branch-light and
 * finite for every finite input (zero, rank-1, reflected, repeated singular
 * values), so a degenerate F can never inject NaN (cf. taichi-dev/taichi#8260). */
#ifndef MPM_LINALG_H
#define MPM_LINALG_H

#include <math.h>

/* Closest rotation R to F (polar decomposition F = R S). In 2D the rotation
 * angle is atan2(f10 - f01, f00 + f11); we form cos/sin by normalising that
 * vector instead of calling trig functions. For F = 0 the angle is undefined
 * and we return the identity. */
static inline void mpm__polar_r(const float F[4], float R[4]) {
    float a = F[0] + F[3], b = F[2] - F[1];
    float n = sqrtf(a * a + b * b);
    float c = 1.0f, s = 0.0f;
    if (n > 1e-30f) {
        c = a / n;
        s = b / n;
    }
    R[0] = c; R[1] = -s;
    R[2] = s; R[3] = c;
}

/* Signed SVD F = U diag(sig) V^T with U, V proper rotations (det +1); sig[1]
 * carries the sign of det F, so a reflected F gives sig[1] < 0 instead of a
 * reflection in U or V (the convention MPM plasticity wants: McAdams et al.
 * 2011). Route: polar F = R S, then a Jacobi rotation V diagonalises the
 * symmetric S, and U = R V. */
static inline void mpm__svd(const float F[4], float U[4], float sig[2], float V[4]) {
    float R[4];
    mpm__polar_r(F, R);
    /* S = R^T F, symmetric up to round-off: symmetrise. */
    float s00 = R[0] * F[0] + R[2] * F[2];
    float s01 = 0.5f * ((R[0] * F[1] + R[2] * F[3]) + (R[1] * F[0] + R[3] * F[2]));
    float s11 = R[1] * F[1] + R[3] * F[3];
    float c = 1.0f, s = 0.0f;
    if (fabsf(s01) > 1e-30f * (fabsf(s00) + fabsf(s11)) && s01 != 0.0f) {
        /* Jacobi rotation (Golub & Van Loan, Alg. 8.4.1), overflow-safe for tiny s01. */
        float tau = (s11 - s00) / (2.0f * s01);
        float t = (tau >= 0.0f ? 1.0f : -1.0f) / (fabsf(tau) + sqrtf(1.0f + fminf(tau * tau, 1e30f)));
        c = 1.0f / sqrtf(1.0f + t * t);
        s = t * c;
        sig[0] = s00 - t * s01;
        sig[1] = s11 + t * s01;
    } else {
        sig[0] = s00;
        sig[1] = s11;
    }
    /* V = [[c, s], [-s, c]] gives V^T S V = diag(sig). */
    V[0] = c; V[1] = s;
    V[2] = -s; V[3] = c;
    U[0] = R[0] * V[0] + R[1] * V[2];
    U[1] = R[0] * V[1] + R[1] * V[3];
    U[2] = R[2] * V[0] + R[3] * V[2];
    U[3] = R[2] * V[1] + R[3] * V[3];
}

/* M = U diag(d) V^T */
static inline void mpm__usv(const float U[4], const float d[2], const float V[4], float M[4]) {
    M[0] = U[0] * d[0] * V[0] + U[1] * d[1] * V[1];
    M[1] = U[0] * d[0] * V[2] + U[1] * d[1] * V[3];
    M[2] = U[2] * d[0] * V[0] + U[3] * d[1] * V[1];
    M[3] = U[2] * d[0] * V[2] + U[3] * d[1] * V[3];
}

#endif
