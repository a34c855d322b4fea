/* The MLS-MPM step (Hu et al. 2018, "A Moving Least Squares Material Point
 * Method with Displacement Discontinuity and Two-Way Rigid Body Coupling"):
 * the substep controller. A step of dt seconds is cut into equal substeps
 * within the CFL bound, and each substep runs the phases
 *
 *   sleep       wake and put to sleep blocks of matter at rest (sleep.c)
 *   sort        re-sort the particles by block once they drifted (sort.c)
 *   split       re-balance the threads' runs when the load moved (team.c)
 *   p2g         1. particles to grid: scatter into tiles (p2g.c, p2g_batch.c)
 *   grid        2. gather the tiles, momentum to velocity, gravity, solid
 *                  boundaries (grid.c)
 *   g2p         3. grid to particles and 4. the particle update: position,
 *                  F or J, plasticity, wall contact (g2p.c, g2p_batch.c)
 *
 * on one team of threads that mpm_world_step opens once for all its
 * substeps. A substep costs two barriers, after the grid update (no particle
 * moves before every grid velocity is known finite) and after the particle
 * pass (the next substep's length needs every particle's speed); between the
 * scatter and the grid update a block waits only for the tiles that cover it.
 * Every thread runs the controller itself on the same inputs, so it needs no
 * `single`. Which thread does what never changes a result: the step is
 * bit-identical for any thread count. */
#include "g2p.h"
#include "grid.h"
#include "p2g.h"
#include "scratch.h"
#include "sleep.h"
#include "sort.h"
#include "stats.h"

#include <float.h>
#include <math.h>
#include <omp.h>

/* The largest particle speed and wave speed of the extremes e. */
static void extremes_speeds(const mpmWorld *w, const mpmExtremes *e, float *vmax, float *cmax) {
    float c = 0.0f;
    for (int m = 0; m < MPM_MAX_MATERIALS; m++) {
        if (!(e->jlo[m] <= e->jhi[m])) continue; /* no particle of this material */
        c = fmaxf(c, mpm__wave_speed_j(w, m, e->jlo[m]));
        c = fmaxf(c, mpm__wave_speed_j(w, m, e->jhi[m]));
    }
    *vmax = sqrtf(e->v2);
    *cmax = c;
}

/* The same over every particle, before the first substep. */
static void speeds(const mpmWorld *w, float *vmax, float *cmax) {
    const mpmParticles *p = &w->p;
    int n = p->count, nt = n < 8192 ? 1 : mpm__world_threads(w);
    mpmExtremes all;
    mpm__extremes_init(&all);
#pragma omp parallel num_threads(nt)
    {
        mpmExtremes e;
        mpm__extremes_init(&e);
#pragma omp for schedule(static) nowait
        for (int i = 0; i < n; i++) mpm__extremes_add(&e, p->mat[i], p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i], p->j[i]);
#pragma omp critical(mpm_extremes)
        mpm__extremes_merge(&all, &e);
    }
    extremes_speeds(w, &all, vmax, cmax);
}

/* CFL bound of explicit MPM: information may cross at most cfl of a cell per
 * substep, carried by the material (|v|) or by its elastic waves (c), cf. Sun,
 * Shinar & Schroeder 2020 and Fang et al. 2018. */
static float stable_dt(const mpmWorld *w, float vmax, float cmax) {
    float s = vmax + cmax;
    float dt = s > 0.0f ? w->def.cfl * w->dx / s : w->def.max_substep;
    /* An overflowing speed (|v|^2 beyond float) gives dt = 0: report the
     * smallest positive substep instead, so the step refuses it cleanly as
     * needing more than max_substeps (MPM_ERR_UNSTABLE). */
    if (!(dt > 0.0f)) dt = FLT_MIN;
    return fminf(dt, w->def.max_substep);
}

float mpm_world_stable_substep(const mpmWorld *w) {
    if (!w) return 0.0f;
    float vmax, cmax;
    speeds(w, &vmax, &cmax);
    return stable_dt(w, vmax, cmax);
}

/* What the team shares during a step: written by thread 0 or with atomics,
 * read by all after a barrier. */
