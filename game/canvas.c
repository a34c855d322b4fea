/* Software drawing primitives, see canvas.h. */
#include "canvas.h"

#include <math.h>
#include <string.h>

static int clip(const Canvas *c, int *x, int *y, int *w, int *h)
{
    if (*x < 0) { *w += *x; *x = 0; }
    if (*y < 0) { *h += *y; *y = 0; }
    if (*x + *w > c->w) *w = c->w - *x;
    if (*y + *h > c->h) *h = c->h - *y;
    return *w > 0 && *h > 0;
}

void canvas_fill(Canvas *c, int x, int y, int w, int h, uint32_t color)
{
    if (!clip(c, &x, &y, &w, &h))
        return;
    for (int j = y; j < y + h; j++) {
        uint32_t *row = c->px + (size_t)j * c->w;
        for (int i = x; i < x + w; i++)
            row[i] = color;
    }
}

void canvas_blend(Canvas *c, int x, int y, int w, int h, uint32_t color, int alpha)
{
    if (!clip(c, &x, &y, &w, &h))
        return;
    for (int j = y; j < y + h; j++) {
        uint32_t *row = c->px + (size_t)j * c->w;
        for (int i = x; i < x + w; i++)
            row[i] = color_mix(row[i], color, alpha);
    }
}

void canvas_outline(Canvas *c, int x, int y, int w, int h, int t, uint32_t color)
{
    canvas_fill(c, x, y, w, t, color);
    canvas_fill(c, x, y + h - t, w, t, color);
    canvas_fill(c, x, y, t, h, color);
    canvas_fill(c, x + w - t, y, t, h, color);
}

void canvas_disc(Canvas *c, float cx, float cy, float r, uint32_t color, int alpha)
{
    int x0 = (int)floorf(cx - r - 1), x1 = (int)ceilf(cx + r + 1);
    int y0 = (int)floorf(cy - r - 1), y1 = (int)ceilf(cy + r + 1);
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > c->w) x1 = c->w;
    if (y1 > c->h) y1 = c->h;
    for (int j = y0; j < y1; j++)
        for (int i = x0; i < x1; i++) {
            float dx = i + 0.5f - cx, dy = j + 0.5f - cy;
            float d = sqrtf(dx * dx + dy * dy);
            float cov = r + 0.5f - d; /* anti-aliased edge */
            if (cov <= 0)
                continue;
            if (cov > 1)
                cov = 1;
            uint32_t *p = c->px + (size_t)j * c->w + i;
            *p = color_mix(*p, color, (int)(alpha * cov));
        }
}

void canvas_ring(Canvas *c, float cx, float cy, float r, float thick, uint32_t color, int alpha)
{
    int x0 = (int)floorf(cx - r - thick - 1), x1 = (int)ceilf(cx + r + thick + 1);
    int y0 = (int)floorf(cy - r - thick - 1), y1 = (int)ceilf(cy + r + thick + 1);
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > c->w) x1 = c->w;
    if (y1 > c->h) y1 = c->h;
    for (int j = y0; j < y1; j++)
        for (int i = x0; i < x1; i++) {
            float dx = i + 0.5f - cx, dy = j + 0.5f - cy;
            float d = fabsf(sqrtf(dx * dx + dy * dy) - r);
            float cov = thick * 0.5f + 0.5f - d;
            if (cov <= 0)
                continue;
            if (cov > 1)
                cov = 1;
            uint32_t *p = c->px + (size_t)j * c->w + i;
            *p = color_mix(*p, color, (int)(alpha * cov));
        }
}

void canvas_panel(Canvas *c, int x, int y, int w, int h, uint32_t fill, int alpha, uint32_t border)
{
    /* body without the four corner pixels, then the border */
    canvas_blend(c, x + 2, y, w - 4, h, fill, alpha);
    canvas_blend(c, x, y + 2, 2, h - 4, fill, alpha);
    canvas_blend(c, x + w - 2, y + 2, 2, h - 4, fill, alpha);
    canvas_fill(c, x + 3, y, w - 6, 2, border);
    canvas_fill(c, x + 3, y + h - 2, w - 6, 2, border);
    canvas_fill(c, x, y + 3, 2, h - 6, border);
    canvas_fill(c, x + w - 2, y + 3, 2, h - 6, border);
    canvas_fill(c, x + 2, y + 1, 1, 2, border);
    canvas_fill(c, x + w - 3, y + 1, 1, 2, border);
    canvas_fill(c, x + 2, y + h - 3, 1, 2, border);
    canvas_fill(c, x + w - 3, y + h - 3, 1, 2, border);
    canvas_fill(c, x + 1, y + 2, 1, 1, border);
    canvas_fill(c, x + w - 2, y + 2, 1, 1, border);
    canvas_fill(c, x + 1, y + h - 3, 1, 1, border);
    canvas_fill(c, x + w - 2, y + h - 3, 1, 1, border);
}

