/* Statistics and the state hash (stats.c). */
#ifndef MPM_STATS_H
#define MPM_STATS_H

#include "world.h"

void mpm__refresh_stats(mpmWorld *w); /* after every change of the particles */

#endif