typedef struct StepShared {
    int taken, status, grid_bad, part_bad;
    int sleepers0;            /* sleeping blocks, or blocks an edit woke, when the step began */
    int since0;               /* and the sleep phase's schedule then (mpmStepScratch) */
    float rested0;
    int stop;                 /* the progress callback asked to stop */
    mpmProgressFn progress;   /* or NULL */
    void *user;
    double interval, last;    /* seconds between calls; omp_get_wtime of the last */
} StepShared;

/* The substep loop, run by every thread of the team, from the speeds and
 * drift the world had when the step began. */
static void substeps(mpmWorld *w, const mpmMaterialTable *t, float dt, float vmax, float cmax, float drift0, StepShared *sh) {
    mpmStepScratch *s = w->ss;
    const int me = omp_get_thread_num(), T = omp_get_num_threads();
    const unsigned epoch0 = s->epoch;
    double left = dt, kleft = 1.0;
    int taken = 0, go = 0;
    float h = 0.0f, vm = vmax, cm = cmax, drift = drift0;
    float hprev = w->stats.last_substep; /* the substep the last particle pass moved by */
    /* the sleep phase's schedule, kept alike by every thread (sleep.h): it runs
     * before every substep while blocks sleep, else every MPM_SLEEP_EVERY */
    int sleepers = sh->sleepers0, since = sh->since0;
    float rested = sh->rested0;
    for (;;) {
        if (go) { /* the substep just done: its speeds set the next bound */
            hprev = h;
            mpmExtremes all;
            mpm__extremes_init(&all);
            for (int u = 0; u < T; u++) mpm__extremes_merge(&all, &s->share[u].ext);
            extremes_speeds(w, &all, &vm, &cm);
            drift += vm * h * w->inv_dx;
            taken++;
            if (me == 0) {
                w->stats.total_substeps++;
                w->stats.time += h;
                w->stats.last_substep = h;
            }
            left = kleft > 1.0 ? left - h : 0.0;
            if (sh->stop) left = 0.0;
            if (sh->part_bad) {
                if (me == 0)
                    sh->status = mpm__fail(w, MPM_ERR_UNSTABLE, "deformation of %d particles would overflow; kept their previous F/J",
                                           sh->part_bad);
                left = 0.0;
            }
        }
        /* equal substeps over what is left, each within the current CFL bound */
        go = 0;
        if (left > 0.0) {
            if (taken >= w->def.max_substeps) {
                if (me == 0)
                    sh->status = mpm__fail(w, MPM_ERR_UNSTABLE, "max_substeps %d reached with %g s of the step left (speed %g m/s)",
                                           w->def.max_substeps, left, (double)vm);
            } else {
                kleft = ceil(left / stable_dt(w, vm, cm));
                h = (float)(left / kleft);
                go = 1;
            }
        }
        if (!go) break;
        const int sort_now = drift > MPM_MAX_DRIFT;
        const float moved = drift; /* since the last sort */
        const unsigned ep = epoch0 + (unsigned)taken + 1u;
        mpmTally tally = {0.0, 0.0, 0.0};
        /* sleep: from the particle passes since the last (sleep.h) */
        if (s->sleep_on) {
            since++;
            rested += hprev;
            if (sleepers || since >= MPM_SLEEP_EVERY) {
                if (me == 0) mpm__sleep_phase(w, rested, ep, drift, sort_now, T);
                mpm__team_barrier(s, T);
                since = 0;
                rested = 0.0f;
            }
        }
        /* sort, or split: the sort splits and loads the claims itself */
        if (sort_now) {
            drift = 0.0f;
            mpm__sort_team(w, moved, ep);
            if (s->nomem) break; /* set by the sort's thread 0 before a barrier: seen by all */
        } else if (mpm__needs_split(w, T)) {
            /* every thread has decided before the split changes what
             * mpm__needs_split reads (only on the rare substeps that split) */
            mpm__team_barrier(s, T);
            if (me == 0) {
                mpm__partition(w, T);
                mpm__claims_reset(w, T);
            }
            mpm__team_barrier(s, T);
        } else {
            mpm__claims_load(w, me);
        }
        /* read after the sleep phase's and the sort's barriers, before the
         * next substep's (the only places the sleeping list changes) */
        sleepers = s->nsocc > 0;
        /* p2g: no barrier after it (see mpm__p2g_scatter) */
        mpm__p2g_scatter(w, t, h, ep, &tally);
        /* grid */
        int bad = mpm__grid_update_team(w, h, ep);
        if (bad) {
#pragma omp atomic
            sh->grid_bad += bad;
        }
        mpm__team_barrier(s, T);
        if (sh->grid_bad) break;
        /* g2p */
        bad = mpm__g2p_team(w, t, h, &tally);
        if (bad) {
#pragma omp atomic
            sh->part_bad += bad;
        }
        /* progress: the caller's thread (OpenMP's thread 0), before the barrier
         * after which every thread reads sh->stop */
        if (me == 0 && sh->progress && omp_get_wtime() - sh->last >= sh->interval) {
            const double done = kleft > 1.0 ? dt - (left - h) : dt;
            sh->stop = sh->progress(sh->user, done, dt) != 0 && kleft > 1.0;
            sh->last = omp_get_wtime();
        }
        mpm__team_barrier(s, T);
    }
    if (me == 0) {
        sh->taken = taken;
        w->drift = drift;
        s->since_phase = since;
        s->phase_time = rested;
    }
}

