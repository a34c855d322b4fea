/*
 * TaiCro unit tests for the modules that need neither SDL nor libmpm: the level
 * loader, dig scripts and saved progress (the screenshot writer, which uses
 * SDL2_image, is game/test_image.c). Built with the
 * address and undefined-behaviour sanitizers by `make test-game-units`.
 * Usage: taicro_units [levels-dir]   (the shipped levels are checked too)
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "level.h"
#include "progress.h"
#include "script.h"
#include "sfx.h"
#include "canvas.h"
#include "tick.h"

static int failures = 0, checks = 0;

#define CHECK(cond, ...)                                                                                               \
    do {                                                                                                               \
        checks++;                                                                                                      \
        if (!(cond)) {                                                                                                 \
            failures++;                                                                                                \
            printf("FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                                                   \
            printf(__VA_ARGS__);                                                                                       \
            printf("\n");                                                                                              \
        }                                                                                                              \
    } while (0)

/* ---- building level texts ------------------------------------------------------------ */

typedef struct Buf {
    char *s;
    size_t n, cap;
} Buf;

static void put(Buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (k < 0)
        return;
    if (b->n + (size_t)k + 1 > b->cap) {
        b->cap = (b->n + (size_t)k + 1) * 2;
        b->s = realloc(b->s, b->cap);
    }
    va_start(ap, fmt);
    vsnprintf(b->s + b->n, (size_t)k + 1, fmt, ap);
    va_end(ap);
    b->n += (size_t)k;
}

/* A valid level: rock border, dirt, a water pool, pipe at the bottom. `header`
 * replaces the default header lines if not NULL; `row_edit` (row, col, char)
 * patches one map character if row >= 0. */
static char *make_level(const char *header, int row, int col, char ch, int rows)
{
    Buf b = {0};
    if (header)
        put(&b, "%s", header);
    else
        put(&b, "# a test level\nname: Test Level\nhint: dig\ngoal: 100\ninlet: 60 44 6 2\n"
                "duck: 20 30\nduck: 40 30\nduck: 50 30\nspout: 30 5 5 0 100 50 water 2\nmap:\n");
    for (int r = 0; r < rows; r++) {
        char line[LEVEL_W + 1];
        for (int c = 0; c < LEVEL_W; c++) {
            char x = '.';
            if (r == 0 || r == LEVEL_H - 1 || c == 0 || c == LEVEL_W - 1)
                x = '#';
            else if (r >= 5 && r <= 10 && c >= 5 && c <= 20)
                x = 'w';
            else if (r == 5 && c >= 25 && c <= 35)
                x = ' ';
            else if (r >= 28 && r <= 32 && c >= 18 && c <= 52)
                x = ' ';
            else if (r >= 40 && r <= 45 && c >= 58 && c <= 67)
                x = ' ';
            if (r == row && c == col)
                x = ch;
            line[c] = x;
        }
        int len = LEVEL_W;
        while (len > 0 && line[len - 1] == ' ')
            len--; /* editors strip trailing blanks: the loader pads */
        line[len] = '\0';
        put(&b, "%s\n", line);
    }
    return b.s;
}

static int parse(const char *text, Level *L, char *err, size_t n)
{
    return level_parse(text, strlen(text), "t.level", L, err, n);
}

/* the message must start with "t.level:LINE:COL: " and contain `has` */
static void expect_error(const char *text, int line, int col, const char *has)
{
    Level L;
    char err[512];
    int rc = parse(text, &L, err, sizeof err);
    char want[64];
    snprintf(want, sizeof want, "t.level:%d:%d: ", line, col);
    CHECK(rc == -1, "expected an error containing '%s', got success", has);
    CHECK(strncmp(err, want, strlen(want)) == 0, "expected position %s, got '%s'", want, err);
    CHECK(strstr(err, has) != NULL, "expected '%s' in '%s'", has, err);
}

static void test_level_valid(void)
{
    char *t = make_level(NULL, -1, 0, 0, LEVEL_H);
    Level L;
    char err[512];
    int rc = parse(t, &L, err, sizeof err);
    CHECK(rc == 0, "valid level rejected: %s", err);
    CHECK(strcmp(L.name, "Test Level") == 0, "name '%s'", L.name);
    CHECK(strcmp(L.hint, "dig") == 0, "hint '%s'", L.hint);
    CHECK(L.goal == 100, "goal %d", L.goal);
    CHECK(L.inlet_x == 60 && L.inlet_y == 44 && L.inlet_w == 6 && L.inlet_h == 2, "inlet");
    CHECK(L.duck_x[1] == 40 && L.duck_y[1] == 30, "duck 2 at %g %g", L.duck_x[1], L.duck_y[1]);
    CHECK(L.spout_count == 1 && L.spouts[0].total == 50 && L.spouts[0].fluid == FLUID_WATER &&
              L.spouts[0].start == 2.0f && L.spouts[0].vx == 5.0f,
          "spout");
    CHECK(L.count_water == 6 * 16, "water cells %d", L.count_water);
    CHECK(L.map[0][0] == '#' && L.map[7][7] == 'w' && L.map[5][30] == ' ', "map contents");
    CHECK(L.map[5][35] == ' ', "trailing blanks padded");
    CHECK(level_water_available(&L) == 6 * 16 * LEVEL_PARTICLES_PER_CHAR + 50, "water available %ld",
          level_water_available(&L));
    CHECK(L.duck_need == 40 && L.brush == 2.5f && L.spouts[0].period == 0 && L.switch_count == 0, "defaults");
    free(t);

    /* CRLF line ends are accepted */
    t = make_level(NULL, -1, 0, 0, LEVEL_H);
    Buf b = {0};
    for (char *c = t; *c; c++)
        put(&b, *c == '\n' ? "\r\n" : "%c", *c);
    rc = parse(b.s, &L, err, sizeof err);
    CHECK(rc == 0, "CRLF level rejected: %s", err);
    free(b.s);
    free(t);
}

