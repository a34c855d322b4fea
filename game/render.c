/* TaiCro renderer, see render.h. Everything is drawn in software into one pixel
 * buffer; the expensive parts (terrain with its textures) are cached and redrawn
 * only where digging changed cells. */
#include "render.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- procedural noise --------------------------------------------------------- */

static uint32_t hash3u(int x, int y, uint32_t seed)
{
    uint32_t h = (uint32_t)x * 374761393u + (uint32_t)y * 668265263u + seed * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return h ^ (h >> 16);
}

static float hashf(int x, int y, uint32_t seed) { return (hash3u(x, y, seed) & 0xFFFFFF) * (1.0f / 16777216.0f); }

static float vnoise(float x, float y, uint32_t seed)
{
    int xi = (int)floorf(x), yi = (int)floorf(y);
    float fx = x - xi, fy = y - yi;
    fx = fx * fx * (3 - 2 * fx);
    fy = fy * fy * (3 - 2 * fy);
    float a = hashf(xi, yi, seed), b = hashf(xi + 1, yi, seed);
    float c = hashf(xi, yi + 1, seed), d = hashf(xi + 1, yi + 1, seed);
    return a + (b - a) * fx + (c - a) * fy + (a - b - c + d) * fx * fy;
}

static float fbm(float x, float y, uint32_t seed, int oct)
{
    float s = 0, amp = 0.5f, norm = 0;
    for (int i = 0; i < oct; i++) {
        s += amp * vnoise(x, y, seed + (uint32_t)i * 101u);
        norm += amp;
        x = x * 2.03f + 17.1f;
        y = y * 2.03f + 5.3f;
        amp *= 0.5f;
    }
    return s / norm;
}

static uint32_t mixf(uint32_t a, uint32_t b, float t)
{
    if (t < 0) t = 0;
    if (t > 1) t = 1;
    return color_mix(a, b, (int)(t * 256));
}

static void make_textures(Renderer *r)
{
    int W = FIELD_W, H = FIELD_H;
#pragma omp parallel for schedule(static)
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t i = (size_t)y * W + x;
            /* rock: cold layered stone with cracks */
            float n = fbm(x / 26.0f, y / 20.0f, 11u, 4);
            float crack = fabsf(vnoise(x / 14.0f, y / 11.0f, 29u) - 0.5f);
            float strata = 0.5f + 0.5f * sinf(y * 0.21f + 6.0f * fbm(x / 60.0f, y / 60.0f, 3u, 2));
            uint32_t rock = mixf(RGB(68, 70, 86), RGB(132, 134, 150), n * 0.8f + strata * 0.25f);
            if (crack < 0.025f)
                rock = color_scale(rock, 150);
            if (hashf(x, y, 5u) < 0.05f)
                rock = color_scale(rock, 300);
            r->tex_rock[i] = rock;
            /* dirt: warm earth with pebbles and speckles */
            float d = fbm(x / 18.0f, y / 15.0f, 41u, 4);
            uint32_t dirt = mixf(RGB(104, 64, 34), RGB(158, 104, 58), d);
            int bx = x / 11, by = y / 11;
            float pr = 1.2f + 2.2f * hashf(bx, by, 77u);
            float pcx = bx * 11 + 2 + 7 * hashf(bx, by, 78u), pcy = by * 11 + 2 + 7 * hashf(bx, by, 79u);
            float dd = (x + 0.5f - pcx) * (x + 0.5f - pcx) + (y + 0.5f - pcy) * (y + 0.5f - pcy);
            if (hashf(bx, by, 80u) < 0.45f && dd < pr * pr)
                dirt = hashf(bx, by, 81u) < 0.5f ? mixf(dirt, RGB(190, 150, 110), 0.55f) : color_scale(dirt, 170);
            if (hashf(x, y, 83u) < 0.06f)
                dirt = color_scale(dirt, 200);
            r->tex_dirt[i] = dirt;
            /* background: the dark dug-out cave wall */
            float b = fbm(x / 40.0f, y / 30.0f, 97u, 3);
            float band = 0.5f + 0.5f * sinf(y * 0.07f + 3.0f * b);
            uint32_t bg = mixf(RGB(38, 26, 30), RGB(70, 48, 44), b * 0.85f + band * 0.15f);
            bg = color_scale(bg, 256 - (int)(40.0f * y / H));
            if (hashf(x, y, 99u) < 0.03f)
                bg = color_scale(bg, 220);
            r->tex_bg[i] = bg;
            /* sand: bright grains */
            float g = hashf(x, y, 131u);
            uint32_t sand = mixf(RGB(214, 170, 96), RGB(246, 214, 140), g);
            if (g < 0.08f)
                sand = RGB(176, 128, 70);
            sand = mixf(sand, RGB(200, 150, 80), 0.3f * fbm(x / 9.0f, y / 9.0f, 133u, 2));
            r->tex_sand[i] = sand;
            /* pipe: brushed steel with soft vertical and horizontal bands */
            float s = 0.5f + 0.25f * sinf(x * 0.63f) + 0.25f * sinf(y * 0.63f);
            uint32_t steel = mixf(RGB(78, 124, 110), RGB(150, 196, 176), s * 0.6f + 0.4f * hashf(x / 2, y, 151u));
            r->tex_pipe[i] = steel;
        }
}

int render_init(Renderer *r)
{
    memset(r, 0, sizeof *r);
    size_t fp = (size_t)FIELD_W * FIELD_H, cells = (size_t)SIM_W * SIM_H;
    r->c.w = WIN_W;
    r->c.h = WIN_H;
    r->c.px = calloc((size_t)WIN_W * WIN_H, 4);
    r->terrain = calloc(fp, 4);
    r->deep = calloc(fp, 4);
    r->open = calloc(fp, 1);
    r->tex_rock = malloc(fp * 4);
    r->tex_dirt = malloc(fp * 4);
    r->tex_bg = malloc(fp * 4);
    r->tex_sand = malloc(fp * 4);
    r->tex_pipe = malloc(fp * 4);
    r->fw = calloc(cells, sizeof(float));
    r->fp = calloc(cells, sizeof(float));
    r->fs = calloc(cells, sizeof(float));
    r->fj = calloc(cells, sizeof(float));
    r->cls = calloc(cells, 1);
    r->ftmp = calloc(8 * cells, sizeof(float));
    if (!r->c.px || !r->terrain || !r->deep || !r->open || !r->tex_rock || !r->tex_dirt || !r->tex_bg || !r->tex_sand ||
        !r->tex_pipe || !r->fw || !r->fp || !r->fs || !r->fj || !r->cls || !r->ftmp) {
        render_free(r);
        return -1;
    }
    make_textures(r);
    return 0;
}

void render_free(Renderer *r)
{
    free(r->c.px);
    free(r->terrain);
    free(r->deep);
    free(r->open);
    free(r->tex_rock);
    free(r->tex_dirt);
    free(r->tex_bg);
    free(r->tex_sand);
    free(r->tex_pipe);
    free(r->fw);
    free(r->fp);
    free(r->fs);
    free(r->fj);
    free(r->cls);
    free(r->ftmp);
    for (int i = 0; i < MENU_MAX; i++)
        free(r->thumbs[i]);
    memset(r, 0, sizeof *r);
}

void render_reset(Renderer *r)
{
    r->bath_for = NULL;
    r->terrain_for = NULL;
    r->terrain_version = 0;
}

/* The thresholds of the smoothed fields (1 = rest density) over which sand
 * and the fluids are drawn. */
#define FLUID_THR 0.42f
#define SAND_THR 0.5f
/* The fluids' colours. A pixel of deep, unpoisoned water (t = 256 below) is
 * the terrain mixed with W_DEEP, which the terrain layer caches as r->deep. */
#define W_LIGHT RGB(96, 186, 255)
#define W_DEEP RGB(24, 92, 208)
#define W_RIM RGB(200, 236, 255)
#define P_LIGHT RGB(206, 112, 232)
#define P_DEEP RGB(110, 30, 150)
#define P_RIM RGB(244, 196, 255)
#define FLUID_ALPHA 226
/* Jelly: a glossy green body, a light rim, a highlight band; drawn over sand
 * and the fluids wherever its field passes FLUID_THR. */
#define J_LIGHT RGB(150, 238, 120)
#define J_DEEP RGB(40, 150, 70)
#define J_RIM RGB(220, 255, 200)
#define JELLY_ALPHA 236
/* Margin of the cell-segment bounds below: far above the rounding of an
 * interpolation, far below anything visible. */
#define FIELD_EPS 1e-4f

/* ---- terrain ------------------------------------------------------------------- */

/* Indicator of a tag class at cell (gx, gy), with the map outside the domain solid. */
static int cls_of(const uint8_t *solid, int gx, int gy)
{
    if (gx < 0 || gy < 0 || gx >= SIM_W || gy >= SIM_H)
        return 1;
    int t = solid[(size_t)gy * SIM_W + gx];
    if (t == TAG_DIRT) return 2;
    if (t == TAG_PIPE) return 3;
    if (t >= TAG_GATE && t < TAG_GATE + LEVEL_MAX_SWITCHES) return 4;
    return t ? 1 : 0; /* rock, border and unknown tags draw as rock */
}

/* Bilinear weights of the three solid classes at field pixel (px, py) + offset. */
static void solid_sample(const uint8_t *solid, float X, float Y, float v[5])
{
    float u = X - 0.5f, w = Y - 0.5f;
    int i0 = (int)floorf(u), j0 = (int)floorf(w);
    float fx = u - i0, fy = w - j0;
    v[0] = v[1] = v[2] = v[3] = v[4] = 0;
    float wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    v[cls_of(solid, i0, j0)] += wt[0];
    v[cls_of(solid, i0 + 1, j0)] += wt[1];
    v[cls_of(solid, i0, j0 + 1)] += wt[2];
    v[cls_of(solid, i0 + 1, j0 + 1)] += wt[3];
}

