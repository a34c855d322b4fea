/* libFuzzer target: the TaiCro level loader (game/level.c, through its header
 * game/level.h), fed arbitrary bytes as a level file.
 *
 * Oracles (a violation traps; ASan and UBSan watch memory and undefined
 * behaviour, and the input buffer is exactly `size` bytes, not NUL-terminated,
 * so any over-read is caught):
 *   - level_parse returns 0 or -1, deterministically;
 *   - on failure the message is NUL-terminated, non-empty and starts with
 *     "<file>:", also when the message buffer is tiny;
 *   - on success every field is inside the ranges the format documents: a
 *     non-empty name, goal in 1..1e6 and not above the water available, the inlet
 *     inside the map and on no solid cell, three finite ducks inside the map,
 *     at most LEVEL_MAX_SPOUTS finite spouts, map characters from the legend,
 *     and the per-character counts equal to a recount of the map. */
#include "level.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define ORACLE(c)                                                                   \
    do {                                                                            \
        if (!(c)) {                                                                 \
            fprintf(stderr, "fuzz_level oracle failed: %s (line %d)\n", #c, __LINE__); \
            __builtin_trap();                                                       \
        }                                                                           \
    } while (0)

static Level lvl, lvl2;

static int nul_within(const char *s, size_t n) { return memchr(s, '\0', n) != NULL; }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    char err[256], err2[256], tiny[6];
    memset(err, 'x', sizeof err);
    int rc = level_parse((const char *)data, size, "fuzz.level", &lvl, err, sizeof err);
    ORACLE(rc == 0 || rc == -1);
    ORACLE(nul_within(err, sizeof err));
    int rc2 = level_parse((const char *)data, size, "fuzz.level", &lvl2, err2, sizeof err2);
    ORACLE(rc2 == rc);
    memset(tiny, 'x', sizeof tiny);
    int rc3 = level_parse((const char *)data, size, "fuzz.level", &lvl2, tiny, sizeof tiny);
    ORACLE(rc3 == rc);
    if (rc != 0) {
        ORACLE(err[0] != '\0' && strncmp(err, "fuzz.level:", 11) == 0);
        ORACLE(strcmp(err, err2) == 0);
        ORACLE(nul_within(tiny, sizeof tiny));
        return 0;
    }
    ORACLE(nul_within(lvl.name, sizeof lvl.name) && lvl.name[0] != '\0');
    ORACLE(nul_within(lvl.hint, sizeof lvl.hint));
    ORACLE(lvl.goal >= 1 && lvl.goal <= 1000000);
    ORACLE(lvl.inlet_x >= 0 && lvl.inlet_y >= 0 && lvl.inlet_w >= 1 && lvl.inlet_h >= 1);
    ORACLE(lvl.inlet_x + lvl.inlet_w <= LEVEL_W && lvl.inlet_y + lvl.inlet_h <= LEVEL_H);
    for (int y = lvl.inlet_y; y < lvl.inlet_y + lvl.inlet_h; y++)
        for (int x = lvl.inlet_x; x < lvl.inlet_x + lvl.inlet_w; x++) ORACLE(!level_is_solid_char(lvl.map[y][x]));
    for (int d = 0; d < LEVEL_DUCKS; d++) {
        ORACLE(isfinite(lvl.duck_x[d]) && isfinite(lvl.duck_y[d]));
        ORACLE(lvl.duck_x[d] >= 0.0f && lvl.duck_x[d] <= LEVEL_W && lvl.duck_y[d] >= 0.0f && lvl.duck_y[d] <= LEVEL_H);
    }
    ORACLE(lvl.spout_count >= 0 && lvl.spout_count <= LEVEL_MAX_SPOUTS);
    for (int k = 0; k < lvl.spout_count; k++) {
        const LevelSpout *s = &lvl.spouts[k];
        ORACLE(isfinite(s->x) && isfinite(s->y) && isfinite(s->vx) && isfinite(s->vy) && isfinite(s->rate) &&
               isfinite(s->start));
        ORACLE(s->x >= 0.0f && s->x <= LEVEL_W && s->y >= 0.0f && s->y <= LEVEL_H);
        ORACLE(s->rate > 0.0f && s->total >= 1 && (s->fluid == FLUID_WATER || s->fluid == FLUID_POISON));
    }
    int cw = 0, cs = 0, cp = 0, cd = 0, cr = 0, cj = 0;
    for (int y = 0; y < LEVEL_H; y++)
        for (int x = 0; x < LEVEL_W; x++) {
            char c = lvl.map[y][x];
            ORACLE(c == MAP_EMPTY || c == MAP_ROCK || c == MAP_DIRT || c == MAP_PIPE || c == MAP_SAND || c == MAP_WATER ||
                   c == MAP_POISON || c == MAP_ALGAE || c == MAP_JELLY || (c >= MAP_GATE1 && c < MAP_GATE1 + 4));
            cw += c == MAP_WATER;
            cs += c == MAP_SAND;
            cp += c == MAP_POISON;
            cd += c == MAP_DIRT;
            cr += c == MAP_ROCK;
            cj += c == MAP_JELLY;
        }
    ORACLE(cw == lvl.count_water && cs == lvl.count_sand && cp == lvl.count_poison && cd == lvl.count_dirt &&
           cr == lvl.count_rock && cj == lvl.count_jelly);
    long avail = level_water_available(&lvl);
    ORACLE(avail >= lvl.goal && avail > 0);
    ORACLE(memcmp(&lvl.map, &lvl2.map, sizeof lvl.map) == 0 && lvl.goal == lvl2.goal);
    return 0;
}
