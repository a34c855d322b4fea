/* Stages 3 and 4, grid to particles and the particle update, on the team:
 * each thread runs the kernel (g2p_batch.c) over the particles of its run,
 * then over what it can take from others' (mpm__next_chunk). */
#include "g2p.h"
#include "scratch.h"
#include "sleep.h"

#include <omp.h>

/* What a piece of the particle pass needs. */
typedef struct Pass {
    const mpmMaterialTable *t;
    float dt;
    mpmExtremes *e;
} Pass;

/* The kernel over awake particles [a, b), and their motions into their
 * blocks for the sleep phase. */
static int run_awake(mpmWorld *w, int a, int b, void *arg) {
    const Pass *q = arg;
    int bad = w->ss->kern->g2p_run(w, q->t, a, b, q->dt, q->e);
    if (w->ss->sleep_on) mpm__sleep_fold(w, a, b);
    return bad;
}

/* Stages 3 and 4 on the team, over every awake particle (sleep.h). Returns this thread's
 * count of particles whose deformation would have become non-finite; leaves
 * its speed and J extremes (for the next substep's CFL bound) and its tally
 * of the substep in its mpmShare. Ends without a barrier. */
int mpm__g2p_team(mpmWorld *w, const mpmMaterialTable *t, float dt, mpmTally *tally) {
    mpmStepScratch *s = w->ss;
    mpmShare *sh = s->share;
    const int me = omp_get_thread_num();
    const double t0 = omp_get_wtime();
    double done = 0.0, stolen = 0.0;
    int bad = 0;
    mpmExtremes e;
    mpm__extremes_init(&e);
    /* chunks of whole batches of particles (the owner's run costs wpp per particle) */
    for (int i, end, got, from; (got = mpm__next_chunk(s, me, MPM_PHASE_MOVE, MPM_BATCH, &i, &end, &from));) {
        double c = (end - i) * sh[from].wpp;
        done += c;
        if (got == 2) stolen += c;
        Pass q = {t, dt, &e};
        bad += mpm__sleep_each_awake(w, i, end, run_awake, &q);
    }
    sh[me].busy += tally->busy + (omp_get_wtime() - t0);
    sh[me].done += tally->done + done;
    sh[me].stolen += tally->stolen + stolen;
    sh[me].ext = e;
    /* counted here, where no thread reads it (see needs_split) */
    if (me == 0) s->since_split++;
    return bad;
}
