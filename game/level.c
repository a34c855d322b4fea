/* TaiCro level loader: see level.h and levels/README.md. */
#include "level.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct Parser {
    const char *file;
    char *err;
    size_t errlen;
} Parser;

static int fail(Parser *p, int line, int col, const char *fmt, ...)
{
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (p->err && p->errlen > 0)
        snprintf(p->err, p->errlen, "%s:%d:%d: %s", p->file ? p->file : "<level>", line, col, msg);
    return -1;
}

int level_is_solid_char(char c)
{
    return c == MAP_ROCK || c == MAP_DIRT || c == MAP_PIPE || LEVEL_GATE_OF(c) != 0;
}

long level_water_available(const Level *lvl)
{
    /* with algae, poison can become water too */
    int algae = lvl->count_algae > 0;
    long n = (long)(lvl->count_water + (algae ? lvl->count_poison : 0)) * LEVEL_PARTICLES_PER_CHAR;
    for (int i = 0; i < lvl->spout_count; i++)
        if (lvl->spouts[i].fluid == FLUID_WATER || algae)
            n += lvl->spouts[i].total;
    return n;
}

/* ---- free space for notes ------------------------------------------------- */

static void mark_disc(unsigned char busy[LEVEL_H][LEVEL_W], float cx, float cy, float r)
{
    for (int y = (int)floorf(cy - r); y <= (int)ceilf(cy + r); y++)
        for (int x = (int)floorf(cx - r); x <= (int)ceilf(cx + r); x++) {
            if (x < 0 || y < 0 || x >= LEVEL_W || y >= LEVEL_H)
                continue;
            float dx = x + 0.5f - cx, dy = y + 0.5f - cy;
            if (dx * dx + dy * dy <= r * r)
                busy[y][x] = 1;
        }
}

void level_busy_cells(const Level *lvl, unsigned char busy[LEVEL_H][LEVEL_W])
{
    memset(busy, 0, sizeof(unsigned char) * LEVEL_H * LEVEL_W);
    for (int y = 0; y < LEVEL_H; y++)
        for (int x = 0; x < LEVEL_W; x++) {
            char c = lvl->map[y][x];
            if (c != MAP_WATER && c != MAP_POISON && c != MAP_SAND && c != MAP_JELLY && c != MAP_ALGAE &&
                !LEVEL_GATE_OF(c))
                continue;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++)
                    if (y + dy >= 0 && y + dy < LEVEL_H && x + dx >= 0 && x + dx < LEVEL_W)
                        busy[y + dy][x + dx] = 1;
        }
    for (int k = 0; k < lvl->spout_count; k++)
        mark_disc(busy, lvl->spouts[k].x, lvl->spouts[k].y, LEVEL_BUSY_SPOUT);
    for (int d = 0; d < LEVEL_DUCKS; d++)
        mark_disc(busy, lvl->duck_x[d], lvl->duck_y[d], LEVEL_BUSY_DUCK);
    for (int k = 0; k < lvl->switch_count; k++) {
        const LevelSwitch *sw = &lvl->switches[k];
        for (int y = sw->y - 1; y <= sw->y + sw->h; y++)
            for (int x = sw->x - 1; x <= sw->x + sw->w; x++)
                if (x >= 0 && y >= 0 && x < LEVEL_W && y < LEVEL_H)
                    busy[y][x] = 1;
    }
    for (int y = lvl->inlet_y - LEVEL_BUSY_INLET; y < lvl->inlet_y + lvl->inlet_h + LEVEL_BUSY_INLET; y++)
        for (int x = lvl->inlet_x - LEVEL_BUSY_INLET; x < lvl->inlet_x + lvl->inlet_w + LEVEL_BUSY_INLET; x++)
            if (x >= 0 && y >= 0 && x < LEVEL_W && y < LEVEL_H)
                busy[y][x] = 1;
}