static void terrain_region(Renderer *r, const Level *L, const uint8_t *solid, int x0, int y0, int x1, int y1)
{
#pragma omp parallel for schedule(static)
    for (int py = y0; py < y1; py++)
        for (int px = x0; px < x1; px++) {
            size_t i = (size_t)py * FIELD_W + px;
            float X = (px + 0.5f) / PX_PER_CELL, Y = SIM_H - (py + 0.5f) / PX_PER_CELL;
            float v[5];
            solid_sample(solid, X, Y, v);
            float s = v[1] + v[2] + v[3] + v[4];
            if (s >= 0.5f) {
                int m = 1;
                for (int k = 2; k <= 4; k++)
                    if (v[k] > v[m])
                        m = k;
                uint32_t base = m == 1 ? r->tex_rock[i] : m == 2 ? r->tex_dirt[i] : r->tex_pipe[i];
                if (m == 4) /* a gate: yellow and black striped steel */
                    base = ((px + py) / 7) % 2 ? RGB(230, 184, 40) : RGB(44, 40, 36);
                if (m == 3) {
                    /* a round metal pipe: shade across its run of pipe cells, with joints */
                    int gx = px / PX_PER_CELL, gy = (int)Y;
                    int a = gx, b = gx;
                    while (a > 0 && gx - a < 24 && cls_of(solid, a - 1, gy) == 3)
                        a--;
                    while (b < SIM_W - 1 && b - gx < 24 && cls_of(solid, b + 1, gy) == 3)
                        b++;
                    float t = (X - a) / (float)(b + 1 - a);
                    float sh = 0.45f + 0.75f * sinf(3.14159f * t);
                    if (t > 0.22f && t < 0.34f)
                        sh += 0.35f; /* highlight */
                    if (py % 30 < 3)
                        sh *= 0.7f;  /* joint */
                    base = color_scale(RGB(96, 150, 128), (int)(sh * 256));
                }
                float up[5], dn[5];
                solid_sample(solid, X, Y + 3.0f / PX_PER_CELL, up);
                solid_sample(solid, X, Y - 3.0f / PX_PER_CELL, dn);
                if (up[1] + up[2] + up[3] + up[4] < 0.5f) /* lit top surface */
                    base = m == 2 ? mixf(base, RGB(196, 150, 96), 0.55f) : color_scale(base, 320);
                else if (dn[1] + dn[2] + dn[3] + dn[4] < 0.5f) /* shaded underside */
                    base = color_scale(base, 190);
                if (s < 0.58f)
                    base = m == 1 ? RGB(38, 38, 48) : m == 2 ? RGB(58, 34, 18) : m == 3 ? RGB(30, 56, 48)
                                                                                : RGB(60, 50, 20);
                r->terrain[i] = base;
                r->deep[i] = base;
                r->open[i] = 0;
            } else {
                /* background, darkened next to terrain (ambient occlusion) */
                uint32_t bg = color_scale(r->tex_bg[i], 256 - (int)(s * 200));
                int mr = py / (CELLS_PER_CHAR * PX_PER_CELL), mc = px / (CELLS_PER_CHAR * PX_PER_CELL);
                if (L && L->map[mr][mc] == MAP_ALGAE) {
                    /* algae: green strands swaying up from the cell */
                    float sway = sinf(py * 0.35f + (px / 4) * 1.7f);
                    int strand = ((px + (int)(2 * sway)) % 5) == 0;
                    bg = strand ? RGB(70, 170, 80) : color_mix(bg, RGB(30, 90, 40), 110);
                }
                r->terrain[i] = bg;
                r->deep[i] = color_mix(bg, W_DEEP, FLUID_ALPHA);
                r->open[i] = 1;
            }
        }
}

static void update_terrain(Renderer *r, Play *p)
{
    if (r->terrain_for != p) {
        terrain_region(r, p->lvl, p->solid, 0, 0, FIELD_W, FIELD_H);
        r->terrain_for = p;
        r->terrain_version = p->terrain_version;
        p->dirty_x0 = 1;
        p->dirty_x1 = 0; /* empty */
        return;
    }
    if (r->terrain_version == p->terrain_version)
        return;
    if (p->dirty_x1 >= p->dirty_x0) {
        int x0 = (p->dirty_x0 - 1) * PX_PER_CELL, x1 = (p->dirty_x1 + 2) * PX_PER_CELL;
        int y0 = (SIM_H - 1 - p->dirty_y1 - 1) * PX_PER_CELL, y1 = (SIM_H - p->dirty_y0 + 1) * PX_PER_CELL;
        if (x0 < 0) x0 = 0;
        if (y0 < 0) y0 = 0;
        if (x1 > FIELD_W) x1 = FIELD_W;
        if (y1 > FIELD_H) y1 = FIELD_H;
        terrain_region(r, p->lvl, p->solid, x0, y0, x1, y1);
    }
    p->dirty_x0 = 1;
    p->dirty_x1 = 0;
    r->terrain_version = p->terrain_version;
}

/* ---- fluids and sand ------------------------------------------------------------ */

static void blur(const float *src, float *dst, float *tmp)
{
    for (int y = 0; y < SIM_H; y++)
        for (int x = 0; x < SIM_W; x++) {
            int xl = x > 0 ? x - 1 : x, xr = x < SIM_W - 1 ? x + 1 : x;
            const float *row = src + (size_t)y * SIM_W;
            tmp[(size_t)y * SIM_W + x] = 0.25f * row[xl] + 0.5f * row[x] + 0.25f * row[xr];
        }
    for (int y = 0; y < SIM_H; y++) {
        int yd = y > 0 ? y - 1 : y, yu = y < SIM_H - 1 ? y + 1 : y;
        for (int x = 0; x < SIM_W; x++)
            dst[(size_t)y * SIM_W + x] = 0.25f * tmp[(size_t)yd * SIM_W + x] + 0.5f * tmp[(size_t)y * SIM_W + x] +
                                         0.25f * tmp[(size_t)yu * SIM_W + x];
    }
}

/* Bilinear sampling at pixel centres: the pixel grid is fixed, so the cell
 * index and weight of every pixel column and row are tabulated once. */
typedef struct Axis {
    int i0[FIELD_W > FIELD_H ? FIELD_W : FIELD_H];
    float f[FIELD_W > FIELD_H ? FIELD_W : FIELD_H];
} Axis;
static Axis ax_x, ax_y;
static int axes_ready = 0;

static void make_axes(void)
{
    for (int px = 0; px < FIELD_W; px++) {
        float u = (px + 0.5f) / PX_PER_CELL - 0.5f;
        int i = (int)floorf(u);
        float f = u - i;
        if (i < 0) { i = 0; f = 0; }
        if (i > SIM_W - 2) { i = SIM_W - 2; f = 1; }
        ax_x.i0[px] = i;
        ax_x.f[px] = f;
    }
    for (int py = 0; py < FIELD_H; py++) {
        float v = SIM_H - (py + 0.5f) / PX_PER_CELL - 0.5f;
        int j = (int)floorf(v);
        float f = v - j;
        if (j < 0) { j = 0; f = 0; }
        if (j > SIM_H - 2) { j = SIM_H - 2; f = 1; }
        ax_y.i0[py] = j;
        ax_y.f[py] = f;
    }
    axes_ready = 1;
}


/* What the pixels of a cell show, as far as the bounds of the smoothed fields
 * over the cell and its eight neighbours (the nodes its pixels interpolate)
 * tell: */
enum {
    CELL_TERRAIN = 0, /* nothing over a threshold: the terrain */
    CELL_DEEP,        /* deep water without poison: the cached r->deep */
    CELL_WATER,       /* water without poison, no rim: a shade per pixel */
    CELL_SAND,        /* sand everywhere: the grain texture, shaded per pixel */
    CELL_MIXED        /* an edge, or jelly may show: each pixel decides (field_pixel) */
};

static inline float min3(float a, float b, float c)
{
    float l = a < b ? a : b;
    return c < l ? c : l;
}

static inline float max3(float a, float b, float c)
{
    float h = a > b ? a : b;
    return c > h ? c : h;
}

/* The least and greatest of each value and its neighbours across (x - 1 ..
 * x + 1 within the row). */
static void row_bounds(const float *src, float *mn, float *mx)
{
    for (int y = 0; y < SIM_H; y++) {
        const float *s = src + (size_t)y * SIM_W;
        float *lo = mn + (size_t)y * SIM_W, *hi = mx + (size_t)y * SIM_W;
        for (int x = 0; x < SIM_W; x++) {
            float a = s[x > 0 ? x - 1 : 0], b = s[x], c = s[x < SIM_W - 1 ? x + 1 : SIM_W - 1];
            lo[x] = min3(a, b, c);
            hi[x] = max3(a, b, c);
        }
    }
}

/* The smoothed fields, and each cell's CELL_* class (r->cls) from their
 * bounds over the cell's 3x3 cells. A cell where any pixel's jelly field may
 * pass FLUID_THR is CELL_MIXED, so jelly is never copied over from the cached
 * terrain or deep layers. */