static void test_level_errors(void)
{
    const char *base = "name: Test Level\ngoal: 100\ninlet: 60 44 6 2\nduck: 20 30\nduck: 40 30\nduck: 50 30\n";
    char hdr[1024];
    char *t;
    /* line numbers: header lines 1..6, the extra header line 7, "map:" follows */
#define WITH(extra) (snprintf(hdr, sizeof hdr, "%s%s\nmap:\n", base, extra), hdr)
    t = make_level(WITH("colour: blue"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 1, "unknown key 'colour'");
    free(t);
    t = make_level(WITH("brush: fat"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 8, "is not a number");
    free(t);
    t = make_level(WITH("brush: 99"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 8, "out of range");
    free(t);
    t = make_level(WITH("duck_need: 2.5"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 12, "whole number");
    free(t);
    t = make_level(WITH("brush: 2 3"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 10, "unexpected '3'");
    free(t);
    t = make_level(WITH("goal: 5"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 1, "given twice (first on line 2)");
    free(t);
    t = make_level(WITH("duck: 60 30"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 1, "more than 3 ducks");
    free(t);
    t = make_level(WITH("spout: 30 5 5 0 100 50 lava"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 24, "'water' or 'poison'");
    free(t);
    t = make_level(WITH("spout: 30 5 0 0 100 50"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 1, "at least 1 cell/s");
    free(t);
    t = make_level(WITH("spout: 10 10 5 0 100 50"), -1, 0, 0, LEVEL_H); /* (10,10) is dirt... it is water */
    expect_error(t, 7, 1, "must be in an empty map cell, found 'w'");
    free(t);
    t = make_level(WITH("just words"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 1, "expected 'key: value'");
    free(t);
    t = make_level(WITH("   # an indented comment is fine\ngoal 7"), -1, 0, 0, LEVEL_H);
    expect_error(t, 8, 1, "expected 'key: value'");
    free(t);
    t = make_level(WITH("map: now"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 6, "unexpected 'now'");
    free(t);

    /* mechanisms: switches and their gates, timed spouts, algae */
    {
        Level L;
        char err[512];
        t = make_level(WITH("switch: 20 28 4 2 30"), 28, 30, '1', LEVEL_H);
        CHECK(parse(t, &L, err, sizeof err) == 0 && L.switch_count == 1 && L.switches[0].x == 20 &&
                  L.switches[0].need == 30 && L.count_gate[1] == 1 && level_is_solid_char('1'),
              "a switch and its gate: %s", err);
        free(t);
        t = make_level(WITH("spout: 30 5 5 0 100 50 water 1 4 1.5"), 30, 30, 'a', LEVEL_H);
        CHECK(parse(t, &L, err, sizeof err) == 0 && L.spout_count == 1 && L.spouts[0].period == 4.0f &&
                  L.spouts[0].on == 1.5f && L.spouts[0].start == 1.0f && L.count_algae == 1,
              "a timed spout and algae: %s", err);
        free(t);
        t = make_level(WITH(""), 30, 30, 'j', LEVEL_H);
        unsigned char busy[LEVEL_H][LEVEL_W];
        int ok = parse(t, &L, err, sizeof err) == 0;
        if (ok)
            level_busy_cells(&L, busy);
        CHECK(ok && L.count_jelly == 1 && L.map[30][30] == 'j' && !level_is_solid_char('j') && busy[30][30] &&
                  busy[29][31],
              "a jelly cell: counted, not solid terrain, kept free of the hint: %s", err);
        free(t);
    }
    t = make_level(WITH("switch: 20 28 4 2 30"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 1, "switch 1 opens gate '1', but the map has no '1' cells");
    free(t);
    t = make_level(WITH("switch: 2 2 4 2 30"), 28, 30, '1', LEVEL_H);
    expect_error(t, 7, 1, "switch 1 covers solid map cell (2, 2) '.'");
    free(t);
    t = make_level(WITH("switch: 94 28 4 2 30"), 28, 30, '1', LEVEL_H);
    expect_error(t, 7, 1, "does not fit");
    free(t);
    t = make_level(WITH("switch: 20 28 4 2 99999"), 28, 30, '1', LEVEL_H);
    expect_error(t, 7, 1, "switch 1 needs 99999 water particles");
    free(t);
    t = make_level(WITH("switch: 20 28 4 2 2.5"), 28, 30, '1', LEVEL_H);
    expect_error(t, 7, 19, "whole number");
    free(t);
    t = make_level(WITH("switch: 20 28 4 2 30\nswitch: 20 28 4 2 30\nswitch: 20 28 4 2 30\nswitch: 20 28 4 2 30\n"
                        "switch: 20 28 4 2 30"),
                   28, 30, '1', LEVEL_H);
    expect_error(t, 11, 1, "more than 4 switches");
    free(t);
    t = make_level(WITH("spout: 30 5 5 0 100 50 water 0 2 3"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 32, "on time 3 is longer than its period 2");
    free(t);
    t = make_level(WITH("spout: 30 5 5 0 100 50 water 1 4"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 33, "expected spout on time, found end of line");
    free(t);
    t = make_level(WITH("spout: 30 5 5 0 100 50 water 1 0 0"), -1, 0, 0, LEVEL_H);
    expect_error(t, 7, 32, "spout period 0 is out of range");
    free(t);

    /* map errors: map rows start on line 8 ("map:" is line 7) */
    snprintf(hdr, sizeof hdr, "%smap:\n", base);
    t = make_level(hdr, 10, 33, 'X', LEVEL_H);
    expect_error(t, 8 + 10, 34, "unknown map character 'X'");
    free(t);
    t = make_level(hdr, 20, 10, '2', LEVEL_H);
    expect_error(t, 8 + 20, 11, "gate '2' has no switch");
    free(t);
    t = make_level(hdr, 3, 3, '\t', LEVEL_H);
    expect_error(t, 8 + 3, 4, "tab in the map");
    free(t);
    t = make_level(hdr, -1, 0, 0, LEVEL_H - 4);
    expect_error(t, 8 + LEVEL_H - 4, 1, "the map has 50 rows; it needs 54");
    free(t);
    /* a row too wide */
    t = make_level(hdr, -1, 0, 0, LEVEL_H);
    {
        Buf b = {0};
        char *nl = strchr(strstr(t, "map:\n") + 5, '\n'); /* end of map row 1 */
        put(&b, "%.*s##%s", (int)(nl - t), t, nl);
        expect_error(b.s, 8, LEVEL_W + 1, "98 characters wide");
        free(b.s);
    }
    /* text after the map */
    {
        Buf b = {0};
        put(&b, "%s\n  stray\n", t);
        expect_error(b.s, 8 + LEVEL_H + 1, 3, "text after the 54 map rows");
        free(b.s);
    }
    free(t);

    /* semantic errors point at the header line */
    t = make_level("name: T\ngoal: 100\ninlet: 60 44 6 2\nduck: 10 40\nduck: 40 30\nduck: 50 30\nmap:\n", -1, 0, 0,
                   LEVEL_H);
    expect_error(t, 4, 1, "duck 1 at (10, 40) sits in solid map cell '.'");
    free(t);
    t = make_level("name: T\ngoal: 100\ninlet: 1 44 6 2\nduck: 20 30\nduck: 40 30\nduck: 50 30\nmap:\n", -1, 0, 0,
                   LEVEL_H);
    expect_error(t, 3, 1, "the inlet covers solid map cell (1, 44) '.'");
    free(t);
    t = make_level("name: T\ngoal: 100\ninlet: 90 44 8 2\nduck: 20 30\nduck: 40 30\nduck: 50 30\nmap:\n", -1, 0, 0,
                   LEVEL_H);
    expect_error(t, 3, 1, "does not fit");
    free(t);
    t = make_level("name: T\ngoal: 100000\ninlet: 60 44 6 2\nduck: 20 30\nduck: 40 30\nduck: 50 30\nmap:\n", -1, 0, 0,
                   LEVEL_H);
    expect_error(t, 2, 1, "goal 100000 is more than the 1536 water particles");
    free(t);
    t = make_level("name: T\ninlet: 60 44 6 2\nduck: 20 30\nduck: 40 30\nduck: 50 30\nmap:\n", -1, 0, 0, LEVEL_H);
    expect_error(t, 6, 1, "missing 'goal:'");
    free(t);
    t = make_level("name: T\ngoal: 10\ninlet: 60 44 6 2\nduck: 20 30\nduck: 40 30\nmap:\n", -1, 0, 0, LEVEL_H);
    expect_error(t, 6, 1, "2 'duck:' lines");
    free(t);
    expect_error("name: T\ngoal: 3\n", 3, 1, "no 'map:' line");
    expect_error("", 1, 1, "no 'map:' line");
    expect_error("name:\n", 1, 6, "name is empty");
    {
        const char bin[] = "name: x\0y\ngoal: 1\n";
        Level L;
        char err[256];
        int rc = level_parse(bin, sizeof bin - 1, "t.level", &L, err, sizeof err);
        CHECK(rc == -1 && strstr(err, "t.level:1:8: NUL byte"), "NUL: '%s'", err);
    }
    expect_error("name: caf\xc3\xa9\n", 1, 10, "non-ASCII byte 0xC3");
#undef WITH
}

/* Random damage to a valid level must never crash the loader, and every
 * failure must come with a file:line:column message. */
static void test_level_fuzz(void)
{
    char *good = make_level(NULL, -1, 0, 0, LEVEL_H);
    size_t n = strlen(good);
    char *t = malloc(n + 64);
    unsigned seed = 12345;
    int ok = 0, bad = 0;
    for (int it = 0; it < 3000; it++) {
        memcpy(t, good, n + 1);
        size_t len = n;
        int edits = 1 + (int)(seed % 4);
        for (int e = 0; e < edits; e++) {
            seed = seed * 1103515245u + 12345u;
            size_t at = (seed >> 8) % (len ? len : 1);
            unsigned op = (seed >> 3) % 4;
            unsigned char c = (unsigned char)(seed >> 16);
            if (op == 0)
                t[at] = (char)c;            /* any byte, NUL included */
            else if (op == 1)
                len = at;                   /* truncate */
            else if (op == 2 && len > 0) {
                memmove(t + at, t + at + 1, len - at - 1); /* delete */
                len--;
            } else if (len + 1 < n + 64) {
                memmove(t + at + 1, t + at, len - at); /* insert */
                t[at] = (char)c;
                len++;
            }
        }
        Level L;
        char err[256];
        int rc = level_parse(t, len, "f.level", &L, err, sizeof err);
        if (rc == 0)
            ok++;
        else {
            bad++;
            int line, col;
            CHECK(sscanf(err, "f.level:%d:%d: ", &line, &col) == 2 && strlen(err) > 12, "bad message '%s'", err);
        }
    }
    CHECK(ok > 0 && bad > 0, "fuzz: %d accepted, %d rejected", ok, bad);
    free(t);
    free(good);
    /* a missing file */
    Level L;
    char err[256];
    CHECK(level_load("/nonexistent/x.level", &L, err, sizeof err) == -1 && strstr(err, "/nonexistent/x.level:0:0:"),
          "missing file: '%s'", err);
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Distance from (px, py) to the rectangle [x, x + w] x [y, y + h]. */
static float rect_dist(float px, float py, int x, int y, int w, int h)
{
    float dx = px < x ? x - px : px > x + w ? px - (x + w) : 0;
    float dy = py < y ? y - py : py > y + h ? py - (y + h) : 0;
    return sqrtf(dx * dx + dy * dy);
}

/* The hint's panel, placed as the renderer places it, covers no fluid, sand,
 * spout, duck or inlet of the level. */
static void check_hint_spot(const char *path, const Level *L)
{
    HintPlace h;
    CHECK(level_hint_place(L, &h) == 0, "%s: no place for the hint", path);
    CHECK(h.busy == 0, "%s: the best hint spot (%d, %d) %dx%d covers %d busy cells", path, h.x, h.y, h.w, h.h,
          h.busy);
    if (h.busy < 0)
        return;
    int x = h.x, y = h.y, W = h.w, H = h.h;
    CHECK(x >= 1 && y >= 1 && x + W <= LEVEL_W - 1 && y + H <= LEVEL_H - 1, "%s: hint off the map", path);
    int bad = 0;
    for (int r = y; r < y + H; r++)
        for (int c = x; c < x + W; c++) {
            char ch = L->map[r][c];
            if (ch == MAP_WATER || ch == MAP_POISON || ch == MAP_SAND)
                bad++;
        }
    CHECK(bad == 0, "%s: the hint at (%d, %d) covers %d fluid or sand cells", path, x, y, bad);
    for (int d = 0; d < LEVEL_DUCKS; d++)
        CHECK(rect_dist(L->duck_x[d], L->duck_y[d], x, y, W, H) >= 2.0f, "%s: the hint covers duck %d", path, d + 1);
    for (int k = 0; k < L->spout_count; k++)
        CHECK(rect_dist(L->spouts[k].x, L->spouts[k].y, x, y, W, H) >= 3.0f, "%s: the hint covers spout %d", path,
              k + 1);
    CHECK(x + W <= L->inlet_x || L->inlet_x + L->inlet_w <= x || y + H <= L->inlet_y || L->inlet_y + L->inlet_h <= y,
          "%s: the hint covers the inlet", path);
    /* every word of the hint is shown */
    char lines[HINT_MAX_LINES][128];
    int n = level_wrap_text(L->hint, h.wrap, lines, HINT_MAX_LINES), chars = 0, want = 0;
    for (int i = 0; i < n; i++)
        for (const char *c = lines[i]; *c; c++)
            chars += *c != ' ';
    for (const char *c = L->hint; *c; c++)
        want += *c != ' ';
    CHECK(n == h.lines && chars == want, "%s: the wrapped hint shows %d of %d characters", path, chars, want);
}

static void test_free_spot(void)
{
    char *t = make_level(NULL, -1, 0, 0, LEVEL_H);
    Level L;
    char err[512];
    CHECK(parse(t, &L, err, sizeof err) == 0, "%s", err);
    free(t);
    int x, y;
    CHECK(level_free_spot(&L, LEVEL_W, 4, &x, &y) == -1, "a note wider than the map does not fit");
    /* the test level's water is rows 5-10, columns 5-20: a note there must move */
    int busy = level_free_spot(&L, 20, 6, &x, &y);
    CHECK(busy == 0 && (x > 21 || y > 11 || x + 20 < 4 || y + 6 < 4), "20x6 note at (%d, %d), busy %d", x, y, busy);
    /* a map full of water leaves no free spot: the best one is still inside */
    memset(L.map, MAP_WATER, sizeof L.map);
    busy = level_free_spot(&L, 20, 6, &x, &y);
    CHECK(busy == 20 * 6 && x >= 1 && y >= 1 && x + 20 <= LEVEL_W - 1 && y + 6 <= LEVEL_H - 1,
          "all water: busy %d at (%d, %d)", busy, x, y);
}

static void test_shipped_levels(const char *dir)
{
    DIR *d = opendir(dir);
    CHECK(d != NULL, "cannot open %s", dir);
    if (!d)
        return;
    char *names[128];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < 128) {
        size_t l = strlen(e->d_name);
        if (l > 6 && strcmp(e->d_name + l - 6, ".level") == 0)
            names[n++] = strdup(e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], cmp_str);
    CHECK(n >= 12, "%d levels in %s, want at least 12", n, dir);
    int particles_max = 0;
    for (int i = 0; i < n; i++) {
        char path[1024], sol[1024], err[512];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        Level L;
        int rc = level_load(path, &L, err, sizeof err);
        CHECK(rc == 0, "%s", err);
        if (rc == 0) {
            CHECK(L.hint[0] != '\0', "%s has no hint", path);
            check_hint_spot(path, &L);
            int parts = (L.count_water + L.count_sand + L.count_poison) * LEVEL_PARTICLES_PER_CHAR;
            if (parts > particles_max)
                particles_max = parts;
        }
        snprintf(sol, sizeof sol, "%s", path);
        strcpy(strrchr(sol, '.'), ".solution");
        Script s;
        rc = script_load(sol, &s, err, sizeof err);
        CHECK(rc == 0, "%s", err);
        CHECK(rc != 0 || s.count >= 2, "%s has no strokes", sol);
        script_free(&s);
        strcpy(strrchr(sol, '.'), ".naive");
        FILE *nf = fopen(sol, "r");
        if (nf) {
            fclose(nf);
            rc = script_load(sol, &s, err, sizeof err);
            CHECK(rc == 0 && s.count >= 2, "%s: %s", sol, rc ? err : "no strokes");
            script_free(&s);
        }
        free(names[i]);
    }
    CHECK(particles_max >= 30000, "largest level starts with %d particles, want >= 30000", particles_max);
    printf("shipped levels: %d, largest starts with %d particles\n", n, particles_max);
}

/* ---- scripts --------------------------------------------------------------------------- */

typedef struct Segs {
    float s[256][4];
    int n;
} Segs;

static void collect(void *u, float x0, float y0, float x1, float y1)
{
    Segs *g = u;
    if (g->n < 256) {
        g->s[g->n][0] = x0;
        g->s[g->n][1] = y0;
        g->s[g->n][2] = x1;
        g->s[g->n][3] = y1;
        g->n++;
    }
}

static void test_scripts(void)
{
    const char *txt = "# test\n10 10 10\n20 20 10   # moving right\n20 20 20\n30 up\n\n40 5 5\n";
    Script s;
    char err[256];
    int rc = script_parse(txt, strlen(txt), "t.sol", &s, err, sizeof err);
    CHECK(rc == 0, "%s", err);
    CHECK(s.count == 5 && script_last_frame(&s) == 40, "count %d last %d", s.count, script_last_frame(&s));
    Segs g = {0};
    float bx, by;
    CHECK(script_frame(&s, 9, collect, &g, &bx, &by) == 0 && g.n == 0, "down before the first point");
    CHECK(script_frame(&s, 10, collect, &g, &bx, &by) == 1 && g.n == 1, "press digs a dot (n=%d)", g.n);
    CHECK(g.n == 1 && g.s[0][0] == 10 && g.s[0][2] == 10 && bx == 10 && by == 10, "dot at the first point");
    /* frames 11..20 move from (10,10) to (20,10), then jump the same-frame point to (20,20) */
    float lastx = 10, lasty = 10;
    int contiguous = 1;
    for (int f = 11; f <= 20; f++) {
        g.n = 0;
        script_frame(&s, f, collect, &g, &bx, &by);
        for (int k = 0; k < g.n; k++) {
            if (fabsf(g.s[k][0] - lastx) > 1e-4f || fabsf(g.s[k][1] - lasty) > 1e-4f)
                contiguous = 0;
            lastx = g.s[k][2];
            lasty = g.s[k][3];
        }
        if (f == 15)
            CHECK(g.n == 1 && fabsf(g.s[0][0] - 14) < 1e-4f && fabsf(g.s[0][2] - 15) < 1e-4f, "frame 15 digs 14..15");
    }
    CHECK(contiguous, "the stroke has gaps");
    CHECK(lastx == 20 && lasty == 20, "stroke ends at (20,20), got (%g,%g)", lastx, lasty);
    g.n = 0;
    CHECK(script_frame(&s, 25, collect, &g, &bx, &by) == 1 && g.n == 1 && g.s[0][0] == 20 && g.s[0][3] == 20,
          "held brush keeps digging in place");
    CHECK(script_frame(&s, 31, NULL, NULL, NULL, NULL) == 0, "lifted after 'up'");
    g.n = 0;
    CHECK(script_frame(&s, 40, collect, &g, &bx, &by) == 1 && bx == 5 && by == 5, "second stroke");
    CHECK(script_frame(&s, 41, NULL, NULL, NULL, NULL) == 0, "a stroke without 'up' lifts after its last point");
    script_free(&s);

    const struct { const char *t; int line, col; const char *has; } bad[] = {
        {"10 1 1\n5 2 2\n", 2, 1, "before the previous frame 10"},
        {"x 1 1\n", 1, 1, "expected a frame number"},
        {"1.5 1 1\n", 1, 1, "expected a frame number"},
        {"3\n", 1, 2, "expected 'X Y' or 'up'"},
        {"3 500 1\n", 1, 3, "x must be a number in [0, 96]"},
        {"3 4\n", 1, 4, "expected Y after X"},
        {"3 4 -1\n", 1, 5, "y must be a number in [0, 54]"},
        {"3 4 5 6\n", 1, 7, "unexpected '6'"},
        {"3 up now\n", 1, 6, "unexpected 'now'"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        rc = script_parse(bad[i].t, strlen(bad[i].t), "t.sol", &s, err, sizeof err);
        char want[48];
        snprintf(want, sizeof want, "t.sol:%d:%d: ", bad[i].line, bad[i].col);
        CHECK(rc == -1 && strncmp(err, want, strlen(want)) == 0 && strstr(err, bad[i].has), "script '%s': got '%s'",
              bad[i].t, err);
        script_free(&s);
    }
}

static void test_recorder(const char *tmpdir)
{
    char path[512];
    snprintf(path, sizeof path, "%s/rec.solution", tmpdir);
    ScriptRecorder r;
    CHECK(script_recorder_open(&r, path, "Rec") == 0, "open %s", path);
    script_recorder_point(&r, 5, 10, 10);  /* press */
    script_recorder_point(&r, 6, 12, 10);
    script_recorder_point(&r, 12, 14, 11); /* rested 6..11, then moved */
    script_recorder_up(&r, 15);
    script_recorder_close(&r);
    Script s;
    char err[256];
    int rc = script_load(path, &s, err, sizeof err);
    CHECK(rc == 0, "%s", err);
    /* the replay must stand still at (12,10) until frame 11 and reach (14,11) at 12 */
    float bx = 0, by = 0;
    script_frame(&s, 9, NULL, NULL, &bx, &by);
    CHECK(fabsf(bx - 12) < 1e-3f && fabsf(by - 10) < 1e-3f, "rested brush at (%g,%g)", bx, by);
    script_frame(&s, 12, NULL, NULL, &bx, &by);
    CHECK(fabsf(bx - 14) < 1e-3f && fabsf(by - 11) < 1e-3f, "moved brush at (%g,%g)", bx, by);
    CHECK(script_frame(&s, 15, NULL, NULL, NULL, NULL) == 1 && script_frame(&s, 16, NULL, NULL, NULL, NULL) == 0,
          "lifted at 15");
    script_free(&s);
}

/* ---- progress ------------------------------------------------------------------------------ */

static void write_file(const char *path, const char *text, size_t len)
{
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL, "cannot write %s", path);
    if (!f)
        return;
    fwrite(text, 1, len, f);
    fclose(f);
}

static int file_exists(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

static void test_progress(const char *tmpdir)
{
    char path[512], buf[600], why[200];
    snprintf(path, sizeof path, "%s/a/b/progress.txt", tmpdir);
    Progress p, q;
    CHECK(progress_load(&p, path, why, sizeof why) == 0 && p.unlocked == 1 && p.best[0] == -1 &&
              p.volume == PROGRESS_VOLUME_DEFAULT && p.muted == 0,
          "missing file gives defaults");
    progress_record_win(&p, 1, 2, 12);
    CHECK(p.unlocked == 2 && p.best[0] == 2, "win unlocks the next level");
    progress_record_win(&p, 1, 1, 12);
    CHECK(p.best[0] == 2, "a worse result keeps the best");
    progress_record_win(&p, 8, 3, 12);
    CHECK(p.unlocked == 2 && p.best[7] == 3, "a locked level won out of order unlocks nothing (unlocked %d)",
          p.unlocked);
    p.best[7] = -1;
    for (int l = 2; l <= 11; l++)
        progress_record_win(&p, l, 3, 12);
    progress_record_win(&p, 12, 3, 12);
    CHECK(p.unlocked == 12, "the last level unlocks nothing beyond (%d)", p.unlocked);
    p.volume = 4;
    p.muted = 1;
    CHECK(progress_save(&p, path) == 0, "save to %s (creates directories)", path);
    CHECK(progress_load(&q, path, why, sizeof why) == 0 && q.unlocked == 12 && q.best[0] == 2 && q.best[1] == 3 &&
              q.best[11] == 3 && q.best[12] == -1 && q.volume == 4 && q.muted == 1,
          "round trip (%s)", why);

    /* chapters: 8 levels each; chapter 2 needs 12 ducks, chapter 3 needs 30 */
    Progress c;
    progress_init(&c);
    CHECK(progress_chapter_of(1) == 1 && progress_chapter_of(8) == 1 && progress_chapter_of(9) == 2 &&
              progress_chapter_of(17) == 3 && progress_chapter_of(24) == 3,
          "chapters of levels 1, 8, 9, 17, 24");
    CHECK(progress_chapter_need(1) == 0 && progress_chapter_need(2) == 12 && progress_chapter_need(3) == 30,
          "ducks the chapters need: %d %d %d", progress_chapter_need(1), progress_chapter_need(2),
          progress_chapter_need(3));
    for (int l = 1; l <= 8; l++)
        progress_record_win(&c, l, 1, 24);
    CHECK(c.unlocked == 9 && progress_ducks(&c) == 8 && progress_playable(&c, 24) == 8,
          "8 ducks: level 9 is unlocked but chapter 2 stays shut (playable %d)", progress_playable(&c, 24));
    progress_lock_reason(&c, 9, 24, buf, sizeof buf);
    CHECK(strcmp(buf, "Level 9 opens with chapter 2: collect 12 ducks (you have 8).") == 0, "reason: '%s'", buf);
    progress_lock_reason(&c, 8, 24, buf, sizeof buf);
    CHECK(buf[0] == '\0', "an open level has no reason ('%s')", buf);
    for (int l = 1; l <= 4; l++)
        progress_record_win(&c, l, 2, 24);
    CHECK(progress_ducks(&c) == 12 && progress_playable(&c, 24) == 9, "12 ducks open chapter 2 (playable %d)",
          progress_playable(&c, 24));
    progress_lock_reason(&c, 11, 24, buf, sizeof buf);
    CHECK(strcmp(buf, "Level 11 is locked: win levels 9 to 10 first.") == 0, "reason: '%s'", buf);
    progress_lock_reason(&c, 20, 24, buf, sizeof buf);
    CHECK(strcmp(buf, "Level 20 opens with chapter 3: collect 30 ducks (you have 12).") == 0, "reason: '%s'", buf);
    for (int l = 9; l <= 16; l++)
        progress_record_win(&c, l, 1, 24);
    CHECK(c.unlocked == 17 && progress_playable(&c, 24) == 16, "20 ducks: chapter 3 shut (playable %d)",
          progress_playable(&c, 24));
    c.best[16] = 0; /* level 17 won before the chapters: it stays open */
    c.unlocked = 18;
    CHECK(progress_playable(&c, 24) == 17, "a level won stays open though its chapter is shut (playable %d)",
          progress_playable(&c, 24));
    progress_lock_reason(&c, 18, 24, buf, sizeof buf);
    CHECK(strcmp(buf, "Level 18 opens with chapter 3: collect 30 ducks (you have 20).") == 0, "reason: '%s'", buf);
    CHECK(progress_playable(&c, 12) == 12, "a shorter level list caps it (%d)", progress_playable(&c, 12));

    /* damaged files: the readable lines are kept, the first problem is named */
    static const struct {
        const char *text;
        size_t len; /* 0: strlen */
        int line;   /* of the first problem */
        const char *has;
    } bad[] = {
        {"garbage\nunlocked 999\nbest 3 7\nbest 4 1\n", 0, 1, "not a progress line"},
        {"unlocked 3\nbest 2 9\n", 0, 2, "out of range"},
        {"unlocked 3 and more\n", 0, 1, "not a progress line"},
        {"unlocked 0\n", 0, 1, "out of range"},
        {"unlocked 3\nvolume 11\n", 0, 2, "volume out of range"},
        {"unlocked 3\nmuted 2\n", 0, 2, "muted"},
        {"", 0, 1, "no 'unlocked' line"},
        {"# only a comment\nbest 1 2\n", 0, 3, "no 'unlocked' line"},
        {"unlocked 2\nbe\0st 1 2\nbest 1 3\n", 25, 2, "NUL byte"},
        {"\x89PNG\r\n\x1a\n", 0, 1, "not a progress line"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_file(path, bad[i].text, bad[i].len ? bad[i].len : strlen(bad[i].text));
        int rc = progress_load(&q, path, why, sizeof why);
        char want[32];
        snprintf(want, sizeof want, "line %d: ", bad[i].line);
        CHECK(rc == 1 && strncmp(why, want, strlen(want)) == 0 && strstr(why, bad[i].has),
              "damaged progress %zu: rc %d, '%s' (want '%s%s')", i, rc, why, want, bad[i].has);
    }
    write_file(path, "garbage\nunlocked 999\nbest 3 7\nbest 4 1\n", 39);
    CHECK(progress_load(&q, path, why, sizeof why) == 1 && q.unlocked == 1 && q.best[2] == -1 && q.best[3] == 1,
          "the good lines of a damaged file are kept");
    write_file(path, "unlocked 2\nbe\0st 1 2\nbest 1 3\n", 30);
    CHECK(progress_load(&q, path, why, sizeof why) == 1 && q.unlocked == 2 && q.best[0] == 3,
          "a NUL byte spoils only its line (best[0] %d)", q.best[0]);
    write_file(path, "# TaiCro\n\n  unlocked 5  \r\nbest 2 1\nvolume 0\nmuted 0\n", 52);
    CHECK(progress_load(&q, path, why, sizeof why) == 0 && q.unlocked == 5 && q.best[1] == 1 && q.volume == 0,
          "comments, blank lines, padding and CRLF are fine (%s)", why);

    /* keeping a damaged file aside */
    char aside[600], aside2[600];
    write_file(path, "garbage\n", 8);
    CHECK(progress_keep_aside(path, aside, sizeof aside) == 0 && !file_exists(path) && file_exists(aside) &&
              strstr(aside, "progress.txt.damaged") != NULL,
          "kept aside as '%s'", aside);
    write_file(path, "more garbage\n", 13);
    CHECK(progress_keep_aside(path, aside2, sizeof aside2) == 0 && strcmp(aside, aside2) != 0 &&
              file_exists(aside) && file_exists(aside2) && !file_exists(path),
          "a second damaged file does not replace the first ('%s', '%s')", aside, aside2);
    CHECK(progress_load(&q, path, why, sizeof why) == 0 && q.unlocked == 1, "after keeping it aside: a fresh start");
    snprintf(buf, sizeof buf, "%s/a", tmpdir);
    CHECK(progress_load(&q, buf, why, sizeof why) == -1 && why[0], "a directory is unreadable: rc -1, '%s'", why);

    setenv("XDG_DATA_HOME", "/x/data", 1);
    CHECK(progress_path(buf, sizeof buf) == 0 && strcmp(buf, "/x/data/taicro/progress.txt") == 0, "xdg: %s", buf);
    unsetenv("XDG_DATA_HOME");
    setenv("HOME", "/home/u", 1);
    CHECK(progress_path(buf, sizeof buf) == 0 && strcmp(buf, "/home/u/.local/share/taicro/progress.txt") == 0,
          "home: %s", buf);
}

/* ---- sounds --------------------------------------------------------------------------------- */

static void test_sounds(void)
{
    SfxBank b, b2;
    CHECK(sfx_bank_make(&b) == 0, "sfx_bank_make failed");
    static const char *names[SFX_COUNT] = {"dig", "squeak", "win", "lose", "poison", "click", "gate"};
    for (int i = 0; i < SFX_COUNT + SFX_LOOP_COUNT; i++) {
        const SfxSound *d = i < SFX_COUNT ? &b.sound[i] : &b.loop[i - SFX_COUNT];
        const char *name = i < SFX_COUNT ? names[i] : i == SFX_COUNT ? "water loop" : "pipe loop";
        CHECK(d->s != NULL && d->n >= SFX_RATE / 50 && d->n <= 2 * SFX_RATE, "%s: %d samples", name, d->n);
        if (!d->s)
            continue;
        float peak = 0, sum2 = 0;
        int finite = 1;
        for (int k = 0; k < d->n; k++) {
            if (!isfinite(d->s[k]))
                finite = 0;
            if (fabsf(d->s[k]) > peak)
                peak = fabsf(d->s[k]);
            sum2 += d->s[k] * d->s[k];
        }
        float rms = sqrtf(sum2 / d->n);
        CHECK(finite && peak >= 0.3f && peak <= 0.8f && rms > 0.02f, "%s: peak %g, rms %g", name, peak, rms);
        if (i < SFX_COUNT)
            CHECK(fabsf(d->s[0]) < 0.02f && fabsf(d->s[d->n - 1]) < 0.02f, "%s starts or ends with a click (%g, %g)",
                  name, d->s[0], d->s[d->n - 1]);
        else
            CHECK(fabsf(d->s[d->n - 1] - d->s[0]) < 0.1f, "%s: a step of %g where it wraps", name,
                  d->s[d->n - 1] - d->s[0]);
    }
    CHECK(sfx_bank_make(&b2) == 0 && memcmp(b.sound[SFX_SQUEAK].s, b2.sound[SFX_SQUEAK].s,
                                            sizeof(float) * (size_t)b.sound[SFX_SQUEAK].n) == 0,
          "the synthesis is deterministic");
    sfx_bank_free(&b2);

    static int16_t out[4 * SFX_RATE], one[4 * SFX_RATE];
    SfxMixer m;
    sfx_mixer_init(&m, &b);
    sfx_mix(&m, out, SFX_RATE / 10);
    int nz = 0;
    for (int k = 0; k < SFX_RATE / 10; k++)
        nz += out[k] != 0;
    CHECK(nz == 0, "an idle mixer makes %d non-zero samples", nz);

    int n = b.sound[SFX_SQUEAK].n;
    sfx_play(&m, SFX_SQUEAK, 1.0f);
    CHECK(sfx_active(&m) == 1, "one voice plays");
    sfx_mix(&m, out, n + 100);
    int peak = 0, tail = 0;
    for (int k = 0; k < n; k++)
        if (abs(out[k]) > peak)
            peak = abs(out[k]);
    for (int k = n; k < n + 100; k++)
        tail += out[k] != 0;
    CHECK(peak > 15000 && tail == 0 && sfx_active(&m) == 0, "squeak: peak %d, %d samples after its end, %d voices",
          peak, tail, sfx_active(&m));

    /* muted or at volume 0: silence, while the sound still runs its course */
    for (int pass = 0; pass < 2; pass++) {
        sfx_mixer_init(&m, &b);
        if (pass == 0)
            m.muted = 1;
        else
            m.volume = 0;
        sfx_play(&m, SFX_WIN, 1.0f);
        sfx_loop(&m, SFX_LOOP_WATER, 1.0f);
        sfx_mix(&m, out, SFX_RATE);
        nz = 0;
        for (int k = 0; k < SFX_RATE; k++)
            nz += out[k] != 0;
        CHECK(nz == 0, "%s: %d non-zero samples", pass ? "volume 0" : "muted", nz);
    }

    /* a full house: the oldest voice gives way, and a loud mix is limited, not wrapped round */
    sfx_mixer_init(&m, &b);
    for (int k = 0; k < SFX_VOICES + 3; k++)
        sfx_play(&m, SFX_WIN, 1.0f);
    CHECK(sfx_active(&m) == SFX_VOICES, "%d voices for %d sounds", sfx_active(&m), SFX_VOICES + 3);
    int wn = b.sound[SFX_WIN].n;
    sfx_mix(&m, out, wn);
    SfxMixer m1;
    sfx_mixer_init(&m1, &b);
    sfx_play(&m1, SFX_WIN, 1.0f);
    sfx_mix(&m1, one, wn);
    int flips = 0, loud = 0;
    for (int k = 0; k < wn; k++) {
        if (abs(one[k]) > 2000 && (one[k] > 0) != (out[k] > 0))
            flips++;
        if (abs(out[k]) > 30000)
            loud++;
    }
    CHECK(flips == 0 && loud > 0, "eight voices at once: %d samples wrapped round, %d near full scale", flips, loud);

    /* loops ease in and out */
    sfx_mixer_init(&m, &b);
    sfx_loop(&m, SFX_LOOP_PIPE, 1.0f);
    sfx_mix(&m, out, SFX_RATE / 2);
    int first = abs(out[0]), later = 0;
    for (int k = SFX_RATE / 10; k < SFX_RATE / 2; k++)
        if (abs(out[k]) > later)
            later = abs(out[k]);
    CHECK(first < 200 && later > 5000, "a loop fades in (first sample %d, later peak %d)", first, later);
    sfx_loop(&m, SFX_LOOP_PIPE, 0.0f);
    sfx_mix(&m, out, SFX_RATE / 2);
    nz = 0;
    for (int k = SFX_RATE / 10; k < SFX_RATE / 2; k++)
        nz += out[k] != 0;
    CHECK(nz == 0, "a loop set to 0 goes quiet (%d non-zero samples after 0.1 s)", nz);
    sfx_bank_free(&b);
}

/* ---- colour arithmetic (canvas.h) ------------------------------------------------------ */

/* color_mix and color_scale work on two channels per multiply; they must give
 * what the same arithmetic gives one channel at a time. */
static void test_colors(void)
{
    uint32_t rng = 12345u;
    int bad_mix = 0, bad_scale = 0;
    for (int n = 0; n < 200000; n++) {
        rng = rng * 1664525u + 1013904223u;
        uint32_t a = rng;
        rng = rng * 1664525u + 1013904223u;
        uint32_t b = rng;
        rng = rng * 1664525u + 1013904223u;
        int t = (int)(rng >> 8) % 257, s = (int)(rng >> 20) % 400;
        if (n < 4) /* the extremes */
            a = n & 1 ? 0xFFFFFFFFu : 0, b = n & 2 ? 0xFFFFFFFFu : 0, t = n & 1 ? 256 : 0, s = n & 2 ? 256 : 399;
        uint32_t want = 0xFF000000u;
        for (int sh = 0; sh <= 16; sh += 8)
            want |= ((((a >> sh) & 255) * (uint32_t)(256 - t) + ((b >> sh) & 255) * (uint32_t)t) >> 8) << sh;
        bad_mix += color_mix(a, b, t) != want;
        want = 0xFF000000u;
        for (int sh = 0; sh <= 16; sh += 8) {
            uint32_t c = ((a >> sh) & 255) * (uint32_t)s >> 8;
            want |= (c > 255 ? 255 : c) << sh;
        }
        bad_scale += color_scale(a, s) != want;
    }
    CHECK(bad_mix == 0, "color_mix differs from the per-channel mix for %d of 200000 inputs", bad_mix);
    CHECK(bad_scale == 0, "color_scale differs from the per-channel scale for %d of 200000 inputs", bad_scale);
    CHECK(color_mix(RGB(10, 20, 30), RGB(210, 220, 230), 128) == RGB(110, 120, 130), "a half-way mix");
    CHECK(color_scale(RGB(200, 100, 50), 384) == RGB(255, 150, 75), "brightening clamps at 255");
}

/* ---- the game loop's clock (tick.h) ---------------------------------------------------- */

static void test_tick_clock(void)
{
    TickClock c;
    const double T = 1000.0 / 60.0;
    tick_clock_init(&c, T, 4);
    CHECK(tick_clock_due(&c, 1000.0) == 1, "the first call starts with a tick");
    CHECK(tick_clock_due(&c, 1000.0 + 0.5 * T) == 0, "half a tick later nothing is due");
    double w = tick_clock_wait(&c, 1000.0 + 0.5 * T);
    CHECK(w > 0.49 * T && w < 0.51 * T, "the next tick is half a tick away (%.3f ms)", w);
    CHECK(tick_clock_due(&c, 1000.0 + 1.0 * T) == 1, "one tick is due after one tick of time");
    /* drawing took 2.5 ticks: the loop runs 2 ticks before the next frame, and the half carries over */
    CHECK(tick_clock_due(&c, 1000.0 + 3.5 * T) == 2, "two ticks due after two and a half");
    CHECK(tick_clock_due(&c, 1000.0 + 4.0 * T) == 1, "the carried half tick and half a tick make one");
    CHECK(c.dropped == 0, "nothing dropped while catching up within the cap (%ld)", c.dropped);
    /* a second of nothing (the simulation cannot keep up): at most 4 ticks, the rest dropped */
    long before = c.ticks;
    int n = tick_clock_due(&c, 1000.0 + 64.0 * T + 0.25 * T);
    CHECK(n == 4, "catching up is capped at 4 ticks per frame (got %d)", n);
    CHECK(c.dropped == 56, "the other 56 ticks are dropped (got %ld)", c.dropped);
    CHECK(c.ticks - before == 4, "ticks handed out count what runs (%ld)", c.ticks - before);
    w = tick_clock_wait(&c, 1000.0 + 64.25 * T);
    CHECK(w > 0.74 * T && w < 0.76 * T, "less than a tick is kept after dropping (%.3f ms to wait)", w);
    /* a thousand frames of real time, drawn every 10 ms: 60 ticks a second, never more than 1 at once */
    tick_clock_init(&c, T, 4);
    int most = 0;
    for (int k = 0; k <= 6000; k++) {
        int d = tick_clock_due(&c, 10.0 * k);
        most = d > most ? d : most;
    }
    CHECK(c.ticks >= 3600 && c.ticks <= 3601, "60 ticks per second of real time (%ld in 60 s)", c.ticks);
    CHECK(most == 1 && c.dropped == 0, "a fast loop runs one tick at a time (most %d, dropped %ld)", most, c.dropped);
    /* the clock going backwards (it should not) asks for nothing */
    CHECK(tick_clock_due(&c, 5.0) == 0, "time going back asks for no ticks");
}

static int picker_run(ThreadPicker *t, int ticks, double cost1, double cost2)
{
    for (int k = 0; k < ticks; k++) {
        int n = thread_picker_threads(t);
        thread_picker_tick(t, 6 * (n == 1 ? cost1 : cost2), 6);
    }
    return t->cur;
}

static void test_thread_picker(void)
{
    ThreadPicker t;
    thread_picker_init(&t, 2);
    CHECK(thread_picker_threads(&t) == 2, "it starts with every thread");
    /* two threads cost twice what one does (another process holds a core) */
    CHECK(picker_run(&t, PICK_FIRST + PICK_TRIAL + 1, 1.0, 2.0) == 1, "one thread is picked after the first trial");
    CHECK(t.trials == 1 && t.switches == 1, "one trial, one switch (%ld, %ld)", t.trials, t.switches);
    /* the core is free again: two threads become cheaper, and the next trial finds it */
    CHECK(picker_run(&t, PICK_PERIOD + PICK_TRIAL + 1, 1.0, 0.6) == 2, "two threads again once cheaper");
    /* equal costs: no switching back and forth */
    long sw = t.switches;
    picker_run(&t, 10 * PICK_PERIOD, 1.0, 1.0);
    CHECK(t.switches == sw && t.cur == 2, "equal costs switch nothing (%ld switches)", t.switches - sw);
    CHECK(t.trials >= 10, "trials keep coming (%ld)", t.trials);
    /* a trial's count runs only for the trial */
    int at1 = 0;
    for (int k = 0; k < PICK_PERIOD + PICK_TRIAL; k++) {
        at1 += thread_picker_threads(&t) == 1;
        thread_picker_tick(&t, 6.0, 6);
    }
    CHECK(at1 == PICK_TRIAL, "a trial runs %d ticks at the other count (ran %d)", PICK_TRIAL, at1);
    /* one thread available: nothing to pick */
    thread_picker_init(&t, 1);
    CHECK(picker_run(&t, 1000, 1.0, 0.1) == 1 && t.trials == 0, "with one thread there are no trials");
}

int main(int argc, char **argv)
{
    char tmpl[] = "/tmp/taicro-units.XXXXXX";
    char *tmpdir = mkdtemp(tmpl);
    if (!tmpdir) {
        perror("mkdtemp");
        return 2;
    }
    test_level_valid();
    test_level_errors();
    test_level_fuzz();
    test_free_spot();
    test_scripts();
    test_recorder(tmpdir);
    test_progress(tmpdir);
    test_sounds();
    test_colors();
    test_tick_clock();
    test_thread_picker();
    if (argc > 1)
        test_shipped_levels(argv[1]);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    if (system(cmd) != 0)
        printf("warning: could not remove %s\n", tmpdir);
    printf("unit tests: %d checks, %d failures\n", checks, failures);
    return failures ? 1 : 0;
}
