/* Stage 1, particles to grid (Hu et al. 2018, "A Moving Least Squares
 * Material Point Method with Displacement Discontinuity and Two-Way Rigid
 * Body Coupling"): each particle scatters its mass, momentum and the MLS
 * stress term to its 3x3 nodes (eq. 29). This file is the batch kernel; p2g.c
 * runs it over a thread's blocks. Compiled once per instruction set
 * (kernels.h). */
#include "batch.h"
#include "kernels.h"
#include "simd.h"

/* Scatter particles i0 .. i0+n-1 (a batch of one block) into the block's
 * tile, whose first node is (ox, oy). */
MPM_INLINE void p2g_batch(mpmWorld *w, const mpmMaterialTable *t, int i0, int n, float dt, float *tile, int ox, int oy,
                          int box[4][MPM_BATCH]) {
    const mpmParticles *p = &w->p;
    const float dx = w->dx, inv_dx = w->inv_dx;
    mpmBatch b;
    mpm__batch_stencil(w, i0, n, ox, oy, &b, box);
    float mass[MPM_BATCH], mvx[MPM_BATCH], mvy[MPM_BATCH], mmu[MPM_BATCH], s[MPM_BATCH];
    float tau[4][MPM_BATCH], a[4][MPM_BATCH];
    const float *vol = p->vol + i0, *J = p->j + i0, *VX = p->vx + i0, *VY = p->vy + i0;
    /* the material constants per lane: broadcast for one material (a table
     * lookup per lane compiles to a gather, see column_sums in g2p_batch.c) */
    float dens[MPM_BATCH], mu[MPM_BATCH], bulk[MPM_BATCH];
    const int same = mpm__batch_one_material(&b, n);
    int other = 0;
    if (same) {
        const int m = b.mat[0];
        for (int l = 0; l < n; l++) dens[l] = t->density[m], mu[l] = t->mu[m], bulk[l] = t->bulk[m];
        other = !t->inviscid_fluid[m];
    } else {
        for (int l = 0; l < n; l++) {
            const int m = b.mat[l];
            dens[l] = t->density[m], mu[l] = t->mu[m], bulk[l] = t->bulk[m];
            other += !t->inviscid_fluid[m];
        }
    }
#pragma omp simd
    for (int l = 0; l < n; l++) {
        mass[l] = vol[l] * dens[l];
        mvx[l] = mass[l] * VX[l];
        mvy[l] = mass[l] * VY[l];
        mmu[l] = mass[l] * mu[l];
        /* inviscid fluid: tau = mpm__fluid_tau (J only); other models below */
        tau[0][l] = tau[3][l] = mpm__fluid_tau(bulk[l], J[l]);
        tau[1][l] = tau[2][l] = 0.0f;
        s[l] = -dt * vol[l] * 4.0f * inv_dx * inv_dx;
    }
    if (other) {
        if (same && t->solid_model[b.mat[0]]) {
            mpm__stress_batch(w, b.mat[0], i0, n, tau); /* one material: across the batch */
        } else {
            for (int l = 0; l < n; l++) {
                if (t->inviscid_fluid[b.mat[l]]) continue;
                float tl[4];
                mpm__stress_one(w, i0 + l, tl);
                for (int k = 0; k < 4; k++) tau[k][l] = tl[k];
            }
        }
    }
    /* MLS-MPM fuses the stress divergence into the affine momentum (Hu et al.
     * 2018, eq. 29): A = -dt V0 M^-1 tau + m C, with M^-1 = 4/dx^2 for quadratic
     * B-splines, so node momentum gains w (m v + A (x_i - x_p)). */
    const float *c00 = p->c00 + i0, *c01 = p->c01 + i0, *c10 = p->c10 + i0, *c11 = p->c11 + i0;
#pragma omp simd
    for (int l = 0; l < n; l++) {
        a[0][l] = s[l] * tau[0][l] + mass[l] * c00[l];
        a[1][l] = s[l] * tau[1][l] + mass[l] * c01[l];
        a[2][l] = s[l] * tau[2][l] + mass[l] * c10[l];
        a[3][l] = s[l] * tau[3][l] + mass[l] * c11[l];
    }
    /* the weight products and node offsets of every lane, across the batch, so
     * the per-particle scatter below only broadcasts them from memory */
    float W[3][3][MPM_BATCH], ox_[3][MPM_BATCH], oy_[3][MPM_BATCH];
    /* and each lane's node update terms as {m, px, py, mu} vectors: Q, Dx, Dy */
    float QA[MPM_BATCH][4], DXA[MPM_BATCH][4], DYA[MPM_BATCH][4];
#pragma omp simd
    for (int l = 0; l < n; l++) {
        for (int q = 0; q < 3; q++) {
            ox_[q][l] = ((float)q - b.fx[l]) * dx;
            oy_[q][l] = ((float)q - b.fy[l]) * dx;
            for (int r = 0; r < 3; r++) W[r][q][l] = b.wx[q][l] * b.wy[r][l];
        }
        QA[l][0] = mass[l]; QA[l][1] = mvx[l]; QA[l][2] = mvy[l]; QA[l][3] = mmu[l];
        DXA[l][0] = 0.0f; DXA[l][1] = a[0][l]; DXA[l][2] = a[2][l]; DXA[l][3] = 0.0f;
        DYA[l][0] = 0.0f; DYA[l][1] = a[1][l]; DYA[l][2] = a[3][l]; DYA[l][3] = 0.0f;
    }
    for (int l = 0; l < n; l++) {
        float *base = tile + 4 * (size_t)b.tbase[l];
        /* one node = {m, px, py, mu}: node q of row r gains
         * W[r][q] (Q + ox_q Dx + oy_r Dy), a row of three nodes at once */
        const mpmF4 Q = mpm_f4_load(QA[l]), Dx = mpm_f4_load(DXA[l]), Dy = mpm_f4_load(DYA[l]);
        const mpmRow E = mpm_row_of(mpm_f4_add(Q, mpm_f4_mul(mpm_f4_set1(ox_[0][l]), Dx)),
                                    mpm_f4_add(Q, mpm_f4_mul(mpm_f4_set1(ox_[1][l]), Dx)),
                                    mpm_f4_add(Q, mpm_f4_mul(mpm_f4_set1(ox_[2][l]), Dx)));
        for (int r = 0; r < 3; r++) {
            const mpmRow dy = mpm_row_splat4(mpm_f4_mul(mpm_f4_set1(oy_[r][l]), Dy));
            const mpmRow wr = mpm_row_weights(W[r][0][l], W[r][1][l], W[r][2][l]);
            mpm_row_accumulate(base + 4 * (size_t)r * MPM_TILE, mpm_row_mul(wr, mpm_row_add(E, dy)));
        }
    }
}