static void fluid_fields(Renderer *r, const Play *p)
{
    const size_t N = (size_t)SIM_W * SIM_H;
    float *b = r->ftmp; /* 8 N: row minima and maxima of sand, water, poison, jelly; first blur scratch */
    blur(p->mass_water, r->fw, b);
    blur(p->mass_poison, r->fp, b);
    blur(p->mass_sand, r->fs, b);
    blur(p->mass_jelly, r->fj, b);
    row_bounds(r->fs, b, b + N);
    row_bounds(r->fw, b + 2 * N, b + 3 * N);
    row_bounds(r->fp, b + 4 * N, b + 5 * N);
    row_bounds(r->fj, b + 6 * N, b + 7 * N);
    for (int y = 0; y < SIM_H; y++) {
        size_t d = (size_t)(y > 0 ? y - 1 : 0) * SIM_W, m = (size_t)y * SIM_W,
               u = (size_t)(y < SIM_H - 1 ? y + 1 : SIM_H - 1) * SIM_W;
        for (int x = 0; x < SIM_W; x++) {
            size_t i = d + x, j = m + x, k = u + x;
            float smin = min3(b[i], b[j], b[k]), smax = max3(b[N + i], b[N + j], b[N + k]);
            float wmin = min3(b[2 * N + i], b[2 * N + j], b[2 * N + k]);
            float wmax = max3(b[3 * N + i], b[3 * N + j], b[3 * N + k]);
            float pmin = min3(b[4 * N + i], b[4 * N + j], b[4 * N + k]);
            float pmax = max3(b[5 * N + i], b[5 * N + j], b[5 * N + k]);
            float jmax = max3(b[7 * N + i], b[7 * N + j], b[7 * N + k]);
            float fmin = wmin + pmin - FIELD_EPS, fmax = wmax + pmax + FIELD_EPS;
            int no_sand = smax < SAND_THR - FIELD_EPS;
            int no_jelly = jmax + FIELD_EPS <= FLUID_THR;
            int clean = pmax + FIELD_EPS < 0.02f * fmin; /* every pixel takes the pure water colour */
            uint8_t c = CELL_MIXED;
            if (!no_jelly)
                c = CELL_MIXED; /* jelly may show: each pixel decides */
            else if (no_sand && fmax <= FLUID_THR)
                c = CELL_TERRAIN;
            else if (no_sand && clean && fmin > FLUID_THR + 0.6f)
                c = CELL_DEEP;
            else if (no_sand && clean && fmin > FLUID_THR + 0.06f)
                c = CELL_WATER;
            else if (smin > SAND_THR + FIELD_EPS)
                c = CELL_SAND;
            r->cls[m + x] = c;
        }
    }
}

/* One pixel (px, py) of the playfield where something may be drawn: jelly
 * over its threshold, else sand over its, else water and poison over theirs,
 * else the terrain. fj, fs, fw, fpz are the interpolated fields; terrain the
 * pixel's terrain colour. */
static uint32_t field_pixel(float fj, float fs, float fw, float fpz, uint32_t terrain, uint32_t sand,
                            const uint32_t *wlut, const uint32_t *plut, int px, int py)
{
    if (fj > FLUID_THR) {
        uint32_t c;
        if (fj < FLUID_THR + 0.08f)
            c = J_RIM;
        else {
            int t = (int)((fj - FLUID_THR) * (256 / 0.7f));
            c = color_mix(J_LIGHT, J_DEEP, t > 256 ? 256 : t);
            if (((px + py) / 3) % 9 == 0)
                c = color_mix(c, J_RIM, 120);
        }
        return color_mix(terrain, c, JELLY_ALPHA);
    }
    if (fs > SAND_THR) {
        float t = (fs - SAND_THR) * 1.5f;
        return color_scale(sand, 200 + (int)(40 * (t > 1 ? 1 : t)));
    }
    float f = fw + fpz;
    if (f <= FLUID_THR)
        return terrain;
    uint32_t c;
    if (f < FLUID_THR + 0.06f) {
        c = fpz < 0.02f * f ? W_RIM : fpz > 0.98f * f ? P_RIM : color_mix(W_RIM, P_RIM, (int)(256 * fpz / f));
    } else {
        int t = (int)((f - FLUID_THR) * (256 / 0.6f));
        if (t > 256)
            t = 256;
        c = fpz < 0.02f * f ? wlut[t] : color_mix(wlut[t], plut[t], (int)(256 * fpz / f));
    }
    return color_mix(terrain, c, FLUID_ALPHA);
}

/* The playfield: the cached terrain, with jelly, sand and fluids over it where the
 * fields reach their thresholds. The fields are sampled bilinearly at pixel
 * centres: each pixel row first interpolates the two field rows it lies
 * between (one value per cell column), then each pixel interpolates along
 * that row. A cell's class (fluid_fields) picks the cheapest way to its
 * pixels: runs of terrain and deep water are copied from the cached layers,
 * clean water and sand compute only their shade, and only the edges go
 * pixel by pixel through field_pixel. Every way gives field_pixel's colour. */
static void draw_field(Renderer *r)
{
    if (!axes_ready)
        make_axes();
    uint32_t wlut[257], plut[257];
    for (int t = 0; t <= 256; t++) {
        wlut[t] = color_mix(W_LIGHT, W_DEEP, t);
        plut[t] = color_mix(P_LIGHT, P_DEEP, t);
    }
    uint32_t *frame = r->c.px + (size_t)HUD_H * WIN_W;
    const float *FW = r->fw, *FP = r->fp, *FS = r->fs, *FJ = r->fj;
#pragma omp parallel for schedule(dynamic, 9)
    for (int py = 0; py < FIELD_H; py++) {
        int gy = SIM_H - 1 - py / PX_PER_CELL;
        const uint8_t *crow = r->cls + (size_t)gy * SIM_W;
        const uint8_t *orow = r->open + (size_t)py * FIELD_W;
        const uint32_t *trow = r->terrain + (size_t)py * FIELD_W;
        const uint32_t *drow = r->deep + (size_t)py * FIELD_W;
        const uint32_t *srow = r->tex_sand + (size_t)py * FIELD_W;
        uint32_t *frow = frame + (size_t)py * FIELD_W;
        size_t base = (size_t)ax_y.i0[py] * SIM_W;
        float fy = ax_y.f[py], gy0 = 1 - fy;
        float rs[SIM_W], rw[SIM_W], rp[SIM_W], rj[SIM_W];
        const float *s0 = FS + base, *s1 = s0 + SIM_W, *w0 = FW + base, *w1 = w0 + SIM_W;
        const float *p0 = FP + base, *p1 = p0 + SIM_W, *j0 = FJ + base, *j1 = j0 + SIM_W;
        for (int x = 0; x < SIM_W; x++) {
            rj[x] = gy0 * j0[x] + fy * j1[x];
            rs[x] = gy0 * s0[x] + fy * s1[x];
            rw[x] = gy0 * w0[x] + fy * w1[x];
            rp[x] = gy0 * p0[x] + fy * p1[x];
        }
        for (int gx = 0; gx < SIM_W;) {
            int c = crow[gx], x0 = gx * PX_PER_CELL, x1 = x0 + PX_PER_CELL;
            if (c == CELL_TERRAIN || c == CELL_DEEP) {
                int e = gx + 1;
                while (e < SIM_W && crow[e] == c)
                    e++;
                memcpy(frow + x0, (c == CELL_DEEP ? drow : trow) + x0, (size_t)(e - gx) * PX_PER_CELL * 4);
                gx = e;
                continue;
            }
            if (c == CELL_WATER) {
                for (int px = x0; px < x1; px++) {
                    int i = ax_x.i0[px];
                    float fx = ax_x.f[px], gx0 = 1 - fx;
                    float f = (gx0 * rw[i] + fx * rw[i + 1]) + (gx0 * rp[i] + fx * rp[i + 1]);
                    int t = (int)((f - FLUID_THR) * (256 / 0.6f));
                    t = t > 256 ? 256 : t;
                    frow[px] = orow[px] ? color_mix(trow[px], wlut[t], FLUID_ALPHA) : trow[px];
                }
            } else if (c == CELL_SAND) {
                for (int px = x0; px < x1; px++) {
                    int i = ax_x.i0[px];
                    float fx = ax_x.f[px];
                    float t = ((1 - fx) * rs[i] + fx * rs[i + 1] - SAND_THR) * 1.5f;
                    uint32_t s = color_scale(srow[px], 200 + (int)(40 * (t > 1 ? 1 : t)));
                    frow[px] = orow[px] ? s : trow[px];
                }
            } else {
                for (int px = x0; px < x1; px++) {
                    if (!orow[px]) {
                        frow[px] = trow[px];
                        continue;
                    }
                    int i = ax_x.i0[px];
                    float fx = ax_x.f[px], gx0 = 1 - fx;
                    frow[px] = field_pixel(gx0 * rj[i] + fx * rj[i + 1], gx0 * rs[i] + fx * rs[i + 1],
                                           gx0 * rw[i] + fx * rw[i + 1], gx0 * rp[i] + fx * rp[i + 1], trow[px],
                                           srow[px], wlut, plut, px, py);
                }
            }
            gx++;
        }
    }
}

static void draw_sand_grains(Renderer *r, Play *p)
{
    static const uint32_t pal[8] = {RGB(236, 196, 120), RGB(222, 178, 100), RGB(250, 222, 150), RGB(200, 150, 82),
                                    RGB(230, 190, 110), RGB(184, 134, 72),  RGB(244, 206, 132), RGB(214, 166, 92)};
    uint32_t *frame = r->c.px + (size_t)HUD_H * WIN_W;
    const float scale = PX_PER_CELL / SIM_DX;
    for (int k = 0; k < p->npart; k++) {
        if (p->mat[k] != MAT_SAND)
            continue;
        int px = (int)(p->pos[2 * k] * scale) - 1;
        int py = (int)(FIELD_H - p->pos[2 * k + 1] * scale) - 1;
        uint32_t c = pal[(hash3u(k, 0, 7u) >> 5) & 7];
        for (int dy = 0; dy < 2; dy++)
            for (int dx = 0; dx < 2; dx++) {
                int x = px + dx, y = py + dy;
                if (x < 0 || y < 0 || x >= FIELD_W || y >= FIELD_H)
                    continue;
                size_t i = (size_t)y * FIELD_W + x;
                if (r->open[i])
                    frame[i] = (dx + dy == 2) ? color_scale(c, 200) : c;
            }
    }
}

/* ---- scene objects ------------------------------------------------------------------ */

static int fx_of(float lx) { return (int)(lx * CELLS_PER_CHAR * PX_PER_CELL); }
static int fy_of(float ly) { return (int)(ly * CELLS_PER_CHAR * PX_PER_CELL) + HUD_H; }

