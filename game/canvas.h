/* Software drawing into a 0xAARRGGBB pixel buffer: rectangles, discs, rings,
 * blending and the built-in 5x7 bitmap font. No SDL. */
#ifndef TAICRO_CANVAS_H
#define TAICRO_CANVAS_H

#include <stdint.h>

typedef struct Canvas {
    uint32_t *px;
    int w, h; /* pixels; stride is w */
} Canvas;

#define RGB(r, g, b) (0xFF000000u | ((uint32_t)(r) << 16) | ((uint32_t)(g) << 8) | (uint32_t)(b))

/* a*(256-t)/256 + b*t/256 per channel, rounded down, alpha opaque. Red and
 * blue share one multiply: each of their products is under 2^16, so they
 * cannot carry into each other. */
static inline uint32_t color_mix(uint32_t a, uint32_t b, int t /* 0..256 */)
{
    uint32_t u = (uint32_t)(256 - t), v = (uint32_t)t;
    uint32_t rb = ((a & 0xFF00FFu) * u + (b & 0xFF00FFu) * v) >> 8 & 0xFF00FFu;
    uint32_t g = ((a & 0xFF00u) * u + (b & 0xFF00u) * v) >> 8 & 0xFF00u;
    return 0xFF000000u | rb | g;
}

/* Multiply the colour by s/256 (s may exceed 256 to brighten; clamped). */
static inline uint32_t color_scale(uint32_t a, int s)
{
    if (s <= 256) { /* nothing to clamp: red and blue in one multiply, as in color_mix */
        uint32_t u = (uint32_t)s;
        return 0xFF000000u | ((a & 0xFF00FFu) * u >> 8 & 0xFF00FFu) | ((a & 0xFF00u) * u >> 8 & 0xFF00u);
    }
    int r = (int)(((a >> 16) & 255) * (uint32_t)s) >> 8;
    int g = (int)(((a >> 8) & 255) * (uint32_t)s) >> 8;
    int b = (int)((a & 255) * (uint32_t)s) >> 8;
    if (r > 255) r = 255;
    if (g > 255) g = 255;
    if (b > 255) b = 255;
    return 0xFF000000u | ((uint32_t)r << 16) | ((uint32_t)g << 8) | (uint32_t)b;
}

const unsigned char *font_glyph(int c); /* 8 rows of 5 bits (font.c) */

void canvas_fill(Canvas *c, int x, int y, int w, int h, uint32_t color);
void canvas_blend(Canvas *c, int x, int y, int w, int h, uint32_t color, int alpha /* 0..256 */);
void canvas_outline(Canvas *c, int x, int y, int w, int h, int t, uint32_t color);
void canvas_disc(Canvas *c, float cx, float cy, float r, uint32_t color, int alpha);
void canvas_ring(Canvas *c, float cx, float cy, float r, float thick, uint32_t color, int alpha);
/* Rounded panel with a 2 px border. */
void canvas_panel(Canvas *c, int x, int y, int w, int h, uint32_t fill, int alpha, uint32_t border);

/* Text: glyph cells are 6*scale wide and 8*scale high ('\n' starts a new line). */
int canvas_text_width(const char *s, int scale);
void canvas_text(Canvas *c, int x, int y, int scale, uint32_t color, const char *s);
/* Text with a one-scale-unit dark drop shadow. */
void canvas_text_shadow(Canvas *c, int x, int y, int scale, uint32_t color, const char *s);
/* Centred on x. */
void canvas_text_centered(Canvas *c, int x, int y, int scale, uint32_t color, const char *s);

/* Icons used by the HUD, the menu and the result screen. */
void canvas_duck(Canvas *c, int x, int y, int scale, int state /* 0 empty, 1 collected, 2 poisoned */);
void canvas_lock(Canvas *c, int x, int y, int scale);

#endif