int level_free_spot(const Level *lvl, int w, int h, int *x, int *y)
{
    if (w < 1 || h < 1 || w > LEVEL_W - 2 || h > LEVEL_H - 2)
        return -1;
    static unsigned char busy[LEVEL_H][LEVEL_W];
    level_busy_cells(lvl, busy);
    /* summed-area tables of busy and open cells */
    static int sb[LEVEL_H + 1][LEVEL_W + 1], so[LEVEL_H + 1][LEVEL_W + 1];
    for (int r = 0; r <= LEVEL_H; r++)
        for (int c = 0; c <= LEVEL_W; c++) {
            if (r == 0 || c == 0) {
                sb[r][c] = so[r][c] = 0;
                continue;
            }
            int open = !level_is_solid_char(lvl->map[r - 1][c - 1]);
            sb[r][c] = busy[r - 1][c - 1] + sb[r - 1][c] + sb[r][c - 1] - sb[r - 1][c - 1];
            so[r][c] = open + so[r - 1][c] + so[r][c - 1] - so[r - 1][c - 1];
        }
    long best = -1;
    int best_busy = -1;
    for (int r = 1; r + h <= LEVEL_H - 1; r++)
        for (int c = 1; c + w <= LEVEL_W - 1; c++) {
            int nb = sb[r + h][c + w] - sb[r][c + w] - sb[r + h][c] + sb[r][c];
            int no = so[r + h][c + w] - so[r][c + w] - so[r + h][c] + so[r][c];
            int dx = c + w / 2 - LEVEL_W / 2;
            long dist = (long)(dx < 0 ? -dx : dx) + 2L * r; /* nearest the top centre */
            long score = (long)nb * 1000000L + (long)no * 1000L + dist;
            if (best < 0 || score < best) {
                best = score;
                best_busy = nb;
                *x = c;
                *y = r;
            }
        }
    return best_busy;
}

int level_wrap_text(const char *s, int width, char lines[][128], int maxl)
{
    int n = 0;
    if (width > 127)
        width = 127;
    if (width < 1)
        width = 1;
    while (*s == ' ')
        s++;
    while (*s && n < maxl) {
        size_t len = strlen(s);
        int take = len > 127 ? 127 : (int)len;
        if (take > width) {
            take = width;
            while (take > 0 && s[take] != ' ')
                take--;
            if (take == 0)
                take = width;
        }
        memcpy(lines[n], s, (size_t)take);
        lines[n][take] = '\0';
        while (take > 0 && lines[n][take - 1] == ' ')
            lines[n][--take] = '\0';
        n++;
        s += take;
        while (*s == ' ')
            s++;
    }
    return n;
}

int level_hint_place(const Level *lvl, HintPlace *out)
{
    static const int wraps[] = {44, 34, 26};
    memset(out, 0, sizeof *out);
    out->busy = -1;
    if (!lvl->hint[0])
        return -1;
    for (size_t k = 0; k < sizeof wraps / sizeof wraps[0]; k++) {
        char lines[HINT_MAX_LINES][128];
        int n = level_wrap_text(lvl->hint, wraps[k], lines, HINT_MAX_LINES), longest = 0;
        for (int i = 0; i < n; i++)
            if ((int)strlen(lines[i]) > longest)
                longest = (int)strlen(lines[i]);
        int wpx = longest * HINT_CHAR_PX - 2 + 2 * HINT_MARGIN_PX, hpx = n * HINT_LINE_PX + 14;
        int w = (wpx + HINT_CELL_PX - 1) / HINT_CELL_PX, h = (hpx + HINT_CELL_PX - 1) / HINT_CELL_PX;
        int x, y;
        int busy = level_free_spot(lvl, w, h, &x, &y);
        if (busy < 0)
            continue;
        if (out->busy < 0 || busy < out->busy) {
            out->x = x;
            out->y = y;
            out->w = w;
            out->h = h;
            out->wrap = wraps[k];
            out->lines = n;
            out->busy = busy;
        }
        if (busy == 0)
            break;
    }
    return out->busy < 0 ? -1 : 0;
}

/* ---- tokenizer over one header value --------------------------------------- */

typedef struct Tok {
    const char *s; /* start of the line */
    size_t len;    /* length of the line (comment stripped) */
    size_t pos;    /* cursor */
    int line;
} Tok;

static int is_space(char c) { return c == ' ' || c == '\t'; }

/* Next whitespace-separated token: *start gets its offset in the line, returns its
 * length (0 at the end of the value). */