static void draw_inlet(Renderer *r, const Play *p)
{
    const Level *L = p->lvl;
    int x = fx_of((float)L->inlet_x), y = fy_of((float)L->inlet_y);
    int w = L->inlet_w * CELLS_PER_CHAR * PX_PER_CELL, h = L->inlet_h * CELLS_PER_CHAR * PX_PER_CELL;
    canvas_blend(&r->c, x, y, w, h, RGB(10, 12, 16), 150);
    /* bouncing arrow into the pipe */
    int cx = x + w / 2;
    int bob = (int)(3 * sinf(r->anim * 0.12f));
    uint32_t col = p->poison_in_pipe ? RGB(220, 80, 220) : RGB(120, 220, 255);
    for (int k = 0; k < 6; k++)
        canvas_blend(&r->c, cx - 6 + k, y + h / 2 - 8 + bob + k, 12 - 2 * k, 1, col, 180);
    canvas_blend(&r->c, cx - 2, y + h / 2 - 16 + bob, 4, 8, col, 180);
}

static void draw_spouts(Renderer *r, const Play *p)
{
    const Level *L = p->lvl;
    for (int i = 0; i < L->spout_count; i++) {
        const LevelSpout *s = &L->spouts[i];
        float cx = s->x * CELLS_PER_CHAR * PX_PER_CELL, cy = s->y * CELLS_PER_CHAR * PX_PER_CELL + HUD_H;
        float sp = sqrtf(s->vx * s->vx + s->vy * s->vy);
        float ux = s->vx / sp, uy = s->vy / sp;
        /* nozzle: a steel disc pointing the way the fluid comes out */
        canvas_disc(&r->c, cx - ux * 6, cy - uy * 6, 8, RGB(60, 90, 80), 256);
        canvas_disc(&r->c, cx - ux * 6, cy - uy * 6, 6, RGB(150, 196, 176), 256);
        float t = p->frame * FRAME_DT;
        /* spent, not started yet, or a timed spout between bursts: a dark core */
        int done = p->spout_emitted[i] >= s->total || t < s->start ||
                   (s->period > 0 && fmodf(t - s->start, s->period) >= s->on);
        uint32_t core = s->fluid == FLUID_POISON ? RGB(150, 50, 180) : RGB(40, 120, 220);
        canvas_disc(&r->c, cx - ux * 2, cy - uy * 2, 3.5f, done ? RGB(40, 40, 40) : core, 256);
    }
}

/* Switches: a frame around the rectangle that fills with a gauge of the
 * water in it, and a light that turns green when its gate is open. */
static void draw_switches(Renderer *r, const Play *p)
{
    const Level *L = p->lvl;
    for (int k = 0; k < L->switch_count; k++) {
        const LevelSwitch *sw = &L->switches[k];
        int x = fx_of((float)sw->x), y = fy_of((float)sw->y);
        int w = sw->w * CELLS_PER_CHAR * PX_PER_CELL, h = sw->h * CELLS_PER_CHAR * PX_PER_CELL;
        int open = p->gate_open[k] != 0;
        uint32_t col = open ? RGB(120, 230, 120) : RGB(230, 184, 40);
        for (int i = 0; i < w; i += 8) { /* dashed frame */
            canvas_blend(&r->c, x + i, y, 4, 2, col, 200);
            canvas_blend(&r->c, x + i, y + h - 2, 4, 2, col, 200);
        }
        for (int j = 0; j < h; j += 8) {
            canvas_blend(&r->c, x, y + j, 2, 4, col, 200);
            canvas_blend(&r->c, x + w - 2, y + j, 2, 4, col, 200);
        }
        /* gauge and light above the frame */
        int gw = w < 40 ? 40 : w, gx = x + (w - gw) / 2, gy = y - 12;
        float f = open ? 1.0f : (float)p->switch_water[k] / sw->need;
        if (f > 1)
            f = 1;
        canvas_fill(&r->c, gx - 1, gy - 1, gw + 2, 6, RGB(20, 20, 30));
        canvas_fill(&r->c, gx, gy, (int)(gw * f), 4, open ? RGB(120, 230, 120) : RGB(90, 190, 255));
        canvas_disc(&r->c, (float)gx - 8, (float)gy + 2, 4, open ? RGB(120, 230, 120) : RGB(200, 60, 50), 256);
        char buf[16];
        snprintf(buf, sizeof buf, "%d", k + 1);
        canvas_text_shadow(&r->c, gx + gw + 4, gy - 2, 1, col, buf);
    }
}

static void draw_ducks(Renderer *r, const Play *p)
{
    const Level *L = p->lvl;
    for (int d = 0; d < LEVEL_DUCKS; d++) {
        int cx = fx_of(L->duck_x[d]), cy = fy_of(L->duck_y[d]);
        if (p->duck[d] == DUCK_COLLECTED) {
            int age = p->frame - p->duck_frame[d];
            if (age < 50) { /* a sparkle and a rising +1 */
                float rr = 6 + age * 0.6f;
                canvas_ring(&r->c, (float)cx, (float)cy, rr, 2, RGB(255, 240, 140), 256 - age * 5);
                canvas_text_centered(&r->c, cx, cy - 20 - age / 2, 2, RGB(255, 236, 120), "+1");
            }
            continue;
        }
        int bob = p->duck[d] == DUCK_WAITING ? (int)(1.5f * sinf(r->anim * 0.08f + d * 2.0f)) : 0;
        canvas_duck(&r->c, cx - 16, cy - 13 + bob, 2, p->duck[d] == DUCK_POISONED ? 2 : 1);
        if (p->duck[d] == DUCK_WAITING && p->duck_absorbed[d] > 0) {
            int w = 28, fill = w * p->duck_absorbed[d] / L->duck_need;
            canvas_fill(&r->c, cx - w / 2 - 1, cy + 15, w + 2, 5, RGB(20, 20, 30));
            canvas_fill(&r->c, cx - w / 2, cy + 16, fill, 3, RGB(90, 190, 255));
        }
    }
}

/* ---- HUD and overlays ------------------------------------------------------------------ */

static const char *croc_sprite[12] = {
    "....ww....ww............",
    "...wkkw..wkkw...........",
    "...gwwg..gwwg...........",
    "..gggggggggggggggggg....",
    ".gGGGGGGGGGGGGGGGGGGGg..",
    ".gGGGGGGGGGGGGGGGGGGGGg.",
    ".ggwgwgwgwgwgwgwgwgwgg..",
    "bbbbbbbbbbbbbbbbbbbbbbbb",
    "TTTTTTTTTTTTTTTTTTTTTTTT",
    ".TTTTTTTTTTTTTTTTTTTTTT.",
    "..TTTTTTTTTTTTTTTTTTTT..",
    "...TT..............TT...",
};

static void draw_croc(Canvas *c, int x, int y, int scale)
{
    for (int j = 0; j < 12; j++)
        for (int i = 0; i < 24; i++) {
            uint32_t col;
            switch (croc_sprite[j][i]) {
            case 'g': col = RGB(40, 120, 60); break;
            case 'G': col = RGB(80, 180, 90); break;
            case 'w': col = RGB(250, 250, 240); break;
            case 'k': col = RGB(20, 20, 20); break;
            case 'b': col = RGB(90, 190, 255); break;
            case 'T': col = RGB(236, 236, 244); break;
            default: continue;
            }
            canvas_fill(c, x + i * scale, y + j * scale, scale, scale, col);
        }
}

static void draw_hud(Renderer *r, const Play *p, const HudInfo *h)
{
    Canvas *c = &r->c;
    for (int y = 0; y < HUD_H; y++)
        canvas_fill(c, 0, y, WIN_W, 1, mixf(RGB(48, 36, 58), RGB(26, 20, 34), (float)y / HUD_H));
    canvas_fill(c, 0, HUD_H - 2, WIN_W, 2, RGB(14, 10, 18));
    char buf[96];
    snprintf(buf, sizeof buf, "%d", h->level_number);
    canvas_disc(c, 20, 18, 14, RGB(20, 60, 110), 256);
    canvas_disc(c, 20, 18, 12, RGB(70, 160, 240), 256);
    canvas_text(c, 21 - canvas_text_width(buf, 2) / 2, 11, 2, RGB(255, 255, 255), buf);
    canvas_text_shadow(c, 42, 11, 2, RGB(255, 240, 200), p->lvl->name);

    /* fill meter */
    int mx = 430, my = 9, mw = 250, mh = 18;
    draw_croc(c, mx - 56, 6, 2);
    canvas_fill(c, mx - 2, my - 2, mw + 4, mh + 4, RGB(14, 10, 18));
    canvas_fill(c, mx, my, mw, mh, RGB(40, 44, 60));
    int fill = (int)((long)mw * (p->collected > p->lvl->goal ? p->lvl->goal : p->collected) / p->lvl->goal);
    for (int y = 0; y < mh; y++)
        canvas_fill(c, mx, my + y, fill, 1, mixf(RGB(130, 210, 255), RGB(30, 110, 220), (float)y / mh));
    for (int k = 1; k < 4; k++)
        canvas_fill(c, mx + mw * k / 4, my, 1, mh, RGB(20, 20, 30));
    int pct = (int)(100L * p->collected / p->lvl->goal);
    if (pct > 100)
        pct = 100;
    snprintf(buf, sizeof buf, "%d%%", pct);
    canvas_text_centered(c, mx + mw / 2, my + 2, 2, RGB(255, 255, 255), buf);

    /* ducks */
    for (int d = 0; d < LEVEL_DUCKS; d++)
        canvas_duck(c, 700 + d * 36, 3, 2, p->duck[d] == DUCK_COLLECTED ? 1 : p->duck[d] == DUCK_POISONED ? 2 : 0);
    if (h->sound_note > 0) {
        if (h->muted)
            snprintf(buf, sizeof buf, "sound off (M)");
        else
            snprintf(buf, sizeof buf, "volume %d/10 (- +)", h->volume);
        canvas_text_shadow(c, WIN_W - 8 - canvas_text_width(buf, 1), 14, 1, RGB(255, 236, 180), buf);
    }
    if (h->debug) {
        /* F3: the numbers behind the picture */
        snprintf(buf, sizeof buf, "%3.0f fps  %d substeps  %d threads", h->fps, p->substeps, h->threads);
        canvas_text_shadow(c, WIN_W - 8 - canvas_text_width(buf, 1), HUD_H + 6, 1, RGB(180, 230, 180), buf);
        snprintf(buf, sizeof buf, "particles %d  water %d", p->stats.particle_count, p->water_left);
        canvas_text_shadow(c, WIN_W - 8 - canvas_text_width(buf, 1), HUD_H + 18, 1, RGB(150, 200, 255), buf);
        snprintf(buf, sizeof buf, "pipe %d/%d  frame %d", p->collected, p->lvl->goal, p->frame);
        canvas_text_shadow(c, WIN_W - 8 - canvas_text_width(buf, 1), HUD_H + 30, 1, RGB(220, 220, 230), buf);
        if (h->sim_speed > 0 && h->sim_speed < 0.995f) {
            snprintf(buf, sizeof buf, "BEHIND: simulation at %.0f%% of real time", 100.0f * h->sim_speed);
            canvas_text_shadow(c, WIN_W - 8 - canvas_text_width(buf, 1), HUD_H + 42, 1, RGB(255, 120, 100), buf);
        }
    }
}

