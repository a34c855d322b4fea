/* The game loop's fixed-tick clock, see tick.h. */
#include "tick.h"

/* A tick is due when the time owed is within this of it (ms): the sums of
 * real time round, and a tick due by a nanosecond less is due. */
#define TICK_SLACK 1e-6

void tick_clock_init(TickClock *c, double tick_ms, int max_ticks)
{
    c->tick_ms = tick_ms;
    c->max_ticks = max_ticks > 0 ? max_ticks : 1;
    c->last = -1;
    c->owed = 0;
    c->ticks = 0;
    c->dropped = 0;
}

int tick_clock_due(TickClock *c, double now)
{
    if (c->last < 0) {
        c->last = now;
        c->ticks++;
        return 1;
    }
    if (now > c->last)
        c->owed += now - c->last;
    c->last = now;
    int n = (int)((c->owed + TICK_SLACK) / c->tick_ms);
    if (n > c->max_ticks) {
        /* more than a frame's worth of catching up: keep what is less than a
         * tick, drop the rest */
        c->dropped += n - c->max_ticks;
        c->owed -= (double)(n - c->max_ticks) * c->tick_ms;
        n = c->max_ticks;
    }
    c->owed -= n * c->tick_ms;
    c->ticks += n;
    return n;
}

double tick_clock_wait(const TickClock *c, double now)
{
    double owed = c->owed + (c->last >= 0 && now > c->last ? now - c->last : 0);
    return owed + TICK_SLACK >= c->tick_ms ? 0 : c->tick_ms - owed;
}

void tick_clock_resync(TickClock *c, double now)
{
    c->last = now;
    c->owed = 0;
}

void thread_picker_init(ThreadPicker *t, int max)
{
    t->max = max > 1 ? max : 1;
    t->cur = t->max;
    t->trial = 0;
    t->since = PICK_PERIOD - PICK_FIRST; /* the first trial comes early */
    t->keep = 0;
    t->kept = 0;
    t->tried = 0;
    t->tries = 0;
    t->trials = t->switches = 0;
}

int thread_picker_threads(const ThreadPicker *t)
{
    if (t->trial > 0)
        return t->cur == 1 ? t->max : 1;
    return t->cur;
}

void thread_picker_tick(ThreadPicker *t, double ms, int substeps)
{
    if (t->max < 2 || substeps <= 0)
        return;
    double cost = ms / substeps;
    if (t->trial > 0) {
        if (t->trial <= PICK_TRIAL - PICK_WARM) {
            t->tried += cost;
            t->tries++;
        }
        if (--t->trial == 0) {
            /* the other count wins if it was clearly cheaper than the
             * running mean of the current one */
            if (t->tries > 0 && t->kept > 0 && t->tried / t->tries < 0.9 * t->keep) {
                t->cur = t->cur == 1 ? t->max : 1;
                t->keep = t->tried / t->tries;
                t->kept = t->tries;
                t->switches++;
            }
            t->since = 0;
        }
        return;
    }
    /* a running mean over about the last 30 ticks */
    t->kept++;
    t->keep += (cost - t->keep) / (t->kept < 30 ? t->kept : 30);
    if (++t->since >= PICK_PERIOD) {
        t->trial = PICK_TRIAL;
        t->tried = 0;
        t->tries = 0;
        t->trials++;
    }
}