static size_t tok_next(Tok *t, size_t *start)
{
    while (t->pos < t->len && is_space(t->s[t->pos]))
        t->pos++;
    *start = t->pos;
    while (t->pos < t->len && !is_space(t->s[t->pos]))
        t->pos++;
    return t->pos - *start;
}

static int parse_number(Parser *p, Tok *t, const char *what, double lo, double hi, int integer, double *out)
{
    size_t st;
    size_t n = tok_next(t, &st);
    int col = (int)st + 1;
    if (n == 0)
        return fail(p, t->line, col, "expected %s, found end of line", what);
    char buf[64];
    if (n >= sizeof buf)
        return fail(p, t->line, col, "%s is too long to be a number", what);
    memcpy(buf, t->s + st, n);
    buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    double v = strtod(buf, &end);
    if (end == buf || *end != '\0' || errno == ERANGE || !isfinite(v))
        return fail(p, t->line, col, "%s: '%s' is not a number", what, buf);
    if (integer && v != floor(v))
        return fail(p, t->line, col, "%s must be a whole number, got '%s'", what, buf);
    if (v < lo || v > hi)
        return fail(p, t->line, col, "%s %s is out of range [%g, %g]", what, buf, lo, hi);
    *out = v;
    return 0;
}

static int expect_end(Parser *p, Tok *t)
{
    size_t st;
    size_t n = tok_next(t, &st);
    if (n != 0)
        return fail(p, t->line, (int)st + 1, "unexpected '%.*s' at the end of the line", (int)(n > 20 ? 20 : n),
                    t->s + st);
    return 0;
}

/* Copy the trimmed rest of the line as text into dst. */
static int parse_text(Parser *p, Tok *t, const char *what, char *dst, size_t cap)
{
    size_t a = t->pos, b = t->len;
    while (a < b && is_space(t->s[a]))
        a++;
    while (b > a && is_space(t->s[b - 1]))
        b--;
    if (a == b)
        return fail(p, t->line, (int)a + 1, "%s is empty", what);
    if (b - a >= cap)
        return fail(p, t->line, (int)(a + cap), "%s is longer than %d characters", what, (int)cap - 1);
    memcpy(dst, t->s + a, b - a);
    dst[b - a] = '\0';
    t->pos = t->len;
    return 0;
}

/* ---- the parser ------------------------------------------------------------- */

enum { SEEN_NAME, SEEN_HINT, SEEN_GOAL, SEEN_INLET, SEEN_DUCK_NEED, SEEN_BRUSH, SEEN_COUNT };

