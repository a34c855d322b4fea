/*
 * TaiCro gameplay over libmpm: builds a world from a Level, digs, runs spouts,
 * the pipe inlet, ducks and poison, and decides won / lost. Uses only the public
 * header mpm.h. No SDL, so headless replays need no display at all.
 *
 * The physics scale is set by the constants below (SI units, as libmpm wants).
 * One map character is CELLS_PER_CHAR x CELLS_PER_CHAR simulation cells of
 * SIM_DX metres. The game uses a gentle gravity and soft materials so that the
 * wave speed, which bounds libmpm's substep (cfl*dx/(speed + wave speed)), stays
 * a small multiple of the flow speed: about 5-7 substeps per 1/60 s frame.
 */
#ifndef TAICRO_PLAY_H
#define TAICRO_PLAY_H

#include <stdint.h>

#include "level.h"
#include "mpm.h"

#define CELLS_PER_CHAR 2
#define SIM_W (LEVEL_W * CELLS_PER_CHAR) /* 192 cells */
#define SIM_H (LEVEL_H * CELLS_PER_CHAR) /* 108 cells */
#define SIM_DX 0.01f                     /* metres per cell: the map is 1.92 m x 1.08 m */
#ifndef SIM_GRAVITY_CELLS
#define SIM_GRAVITY_CELLS 60.0f          /* gravity, cells/s^2 (0.6 m/s^2) */
#endif
#ifndef SIM_WAVE_CELLS
#define SIM_WAVE_CELLS 120.0f            /* sound speed of water and sand, cells/s */
#endif
#ifndef SIM_FRICTION
#define SIM_FRICTION 0.0f               /* Coulomb friction at walls: any friction makes thin water films stick */
#endif
#ifndef SIM_CFL
#define SIM_CFL 0.7f
#endif
#define SIM_PER_CELL 4                   /* particles per cell at rest (libmpm's rest density) */
#define FRAME_DT (1.0f / 60.0f)

/* Material slots of the game's world. */
enum { MAT_WATER = 0, MAT_SAND = 1, MAT_POISON = 2, MAT_JELLY = 3 };
#define MASK_WATER (1u << MAT_WATER)
#define MASK_SAND (1u << MAT_SAND)
#define MASK_POISON (1u << MAT_POISON)
#define MASK_JELLY (1u << MAT_JELLY)

/* Solid tags: gate k (1..LEVEL_MAX_SWITCHES) is TAG_GATE + k - 1. */
enum { TAG_ROCK = 1, TAG_DIRT = 2, TAG_PIPE = 3, TAG_GATE = 4 };

#define DUCK_RADIUS 1.6f /* level cells */
#define PLAY_STUCK_FRAMES 150               /* 2.5 s of nothing happening */
#define PLAY_STUCK_IDLE 1800                /* 30 s: a player who has not dug yet is thinking */
#define PLAY_STILL_SPEED (3.0f * SIM_DX)    /* m/s: RMS particle speed of settled water */

typedef enum { PLAY_RUNNING = 0, PLAY_WON = 1, PLAY_LOST = 2 } PlayState;
typedef enum { DUCK_WAITING = 0, DUCK_COLLECTED = 1, DUCK_POISONED = 2 } DuckState;

typedef struct Play {
    const Level *lvl;
    mpmWorld *world;
    int frame;               /* steps taken */
    PlayState state;
    char reason[96];         /* why the level ended */
    int end_frame;           /* frame the level was won or lost */
    int collected;           /* water particles swallowed by the pipe */
    int poison_in_pipe;
    int inflow;              /* water particles the pipe swallowed in the last frame */
    int duck_absorbed[LEVEL_DUCKS];
    DuckState duck[LEVEL_DUCKS];
    int duck_frame[LEVEL_DUCKS]; /* frame the duck was collected or poisoned */
    int spout_emitted[LEVEL_MAX_SPOUTS];
    int switch_water[LEVEL_MAX_SWITCHES]; /* water in each switch's rectangle, last frame */
    int gate_open[LEVEL_MAX_SWITCHES];    /* frame the gate opened, 0 while closed */
    int converted;           /* poison particles the algae turned into water */
    float *algae;            /* algae rectangles, metres: x0 y0 x1 y1 each */
    int algae_count;
    float spout_accum[LEVEL_MAX_SPOUTS];
    int water_left;          /* water particles in the world + still to come from spouts (with
                              * algae in the level, poison counts as water here) */
    int quiet_frames;        /* frames since water last entered the pipe, a spout poured, the
                              * player dug or the fluids moved faster than PLAY_STILL_SPEED */
    int stuck;               /* running, quiet for PLAY_STUCK_FRAMES, and the player has dug (or
                              * PLAY_STUCK_IDLE frames have passed): "stuck? R to retry" */
    long dug;                /* dirt cells cleared and sand particles erased so far */
    int stuck_frame;         /* first frame stuck was set, -1 if never */
    uint32_t rng;

    /* fields for game logic and drawing, refreshed every step */
    float *mass_water, *mass_poison, *mass_sand, *mass_jelly; /* SIM_W*SIM_H, normalised: 1 = rest density */
    uint8_t *solid;          /* SIM_W*SIM_H solid tags, row-major from the bottom row */
    unsigned terrain_version; /* bumped whenever digging changed a cell */
    int dirty_x0, dirty_y0, dirty_x1, dirty_y1; /* changed cells since play_take_dirty, inclusive */

    /* particle copies for drawing (play_fetch_particles) */
    float *pos;
    uint8_t *mat;
    int npart, cap;

    /* measurements */
    double step_ms;          /* mpm_world_step of the last frame */
    double logic_ms;         /* the game's own queries of the last frame */
    int substeps;            /* substeps of the last frame */
    mpmStats stats;
    char error[256];         /* set when a library call failed */
} Play;

/* OpenMP threads for worlds created from now on (0 = OpenMP's default). */
void play_set_threads(int threads);

/* The world lvl starts with, as the game plays it: SIM_W x SIM_H cells of SIM_DX,
 * the gravity, CFL number, wall friction and materials above, the level's terrain
 * (TAG_*), and 4 particles per cell of each water, sand and poison character,
 * jittered by a generator seeded from the level's name. threads: OpenMP threads
 * (0 = OpenMP's default). Returns 0 with the world in *out (the caller destroys
 * it) and in *rng the generator's state after the particles, which the spouts go
 * on with; or -1 with a message in err. play_init builds its world with it, and
 * so does the benchmark's game scene (bench/bench.c). */
int play_world_create(const Level *lvl, int threads, mpmWorld **out, uint32_t *rng, char *err, size_t errlen);

/* Build the world for lvl (which must outlive the Play). Returns 0, or -1 with a
 * message in err. */
int play_init(Play *p, const Level *lvl, char *err, size_t errlen);
void play_free(Play *p);

/* Dig a stroke segment (level cells): clears dirt cells and erases sand along it,
 * never rock, pipe or fluids. Returns the number of dirt cells cleared plus sand
 * particles erased. Does nothing once the level has ended. */
int play_dig(Play *p, float x0, float y0, float x1, float y1);

/* Advance one frame (FRAME_DT). Returns 0, or a negative libmpm status (message in
 * p->error) if the simulation failed. */
int play_step(Play *p);

/* Copy particle positions and materials into p->pos / p->mat for drawing. */
int play_fetch_particles(Play *p);

/* Number of ducks collected. */
int play_ducks(const Play *p);

/* Level cells -> metres and back. */
float play_to_mx(float lx);
float play_to_my(float ly);
float play_to_lx(float mx);
float play_to_ly(float my);

#endif
