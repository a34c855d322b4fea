/* Sleeping blocks (sleep.c): matter at rest costs nothing.
 *
 * A block (MPM_BLOCK x MPM_BLOCK cells) whose particles have all stayed at
 * rest for sleep_time seconds, with every neighbour of its 3x3 at rest as
 * long, empty or asleep, falls asleep: its particles' v and C are set to zero
 * and no stage runs on them until it wakes. "At rest" is a squared motion
 * |v|^2 + dx^2 |C|^2 below sleep_speed^2 (mpmWorldDef): C's part is the spread
 * of speeds across a cell, so a block that deforms slowly without moving
 * (a sagging beam's middle) is not at rest.
 *
 * A sleeping region still holds up what rests on it. A sleeping block next to
 * the awake ones keeps a frozen tile: its particles' scatter with v = C = 0
 * over one second, that is their mass and their stress impulse per second
 * (Hu et al. 2018, eq. 29 with C = 0), which every gather adds scaled by the
 * substep. The awake grid nodes therefore see the sleeping particles as they
 * would see them awake and at rest; the sleeping ones themselves do not move.
 *
 * A sleeping block wakes, before the next scatter, when a neighbour of its
 * 3x3 moved (some particle's motion at or above sleep_speed) in the last
 * particle pass, when a sort finds awake particles in it, and when an edit
 * reaches it (adds, erases, converts and solid edits wake the blocks within
 * one block of what they touch; a change of gravity or of a material wakes
 * every block). The wake reaches a block a substep, faster than anything
 * moves through the grid (CFL < 1 cell a substep).
 *
 * Why these thresholds: a block sleeps only after its particles moved less
 * than sleep_speed x sleep_time over the last sleep_time. With the default
 * sleep_speed of 0.1 dx per second and 0.5 s, that is a twentieth of a cell:
 * a motion slower than that over half a second is a settling at rest, and
 * one that goes on moving (a slope creeping, a beam sagging) keeps some
 * particle above the threshold and its block awake. Everything the rule
 * reads is particle state, so sleeping stays bit-identical for any thread
 * count. */
#ifndef MPM_SLEEP_H
#define MPM_SLEEP_H

#include "scratch.h"

/* Substeps between two sleep phases while no block sleeps (then every
 * substep: a moving neighbour wakes a sleeping block before the next
 * scatter). The rest times count the seconds since the last phase. */
#define MPM_SLEEP_EVERY 8

/* The sleep threshold of w: its squared speed, (m/s)^2. */
float mpm__sleep_speed2(const mpmWorld *w);

/* Fold the squared motions of particles [a, b) (the particle pass's lanes)
 * into their blocks' largest, with atomics (threads share blocks). */
void mpm__sleep_fold(mpmWorld *w, int a, int b);

/* The sleep phase, on thread 0 between two barriers, before substep ep
 * (h seconds of particle passes since the last phase, drift cells since the
 * last sort):
 * updates every awake block's rest time from the last particle pass, wakes
 * and puts to sleep as the rule says, and unless a sort comes now (sort_now)
 * rebuilds the lists and the split of a team of T when anything changed. */
void mpm__sleep_phase(mpmWorld *w, float h, unsigned ep, float drift, int sort_now, int T);

/* Wake the blocks within one block of the rectangle [x0, x1] x [y0, y1]
 * (metres), or every block. */
void mpm__sleep_wake_box(mpmWorld *w, double x0, double y0, double x1, double y1);
void mpm__sleep_wake_all(mpmWorld *w);

/* The awake particles of [i, end): calls run(w, a, b, arg) on each maximal
 * range [a, b) between the sleeping runs, in order; returns the sum. */
typedef int (*mpmAwakeFn)(mpmWorld *w, int a, int b, void *arg);
int mpm__sleep_each_awake(mpmWorld *w, int i, int end, mpmAwakeFn run, void *arg);

#endif