/* ---- the result panel ------------------------------------------------------------------- */

#define PANEL_W 460
#define PANEL_H 250
#define BTN_W 128
#define BTN_H 34
#define BTN_GAP 16

static int panel_up(const Play *p) { return p->state != PLAY_RUNNING && p->frame - p->end_frame >= RESULT_DELAY; }

/* The buttons of the panel for this result: ids and rectangles (x, y, w, h). */
static int result_buttons(const Play *p, const HudInfo *h, ResultButton ids[3], int rect[3][4])
{
    int n = 0;
    if (p->state == PLAY_WON) {
        if (h->is_last)
            ids[n++] = BTN_FINISH;
        else if (h->has_next)
            ids[n++] = BTN_NEXT;
        ids[n++] = BTN_RETRY;
    } else {
        ids[n++] = BTN_RETRY;
    }
    ids[n++] = BTN_MENU;
    int total = n * BTN_W + (n - 1) * BTN_GAP;
    int x0 = (WIN_W - total) / 2, y = HUD_H + (FIELD_H - PANEL_H) / 2 + 192;
    for (int i = 0; i < n; i++) {
        rect[i][0] = x0 + i * (BTN_W + BTN_GAP);
        rect[i][1] = y;
        rect[i][2] = BTN_W;
        rect[i][3] = BTN_H;
    }
    return n;
}

ResultButton render_result_hit(const Play *p, const HudInfo *h, int x, int y)
{
    if (!panel_up(p))
        return BTN_NONE;
    ResultButton ids[3];
    int rect[3][4];
    int n = result_buttons(p, h, ids, rect);
    for (int i = 0; i < n; i++)
        if (x >= rect[i][0] && x < rect[i][0] + rect[i][2] && y >= rect[i][1] && y < rect[i][1] + rect[i][3])
            return ids[i];
    return BTN_NONE;
}

static const char *button_label(ResultButton b, int won)
{
    switch (b) {
    case BTN_NEXT: return "Next  N";
    case BTN_FINISH: return "Finish  N";
    case BTN_RETRY: return won ? "Replay  R" : "Retry  R";
    case BTN_MENU: return "Menu  Esc";
    default: return "";
    }
}

static void draw_result_panel(Renderer *r, const Play *p, const HudInfo *h)
{
    Canvas *c = &r->c;
    int won = p->state == PLAY_WON;
    int x = (WIN_W - PANEL_W) / 2, y = HUD_H + (FIELD_H - PANEL_H) / 2;
    canvas_blend(c, 0, HUD_H, WIN_W, FIELD_H, RGB(0, 0, 0), 90);
    canvas_panel(c, x, y, PANEL_W, PANEL_H, won ? RGB(24, 40, 70) : RGB(60, 24, 30), 236,
                 won ? RGB(120, 200, 255) : RGB(255, 120, 120));
    canvas_text_centered(c, WIN_W / 2, y + 18, 4, won ? RGB(160, 230, 255) : RGB(255, 170, 160),
                         won ? (h->is_last ? "ALL CLEAR!" : "LEVEL CLEAR!") : "TRY AGAIN");
    canvas_text_centered(c, WIN_W / 2, y + 62, 2, RGB(240, 230, 220), p->reason);
    int ducks = play_ducks(p);
    for (int d = 0; d < LEVEL_DUCKS; d++)
        canvas_duck(c, WIN_W / 2 - 120 + d * 84, y + 90, 4, d < ducks ? 1 : 0);
    char buf[64];
    snprintf(buf, sizeof buf, "%d of 3 ducks", ducks);
    canvas_text_centered(c, WIN_W / 2, y + 150, 2, RGB(255, 230, 130), buf);
    ResultButton ids[3];
    int rect[3][4];
    int n = result_buttons(p, h, ids, rect);
    ResultButton hover = render_result_hit(p, h, h->mouse_x, h->mouse_y);
    for (int i = 0; i < n; i++) {
        int hi = ids[i] == hover;
        int first = i == 0;
        uint32_t fill = hi ? RGB(90, 150, 220) : first ? RGB(50, 96, 160) : RGB(44, 44, 62);
        canvas_panel(c, rect[i][0], rect[i][1], rect[i][2], rect[i][3], fill, 256,
                     hi ? RGB(255, 240, 170) : RGB(160, 180, 220));
        canvas_text_centered(c, rect[i][0] + rect[i][2] / 2, rect[i][1] + 10, 2, RGB(255, 255, 255),
                             button_label(ids[i], won));
    }
}

/* ---- overlays ---------------------------------------------------------------------------- */

static void draw_hint(Renderer *r, const Play *p, const HudInfo *h)
{
    Canvas *c = &r->c;
    const Level *L = p->lvl;
    if (r->hint_for != L) {
        r->hint_for = L;
        r->hint_alpha = 256;
        r->stuck_x = r->stuck_y = 0;
        if (level_hint_place(L, &r->hint_place) != 0)
            r->hint_place.lines = 0;
    }
    const HintPlace *hp = &r->hint_place;
    if (!L->hint[0] || hp->lines == 0 || p->frame >= 360 || p->state != PLAY_RUNNING || p->stuck)
        return;
    int x = hp->x * HINT_CELL_PX, y = HUD_H + hp->y * HINT_CELL_PX;
    int w = hp->w * HINT_CELL_PX, hh = hp->h * HINT_CELL_PX;
    /* fade out while the brush is over the panel or close to it */
    int near = 0;
    if (h->cursor) {
        float cx = h->cursor_x * CELLS_PER_CHAR * PX_PER_CELL, cy = h->cursor_y * CELLS_PER_CHAR * PX_PER_CELL + HUD_H;
        float pad = L->brush * CELLS_PER_CHAR * PX_PER_CELL + 30;
        near = cx > x - pad && cx < x + w + pad && cy > y - pad && cy < y + hh + pad;
    }
    r->hint_alpha += near ? -32 : 16;
    if (r->hint_alpha < 0) r->hint_alpha = 0;
    if (r->hint_alpha > 256) r->hint_alpha = 256;
    int a = p->frame < 300 ? 200 : 200 - (p->frame - 300) * 3;
    a = a * r->hint_alpha / 256;
    if (a <= 8)
        return;
    char lines[HINT_MAX_LINES][128];
    int n = level_wrap_text(L->hint, hp->wrap, lines, HINT_MAX_LINES);
    canvas_panel(c, x, y, w, hh, RGB(20, 16, 28), a, RGB(200, 170, 110));
    if (a < 60)
        return; /* nearly gone: the panel only */
    uint32_t tc = color_mix(RGB(120, 110, 100), RGB(255, 244, 214), a * 256 / 200 > 256 ? 256 : a * 256 / 200);
    for (int k = 0; k < n; k++)
        canvas_text_centered(c, x + w / 2, y + 8 + k * HINT_LINE_PX, 2, tc, lines[k]);
}

static void draw_overlays(Renderer *r, const Play *p, const HudInfo *h)
{
    Canvas *c = &r->c;
    draw_hint(r, p, h);
    if (p->stuck && !h->paused) {
        /* nothing moves and nothing reaches the pipe: nudge the player */
        int pulse = 200 + (int)(40 * sinf(r->anim * 0.1f));
        const char *msg = "Stuck?  Press R to retry";
        int w = canvas_text_width(msg, 2) + 36, hh = 38;
        int wc = (w + HINT_CELL_PX - 1) / HINT_CELL_PX, hc = (hh + HINT_CELL_PX - 1) / HINT_CELL_PX;
        if (r->hint_for != p->lvl || (r->stuck_x == 0 && r->stuck_y == 0)) {
            if (level_free_spot(p->lvl, wc, hc, &r->stuck_x, &r->stuck_y) < 0) {
                r->stuck_x = (LEVEL_W - wc) / 2;
                r->stuck_y = 1;
            }
        }
        int x = r->stuck_x * HINT_CELL_PX + (wc * HINT_CELL_PX - w) / 2, y = HUD_H + r->stuck_y * HINT_CELL_PX;
        canvas_panel(c, x, y, w, hh, RGB(60, 30, 24), pulse, RGB(255, 190, 120));
        canvas_text_centered(c, x + w / 2, y + 12, 2, RGB(255, 236, 200), msg);
    }
    if (h->paused && p->state == PLAY_RUNNING) {
        canvas_blend(c, 0, HUD_H, WIN_W, FIELD_H, RGB(0, 0, 0), 110);
        canvas_text_centered(c, WIN_W / 2, 230, 6, RGB(255, 255, 255), "PAUSED");
        canvas_text_centered(c, WIN_W / 2, 300, 2, RGB(220, 220, 230), "Space: resume   R: restart   Esc: menu");
    }
    /* the result panel comes up a moment after the end, so the player sees it happen */
    if (panel_up(p))
        draw_result_panel(r, p, h);
}