/* Scatter particles i0 .. i1-1 (one block's) into the block's tile (see
 * mpmKernels.p2g_block). */
void MPM_KERNEL(p2g_block)(mpmWorld *w, const mpmMaterialTable *t, int i0, int i1, float dt, float *tile, int ox, int oy,
                           int out[4]) {
    int box[4][MPM_BATCH];
    for (int l = 0; l < MPM_BATCH; l++) {
        box[0][l] = box[2][l] = MPM_TILE;
        box[1][l] = box[3][l] = -3;
    }
    for (int i = i0; i < i1; i += MPM_BATCH) {
        int n = i1 - i;
        /* a full batch as its own copy: constant trip counts, no vector epilogues */
        if (n >= MPM_BATCH) p2g_batch(w, t, i, MPM_BATCH, dt, tile, ox, oy, box);
        else p2g_batch(w, t, i, n, dt, tile, ox, oy, box);
    }
    int x0 = MPM_TILE, x1 = -3, y0 = MPM_TILE, y1 = -3;
    for (int l = 0; l < MPM_BATCH; l++) {
        x0 = box[0][l] < x0 ? box[0][l] : x0;
        x1 = box[1][l] > x1 ? box[1][l] : x1;
        y0 = box[2][l] < y0 ? box[2][l] : y0;
        y1 = box[3][l] > y1 ? box[3][l] : y1;
    }
    out[0] = x0;
    out[1] = x1 + 3;
    out[2] = y0;
    out[3] = y1 + 3;
}

void MPM_KERNEL(kernel_stress)(const mpmWorld *w, int i, float tau[4]) { mpm__stress_one(w, i, tau); }
