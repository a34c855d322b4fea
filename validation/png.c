/* A tiny PNG writer (fixed-Huffman deflate with run matches, no compression library) and a
 * log-log scatter plot with the Pareto front marked, for bench-accuracy. */
#include "val.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- PNG ---------------------------------------------------------------- */
static unsigned long crc_table[256];
static void crc_init(void) {
    for (unsigned long n = 0; n < 256; n++) {
        unsigned long c = n;
        for (int k = 0; k < 8; k++) c = c & 1 ? 0xedb88320UL ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}
static unsigned long crc(unsigned long c, const unsigned char *b, size_t n) {
    for (size_t i = 0; i < n; i++) c = crc_table[(c ^ b[i]) & 0xff] ^ (c >> 8);
    return c;
}
static void be32(unsigned char *p, unsigned long v) {
    p[0] = (unsigned char)(v >> 24); p[1] = (unsigned char)(v >> 16); p[2] = (unsigned char)(v >> 8); p[3] = (unsigned char)v;
}
static void chunk(FILE *f, const char *type, const unsigned char *data, size_t n) {
    unsigned char h[8];
    be32(h, (unsigned long)n);
    memcpy(h + 4, type, 4);
    fwrite(h, 1, 8, f);
    if (n) fwrite(data, 1, n, f);
    unsigned long c = crc(0xffffffffUL, (const unsigned char *)type, 4);
    c = crc(c, data, n) ^ 0xffffffffUL;
    be32(h, c);
    fwrite(h, 1, 4, f);
}
/* Deflate with the fixed Huffman code and two match distances only: the
 * previous pixel (3 bytes) and the previous row; plots are mostly runs. */
typedef struct { unsigned char *p; size_t n; unsigned long bits; int nb; } bitw;
static void put(bitw *w, unsigned long v, int n) { /* LSB first */
    w->bits |= v << w->nb;
    w->nb += n;
    while (w->nb >= 8) { w->p[w->n++] = (unsigned char)(w->bits & 0xff); w->bits >>= 8; w->nb -= 8; }
}
static void put_huff(bitw *w, unsigned code, int n) { /* Huffman codes go MSB first */
    unsigned r = 0;
    for (int i = 0; i < n; i++) r |= ((code >> i) & 1u) << (n - 1 - i);
    put(w, r, n);
}
static void sym(bitw *w, int s) {
    if (s < 144) put_huff(w, 0x30u + (unsigned)s, 8);
    else if (s < 256) put_huff(w, 0x190u + (unsigned)(s - 144), 9);
    else if (s < 280) put_huff(w, (unsigned)(s - 256), 7);
    else put_huff(w, 0xC0u + (unsigned)(s - 280), 8);
}
static const int LBASE[29] = {3,4,5,6,7,8,9,10,11,13,15,17,19,23,27,31,35,43,51,59,67,83,99,115,131,163,195,227,258};
static const int LEXT[29] = {0,0,0,0,0,0,0,0,1,1,1,1,2,2,2,2,3,3,3,3,4,4,4,4,5,5,5,5,0};
static const int DBASE[30] = {1,2,3,4,5,7,9,13,17,25,33,49,65,97,129,193,257,385,513,769,1025,1537,2049,3073,4097,6145,8193,12289,16385,24577};
static const int DEXT[30] = {0,0,0,0,1,1,2,2,3,3,4,4,5,5,6,6,7,7,8,8,9,9,10,10,11,11,12,12,13,13};
static size_t deflate_fixed(const unsigned char *in, size_t n, size_t stride, unsigned char *out) {
    bitw w = {out, 0, 0, 0};
    put(&w, 1, 1); /* final block */
    put(&w, 1, 2); /* fixed Huffman */
    size_t i = 0;
    while (i < n) {
        size_t best = 0, bd = 0, dists[2] = {3, stride};
        for (int k = 0; k < 2; k++) {
            size_t d = dists[k];
            if (d > i || d > 32768) continue;
            size_t l = 0;
            while (l < 258 && i + l < n && in[i + l] == in[i + l - d]) l++;
            if (l > best) { best = l; bd = d; }
        }
        if (best >= 3) {
            int c = 28;
            while (LBASE[c] > (int)best) c--;
            sym(&w, 257 + c);
            if (LEXT[c]) put(&w, (unsigned long)(best - (size_t)LBASE[c]), LEXT[c]);
            int dc = 29;
            while (DBASE[dc] > (int)bd) dc--;
            put_huff(&w, (unsigned)dc, 5);
            if (DEXT[dc]) put(&w, (unsigned long)(bd - (size_t)DBASE[dc]), DEXT[dc]);
            i += best;
        } else {
            sym(&w, in[i]);
            i++;
        }
    }
    sym(&w, 256);
    if (w.nb) put(&w, 0, 8 - w.nb);
    return w.n;
}

static int png_write(const char *path, const unsigned char *rgb, int w, int h) {
    crc_init();
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    static const unsigned char sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    fwrite(sig, 1, 8, f);
    unsigned char ihdr[13];
    be32(ihdr, (unsigned long)w); be32(ihdr + 4, (unsigned long)h);
    ihdr[8] = 8; ihdr[9] = 2; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0;
    chunk(f, "IHDR", ihdr, 13);
    size_t raw_n = (size_t)h * (size_t)(3 * w + 1);
    unsigned char *raw = malloc(raw_n);
    for (int y = 0; y < h; y++) {
        raw[(size_t)y * (3 * w + 1)] = 0;
        memcpy(raw + (size_t)y * (3 * w + 1) + 1, rgb + (size_t)y * 3 * w, (size_t)3 * w);
    }
    /* worst case of the fixed code: 9 bits a byte */
    size_t zn = 2 + raw_n + raw_n / 8 + 64 + 4;
    unsigned char *z = malloc(zn), *q = z;
    *q++ = 0x78; *q++ = 0x01;
    unsigned long a = 1, b = 0;
    q += deflate_fixed(raw, raw_n, (size_t)(3 * w + 1), q);
    for (size_t i = 0; i < raw_n; i++) { a = (a + raw[i]) % 65521; b = (b + a) % 65521; }
    be32(q, (b << 16) | a);
    q += 4;
    chunk(f, "IDAT", z, (size_t)(q - z));
    chunk(f, "IEND", NULL, 0);
    free(raw); free(z);
    return fclose(f);
}

/* ---- drawing ------------------------------------------------------------ */
typedef struct { unsigned char *p; int w, h; } canvas;
static void px(canvas *c, int x, int y, unsigned rgb) {
    if (x < 0 || y < 0 || x >= c->w || y >= c->h) return;
    unsigned char *d = c->p + 3 * ((size_t)y * c->w + x);
    d[0] = (unsigned char)(rgb >> 16); d[1] = (unsigned char)(rgb >> 8); d[2] = (unsigned char)rgb;
}
static void line(canvas *c, int x0, int y0, int x1, int y1, unsigned rgb, int thick) {
    int dx = abs(x1 - x0), dy = -abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1, e = dx + dy;
    for (;;) {
        for (int a = -thick / 2; a <= thick / 2; a++)
            for (int b = -thick / 2; b <= thick / 2; b++) px(c, x0 + a, y0 + b, rgb);
        if (x0 == x1 && y0 == y1) break;
        int e2 = 2 * e;
        if (e2 >= dy) { e += dy; x0 += sx; }
        if (e2 <= dx) { e += dx; y0 += sy; }
    }
}
/* 5x7 font: digits, upper-case letters and a few signs; lower case is drawn upper case */
static const char *GLYPHS = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ.-+=/():,%^_*<>[]";
static const unsigned char FONT[][7] = {
    {14,17,19,21,25,17,14},{4,12,4,4,4,4,14},{14,17,1,2,4,8,31},{31,2,4,2,1,17,14},{2,6,10,18,31,2,2},
    {31,16,30,1,1,17,14},{6,8,16,30,17,17,14},{31,1,2,4,8,8,8},{14,17,17,14,17,17,14},{14,17,17,15,1,2,12},
    {14,17,17,31,17,17,17},{30,17,17,30,17,17,30},{14,17,16,16,16,17,14},{28,18,17,17,17,18,28},{31,16,16,30,16,16,31},
    {31,16,16,30,16,16,16},{14,17,16,23,17,17,15},{17,17,17,31,17,17,17},{14,4,4,4,4,4,14},{7,2,2,2,2,18,12},
    {17,18,20,24,20,18,17},{16,16,16,16,16,16,31},{17,27,21,21,17,17,17},{17,17,25,21,19,17,17},{14,17,17,17,17,17,14},
    {30,17,17,30,16,16,16},{14,17,17,17,21,18,13},{30,17,17,30,20,18,17},{15,16,16,14,1,1,30},{31,4,4,4,4,4,4},
    {17,17,17,17,17,17,14},{17,17,17,17,17,10,4},{17,17,17,21,21,21,10},{17,17,10,4,10,17,17},{17,17,10,4,4,4,4},
    {31,1,2,4,8,16,31},{0,0,0,0,0,12,12},{0,0,0,31,0,0,0},{0,4,4,31,4,4,0},{0,0,31,0,31,0,0},{1,1,2,4,8,16,16},
    {2,4,8,8,8,4,2},{8,4,2,2,2,4,8},{0,12,12,0,12,12,0},{0,0,0,0,12,4,8},{24,25,2,4,8,19,3},{4,10,17,0,0,0,0},
    {0,0,0,0,0,0,31},{0,4,21,14,21,4,0},{2,4,8,16,8,4,2},{8,4,2,1,2,4,8},{14,8,8,8,8,8,14},{14,2,2,2,2,2,14}};
static void text(canvas *c, int x, int y, const char *s, unsigned rgb, int vertical) {
    for (int k = 0; s[k]; k++) {
        char ch = s[k];
        if (ch >= 'a' && ch <= 'z') ch = (char)(ch - 'a' + 'A');
        const char *g = strchr(GLYPHS, ch);
        if (ch != ' ' && g)
            for (int r = 0; r < 7; r++)
                for (int q = 0; q < 5; q++)
                    if (FONT[g - GLYPHS][r] & (16 >> q)) {
                        if (vertical) px(c, x + r, y - 6 * k - q, rgb);
                        else px(c, x + 6 * k + q, y + r, rgb);
                    }
    }
}

int png_loglog(const char *path, const char *title, const char *xlab, const char *ylab, const vseries *s, int ns) {
    const int W = 720, H = 480, L = 80, R = 190, T = 40, B = 60;
    canvas c = {calloc((size_t)W * H * 3, 1), W, H};
    memset(c.p, 255, (size_t)W * H * 3);
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (int k = 0; k < ns; k++)
        for (int i = 0; i < s[k].n; i++) {
            double x = s[k].x[i], y = s[k].y[i];
            if (!(x > 0 && y > 0 && isfinite(x) && isfinite(y))) continue;
            x0 = fmin(x0, x); x1 = fmax(x1, x); y0 = fmin(y0, y); y1 = fmax(y1, y);
        }
    if (!(x1 >= x0)) { x0 = 1; x1 = 10; y0 = 1; y1 = 10; }
    double lx0 = floor(log10(x0) - 0.05), lx1 = ceil(log10(x1) + 0.05), ly0 = floor(log10(y0) - 0.05), ly1 = ceil(log10(y1) + 0.05);
    if (lx1 - lx0 < 1) lx1 = lx0 + 1;
    if (ly1 - ly0 < 1) ly1 = ly0 + 1;
#define MX(v) (L + (int)lround((log10(v) - lx0) / (lx1 - lx0) * (W - L - R)))
#define MY(v) (H - B - (int)lround((log10(v) - ly0) / (ly1 - ly0) * (H - T - B)))
    /* grid and decades */
    for (double e = lx0; e <= lx1 + 1e-9; e += 1) {
        for (int m = 1; m < 10 && e + log10(m) <= lx1 + 1e-9; m++) {
            int X = MX(pow(10, e) * m);
            line(&c, X, T, X, H - B, m == 1 ? 0xbbbbbb : 0xeeeeee, 1);
        }
        char lab[32];
        snprintf(lab, sizeof lab, "1E%d", (int)e);
        text(&c, MX(pow(10, e)) - 9, H - B + 8, lab, 0, 0);
    }
    for (double e = ly0; e <= ly1 + 1e-9; e += 1) {
        for (int m = 1; m < 10 && e + log10(m) <= ly1 + 1e-9; m++) {
            int Y = MY(pow(10, e) * m);
            line(&c, L, Y, W - R, Y, m == 1 ? 0xbbbbbb : 0xeeeeee, 1);
        }
        char lab[32];
        snprintf(lab, sizeof lab, "1E%d", (int)e);
        text(&c, L - 8 - 6 * (int)strlen(lab), MY(pow(10, e)) - 3, lab, 0, 0);
    }
    line(&c, L, T, L, H - B, 0, 1); line(&c, L, H - B, W - R, H - B, 0, 1);
    line(&c, W - R, T, W - R, H - B, 0, 1); line(&c, L, T, W - R, T, 0, 1);
    text(&c, L, 14, title, 0, 0);
    text(&c, L + (W - L - R) / 2 - 3 * (int)strlen(xlab), H - 24, xlab, 0, 0);
    text(&c, 12, T + (H - T - B) / 2 + 3 * (int)strlen(ylab), ylab, 0, 1);
    /* Pareto front over all points of the series flagged pareto */
    int tot = 0;
    for (int k = 0; k < ns; k++) if (s[k].pareto) tot += s[k].n;
    double *fx = malloc(sizeof(double) * (size_t)(tot + 1)), *fy = malloc(sizeof(double) * (size_t)(tot + 1));
    int nf = 0;
    for (int k = 0; k < ns; k++) {
        if (!s[k].pareto) continue;
        for (int i = 0; i < s[k].n; i++) {
            double x = s[k].x[i], y = s[k].y[i];
            if (!(x > 0 && y > 0 && isfinite(x) && isfinite(y))) continue;
            int dom = 0;
            for (int q = 0; q < ns && !dom; q++) {
                if (!s[q].pareto) continue;
                for (int j = 0; j < s[q].n; j++)
                    if ((s[q].x[j] <= x && s[q].y[j] < y) || (s[q].x[j] < x && s[q].y[j] <= y)) { dom = 1; break; }
            }
            if (!dom) { fx[nf] = x; fy[nf] = y; nf++; }
        }
    }
    for (int i = 1; i < nf; i++)
        for (int j = i; j > 0 && fx[j] < fx[j - 1]; j--) {
            double t = fx[j]; fx[j] = fx[j - 1]; fx[j - 1] = t;
            t = fy[j]; fy[j] = fy[j - 1]; fy[j - 1] = t;
        }
    for (int i = 0; i + 1 < nf; i++) {
        /* staircase */
        line(&c, MX(fx[i]), MY(fy[i]), MX(fx[i + 1]), MY(fy[i]), 0x222222, 1);
        line(&c, MX(fx[i + 1]), MY(fy[i]), MX(fx[i + 1]), MY(fy[i + 1]), 0x222222, 1);
    }
    for (int i = 0; i < nf; i++)
        for (int a = -6; a <= 6; a++)
            for (int b = -6; b <= 6; b++)
                if (a * a + b * b >= 25 && a * a + b * b <= 40) px(&c, MX(fx[i]) + a, MY(fy[i]) + b, 0x000000);
    /* points and legend */
    for (int k = 0; k < ns; k++) {
        for (int i = 0; i < s[k].n; i++) {
            double x = s[k].x[i], y = s[k].y[i];
            if (!(x > 0 && y > 0 && isfinite(x) && isfinite(y))) continue;
            int X = MX(x), Y = MY(y);
            for (int a = -3; a <= 3; a++)
                for (int b = -3; b <= 3; b++)
                    if (a * a + b * b <= 10) px(&c, X + a, Y + b, s[k].rgb);
            if (i > 0 && s[k].x[i - 1] > 0 && s[k].y[i - 1] > 0 && isfinite(s[k].y[i - 1]))
                line(&c, MX(s[k].x[i - 1]), MY(s[k].y[i - 1]), X, Y, s[k].rgb, 1);
        }
        int ly = T + 10 + 16 * k;
        for (int a = -3; a <= 3; a++)
            for (int b = -3; b <= 3; b++) if (a * a + b * b <= 10) px(&c, W - R + 16 + a, ly + 3 + b, s[k].rgb);
        text(&c, W - R + 26, ly, s[k].label, 0, 0);
    }
    int ly = T + 10 + 16 * ns;
    for (int a = -6; a <= 6; a++)
        for (int b = -6; b <= 6; b++)
            if (a * a + b * b >= 25 && a * a + b * b <= 40) px(&c, W - R + 16 + a, ly + 3 + b, 0);
    text(&c, W - R + 26, ly, "PARETO FRONT", 0, 0);
    int st = png_write(path, c.p, W, H);
    free(c.p); free(fx); free(fy);
    return st;
}

int png_lines(const char *path, const char *title, const char *xlab, const char *ylab, const vseries *s, int ns,
              double x0, double x1, double xt, double y0, double y1, double yt) {
    const int W = 720, H = 480, L = 60, R = 190, T = 40, B = 60;
    canvas c = {calloc((size_t)W * H * 3, 1), W, H};
    memset(c.p, 255, (size_t)W * H * 3);
#define LX(v) (L + (int)lround(((v) - x0) / (x1 - x0) * (W - L - R)))
#define LY(v) (H - B - (int)lround(((v) - y0) / (y1 - y0) * (H - T - B)))
    char lab[32];
    for (int k = 0; x0 + k * xt <= x1 + 1e-9; k++) {
        double v = x0 + k * xt;
        line(&c, LX(v), T, LX(v), H - B, 0xdddddd, 1);
        snprintf(lab, sizeof lab, "%.1f", v);
        text(&c, LX(v) - 3 * (int)strlen(lab), H - B + 8, lab, 0, 0);
    }
    for (int k = 0; y0 + k * yt <= y1 + 1e-9; k++) {
        double v = y0 + k * yt;
        line(&c, L, LY(v), W - R, LY(v), 0xdddddd, 1);
        snprintf(lab, sizeof lab, "%.1f", v);
        text(&c, L - 8 - 6 * (int)strlen(lab), LY(v) - 3, lab, 0, 0);
    }
    line(&c, L, T, L, H - B, 0, 1); line(&c, L, H - B, W - R, H - B, 0, 1);
    line(&c, W - R, T, W - R, H - B, 0, 1); line(&c, L, T, W - R, T, 0, 1);
    text(&c, L, 14, title, 0, 0);
    text(&c, L + (W - L - R) / 2 - 3 * (int)strlen(xlab), H - 24, xlab, 0, 0);
    text(&c, 12, T + (H - T - B) / 2 + 3 * (int)strlen(ylab), ylab, 0, 1);
    for (int k = 0; k < ns; k++) {
        int seg = 0;
        for (int i = 0; i < s[k].n; i++) {
            double x = s[k].x[i], y = s[k].y[i];
            if (!(isfinite(x) && isfinite(y)) || x < x0 || x > x1 || y < y0 || y > y1) continue;
            int X = LX(x), Y = LY(y);
            if (s[k].style == 1) {
                for (int a = -5; a <= 5; a++)
                    for (int b = -5; b <= 5; b++)
                        if (a * a + b * b >= 12 && a * a + b * b <= 25) px(&c, X + a, Y + b, s[k].rgb);
                continue;
            }
            if (i > 0 && isfinite(s[k].x[i - 1]) && isfinite(s[k].y[i - 1]) && s[k].y[i - 1] >= y0 && s[k].y[i - 1] <= y1 &&
                s[k].x[i - 1] >= x0 && (s[k].style != 2 || (seg++ & 1) == 0))
                line(&c, LX(s[k].x[i - 1]), LY(s[k].y[i - 1]), X, Y, s[k].rgb, 1);
        }
        int ly = T + 10 + 16 * k;
        if (s[k].style == 1) {
            for (int a = -5; a <= 5; a++)
                for (int b = -5; b <= 5; b++)
                    if (a * a + b * b >= 12 && a * a + b * b <= 25) px(&c, W - R + 16 + a, ly + 3 + b, s[k].rgb);
        } else {
            line(&c, W - R + 8, ly + 3, W - R + 14, ly + 3, s[k].rgb, 2);
            if (s[k].style != 2) line(&c, W - R + 14, ly + 3, W - R + 22, ly + 3, s[k].rgb, 2);
        }
        text(&c, W - R + 28, ly, s[k].label, 0, 0);
    }
#undef LX
#undef LY
    int st = png_write(path, c.p, W, H);
    free(c.p);
    return st;
}