int canvas_text_width(const char *s, int scale)
{
    int best = 0, cur = 0;
    for (; *s; s++) {
        if (*s == '\n') {
            cur = 0;
            continue;
        }
        cur += 6 * scale;
        if (cur > best)
            best = cur;
    }
    return best > 0 ? best - scale : 0;
}

void canvas_text(Canvas *c, int x, int y, int scale, uint32_t color, const char *s)
{
    int cx = x;
    for (; *s; s++) {
        if (*s == '\n') {
            cx = x;
            y += 9 * scale;
            continue;
        }
        const unsigned char *g = font_glyph((unsigned char)*s);
        for (int row = 0; row < 8; row++)
            for (int col = 0; col < 5; col++)
                if (g[row] & (0x10 >> col))
                    canvas_fill(c, cx + col * scale, y + row * scale, scale, scale, color);
        cx += 6 * scale;
    }
}

void canvas_text_shadow(Canvas *c, int x, int y, int scale, uint32_t color, const char *s)
{
    int d = scale > 1 ? scale / 2 + 1 : 1;
    canvas_text(c, x + d, y + d, scale, RGB(16, 12, 20), s);
    canvas_text(c, x, y, scale, color, s);
}

void canvas_text_centered(Canvas *c, int x, int y, int scale, uint32_t color, const char *s)
{
    canvas_text_shadow(c, x - canvas_text_width(s, scale) / 2, y, scale, color, s);
}

/* 16x13 rubber duck facing right: Y highlight, y body, d shade, k eye, o beak, O beak shade. */
static const char *duck_sprite[13] = {
    "......YYYY......",
    ".....YyyyyY.....",
    ".....yyykyyoo...",
    ".....yyyyyyooO..",
    "......yyyyyO....",
    "Yy.....yyyy.....",
    "yyy..YYyyyyyyy..",
    "yyyyyyyyyyyyyyy.",
    "dyyyyyyyyyyyyyy.",
    ".dyyyyyyyyyyyyd.",
    "..ddyyyyyyyyydd.",
    "....ddddddddd...",
    "................",
};

void canvas_duck(Canvas *c, int x, int y, int scale, int state)
{
    uint32_t Y, yb, d, k = RGB(20, 20, 28), o, O;
    if (state == 1) {
        Y = RGB(255, 247, 160); yb = RGB(255, 214, 40); d = RGB(214, 150, 20); o = RGB(255, 130, 30); O = RGB(200, 80, 20);
    } else if (state == 2) {
        Y = RGB(170, 200, 120); yb = RGB(120, 160, 80); d = RGB(80, 110, 50); o = RGB(110, 120, 60); O = RGB(80, 90, 40);
        k = RGB(60, 20, 60);
    } else {
        Y = RGB(120, 120, 130); yb = RGB(86, 86, 98); d = RGB(62, 62, 72); o = RGB(100, 96, 96); O = RGB(80, 76, 76);
        k = RGB(40, 40, 48);
    }
    for (int j = 0; j < 13; j++)
        for (int i = 0; i < 16; i++) {
            uint32_t col;
            switch (duck_sprite[j][i]) {
            case 'Y': col = Y; break;
            case 'y': col = yb; break;
            case 'd': col = d; break;
            case 'k': col = k; break;
            case 'o': col = o; break;
            case 'O': col = O; break;
            default: continue;
            }
            canvas_fill(c, x + i * scale, y + j * scale, scale, scale, col);
        }
}

static const char *lock_sprite[11] = {
    "..XXXX..",
    ".X....X.",
    ".X....X.",
    ".X....X.",
    "XXXXXXXX",
    "XooooooX",
    "XoooXooX",
    "XoooXooX",
    "XooooooX",
    "XooooooX",
    "XXXXXXXX",
};

void canvas_lock(Canvas *c, int x, int y, int scale)
{
    for (int j = 0; j < 11; j++)
        for (int i = 0; i < 8; i++) {
            char ch = lock_sprite[j][i];
            if (ch == '.')
                continue;
            canvas_fill(c, x + i * scale, y + j * scale, scale, scale, ch == 'X' ? RGB(60, 50, 40) : RGB(220, 180, 70));
        }
}