/* ---- the croc's bath ------------------------------------------------------------------------ */

/* The pipe's end: the '=' run in the map's bottom row (else the inlet's columns),
 * in window pixels. */
static void pipe_end(const Level *L, int *x0, int *x1)
{
    int a = -1, b = -1;
    for (int c = 0; c < LEVEL_W; c++)
        if (L->map[LEVEL_H - 1][c] == MAP_PIPE) {
            if (a < 0)
                a = c;
            b = c;
        }
    if (a < 0) {
        a = L->inlet_x;
        b = L->inlet_x + L->inlet_w - 1;
    }
    *x0 = a * CELLS_PER_CHAR * PX_PER_CELL;
    *x1 = (b + 1) * CELLS_PER_CHAR * PX_PER_CELL;
}

typedef enum { CROC_WAITING, CROC_HAPPY, CROC_UPSET, CROC_SAD } CrocMood;

/* The croc in its tub, in profile and facing f (+1 right, -1 left, towards
 * the pipe): its back and tail in the water, the head with eyes on top and a
 * long snout above the rim (y_rim), in a mood. cx: the middle of its body. */
static void draw_croc_side(Canvas *c, int cx, int y_rim, int f, CrocMood mood, int frame, int bob)
{
    uint32_t skin = mood == CROC_UPSET ? RGB(140, 100, 170) : RGB(70, 160, 80);
    uint32_t dark = mood == CROC_UPSET ? RGB(90, 60, 120) : RGB(36, 104, 52);
    uint32_t belly = mood == CROC_UPSET ? RGB(200, 170, 210) : RGB(190, 220, 140);
    uint32_t ink = RGB(20, 24, 20);
    int y = y_rim + bob;
    /* back and tail, mostly under the water */
    for (int k = 0; k < 9; k++)
        canvas_disc(c, (float)(cx - f * (k * 9 - 10)), (float)(y + 14 + k), 16.0f - k * 1.3f, skin, 256);
    for (int k = 0; k < 6; k++) /* ridges */
        canvas_disc(c, (float)(cx - f * (k * 11)), (float)(y + 1 + k), 3.0f, dark, 256);
    /* head and snout */
    int hx = cx + f * 26, hy = y - 4;
    canvas_disc(c, (float)hx, (float)hy, 17, skin, 256);
    int sx0 = f > 0 ? hx : hx - 56, sx1 = f > 0 ? hx + 56 : hx;
    int happy = mood == CROC_HAPPY;
    int jaw = happy ? 9 + (int)(3 * sinf(frame * 0.3f)) : 0; /* an open, grinning mouth */
    canvas_fill(c, sx0, hy - 8, sx1 - sx0, 14, skin);                  /* upper jaw */
    canvas_disc(c, (float)(hx + f * 56), (float)(hy - 1), 7.5f, skin, 256);
    canvas_disc(c, (float)(hx + f * 54), (float)(hy - 8), 2.2f, ink, 256); /* nostril */
    if (jaw) {
        canvas_fill(c, sx0 + 6, hy + 6, sx1 - sx0 - 6, jaw, RGB(200, 70, 90)); /* mouth */
        canvas_fill(c, sx0, hy + 6 + jaw, sx1 - sx0, 6, belly);                /* lower jaw */
    }
    canvas_fill(c, sx0 + (f > 0 ? 6 : 0), hy + 5, sx1 - sx0 - 6, 2, ink); /* the line of the mouth */
    for (int t = 0; t < 6; t++) { /* teeth */
        int tx = hx + f * (12 + t * 8);
        canvas_fill(c, tx - 1, hy + 7, 3, 3, RGB(250, 250, 240));
        if (jaw)
            canvas_fill(c, tx - 1, hy + 3 + jaw, 3, 3, RGB(250, 250, 240));
    }
    /* eyes on top of the head */
    for (int e = 0; e < 2; e++) {
        float ex = (float)(hx - f * 8 + f * e * 14), ey = (float)(hy - 17 - e);
        canvas_disc(c, ex, ey, 8, skin, 256);
        if (happy) { /* closed, smiling: ^ ^ */
            for (int k = -4; k <= 4; k++)
                canvas_fill(c, (int)ex + k, (int)ey - 2 + (k < 0 ? -k : k) / 2, 2, 2, ink);
            continue;
        }
        canvas_disc(c, ex, ey, 5.5f, RGB(250, 250, 240), 256);
        int blink = mood == CROC_WAITING && frame % 180 < 6;
        if (blink) {
            canvas_disc(c, ex, ey, 5.5f, skin, 256);
            canvas_fill(c, (int)ex - 5, (int)ey, 10, 2, ink);
            continue;
        }
        canvas_disc(c, ex + f * 2.0f, ey - 1, 2.6f, ink, 256); /* looking at the pipe */
        if (mood == CROC_SAD || mood == CROC_UPSET) {          /* heavy lids, brows */
            canvas_fill(c, (int)ex - 6, (int)ey - 6, 12, 4, skin);
            for (int k = 0; k < 5; k++)
                canvas_fill(c, (int)ex - 5 + k * 2, (int)ey - 9 + (mood == CROC_UPSET ? (e ? 4 - k : k) : k / 2) / 2,
                            3, 2, ink);
        }
    }
    if (mood == CROC_SAD) /* a tear */
        canvas_disc(c, (float)(hx - f * 2), (float)(hy - 8 + (frame / 3) % 14), 2.0f, RGB(150, 210, 255), 230);
}

static void say(Canvas *c, int x, int y, const char *msg, uint32_t fill, int left)
{
    int w = canvas_text_width(msg, 2) + 20;
    if (left)
        x += 200 - w;
    if (x + w > WIN_W - 4)
        x = WIN_W - 4 - w;
    if (x < 4)
        x = 4;
    canvas_panel(c, x, y, w, 28, fill, 240, RGB(30, 30, 40));
    canvas_text(c, x + 10, y + 7, 2, RGB(30, 30, 40), msg);
}

static float splash_rand(Renderer *r)
{
    uint32_t x = r->splash_rng ? r->splash_rng : 0x1234567u;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    r->splash_rng = x;
    return (x >> 8) * (1.0f / 16777216.0f);
}

