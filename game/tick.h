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

/*
 * The thread count, chosen by measurement: on a machine where another process
 * holds a core, a team of two threads waits for its descheduled member and
 * can be slower than one thread. The picker runs the simulation (and the
 * drawing, which uses the same OpenMP threads) at `cur` threads, and every
 * PICK_PERIOD ticks tries the other count (1 or max) for PICK_TRIAL ticks; it
 * keeps whichever costs less per substep. The simulation's results do not
 * depend on the thread count, so replays are unchanged. No SDL, no OpenMP.
 */
#define PICK_PERIOD 240 /* ticks between trials (4 s) */
#define PICK_TRIAL 16   /* ticks of a trial, the first PICK_WARM not counted */
#define PICK_WARM 2
#define PICK_FIRST 60  /* ticks before the first trial */

typedef struct ThreadPicker {
    int max;       /* the most threads (>= 1) */
    int cur;       /* the count in use: 1 or max */
    int trial;     /* ticks left of a trial of the other count, 0 when none */
    int since;     /* ticks at cur since the last trial */
    double keep;   /* ms per substep at cur, a running mean */
    int kept;      /* ticks in keep */
    double tried;  /* ms per substep summed over the trial */
    int tries;     /* ticks in tried */
    long trials, switches;
} ThreadPicker;

void thread_picker_init(ThreadPicker *t, int max);

/* After a tick that ran at thread_picker_threads(t) threads and took ms for
 * its substeps: account it and choose the count for the next tick. */
void thread_picker_tick(ThreadPicker *t, double ms, int substeps);

/* The thread count for the next tick. */
int thread_picker_threads(const ThreadPicker *t);

#endif
