/* libmpm stress suite: shared harness.
 *
 * Every case drives a world through the public API (a few, marked "internal",
 * also read or write particle state through libmpm/src/world.h, as the
 * Check suite does) and checks after every frame that the state is sane:
 *
 *   - every position, velocity and deformation gradient is finite;
 *   - every particle is inside the domain interior and not in a solid cell;
 *   - the kinetic energy stays under the case's budget (initial kinetic energy
 *     plus the potential energy gravity can release plus any stored energy,
 *     with a margin): explicit MPM that goes unstable gains energy first;
 *
 * or else the step returned a clean MPM_ERR_UNSTABLE with a message, and the
 * state it left passes the same checks. */
#ifndef MPM_STRESS_H
#define MPM_STRESS_H

#include "mpm.h"

#include <stdint.h>
#include <stdio.h>

typedef struct StressCtx {
    int long_mode;     /* 1 under `make stress`: larger grids, more steps */
    char detail[1024];  /* one-line result written by the case */
} StressCtx;

/* A case returns 1 on pass, 0 on fail, and fills ctx->detail either way. */
typedef int (*StressFn)(StressCtx *ctx);

typedef struct StressCase {
    const char *name;
    const char *what;
    StressFn fn;
    int long_only; /* 1: run only with --long */
} StressCase;

/* Case tables of each file (NULL-name terminated). */
extern const StressCase stress_cases_numeric[];
extern const StressCase stress_cases_internal[];
extern const StressCase stress_cases_taichi[];
extern const StressCase stress_cases_api[];
extern const StressCase stress_cases_soak[];

/* ---- helpers (harness.c) ---- */

/* Small deterministic RNG (xorshift64*). */
typedef struct { uint64_t s; } StressRng;
void rng_seed(StressRng *r, uint64_t seed);
float rng_unit(StressRng *r);             /* [0, 1) */
float rng_range(StressRng *r, float a, float b);

/* Threads for worlds whose def says 0 (default 1 in short mode, 0 = OpenMP default in long). */
extern int stress_threads;

/* Append "[label: why]" to notes (for runs that ended in a clean MPM_ERR_UNSTABLE). */
void stress_note(char *notes, size_t n, const char *label, const char *why);

/* Create a world (threads 0 -> stress_threads) or print why not; NULL on failure. */
mpmWorld *stress_world(const mpmWorldDef *def);

/* Sanity of the state: returns 1 if sane, else 0 with the reason in why. */
int stress_sane(const mpmWorld *w, double ke_budget, char *why, size_t n);

/* Energy budget: 1.25 * (KE now + M |g| L) + extra + 1e-9, L = the domain
 * diagonal (the most any particle can fall). */
double stress_budget(const mpmWorld *w, double extra);

/* Run `frames` calls of mpm_world_step(w, dt), checking sanity after each.
 * Returns 1 if every frame was sane (or a clean MPM_ERR_UNSTABLE ended the run:
 * then *unstable = 1), 0 on a failure (reason in why). *substeps receives the
 * total substeps taken. */
int stress_run(mpmWorld *w, int frames, float dt, double budget, int *unstable, long long *substeps, char *why,
               size_t n);

/* Fill a rectangle with jittered particles carrying a random velocity
 * perturbation of amplitude amp (m/s) on top of (vx, vy). Returns count. */
int stress_block(mpmWorld *w, int material, float x0, float y0, float x1, float y1, int per_cell, float vx, float vy,
                 float amp, uint64_t seed);

double stress_now(void); /* wall clock, s */

#endif