int level_parse(const char *text, size_t len, const char *filename, Level *out, char *err, size_t errlen)
{
    Parser p = {filename, err, errlen};
    if (err && errlen)
        err[0] = '\0';
    if (!out)
        return fail(&p, 0, 0, "no output level");
    if (!text)
        return fail(&p, 0, 0, "no text");
    if (len > LEVEL_MAX_FILE)
        return fail(&p, 0, 0, "file is larger than %d bytes", LEVEL_MAX_FILE);

    memset(out, 0, sizeof *out);
    memset(out->map, MAP_EMPTY, sizeof out->map);
    out->duck_need = 40;
    out->brush = 2.5f;

    int seen_line[SEEN_COUNT] = {0};
    int gate_line[LEVEL_MAX_SWITCHES + 1] = {0}, gate_col[LEVEL_MAX_SWITCHES + 1] = {0};
    int duck_line[LEVEL_DUCKS] = {0};
    int ducks = 0;
    int map_line = 0;  /* line of "map:" */
    int map_rows = 0;  /* map rows read so far */
    int line = 0;
    size_t i = 0;

    while (i < len) {
        size_t a = i;
        while (i < len && text[i] != '\n')
            i++;
        size_t b = i; /* line is text[a, b) */
        if (i < len)
            i++; /* skip '\n' */
        line++;
        if (b > a && text[b - 1] == '\r')
            b--;
        const char *s = text + a;
        size_t n = b - a;

        for (size_t k = 0; k < n; k++) {
            unsigned char c = (unsigned char)s[k];
            if (c == '\0')
                return fail(&p, line, (int)k + 1, "NUL byte in a text file");
            if (c >= 0x80)
                return fail(&p, line, (int)k + 1, "non-ASCII byte 0x%02X (levels are plain ASCII)", c);
            if (c == '\r')
                return fail(&p, line, (int)k + 1, "stray carriage return");
            if (c == '\t' && map_line)
                return fail(&p, line, (int)k + 1, "tab in the map; use spaces for empty cells");
            if (c < 0x20 && c != '\t')
                return fail(&p, line, (int)k + 1, "control character 0x%02X", c);
        }

        if (map_line) {
            if (map_rows < LEVEL_H) {
                if (n > LEVEL_W)
                    return fail(&p, line, LEVEL_W + 1, "map row %d is %d characters wide; the map is %d wide",
                                map_rows + 1, (int)n, LEVEL_W);
                for (size_t k = 0; k < n; k++) {
                    char c = s[k];
                    switch (c) {
                    case MAP_EMPTY: break;
                    case MAP_ROCK: out->count_rock++; break;
                    case MAP_DIRT: out->count_dirt++; break;
                    case MAP_PIPE: break;
                    case MAP_SAND: out->count_sand++; break;
                    case MAP_WATER: out->count_water++; break;
                    case MAP_POISON: out->count_poison++; break;
                    case MAP_ALGAE: out->count_algae++; break;
                    case MAP_JELLY: out->count_jelly++; break;
                    default:
                        if (LEVEL_GATE_OF(c)) {
                            int g = LEVEL_GATE_OF(c);
                            if (!out->count_gate[g]++) {
                                gate_line[g] = line;
                                gate_col[g] = (int)k + 1;
                            }
                            break;
                        }
                        return fail(&p, line, (int)k + 1,
                                    "unknown map character '%c' (use '#' rock, '.' dirt, '=' pipe, 's' sand, "
                                    "'w' water, 'p' poison, 'j' jelly, 'a' algae, '1'-'4' gates, ' ' empty)",
                                    c);
                    }
                    out->map[map_rows][k] = c;
                }
                map_rows++;
            } else {
                size_t k = 0;
                while (k < n && is_space(s[k]))
                    k++;
                if (k < n)
                    return fail(&p, line, (int)k + 1, "text after the %d map rows (the map has %d rows)", LEVEL_H,
                                LEVEL_H);
            }
            continue;
        }

        /* header line: strip blanks, skip comments */
        size_t k = 0;
        while (k < n && is_space(s[k]))
            k++;
        if (k == n || s[k] == '#')
            continue;
        size_t ks = k;
        while (k < n && ((s[k] >= 'a' && s[k] <= 'z') || s[k] == '_'))
            k++;
        if (k == ks || k >= n || s[k] != ':')
            return fail(&p, line, (int)ks + 1, "expected 'key: value' or 'map:'");
        size_t klen = k - ks;
        const char *key = s + ks;
        Tok t = {s, n, k + 1, line};

#define KEY(str) (klen == sizeof(str) - 1 && memcmp(key, str, klen) == 0)
        int keycol = (int)ks + 1;
        /* numeric values may carry a trailing comment */
        if (!KEY("name") && !KEY("hint")) {
            for (size_t c = t.pos; c < n; c++)
                if (s[c] == '#') {
                    t.len = c;
                    break;
                }
        }
        int slot = -1;
        if (KEY("name")) slot = SEEN_NAME;
        else if (KEY("hint")) slot = SEEN_HINT;
        else if (KEY("goal")) slot = SEEN_GOAL;
        else if (KEY("inlet")) slot = SEEN_INLET;
        else if (KEY("duck_need")) slot = SEEN_DUCK_NEED;
        else if (KEY("brush")) slot = SEEN_BRUSH;
        if (slot >= 0) {
            if (seen_line[slot])
                return fail(&p, line, keycol, "'%.*s' given twice (first on line %d)", (int)klen, key,
                            seen_line[slot]);
            seen_line[slot] = line;
        }
        double v[8];
        if (KEY("map")) {
            if (expect_end(&p, &t))
                return -1;
            map_line = line;
        } else if (KEY("name")) {
            if (parse_text(&p, &t, "name", out->name, sizeof out->name))
                return -1;
        } else if (KEY("hint")) {
            if (parse_text(&p, &t, "hint", out->hint, sizeof out->hint))
                return -1;
        } else if (KEY("goal")) {
            if (parse_number(&p, &t, "goal", 1, 1e6, 1, &v[0]) || expect_end(&p, &t))
                return -1;
            out->goal = (int)v[0];
        } else if (KEY("duck_need")) {
            if (parse_number(&p, &t, "duck_need", 1, 1e5, 1, &v[0]) || expect_end(&p, &t))
                return -1;
            out->duck_need = (int)v[0];
        } else if (KEY("brush")) {
            if (parse_number(&p, &t, "brush radius", 0.5, 10, 0, &v[0]) || expect_end(&p, &t))
                return -1;
            out->brush = (float)v[0];
        } else if (KEY("inlet")) {
            if (parse_number(&p, &t, "inlet x", 0, LEVEL_W - 1, 1, &v[0]) ||
                parse_number(&p, &t, "inlet y", 0, LEVEL_H - 1, 1, &v[1]) ||
                parse_number(&p, &t, "inlet width", 1, LEVEL_W, 1, &v[2]) ||
                parse_number(&p, &t, "inlet height", 1, LEVEL_H, 1, &v[3]) || expect_end(&p, &t))
                return -1;
            if (v[0] + v[2] > LEVEL_W || v[1] + v[3] > LEVEL_H)
                return fail(&p, line, keycol, "inlet %gx%g at (%g, %g) does not fit in the %dx%d map", v[2], v[3],
                            v[0], v[1], LEVEL_W, LEVEL_H);
            out->inlet_x = (int)v[0];
            out->inlet_y = (int)v[1];
            out->inlet_w = (int)v[2];
            out->inlet_h = (int)v[3];
        } else if (KEY("duck")) {
            if (ducks >= LEVEL_DUCKS)
                return fail(&p, line, keycol, "more than %d ducks", LEVEL_DUCKS);
            if (parse_number(&p, &t, "duck x", 0, LEVEL_W, 0, &v[0]) ||
                parse_number(&p, &t, "duck y", 0, LEVEL_H, 0, &v[1]) || expect_end(&p, &t))
                return -1;
            out->duck_x[ducks] = (float)v[0];
            out->duck_y[ducks] = (float)v[1];
            duck_line[ducks] = line;
            ducks++;
        } else if (KEY("spout")) {
            if (out->spout_count >= LEVEL_MAX_SPOUTS)
                return fail(&p, line, keycol, "more than %d spouts", LEVEL_MAX_SPOUTS);
            LevelSpout *sp = &out->spouts[out->spout_count];
            if (parse_number(&p, &t, "spout x", 0, LEVEL_W, 0, &v[0]) ||
                parse_number(&p, &t, "spout y", 0, LEVEL_H, 0, &v[1]) ||
                parse_number(&p, &t, "spout vx", -200, 200, 0, &v[2]) ||
                parse_number(&p, &t, "spout vy", -200, 200, 0, &v[3]) ||
                parse_number(&p, &t, "spout rate", 1, 5000, 0, &v[4]) ||
                parse_number(&p, &t, "spout total", 1, 200000, 1, &v[5]))
                return -1;
            sp->x = (float)v[0];
            sp->y = (float)v[1];
            sp->vx = (float)v[2];
            sp->vy = (float)v[3];
            sp->rate = (float)v[4];
            sp->total = (int)v[5];
            sp->fluid = FLUID_WATER;
            sp->start = 0;
            sp->line = line;
            size_t st, save;
            size_t m = tok_next(&t, &st);
            if (m) {
                if (m == 5 && memcmp(s + st, "water", 5) == 0)
                    sp->fluid = FLUID_WATER;
                else if (m == 6 && memcmp(s + st, "poison", 6) == 0)
                    sp->fluid = FLUID_POISON;
                else
                    return fail(&p, line, (int)st + 1, "spout fluid must be 'water' or 'poison', got '%.*s'",
                                (int)(m > 20 ? 20 : m), s + st);
                save = t.pos;
                m = tok_next(&t, &st);
                t.pos = save;
                if (m) {
                    if (parse_number(&p, &t, "spout start time", 0, 600, 0, &v[6]))
                        return -1;
                    sp->start = (float)v[6];
                }
            }
            save = t.pos;
            m = tok_next(&t, &st);
            t.pos = save;
            if (m) {
                if (parse_number(&p, &t, "spout period", 0.1, 600, 0, &v[6]) ||
                    parse_number(&p, &t, "spout on time", 0.05, 600, 0, &v[7]))
                    return -1;
                if (v[7] > v[6])
                    return fail(&p, line, (int)st + 1, "spout on time %g is longer than its period %g", v[7], v[6]);
                sp->period = (float)v[6];
                sp->on = (float)v[7];
            }
            if (expect_end(&p, &t))
                return -1;
            if (sp->vx * sp->vx + sp->vy * sp->vy < 1.0f)
                return fail(&p, line, keycol, "spout speed must be at least 1 cell/s");
            out->spout_count++;
        } else if (KEY("switch")) {
            if (out->switch_count >= LEVEL_MAX_SWITCHES)
                return fail(&p, line, keycol, "more than %d switches", LEVEL_MAX_SWITCHES);
            if (parse_number(&p, &t, "switch x", 0, LEVEL_W - 1, 1, &v[0]) ||
                parse_number(&p, &t, "switch y", 0, LEVEL_H - 1, 1, &v[1]) ||
                parse_number(&p, &t, "switch width", 1, LEVEL_W, 1, &v[2]) ||
                parse_number(&p, &t, "switch height", 1, LEVEL_H, 1, &v[3]) ||
                parse_number(&p, &t, "switch need", 1, 1e5, 1, &v[4]) || expect_end(&p, &t))
                return -1;
            if (v[0] + v[2] > LEVEL_W || v[1] + v[3] > LEVEL_H)
                return fail(&p, line, keycol, "switch %gx%g at (%g, %g) does not fit in the %dx%d map", v[2], v[3],
                            v[0], v[1], LEVEL_W, LEVEL_H);
            LevelSwitch *sw = &out->switches[out->switch_count++];
            sw->x = (int)v[0];
            sw->y = (int)v[1];
            sw->w = (int)v[2];
            sw->h = (int)v[3];
            sw->need = (int)v[4];
            sw->line = line;
        } else {
            return fail(&p, line, keycol, "unknown key '%.*s' (known: name, hint, goal, inlet, duck, duck_need, "
                        "spout, switch, brush, map)", (int)(klen > 20 ? 20 : klen), key);
        }
#undef KEY
    }

    int end_line = line + 1;
    if (!map_line)
        return fail(&p, end_line, 1, "no 'map:' line");
    if (map_rows < LEVEL_H)
        return fail(&p, end_line, 1, "the map has %d rows; it needs %d", map_rows, LEVEL_H);
    if (!seen_line[SEEN_NAME])
        return fail(&p, map_line, 1, "missing 'name:' before the map");
    if (!seen_line[SEEN_GOAL])
        return fail(&p, map_line, 1, "missing 'goal:' before the map");
    if (!seen_line[SEEN_INLET])
        return fail(&p, map_line, 1, "missing 'inlet:' before the map");
    if (ducks != LEVEL_DUCKS)
        return fail(&p, map_line, 1, "%d 'duck:' lines; a level has exactly %d ducks", ducks, LEVEL_DUCKS);

    /* semantic checks against the map */
    for (int y = out->inlet_y; y < out->inlet_y + out->inlet_h; y++)
        for (int x = out->inlet_x; x < out->inlet_x + out->inlet_w; x++)
            if (level_is_solid_char(out->map[y][x]))
                return fail(&p, seen_line[SEEN_INLET], 1,
                            "the inlet covers solid map cell (%d, %d) '%c' (map line %d, column %d)", x, y,
                            out->map[y][x], map_line + 1 + y, x + 1);
    for (int d = 0; d < LEVEL_DUCKS; d++) {
        int cx = (int)out->duck_x[d], cy = (int)out->duck_y[d];
        if (cx >= LEVEL_W) cx = LEVEL_W - 1;
        if (cy >= LEVEL_H) cy = LEVEL_H - 1;
        if (level_is_solid_char(out->map[cy][cx]))
            return fail(&p, duck_line[d], 1, "duck %d at (%g, %g) sits in solid map cell '%c' (map line %d, column %d)",
                        d + 1, out->duck_x[d], out->duck_y[d], out->map[cy][cx], map_line + 1 + cy, cx + 1);
    }
    for (int k = 0; k < out->spout_count; k++) {
        const LevelSpout *sp = &out->spouts[k];
        int cx = (int)sp->x, cy = (int)sp->y;
        if (cx >= LEVEL_W) cx = LEVEL_W - 1;
        if (cy >= LEVEL_H) cy = LEVEL_H - 1;
        if (cx < 1 || cy < 1 || cx >= LEVEL_W - 1 || cy >= LEVEL_H - 1)
            return fail(&p, sp->line, 1, "spout %d at (%g, %g) is on the map border", k + 1, sp->x, sp->y);
        if (out->map[cy][cx] != MAP_EMPTY)
            return fail(&p, sp->line, 1, "spout %d at (%g, %g) must be in an empty map cell, found '%c'", k + 1,
                        sp->x, sp->y, out->map[cy][cx]);
    }
    for (int g = 1; g <= LEVEL_MAX_SWITCHES; g++)
        if (out->count_gate[g] && g > out->switch_count)
            return fail(&p, gate_line[g], gate_col[g],
                        "gate '%d' has no switch (the level has %d 'switch:' lines; switch %d opens gate '%d')", g,
                        out->switch_count, g, g);
    for (int k = 0; k < out->switch_count; k++) {
        const LevelSwitch *sw = &out->switches[k];
        if (!out->count_gate[k + 1])
            return fail(&p, sw->line, 1, "switch %d opens gate '%d', but the map has no '%d' cells", k + 1, k + 1,
                        k + 1);
        for (int y = sw->y; y < sw->y + sw->h; y++)
            for (int x = sw->x; x < sw->x + sw->w; x++)
                if (level_is_solid_char(out->map[y][x]))
                    return fail(&p, sw->line, 1,
                                "switch %d covers solid map cell (%d, %d) '%c' (map line %d, column %d)", k + 1, x,
                                y, out->map[y][x], map_line + 1 + y, x + 1);
    }
    long avail = level_water_available(out);
    for (int k = 0; k < out->switch_count; k++)
        if (out->switches[k].need > avail)
            return fail(&p, out->switches[k].line, 1, "switch %d needs %d water particles; the level has %ld", k + 1,
                        out->switches[k].need, avail);
    if (out->goal > avail)
        return fail(&p, seen_line[SEEN_GOAL], 1, "goal %d is more than the %ld water particles the level has",
                    out->goal, avail);
    if (avail == 0)
        return fail(&p, map_line, 1, "the level has no water ('w' cells or water spouts, or poison and algae)");
    return 0;
}

