/* Dig-stroke scripts, see script.h. */
#include "script.h"

#include "level.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

static int sfail(char *err, size_t errlen, const char *file, int line, int col, const char *fmt, ...)
{
    char msg[200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (err && errlen)
        snprintf(err, errlen, "%s:%d:%d: %s", file ? file : "<script>", line, col, msg);
    return -1;
}

static int push(Script *s, ScriptKey k)
{
    if (s->count == s->cap) {
        int nc = s->cap ? s->cap * 2 : 64;
        ScriptKey *nk = realloc(s->keys, (size_t)nc * sizeof *nk);
        if (!nk)
            return -1;
        s->keys = nk;
        s->cap = nc;
    }
    s->keys[s->count++] = k;
    return 0;
}

void script_free(Script *s)
{
    if (!s)
        return;
    free(s->keys);
    s->keys = NULL;
    s->count = s->cap = 0;
}

/* token [a, b) of the line */
static int next_tok(const char *s, size_t n, size_t *pos, size_t *a, size_t *b)
{
    size_t k = *pos;
    while (k < n && (s[k] == ' ' || s[k] == '\t'))
        k++;
    *a = k;
    while (k < n && s[k] != ' ' && s[k] != '\t')
        k++;
    *b = k;
    *pos = k;
    return *b > *a;
}

static int tok_num(const char *s, size_t a, size_t b, double *v)
{
    char buf[48];
    if (b - a >= sizeof buf)
        return -1;
    memcpy(buf, s + a, b - a);
    buf[b - a] = '\0';
    char *end;
    errno = 0;
    *v = strtod(buf, &end);
    if (end == buf || *end || errno == ERANGE || !isfinite(*v))
        return -1;
    return 0;
}

int script_parse(const char *text, size_t len, const char *file, Script *out, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!out || !text)
        return sfail(err, errlen, file, 0, 0, "no script");
    memset(out, 0, sizeof *out);
    int line = 0, last_frame = 0;
    size_t i = 0;
    while (i < len) {
        size_t a0 = i;
        while (i < len && text[i] != '\n')
            i++;
        size_t n = i - a0;
        if (i < len)
            i++;
        line++;
        const char *s = text + a0;
        for (size_t k = 0; k < n; k++) {
            if (s[k] == '#') {
                n = k;
                break;
            }
            unsigned char c = (unsigned char)s[k];
            if (c != '\t' && c != '\r' && (c < 0x20 || c >= 0x7f))
                return sfail(err, errlen, file, line, (int)k + 1, "unexpected byte 0x%02X", c);
        }
        while (n > 0 && (s[n - 1] == '\r' || s[n - 1] == ' ' || s[n - 1] == '\t'))
            n--;
        size_t pos = 0, a, b;
        if (!next_tok(s, n, &pos, &a, &b))
            continue;
        double f;
        if (tok_num(s, a, b, &f) || f != floor(f) || f < 0 || f > 1e7)
            return sfail(err, errlen, file, line, (int)a + 1, "expected a frame number (0 .. 10000000), got '%.*s'",
                         (int)(b - a > 20 ? 20 : b - a), s + a);
        if ((int)f < last_frame)
            return sfail(err, errlen, file, line, (int)a + 1, "frame %d comes before the previous frame %d",
                         (int)f, last_frame);
        last_frame = (int)f;
        ScriptKey k = {(int)f, 0, 0, 0};
        if (!next_tok(s, n, &pos, &a, &b))
            return sfail(err, errlen, file, line, (int)b + 1, "expected 'X Y' or 'up' after the frame");
        if (b - a == 2 && memcmp(s + a, "up", 2) == 0) {
            k.up = 1;
        } else {
            double x, y;
            if (tok_num(s, a, b, &x) || x < 0 || x > LEVEL_W)
                return sfail(err, errlen, file, line, (int)a + 1, "x must be a number in [0, %d], got '%.*s'",
                             LEVEL_W, (int)(b - a > 20 ? 20 : b - a), s + a);
            if (!next_tok(s, n, &pos, &a, &b))
                return sfail(err, errlen, file, line, (int)b + 1, "expected Y after X");
            if (tok_num(s, a, b, &y) || y < 0 || y > LEVEL_H)
                return sfail(err, errlen, file, line, (int)a + 1, "y must be a number in [0, %d], got '%.*s'",
                             LEVEL_H, (int)(b - a > 20 ? 20 : b - a), s + a);
            k.x = (float)x;
            k.y = (float)y;
        }
        if (next_tok(s, n, &pos, &a, &b))
            return sfail(err, errlen, file, line, (int)a + 1, "unexpected '%.*s' at the end of the line",
                         (int)(b - a > 20 ? 20 : b - a), s + a);
        if (push(out, k))
            return sfail(err, errlen, file, line, 1, "out of memory");
    }
    return 0;
}

