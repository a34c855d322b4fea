/*
 * The game loop's clock: the simulation advances in fixed ticks of real time
 * (1/60 s), however long drawing takes. Each pass of the loop asks how many
 * ticks are due, runs them, and draws one frame; when a pass falls behind,
 * the next one runs several ticks before it draws (drawing is skipped), up to
 * max_ticks. Time owed beyond that is dropped and counted: then the
 * simulation itself cannot keep up, and the game plays slower than real time.
 * No SDL.
 */
#ifndef TAICRO_TICK_H
#define TAICRO_TICK_H

typedef struct TickClock {
    double tick_ms;  /* real time of one tick */
    int max_ticks;   /* the most ticks run before a frame is drawn */
    double last;     /* real time (ms) of the last tick_clock_due, < 0 before the first */
    double owed;     /* real time not yet simulated (ms) */
    long ticks;      /* ticks handed out */
    long dropped;    /* ticks dropped because the simulation fell behind */
} TickClock;

void tick_clock_init(TickClock *c, double tick_ms, int max_ticks);

/* The number of ticks to run now (0 .. max_ticks), at real time now (ms, a
 * monotonic clock). The first call starts the clock and asks for one tick. */
int tick_clock_due(TickClock *c, double now);

/* Real time (ms) until the next tick is due, 0 if one is due now. */
double tick_clock_wait(const TickClock *c, double now);

/* Forget time owed (after a pause of the whole loop, such as loading). */
void tick_clock_resync(TickClock *c, double now);

#endif