char *level_read_file(const char *path, size_t maxlen, size_t *len, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    FILE *f = path ? fopen(path, "rb") : NULL;
    if (!f) {
        if (err)
            snprintf(err, errlen, "%s:0:0: cannot open: %s", path ? path : "(null)", strerror(errno));
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap + 1);
    while (buf) {
        if (n == cap) {
            if (cap > maxlen)
                break;
            cap *= 2;
            char *nb = realloc(buf, cap + 1);
            if (!nb) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = nb;
        }
        size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    int rerr = ferror(f);
    fclose(f);
    if (!buf) {
        if (err)
            snprintf(err, errlen, "%s:0:0: out of memory", path);
        return NULL;
    }
    if (rerr || n > maxlen) {
        if (err && rerr)
            snprintf(err, errlen, "%s:0:0: read error", path);
        else if (err)
            snprintf(err, errlen, "%s:0:0: file is larger than %lu bytes", path, (unsigned long)maxlen);
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

int level_load(const char *path, Level *out, char *err, size_t errlen)
{
    size_t len = 0;
    char *text = level_read_file(path, LEVEL_MAX_FILE, &len, err, errlen);
    if (!text)
        return -1;
    int rc = level_parse(text, len, path, out, err, errlen);
    free(text);
    return rc;
}
