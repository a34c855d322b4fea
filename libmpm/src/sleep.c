/* Sleeping blocks (see sleep.h): the rest times, the rule that puts blocks to
 * sleep and wakes them, and the awake ranges the particle pass runs on. */
#include "sleep.h"
#include "sort.h"
#include "team.h"

#include <string.h>

float mpm__sleep_speed2(const mpmWorld *w) {
    const float v = w->def.sleep_speed > 0.0f ? w->def.sleep_speed : 0.1f * w->dx;
    return v * v;
}

static uint32_t bits_of(float f) {
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float float_of(uint32_t u) {
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

void mpm__sleep_fold(mpmWorld *w, int a, int b) {
    mpmStepScratch *s = w->ss;
    const int *start = w->block_count;
    /* the awake block holding particle a: the last with its first particle <= a */
    int lo = 0, hi = s->nocc - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (start[s->occ[mid]] <= a) lo = mid;
        else hi = mid - 1;
    }
    for (int o = lo; a < b && o < s->nocc; o++) {
        const int k = s->occ[o], e = start[k + 1] < b ? start[k + 1] : b;
        uint32_t want = 0;
        for (int i = a; i < e; i++) want = s->pmotion[i] > want ? s->pmotion[i] : want;
        /* not finite (the pass keeps such a particle's old state): moving */
        want = want < bits_of(3.0e38f) ? want : bits_of(3.0e38f);
        uint32_t old = __atomic_load_n(&s->motion[k], __ATOMIC_RELAXED);
        while (want > old && !__atomic_compare_exchange_n(&s->motion[k], &old, want, 0, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {
        }
        a = e;
    }
}

/* Whether an awake occupied block of block k's 3x3 has rested less than need
 * seconds (need >= 0), or moved in the last particle pass (need < 0). */
static int awake_neighbour(const mpmWorld *w, int k, float need) {
    const mpmStepScratch *s = w->ss;
    const int bx = k % w->nbx, by = k / w->nbx;
    for (int y = by - 1; y <= by + 1; y++)
        for (int x = bx - 1; x <= bx + 1; x++) {
            if (x < 0 || y < 0 || x >= w->nbx || y >= w->nbands) continue;
            const int n = y * w->nbx + x;
            if (!(s->flag[n] & MPM_FLAG_OCC) || s->asleep[n]) continue;
            if (need < 0.0f ? (s->flag[n] & MPM_FLAG_MOVING) != 0 : !(s->rest[n] >= need)) return 1;
        }
    return 0;
}

void mpm__sleep_phase(mpmWorld *w, float h, unsigned ep, float drift, int sort_now, int T) {
    mpmStepScratch *s = w->ss;
    mpmParticles *p = &w->p;
    const float v2 = mpm__sleep_speed2(w), need = w->def.sleep_time;
    int changed = s->relist;
    s->relist = 0;
    /* the rest times, from the last particle pass */
    for (int o = 0; o < s->nocc; o++) {
        const int k = s->occ[o];
        const float m = float_of(s->motion[k]);
        s->motion[k] = 0;
        if (m < v2) {
            s->rest[k] += h;
            s->flag[k] &= (uint8_t)~MPM_FLAG_MOVING;
        } else {
            s->rest[k] = 0.0f;
            s->flag[k] |= MPM_FLAG_MOVING;
        }
    }
    /* wake what a moving neighbour reaches */
    for (int q = 0; q < s->nsocc; q++) {
        const int k = s->socc[q];
        if (!s->asleep[k] || !awake_neighbour(w, k, -1.0f)) continue;
        s->asleep[k] = 0;
        s->rest[k] = 0.0f;
        changed = 1;
    }
    /* and put to sleep what has rested long enough among neighbours at rest */
    for (int o = 0; o < s->nocc; o++) {
        const int k = s->occ[o];
        if (!(s->rest[k] >= need) || awake_neighbour(w, k, need)) continue;
        const int a = w->block_count[k], b = w->block_count[k + 1];
        s->asleep[k] = 1;
        s->sleep_n[k] = b - a;
        for (int i = a; i < b; i++) p->vx[i] = p->vy[i] = p->c00[i] = p->c01[i] = p->c10[i] = p->c11[i] = 0.0f;
        changed = 1;
    }
    if (!changed || sort_now) return; /* a sort now rebuilds the lists itself */
    int r[4];
    mpm__sort_region(w, drift, r);
    mpm__update_blocks(w, r, ep);
    for (int o = 0; o < s->nocc; o++) s->base_occ[o] = s->kcost[s->occ[o]];
    mpm__partition(w, T);
    mpm__claims_reset(w, T);
}

static void wake_keys(mpmWorld *w, int bx0, int by0, int bx1, int by1) {
    mpmStepScratch *s = w->ss;
    bx0 = bx0 > 0 ? bx0 : 0;
    by0 = by0 > 0 ? by0 : 0;
    bx1 = bx1 < w->nbx - 1 ? bx1 : w->nbx - 1;
    by1 = by1 < w->nbands - 1 ? by1 : w->nbands - 1;
    for (int by = by0; by <= by1; by++)
        for (int bx = bx0; bx <= bx1; bx++) {
            const int k = by * w->nbx + bx;
            if (s->asleep[k]) { /* the stats follow at once (mpm__refresh_stats counts the same) */
                w->stats.sleeping_count -= s->sleep_n[k];
                w->stats.awake_count += s->sleep_n[k];
                s->relist = 1;
            }
            s->asleep[k] = 0;
            s->rest[k] = 0.0f;
        }
}

void mpm__sleep_wake_box(mpmWorld *w, double x0, double y0, double x1, double y1) {
    if (!w->ss->sleep_on) return;
    const double b = (double)w->inv_dx / MPM_BLOCK, lim = 1e9;
    /* clamped before the conversion: the box may reach far outside the domain */
    double c[4] = {x0 * b, y0 * b, x1 * b, y1 * b};
    for (int q = 0; q < 4; q++) c[q] = c[q] < -2.0 ? -2.0 : c[q] > lim ? lim : c[q];
    wake_keys(w, (int)c[0] - 1, (int)c[1] - 1, (int)c[2] + 1, (int)c[3] + 1);
}

void mpm__sleep_wake_all(mpmWorld *w) {
    if (!w->ss->sleep_on) return;
    wake_keys(w, 0, 0, w->nbx - 1, w->nbands - 1);
}

int mpm__sleep_each_awake(mpmWorld *w, int i, int end, mpmAwakeFn run, void *arg) {
    const mpmStepScratch *s = w->ss;
    if (s->nsrun == 0) return run(w, i, end, arg);
    /* the first sleeping run that ends after i */
    int lo = 0, hi = s->nsrun;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (s->srun[2 * mid + 1] <= i) lo = mid + 1;
        else hi = mid;
    }
    int sum = 0;
    for (int a = i, q = lo; a < end;) {
        if (q < s->nsrun && s->srun[2 * q] <= a) {
            a = s->srun[2 * q + 1] > a ? s->srun[2 * q + 1] : a;
            q++;
            continue;
        }
        int b = q < s->nsrun && s->srun[2 * q] < end ? s->srun[2 * q] : end;
        sum += run(w, a, b, arg);
        a = b;
    }
    return sum;
}