/* The step, with or without a progress callback. */
static int step(mpmWorld *w, float dt, mpmProgressFn progress, void *user, double interval) {
    if (!mpm__finite(dt) || dt <= 0.0f) return mpm__fail(w, MPM_ERR_INVALID, "dt must be finite and > 0 (got %g)", (double)dt);
    if (w->p.count == 0) {
        w->stats.substeps = 0;
        w->stats.time += dt;
        mpm__ok(w);
        return 0;
    }
    float vmax, cmax;
    speeds(w, &vmax, &cmax);
    double need = ceil((double)dt / (double)stable_dt(w, vmax, cmax));
    if (need > (double)w->def.max_substeps)
        return mpm__fail(w, MPM_ERR_UNSTABLE, "step of %g s needs %.0f substeps (speed %g m/s, wave speed %g m/s), over max_substeps %d",
                         (double)dt, need, (double)vmax, (double)cmax, w->def.max_substeps);
    mpmMaterialTable t;
    mpm__material_table(w, &t);
    const int nt = mpm__sort_reserve(w, w->p.count < 2048 ? 1 : mpm__world_threads(w));
    const unsigned epoch0 = w->ss->epoch;
    const float drift0 = w->drift;
    StepShared sh = {0, MPM_OK, 0, 0, w->ss->nsocc > 0 || w->ss->relist, w->ss->since_phase, w->ss->phase_time, 0, progress,
                     user, interval, omp_get_wtime()};
#pragma omp parallel num_threads(nt)
    substeps(w, &t, dt, vmax, cmax, drift0, &sh);
    w->ss->epoch = epoch0 + (unsigned)sh.taken + 1u; /* past any epoch this step used */
    int status = sh.status;
    if (w->ss->nomem) {
        w->ss->nomem = 0;
        w->drift = MPM_ORDER_INVALID; /* the block lists are incomplete: rebuild them next time */
        status = mpm__fail(w, MPM_ERR_NOMEM, "out of memory for the scatter tiles");
    } else if (sh.grid_bad) {
        status = mpm__fail(w, MPM_ERR_UNSTABLE, "grid velocity not finite at %d nodes; particles left unchanged", sh.grid_bad);
    } else if (sh.stop && status == MPM_OK) {
        status = mpm__fail(w, MPM_ERR_STOPPED, "stopped by the progress callback after %d substeps", sh.taken);
    }
    w->stats.substeps = sh.taken;
    mpm__refresh_stats(w);
    if (status != MPM_OK) return status;
    mpm__ok(w);
    return sh.taken;
}

int mpm_world_step(mpmWorld *w, float dt) {
    if (!w) return MPM_ERR_NULL;
    return step(w, dt, NULL, NULL, 0.0);
}

int mpm_world_step_with_progress(mpmWorld *w, float dt, mpmProgressFn progress, void *user, double interval) {
    if (!w) return MPM_ERR_NULL;
    if (!progress) return mpm__fail(w, MPM_ERR_NULL, "progress callback is NULL");
    if (!(interval >= 0.0 && interval <= 1e300)) return mpm__fail(w, MPM_ERR_INVALID, "interval must be finite and >= 0");
    return step(w, dt, progress, user, interval);
}
