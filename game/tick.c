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