static void draw_bath(Renderer *r, const Play *p)
{
    Canvas *c = &r->c;
    const Level *L = p->lvl;
    if (r->bath_for != p || p->collected < r->bath_last) {
        r->bath_for = p;
        r->bath_last = p->collected;
        r->bath_flow = 0;
        r->bath_level = p->collected >= L->goal ? 1.0f : (float)p->collected / L->goal;
        r->bath_flow = (float)p->inflow;
        r->bath_frame = p->frame;
        r->splash_n = 0;
    }
    /* the bathroom: tiles under the rock */
    for (int y = BATH_Y; y < WIN_H; y++)
        for (int x = 0; x < WIN_W; x++) {
            int tx = x % 32, ty = (y - BATH_Y) % 32;
            uint32_t t = ((x / 32 + (y - BATH_Y) / 32) & 1) ? RGB(58, 74, 92) : RGB(66, 84, 104);
            if (tx == 0 || ty == 0)
                t = RGB(40, 50, 64);
            c->px[(size_t)y * WIN_W + x] = t;
        }
    canvas_fill(c, 0, BATH_Y, WIN_W, 3, RGB(20, 18, 24));
    int px0, px1;
    pipe_end(L, &px0, &px1);
    int pcx = (px0 + px1) / 2;
    /* the pipe comes through the ceiling and ends in a spout */
    int pw = px1 - px0 - 24;
    if (pw < 16)
        pw = 16;
    int spout_y = BATH_Y + 14;
    for (int x = pcx - pw / 2; x < pcx + pw / 2; x++) {
        float t = (float)(x - (pcx - pw / 2)) / pw;
        uint32_t col = color_scale(RGB(96, 150, 128), (int)((0.45f + 0.75f * sinf(3.14159f * t)) * 256));
        canvas_fill(c, x, BATH_Y, 1, spout_y - BATH_Y, col);
    }
    canvas_fill(c, pcx - pw / 2 - 4, spout_y - 4, pw + 8, 6, RGB(70, 110, 96));
    /* the tub */
    /* the tub: the water falls into one end, the croc lies at the other */
    int tw = 320, th = 58;
    int croc_s = 6, croc_w = 24 * croc_s;
    int croc_right = pcx - 70 + tw <= WIN_W - 6;
    int tx = croc_right ? pcx - 70 : pcx + 70 - tw;
    if (tx < 6)
        tx = 6;
    int ty = WIN_H - th - 6;
    int croc_x = croc_right ? tx + tw - croc_w - 12 : tx + 12;
    CrocMood mood = CROC_WAITING;
    if (p->state == PLAY_WON)
        mood = CROC_HAPPY;
    else if (p->poison_in_pipe > 0)
        mood = CROC_UPSET;
    else if (p->state == PLAY_LOST)
        mood = CROC_SAD;
    int since = p->state != PLAY_RUNNING ? p->frame - p->end_frame : 0;
    int bob = mood == CROC_HAPPY ? (int)(-6 * fabsf(sinf(since * 0.15f))) : (int)(2 * sinf(r->anim * 0.05f));
    int croc_y = ty - 5 * croc_s + bob; /* eyes and snout above the rim */
    if (croc_y < spout_y + 4)
        croc_y = spout_y + 4;
    int facing = pcx < croc_x + croc_w / 2 ? -1 : 1; /* towards the pipe */
    draw_croc_side(c, croc_x + croc_w / 2 - facing * 16, ty - 2, facing, mood, p->frame + 40, bob);

    /* water: the level the pipe has delivered, rising smoothly */
    float goal = (float)L->goal;
    float want = p->collected >= L->goal ? 1.0f : p->collected / goal;
    /* frames since the last drawing: a headless screenshot draws only once */
    int dt = p->frame - r->bath_frame;
    if (dt < 1)
        dt = 1;
    r->bath_frame = p->frame;
    r->bath_level += (want - r->bath_level) * (1.0f - powf(0.92f, (float)dt));
    int arrived = p->inflow;
    r->bath_last = p->collected;
    float k = powf(0.85f, (float)dt);
    r->bath_flow = r->bath_flow * k + (1.0f - k) * (float)arrived;
    int inner = th - 8;
    int wl = (int)(inner * r->bath_level + 0.5f);
    int poison = p->poison_in_pipe > 0;
    if (poison && wl < 10)
        wl = 10; /* the poison that came down */
    uint32_t wtop = poison ? RGB(206, 112, 232) : RGB(120, 200, 255), wdeep = poison ? RGB(110, 30, 150) : RGB(30, 100, 210);
    for (int y = 0; y < wl; y++) {
        int yy = ty + th - 4 - wl + y;
        int wave = y == 0 ? (int)(2 * sinf(r->anim * 0.15f)) : 0;
        canvas_blend(c, tx + 6, yy + wave, tw - 12, 1, mixf(wtop, wdeep, (float)y / (inner + 1)), 200);
    }
    /* the stream from the spout while water arrives, and its splashes */
    int surface = ty + th - 4 - wl;
    if (r->bath_flow > 0.2f) {
        int sw = (int)(3 + r->bath_flow * 1.5f);
        if (sw > pw - 4)
            sw = pw - 4;
        canvas_blend(c, pcx - sw / 2, spout_y + 2, sw, surface - spout_y - 2, poison ? RGB(170, 80, 210) : RGB(90, 180, 250),
                     210);
        int spawn = arrived > 0 ? 1 + arrived / 6 : 0;
        for (int k = 0; k < spawn && r->splash_n < BATH_SPLASH_MAX; k++) {
            float *d = r->splash[r->splash_n++];
            d[0] = pcx + (splash_rand(r) - 0.5f) * sw;
            d[1] = (float)surface;
            d[2] = (splash_rand(r) - 0.5f) * 5.0f;
            d[3] = -1.5f - 3.0f * splash_rand(r);
            d[4] = 20 + 10 * splash_rand(r);
        }
    }
    for (int k = 0; k < r->splash_n;) {
        float *d = r->splash[k];
        d[0] += d[2];
        d[1] += d[3];
        d[3] += 0.35f;
        d[4] -= 1;
        if (d[4] <= 0 || d[1] > surface + 2) {
            memcpy(d, r->splash[--r->splash_n], sizeof r->splash[0]);
            continue;
        }
        canvas_disc(c, d[0], d[1], 2.0f, poison ? RGB(220, 150, 240) : RGB(190, 230, 255), 230);
        k++;
    }
    /* the tub's rim and feet, over the water */
    canvas_fill(c, tx, ty, tw, 5, RGB(240, 240, 248));
    canvas_fill(c, tx, ty, 5, th, RGB(226, 226, 236));
    canvas_fill(c, tx + tw - 5, ty, 5, th, RGB(226, 226, 236));
    canvas_fill(c, tx + 4, ty + th - 5, tw - 8, 5, RGB(210, 210, 222));
    canvas_fill(c, tx + 12, ty + th, 10, 6, RGB(200, 180, 90));
    canvas_fill(c, tx + tw - 22, ty + th, 10, 6, RGB(200, 180, 90));
    /* how full, beside the tub */
    char buf[48];
    int pct = (int)(100L * (p->collected > L->goal ? L->goal : p->collected) / L->goal);
    snprintf(buf, sizeof buf, "bath %d%%", pct);
    /* the label and the croc's words go on the side of the tub with more room */
    int left = tx > WIN_W - tx - tw;
    int lx = left ? tx - 16 - canvas_text_width(buf, 2) : tx + tw + 16;
    canvas_text_shadow(c, lx, BATH_Y + 80, 2, RGB(220, 236, 255), buf);

    /* the croc's reaction */
    int bx = left ? tx - 16 - 200 : tx + tw + 16, by = BATH_Y + 34;
    if (mood == CROC_HAPPY) {
        say(c, bx, by, p->collected >= L->goal ? "Aaah! Full bath!" : "Aaah!", RGB(255, 248, 210), left);
        for (int k = 0; k < 6; k++) { /* sparkles */
            float a = since * 0.08f + k * 1.047f;
            float rx = croc_x + croc_w / 2 + cosf(a) * (40 + 6 * sinf(since * 0.2f)), ry = croc_y + 10 + sinf(a) * 18;
            canvas_disc(c, rx, ry, 2.5f, RGB(255, 240, 140), 230);
        }
    } else if (mood == CROC_UPSET) {
        say(c, bx, by, "Yuck! Poison!", RGB(236, 200, 255), left);
    } else if (mood == CROC_SAD) {
        say(c, bx, by, "No bath today...", RGB(220, 220, 230), left);
    } else if (r->bath_flow > 0.5f) {
        say(c, bx, by, "Splash!", RGB(210, 236, 255), left);
    }
}

void render_game(Renderer *r, Play *p, const HudInfo *h)
{
    r->anim++;
    update_terrain(r, p);
    play_fetch_particles(p);
    fluid_fields(r, p);
    draw_field(r);
    draw_sand_grains(r, p);
    draw_inlet(r, p);
    draw_spouts(r, p);
    draw_switches(r, p);
    draw_ducks(r, p);
    if (h->cursor && p->state == PLAY_RUNNING) {
        float cx = h->cursor_x * CELLS_PER_CHAR * PX_PER_CELL, cy = h->cursor_y * CELLS_PER_CHAR * PX_PER_CELL + HUD_H;
        float rad = p->lvl->brush * CELLS_PER_CHAR * PX_PER_CELL;
        canvas_ring(&r->c, cx, cy, rad, h->digging ? 3.0f : 2.0f, h->digging ? RGB(255, 220, 120) : RGB(255, 255, 255),
                    h->digging ? 220 : 150);
    }
    draw_hud(r, p, h);
    draw_bath(r, p);
    draw_overlays(r, p, h);
}

/* ---- menu --------------------------------------------------------------------------- */

typedef struct MenuLayout {
    int cols, tw, th, x0, y0, gap_x, row_h;
    int chapters;   /* > 0: one row of PROGRESS_CHAPTER_SIZE tiles per chapter, under its heading */
    int label_h;    /* the label strip under a thumbnail */
    int head_h;     /* a chapter's heading above its row */
} MenuLayout;

static MenuLayout menu_layout(int count)
{
    MenuLayout m;
    memset(&m, 0, sizeof m);
    m.y0 = 124;
    int avail = WIN_H - m.y0 - 58;          /* leave room for the footer */
    if (count > 12) {
        /* chapters: the number and ducks on one line, the name on a second */
        m.chapters = (count + PROGRESS_CHAPTER_SIZE - 1) / PROGRESS_CHAPTER_SIZE;
        m.cols = PROGRESS_CHAPTER_SIZE;
        m.gap_x = 10;
        m.label_h = 38;
        m.head_h = 24;
        m.tw = (940 - (m.cols - 1) * m.gap_x) / m.cols;
        m.th = m.tw * LEVEL_H / LEVEL_W;
        int room = avail / m.chapters - m.head_h - m.label_h - 14;
        if (m.th > room) {
            m.th = room;
            m.tw = m.th * LEVEL_W / LEVEL_H;
        }
        m.row_h = m.head_h + m.th + m.label_h + 14;
        if (avail > m.chapters * m.row_h)
            m.y0 += (avail - m.chapters * m.row_h) / 2;
        m.x0 = (WIN_W - (m.cols * m.tw + (m.cols - 1) * m.gap_x)) / 2;
        return m;
    }
    m.cols = count <= 12 ? 4 : count <= 20 ? 5 : 6;
    m.gap_x = 24;
    m.label_h = 26;
    int rows = (count + m.cols - 1) / m.cols;
    if (rows < 1)
        rows = 1;
    int th = avail / rows - 40;             /* label strip + gap below each thumbnail */
    int tw = th * LEVEL_W / LEVEL_H;
    int maxw = (900 - (m.cols - 1) * m.gap_x) / m.cols;
    if (tw > maxw) {
        tw = maxw;
        th = tw * LEVEL_H / LEVEL_W;
    }
    m.tw = tw;
    m.th = th;
    m.row_h = th + 40;
    if (avail > rows * m.row_h)
        m.y0 += (avail - rows * m.row_h) / 2; /* centred in the room left */
    m.x0 = (WIN_W - (m.cols * m.tw + (m.cols - 1) * m.gap_x)) / 2;
    return m;
}

/* Top-left corner of level i's thumbnail. */
static void menu_tile(const MenuLayout *m, int i, int *tx, int *ty)
{
    *tx = m->x0 + (i % m->cols) * (m->tw + m->gap_x);
    *ty = m->y0 + (i / m->cols) * m->row_h + m->head_h;
}

int render_menu_cols(int count) { return menu_layout(count).cols; }

int render_menu_hit(int count, int x, int y)
{
    MenuLayout m = menu_layout(count);
    for (int i = 0; i < count; i++) {
        int tx, ty;
        menu_tile(&m, i, &tx, &ty);
        if (x >= tx && x < tx + m.tw && y >= ty && y < ty + m.th + m.label_h + 4)
            return i;
    }
    return -1;
}

static uint32_t map_color(char ch, int x, int y)
{
    uint32_t n = hash3u(x, y, 3u) & 15;
    switch (ch) {
    case MAP_ROCK: return RGB(100 + n, 102 + n, 118 + n);
    case MAP_DIRT: return RGB(130 + n, 86 + n / 2, 46);
    case MAP_PIPE: return RGB(110, 160, 140);
    case MAP_SAND: return RGB(226 + n / 2, 186 + n, 110);
    case MAP_WATER: return RGB(50, 140 + n, 240);
    case MAP_POISON: return RGB(160, 60, 200);
    case MAP_ALGAE: return RGB(60, 150, 70);
    case MAP_JELLY: return RGB(120, 220, 110);
    default:
        if (LEVEL_GATE_OF(ch))
            return (x + y) % 2 ? RGB(230, 184, 40) : RGB(44, 40, 36);
        return RGB(48 + n / 2, 34, 34);
    }
}

