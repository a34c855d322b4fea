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
#define LEVEL_MAX_SWITCHES 4  /* switch k opens the gate drawn with the digit k */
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
    MAP_POISON = 'p', /* poison particles */
    MAP_GATE1 = '1',  /* '1'..'4': a gate, solid until its switch opens it */
    MAP_ALGAE = 'a',  /* algae: open space where poison turns into water */
    MAP_JELLY = 'j'   /* jelly: a soft elastic solid that falls and wobbles; the brush cannot cut it */
};

/* 1..LEVEL_MAX_SWITCHES for a gate character, else 0. */
#define LEVEL_GATE_OF(c) ((c) >= '1' && (c) < '1' + LEVEL_MAX_SWITCHES ? (c) - '0' : 0)

typedef enum { FLUID_WATER = 0, FLUID_POISON = 1 } LevelFluid;

typedef struct LevelSpout {
    float x, y;       /* nozzle centre, level cells */
    float vx, vy;     /* exit velocity, level cells per second (y down) */
    float rate;       /* particles per second */
    int total;        /* particles emitted in all */
    LevelFluid fluid; /* water or poison */
    float start;      /* seconds after the level starts */
    float period, on; /* pours for `on` seconds of every `period` from start; period 0: always */
    int line;         /* line of the header that defined it */
} LevelSpout;

/* A switch: when `need` water particles are inside its rectangle at once, the
 * gate drawn with its digit opens for good. */
typedef struct LevelSwitch {
    int x, y, w, h;   /* rectangle, level cells, top-left */
    int need;         /* water particles */
    int line;
} LevelSwitch;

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
    LevelSwitch switches[LEVEL_MAX_SWITCHES];
    int switch_count;
    int count_gate[LEVEL_MAX_SWITCHES + 1]; /* map characters of gate k (index k) */
    int count_algae;
    char map[LEVEL_H][LEVEL_W];       /* map characters, row 0 at the top */
    int count_water, count_sand, count_poison, count_dirt, count_rock, count_jelly; /* map characters of each */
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

/* Water particles available in the level: initial water plus water spouts,
 * and with algae ('a') the poison and poison spouts as well. */
long level_water_available(const Level *lvl);

/* 1 if the map character is solid terrain. */
int level_is_solid_char(char c);

/* Map cells a note on screen (the hint) should not cover: water, poison,
 * sand, jelly, algae and gates with one cell around them, switches with one cell
 * around them, LEVEL_BUSY_SPOUT cells around a spout's
 * nozzle, LEVEL_BUSY_DUCK around a duck and LEVEL_BUSY_INLET around the inlet.
 * busy[r][c] = 1 for those, 0 elsewhere. */
#define LEVEL_BUSY_SPOUT 5
#define LEVEL_BUSY_DUCK 4
#define LEVEL_BUSY_INLET 3
void level_busy_cells(const Level *lvl, unsigned char busy[LEVEL_H][LEVEL_W]);

/* Where to put a w x h cell note: the top-left cell (*x, *y) of the rectangle,
 * inside the map's border, that covers the fewest busy cells, then the fewest
 * empty (open) cells, then lies nearest the top centre. Returns the number of
 * busy cells it covers (0 when there is free space), or -1 if it does not fit. */
int level_free_spot(const Level *lvl, int w, int h, int *x, int *y);

/* Word-wrap s into at most maxl lines of at most width characters (a word
 * longer than width is cut). Returns the number of lines. */
int level_wrap_text(const char *s, int width, char lines[][128], int maxl);

/* The hint's panel as the renderer draws it: text at 12 px per character and
 * 20 px per line with a 16 px margin, on 10 px map cells. */
#define HINT_CHAR_PX 12
#define HINT_LINE_PX 20
#define HINT_MARGIN_PX 16
#define HINT_CELL_PX 10
#define HINT_MAX_LINES 5
typedef struct HintPlace {
    int x, y, w, h;     /* the panel in map cells: top-left cell and size */
    int wrap;           /* characters per line */
    int lines;          /* lines of text */
    int busy;           /* busy cells it covers (level_busy_cells) */
} HintPlace;
/* Place lvl's hint: wrapped at 44, then 34, then 26 characters, the first
 * width with a spot that covers no busy cell, else the one that covers the
 * fewest. Returns 0, or -1 if the level has no hint. */
int level_hint_place(const Level *lvl, HintPlace *out);

#endif