int script_load(const char *path, Script *out, char *err, size_t errlen)
{
    size_t len = 0;
    memset(out, 0, sizeof *out);
    char *text = level_read_file(path, 16u << 20, &len, err, errlen);
    if (!text)
        return -1;
    int rc = script_parse(text, len, path, out, err, errlen);
    free(text);
    return rc;
}

int script_last_frame(const Script *s)
{
    return s->count ? s->keys[s->count - 1].frame : -1;
}

/* Position along stroke keys [i0, i1] at time t (keys[i0].frame <= t). */
static void stroke_pos(const Script *s, int i0, int i1, double t, float *x, float *y)
{
    const ScriptKey *k = s->keys;
    int j = i0;
    while (j < i1 && k[j + 1].frame <= t)
        j++;
    if (j == i1 || k[j + 1].frame == k[j].frame) {
        *x = k[j].x;
        *y = k[j].y;
        return;
    }
    double a = (t - k[j].frame) / (double)(k[j + 1].frame - k[j].frame);
    *x = (float)(k[j].x + a * (k[j + 1].x - k[j].x));
    *y = (float)(k[j].y + a * (k[j + 1].y - k[j].y));
}

int script_frame(const Script *s, int frame, ScriptDigFn dig, void *user, float *bx, float *by)
{
    const ScriptKey *k = s->keys;
    int down = 0;
    int i = 0;
    while (i < s->count) {
        if (k[i].up) {
            i++;
            continue;
        }
        int i0 = i, i1 = i;
        while (i1 + 1 < s->count && !k[i1 + 1].up)
            i1++;
        int up_frame = (i1 + 1 < s->count) ? k[i1 + 1].frame : k[i1].frame;
        i = i1 + 1;
        int f0 = k[i0].frame;
        if (frame < f0)
            break; /* later strokes start later still */
        if (frame > up_frame)
            continue;
        down = 1;
        float px, py;
        if (frame == f0) {
            px = k[i0].x;
            py = k[i0].y;
            int j = i0 + 1, any = 0;
            for (; j <= i1 && k[j].frame == f0; j++) {
                if (dig)
                    dig(user, px, py, k[j].x, k[j].y);
                px = k[j].x;
                py = k[j].y;
                any = 1;
            }
            if (!any && dig)
                dig(user, px, py, px, py);
        } else {
            stroke_pos(s, i0, i1, frame - 1, &px, &py);
            int any = 0;
            for (int j = i0; j <= i1; j++) {
                if (k[j].frame > frame - 1 && k[j].frame <= frame) {
                    if (k[j].x != px || k[j].y != py) {
                        if (dig)
                            dig(user, px, py, k[j].x, k[j].y);
                        any = 1;
                    }
                    px = k[j].x;
                    py = k[j].y;
                }
            }
            float ex, ey;
            stroke_pos(s, i0, i1, frame, &ex, &ey);
            if (ex != px || ey != py || !any) {
                if (dig)
                    dig(user, px, py, ex, ey);
            }
            px = ex;
            py = ey;
        }
        if (bx)
            *bx = px;
        if (by)
            *by = py;
    }
    return down;
}

/* ---- recorder ----------------------------------------------------------------- */

int script_recorder_open(ScriptRecorder *r, const char *path, const char *level_name)
{
    memset(r, 0, sizeof *r);
    r->f = fopen(path, "w");
    if (!r->f)
        return -1;
    fprintf(r->f, "# taicro dig-stroke recording%s%s\n# frame x y | frame up (level cells, y down)\n",
            level_name ? " of " : "", level_name ? level_name : "");
    r->last_frame = -1;
    return 0;
}

void script_recorder_point(ScriptRecorder *r, int frame, float x, float y)
{
    if (!r->f)
        return;
    /* The brush rested at the last point since last_frame: pin it there on the
     * frame before this motion, so a replay does not spread the motion over the
     * frames it stood still. */
    if (r->down && r->last_frame < frame - 1)
        fprintf(r->f, "%d %.3f %.3f\n", frame - 1, r->last_x, r->last_y);
    fprintf(r->f, "%d %.3f %.3f\n", frame, x, y);
    r->down = 1;
    r->last_frame = frame;
    r->last_x = x;
    r->last_y = y;
}

void script_recorder_up(ScriptRecorder *r, int frame)
{
    if (!r->f || !r->down)
        return;
    fprintf(r->f, "%d up\n", frame);
    r->down = 0;
    r->last_frame = frame;
    fflush(r->f);
}

void script_recorder_close(ScriptRecorder *r)
{
    if (r->f)
        fclose(r->f);
    r->f = NULL;
}