static void make_thumb(Renderer *r, int i, const Level *L, int tw, int th)
{
    free(r->thumbs[i]);
    r->thumbs[i] = malloc((size_t)tw * th * 4);
    if (!r->thumbs[i])
        return;
    uint32_t *t = r->thumbs[i];
    for (int y = 0; y < th; y++)
        for (int x = 0; x < tw; x++) {
            int mx = x * LEVEL_W / tw, my = y * LEVEL_H / th;
            float lx = (x + 0.5f) * LEVEL_W / tw, ly = (y + 0.5f) * LEVEL_H / th;
            uint32_t c = map_color(L->map[my][mx], mx, my);
            if (lx >= L->inlet_x && lx < L->inlet_x + L->inlet_w && ly >= L->inlet_y && ly < L->inlet_y + L->inlet_h)
                c = RGB(16, 16, 20);
            for (int d = 0; d < LEVEL_DUCKS; d++) {
                float dx = lx - L->duck_x[d], dy = ly - L->duck_y[d];
                if (dx * dx + dy * dy < 2.2f)
                    c = RGB(255, 214, 40);
            }
            for (int s = 0; s < L->spout_count; s++) {
                float dx = lx - L->spouts[s].x, dy = ly - L->spouts[s].y;
                if (dx * dx + dy * dy < 1.6f)
                    c = L->spouts[s].fluid == FLUID_POISON ? RGB(160, 60, 200) : RGB(50, 140, 240);
            }
            t[(size_t)y * tw + x] = c;
        }
}

void render_menu(Renderer *r, const Level *levels, int count, const Progress *prog, int unlocked, int sel,
                 int hover, const char *note)
{
    Canvas *c = &r->c;
    r->anim++;
    if (count > MENU_MAX)
        count = MENU_MAX;
    MenuLayout m = menu_layout(count);
    if (r->thumb_w != m.tw || r->thumb_h != m.th || !r->thumbs[0]) {
        for (int i = 0; i < count; i++)
            make_thumb(r, i, &levels[i], m.tw, m.th);
        r->thumb_w = m.tw;
        r->thumb_h = m.th;
    }
    /* backdrop: the cave wall texture, darkened, with a band of rippling water */
    for (int y = 0; y < WIN_H; y++) {
        int ty = y < FIELD_H ? y : FIELD_H - 1;
        for (int x = 0; x < WIN_W; x++)
            c->px[(size_t)y * WIN_W + x] = color_scale(r->tex_bg[(size_t)ty * FIELD_W + x], 200);
    }
    for (int x = 0; x < WIN_W; x++) {
        int top = WIN_H - 22 + (int)(4 * sinf(x * 0.03f + r->anim * 0.05f));
        for (int y = top; y < WIN_H; y++)
            c->px[(size_t)y * WIN_W + x] = mixf(RGB(96, 186, 255), RGB(24, 92, 208), (float)(y - top) / 22);
    }
    draw_croc(c, WIN_W / 2 - 256, 24, 4);
    canvas_text_shadow(c, WIN_W / 2 - 140, 22, 8, RGB(110, 200, 255), "TAICRO");
    canvas_text_shadow(c, WIN_W / 2 - 140, 92, 2, RGB(255, 236, 200), "Dig to guide the water to the croc's bath");

    int ducks = progress_ducks(prog);
    for (int k = 0; k < m.chapters; k++) {
        /* the chapter's heading: its number, and the ducks it needs while closed */
        char head[96];
        int need = progress_chapter_need(k + 1), y = m.y0 + k * m.row_h + 4;
        if (ducks >= need)
            snprintf(head, sizeof head, "Chapter %d", k + 1);
        else
            snprintf(head, sizeof head, "Chapter %d  -  opens with %d ducks (you have %d)", k + 1, need, ducks);
        canvas_text_shadow(c, m.x0, y, 2, ducks >= need ? RGB(255, 236, 200) : RGB(200, 170, 150), head);
        if (ducks < need)
            canvas_duck(c, m.x0 + canvas_text_width(head, 2) + 10, y - 2, 1, 0);
    }
    for (int i = 0; i < count; i++) {
        int tx, ty;
        menu_tile(&m, i, &tx, &ty);
        int locked = i + 1 > unlocked;
        uint32_t border = i == sel ? RGB(255, 220, 90) : i == hover ? RGB(200, 220, 255) : RGB(20, 14, 22);
        canvas_fill(c, tx - 3, ty - 3, m.tw + 6, m.th + m.label_h + 6, border);
        canvas_fill(c, tx, ty, m.tw, m.th + m.label_h, RGB(34, 26, 40));
        if (r->thumbs[i])
            for (int y = 0; y < m.th; y++)
                for (int x = 0; x < m.tw; x++) {
                    uint32_t v = r->thumbs[i][(size_t)y * m.tw + x];
                    c->px[(size_t)(ty + y) * WIN_W + tx + x] = locked ? color_scale(v, 80) : v;
                }
        if (locked)
            canvas_lock(c, tx + m.tw / 2 - 12, ty + m.th / 2 - 16, 3);
        char buf[80];
        snprintf(buf, sizeof buf, "%d", i + 1);
        canvas_text_shadow(c, tx + 4, ty + m.th + 6, 2, locked ? RGB(120, 110, 110) : RGB(120, 210, 255), buf);
        int nx = tx + 8 + canvas_text_width(buf, 2), ny = ty + m.th + 10;
        int maxc = (m.tw - (nx - tx) - 56) / 6;
        if (m.chapters) { /* the name on its own line */
            nx = tx + 4;
            ny = ty + m.th + 26;
            maxc = (m.tw - 6) / 6;
        }
        snprintf(buf, sizeof buf, "%.*s", maxc > 0 ? maxc : 0, levels[i].name);
        canvas_text_shadow(c, nx + 2, ny, 1, locked ? RGB(120, 110, 110) : RGB(255, 240, 210), buf);
        int best = prog->best[i];
        for (int d = 0; d < LEVEL_DUCKS; d++)
            canvas_duck(c, tx + m.tw - 52 + d * 17, ty + m.th + 7, 1, best > d ? 1 : 0);
    }
    if (note && note[0]) {
        /* in place of the footer */
        int w = canvas_text_width(note, 2) + 36;
        canvas_panel(c, (WIN_W - w) / 2, WIN_H - 62, w, 36, RGB(60, 30, 24), 236, RGB(255, 190, 120));
        canvas_text_centered(c, WIN_W / 2, WIN_H - 51, 2, RGB(255, 236, 200), note);
        return;
    }
    canvas_text_centered(c, WIN_W / 2, WIN_H - 46, 1, RGB(230, 220, 210),
                         "Click a level (or arrows + Enter).  In a level: hold the left button to dig,  R restart,  "
                         "Space pause,  N/P next/previous,  M mute,  -/+ volume,  Esc menu.");
}

void render_end(Renderer *r, const Level *levels, int count, const Progress *prog)
{
    Canvas *c = &r->c;
    r->anim++;
    if (count > MENU_MAX)
        count = MENU_MAX;
    for (int y = 0; y < WIN_H; y++) {
        int ty = y < FIELD_H ? y : FIELD_H - 1;
        for (int x = 0; x < WIN_W; x++)
            c->px[(size_t)y * WIN_W + x] = color_scale(r->tex_bg[(size_t)ty * FIELD_W + x], 170);
    }
    /* the croc in its full bath, with bubbles */
    int bx = WIN_W / 2 - 120, by = 130;
    draw_croc(c, bx, by + (int)(3 * sinf(r->anim * 0.08f)), 10);
    for (int k = 0; k < 14; k++) {
        float t = (float)((r->anim + k * 37) % 120) / 120.0f;
        float x = bx + 10 + (float)((k * 53) % 220), y = by + 70 - t * 80;
        canvas_ring(c, x, y, 3 + (k % 3), 1.5f, RGB(220, 240, 255), (int)(220 * (1 - t)));
    }
    int ducks = 0, all = 0;
    for (int i = 0; i < count; i++) {
        all += LEVEL_DUCKS;
        ducks += prog->best[i] > 0 ? prog->best[i] : 0;
    }
    canvas_text_shadow(c, WIN_W / 2 - canvas_text_width("ALL LEVELS CLEAR!", 5) / 2, 30, 5, RGB(120, 220, 255),
                       "ALL LEVELS CLEAR!");
    canvas_text_centered(c, WIN_W / 2, 92, 2, RGB(255, 236, 200), "The croc's bath is full. Thank you for digging!");
    char buf[96];
    snprintf(buf, sizeof buf, "Ducks: %d of %d", ducks, all);
    canvas_text_centered(c, WIN_W / 2, 276, 3, RGB(255, 230, 130), buf);
    /* every level's best */
    /* up to 24 levels in four columns of up to six rows, more in six narrower columns */
    int cols = count <= 24 ? 4 : 6, cw = cols == 4 ? 220 : 150;
    int x0 = (WIN_W - cols * cw) / 2;
    for (int i = 0; i < count; i++) {
        int x = x0 + (i % cols) * cw, y = 320 + (i / cols) * 30;
        snprintf(buf, sizeof buf, "%2d %.14s", i + 1, levels[i].name);
        canvas_text_shadow(c, x, y + 4, 1, RGB(230, 220, 210), buf);
        for (int d = 0; d < LEVEL_DUCKS; d++)
            canvas_duck(c, x + 150 + d * 18, y, 1, prog->best[i] > d ? 1 : 0);
    }
    const char *more = ducks < all ? "Missed a duck? Every level stays open for another go." : "Every duck found!";
    canvas_text_centered(c, WIN_W / 2, WIN_H - 74, 2, RGB(220, 220, 230), more);
    canvas_text_centered(c, WIN_W / 2, WIN_H - 46, 2, RGB(255, 255, 255), "Click or press Enter for the menu");
}
