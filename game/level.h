/*
 * TaiCro level files: parsing and validation. No SDL and no libmpm here, so the
 * loader can be unit-tested on its own (game/test_game_units.c).
 *
 * The format is documented in levels/README.md. In short: "key: value" header
 * lines, then "map:" and LEVEL_H lines of at most LEVEL_W characters.
 *
 * Level coordinates are in map characters ("level cells"): x grows to the right
 * from the left edge of the map, y grows DOWN from the top edge, so (0, 0) is the
 * top-left corner of the first character of the first map line and the centre of
 * the character in column c, row r is (c + 0.5, r + 0.5).
 */
#ifndef TAICRO_LEVEL_H
#define TAICRO_LEVEL_H

#include <stddef.h>

#define LEVEL_W 96            /* map characters per row */
#define LEVEL_H 54            /* map rows */
#define LEVEL_DUCKS 3         /* every level has exactly three ducks */
#define LEVEL_MAX_SPOUTS 8
#define LEVEL_MAX_FILE (1 << 20) /* larger files are rejected */
#define LEVEL_NAME_MAX 48
#define LEVEL_HINT_MAX 160

/* Particles one map character of water, sand or poison starts with. The game
 * uses CELLS_PER_CHAR^2 simulation cells per character and 4 particles per cell
 * (game/play.h); the loader needs the number only to check that a goal can be met. */
#define LEVEL_PARTICLES_PER_CHAR 16

/* Map characters. */
enum {
    MAP_EMPTY = ' ',
    MAP_ROCK = '#',   /* static solid, never erasable */
    MAP_DIRT = '.',   /* static solid, dug away by the brush */
    MAP_PIPE = '=',   /* static solid drawn as metal pipe, never erasable */
    MAP_SAND = 's',   /* sand particles */
    MAP_WATER = 'w',  /* water particles */
    MAP_POISON = 'p'  /* poison particles */
};

typedef enum { FLUID_WATER = 0, FLUID_POISON = 1 } LevelFluid;

typedef struct LevelSpout {
    float x, y;       /* nozzle centre, level cells */
    float vx, vy;     /* exit velocity, level cells per second (y down) */
    float rate;       /* particles per second */
    int total;        /* particles emitted in all */
    LevelFluid fluid; /* water or poison */
    float start;      /* seconds after the level starts */
    int line;         /* line of the header that defined it */
} LevelSpout;

typedef struct Level {
    char name[LEVEL_NAME_MAX];
    char hint[LEVEL_HINT_MAX];        /* "" if none */
    int goal;                         /* water particles the pipe must swallow */
    int inlet_x, inlet_y, inlet_w, inlet_h; /* pipe mouth rectangle, level cells, top-left */
    float duck_x[LEVEL_DUCKS], duck_y[LEVEL_DUCKS];
    int duck_need;                    /* water particles a duck must absorb */
    float brush;                      /* dig brush radius, level cells */
    LevelSpout spouts[LEVEL_MAX_SPOUTS];
    int spout_count;
    char map[LEVEL_H][LEVEL_W];       /* map characters, row 0 at the top */
    int count_water, count_sand, count_poison, count_dirt, count_rock; /* map characters of each */
} Level;

/* Parse a level from text (len bytes, need not be NUL-terminated). filename is used
 * only in messages. Returns 0 on success; on failure returns -1, leaves a message
 * "file:line:column: message" in err (errlen bytes) and *out is unspecified. */
int level_parse(const char *text, size_t len, const char *filename, Level *out, char *err, size_t errlen);

/* Read and parse a level file. Same contract as level_parse (I/O errors are
 * reported as "file:0:0: ..."). */
int level_load(const char *path, Level *out, char *err, size_t errlen);

/* Read a whole file into a malloc'd, NUL-terminated buffer of at most maxlen bytes.
 * Returns NULL (and a message in err) on failure. *len receives the size. */
char *level_read_file(const char *path, size_t maxlen, size_t *len, char *err, size_t errlen);

/* Water particles available in the level: initial water plus water spouts. */
long level_water_available(const Level *lvl);

/* 1 if the map character is solid terrain. */
int level_is_solid_char(char c);

#endif
