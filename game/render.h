/*
 * TaiCro renderer: draws a whole frame (playfield, HUD, overlays, or the level
 * menu) into one 0xAARRGGBB pixel buffer. The window uploads that buffer to a
 * streaming texture once per frame; --screenshot writes the same buffer to a
 * file, so a screenshot is exactly what the player sees. No SDL.
 */
#ifndef TAICRO_RENDER_H
#define TAICRO_RENDER_H

#include "canvas.h"
#include "level.h"
#include "play.h"
#include "progress.h"

#define PX_PER_CELL 5
#define HUD_H 36
#define FIELD_W (SIM_W * PX_PER_CELL)  /* 960 */
#define FIELD_H (SIM_H * PX_PER_CELL)  /* 540 */
#define BATH_H 120                     /* the croc's bathroom under the map, at the pipe's end */
#define BATH_Y (HUD_H + FIELD_H)       /* its top row */
#define WIN_W FIELD_W
#define WIN_H (FIELD_H + HUD_H + BATH_H) /* 696 */
#define BATH_SPLASH_MAX 48
#define RESULT_DELAY 75                /* frames from the end to the result panel: the croc reacts first */
#define MENU_MAX 32

/* The result panel's buttons. */
typedef enum { BTN_NONE = 0, BTN_NEXT, BTN_RETRY, BTN_MENU, BTN_FINISH } ResultButton;

typedef struct HudInfo {
    int level_number, level_count; /* 1-based number of this level, levels in all */
    int debug;                     /* show fps, particles and substeps (F3) */
    float fps;                     /* frames drawn per second */
    float sim_speed;               /* simulated time per real time (1: the simulation keeps up) */
    int threads;                   /* OpenMP threads in use */
    int paused;
    int cursor;                    /* draw the brush at (cursor_x, cursor_y), level cells */
    float cursor_x, cursor_y;
    int digging;                   /* the brush is pressed */
    int has_next;                  /* a next level is unlocked (result screen) */
    int is_last;                   /* this is the last level: a win offers the end screen */
    int best;                      /* best ducks so far, -1 if never won */
    int mouse_x, mouse_y;          /* window pixels, for the buttons' hover (-1: none) */
    int muted, volume;             /* sound settings, shown for a moment after a change */
    int sound_note;                /* frames left to show them (0: hidden) */
} HudInfo;

typedef struct Renderer {
    Canvas c;                      /* the frame, WIN_W x WIN_H */
    uint32_t *terrain;             /* FIELD_W x FIELD_H cached background + terrain */
    uint32_t *deep;                /* the terrain under deep water (draw_field) */
    uint8_t *open;                 /* FIELD_W x FIELD_H: 1 where fluids and sand may be drawn */
    uint32_t *tex_rock, *tex_dirt, *tex_bg, *tex_sand, *tex_pipe;
    float *fw, *fp, *fs, *fj;      /* smoothed fluid / sand / jelly fields */
    float *ftmp;                   /* 8 SIM_W x SIM_H: scratch of the fields (fluid_fields) */
    uint8_t *cls;                  /* SIM_W x SIM_H: what a cell's pixels show (draw_field) */
    unsigned terrain_version;
    const Play *terrain_for;
    int anim;                      /* frame counter for small animations */
    uint32_t *thumbs[MENU_MAX];    /* menu thumbnails */
    int thumb_w, thumb_h;
    const Level *hint_for;         /* the level hint_place belongs to */
    HintPlace hint_place;
    int stuck_x, stuck_y;          /* map cell of the "stuck?" prompt's top-left corner */
    int hint_alpha;                /* 0..256: the hint fades while the cursor is near it */
    /* the croc's bath */
    const Play *bath_for;
    int bath_last;                 /* p->collected at the last frame drawn */
    int bath_frame;                /* p->frame at the last frame drawn */
    float bath_flow;               /* smoothed water arriving, particles per frame */
    float bath_level;              /* drawn water level, 0..1 of the goal */
    int splash_n;
    float splash[BATH_SPLASH_MAX][5]; /* x, y, vx, vy, life (frames) */
    uint32_t splash_rng;
} Renderer;

int render_init(Renderer *r);
void render_free(Renderer *r);
/* Forget cached terrain (call when a new Play starts). */
void render_reset(Renderer *r);

/* Draw a frame of play. p must have fresh fields (play_step or play_init did that). */
void render_game(Renderer *r, Play *p, const HudInfo *hud);

/* The result panel's button under window pixel (x, y), BTN_NONE if none (or the
 * panel is not up). */
ResultButton render_result_hit(const Play *p, const HudInfo *h, int x, int y);

/* Draw the level-select menu. sel = keyboard selection, hover = level under the
 * mouse (-1 none); unlocked = levels that may be played; note = a message shown
 * above the footer (NULL or "" for none). */
void render_menu(Renderer *r, const Level *levels, int count, const Progress *prog, int unlocked, int sel,
                 int hover, const char *note);

/* Draw the end-of-game screen: every level won, with the ducks of each. */
void render_end(Renderer *r, const Level *levels, int count, const Progress *prog);

/* Menu layout: the level tile under window pixel (x, y), or -1. */
int render_menu_hit(int count, int x, int y);
/* Tiles per row of the menu (the arrow keys' step up and down). */
int render_menu_cols(int count);

#endif
