/* TaiCro's synthesised sounds and their mixer, see sfx.h. */
#include "sfx.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265f

typedef struct Noise {
    uint32_t s;
} Noise;

static float noise(Noise *g) /* white, in [-1, 1] */
{
    uint32_t x = g->s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    g->s = x;
    return (float)(x >> 8) * (2.0f / 16777216.0f) - 1.0f;
}

static int alloc_sound(SfxSound *d, float seconds)
{
    d->n = (int)(seconds * SFX_RATE);
    d->s = calloc((size_t)d->n, sizeof(float));
    return d->s ? 0 : -1;
}

/* Scale to a peak of `peak`. */
static void normalise(SfxSound *d, float peak)
{
    float m = 0;
    for (int i = 0; i < d->n; i++)
        if (fabsf(d->s[i]) > m)
            m = fabsf(d->s[i]);
    if (m > 0)
        for (int i = 0; i < d->n; i++)
            d->s[i] *= peak / m;
}

/* Short fades at both ends, so that no sound starts or stops with a click. */
static void fade_ends(SfxSound *d, float seconds)
{
    int k = (int)(seconds * SFX_RATE);
    if (k * 2 > d->n)
        k = d->n / 2;
    for (int i = 0; i < k; i++) {
        float g = (float)i / k;
        d->s[i] *= g;
        d->s[d->n - 1 - i] *= g;
    }
}

/* A crunch: low-passed noise with a fast decay over a short low thump. */
static int make_dig(SfxSound *d)
{
    if (alloc_sound(d, 0.10f))
        return -1;
    Noise g = {0x1234567u};
    float lp = 0;
    for (int i = 0; i < d->n; i++) {
        float t = (float)i / SFX_RATE;
        lp += 0.35f * (noise(&g) - lp);
        float grit = lp * expf(-t * 38.0f) * (0.6f + 0.4f * (noise(&g) > 0.6f));
        float thump = sinf(2 * PI * (95.0f - 200.0f * t) * t) * expf(-t * 30.0f);
        d->s[i] = 0.8f * grit + 0.5f * thump;
    }
    normalise(d, 0.7f);
    fade_ends(d, 0.002f);
    return 0;
}

/* A rubber duck: two rising chirps with a little vibrato. */
static int make_squeak(SfxSound *d)
{
    if (alloc_sound(d, 0.26f))
        return -1;
    float ph = 0;
    for (int i = 0; i < d->n; i++) {
        float t = (float)i / SFX_RATE;
        int second = t >= 0.11f;
        float u = second ? t - 0.11f : t;
        float len = second ? 0.15f : 0.10f;
        float f = (second ? 1500.0f : 1300.0f) + 900.0f * (u / len) + 40.0f * sinf(2 * PI * 28.0f * t);
        ph += 2 * PI * f / SFX_RATE;
        float env = sinf(PI * fminf(u / len, 1.0f));
        d->s[i] = env * (0.75f * sinf(ph) + 0.25f * sinf(2 * ph));
    }
    normalise(d, 0.6f);
    fade_ends(d, 0.003f);
    return 0;
}

/* Notes one after another: freq[k] for dur[k] seconds, a soft square-ish
 * tone (odd harmonics), each note with its own attack and decay. */
static int make_tune(SfxSound *d, const float *freq, const float *dur, int notes, float bright)
{
    float total = 0;
    for (int k = 0; k < notes; k++)
        total += dur[k];
    if (alloc_sound(d, total + 0.05f))
        return -1;
    int at = 0;
    for (int k = 0; k < notes; k++) {
        int len = (int)(dur[k] * SFX_RATE);
        for (int i = 0; i < len + SFX_RATE / 20 && at + i < d->n; i++) {
            float t = (float)i / SFX_RATE;
            float ph = 2 * PI * freq[k] * t;
            float env = fminf(t / 0.01f, 1.0f) * expf(-t * (k == notes - 1 ? 3.5f : 9.0f));
            if (i >= len && k < notes - 1)
                env *= 1.0f - (float)(i - len) / (SFX_RATE / 20); /* overlap into the next note */
            d->s[at + i] += env * (sinf(ph) + bright * sinf(3 * ph) / 3 + bright * sinf(5 * ph) / 5);
        }
        at += len;
    }
    normalise(d, 0.65f);
    fade_ends(d, 0.004f);
    return 0;
}

/* Poison: two detuned buzzing saws sliding down, with a wobble. */
static int make_poison(SfxSound *d)
{
    if (alloc_sound(d, 0.7f))
        return -1;
    float p1 = 0, p2 = 0, lp = 0;
    for (int i = 0; i < d->n; i++) {
        float t = (float)i / SFX_RATE;
        float f = 180.0f - 90.0f * t;
        p1 += f / SFX_RATE;
        p2 += f * 1.06f / SFX_RATE;
        p1 -= floorf(p1);
        p2 -= floorf(p2);
        float saw = (2 * p1 - 1) + (2 * p2 - 1);
        lp += 0.25f * (saw - lp);
        float env = fminf(t / 0.02f, 1.0f) * (1.0f - t / 0.7f) * (0.7f + 0.3f * sinf(2 * PI * 9.0f * t));
        d->s[i] = lp * env;
    }
    normalise(d, 0.6f);
    fade_ends(d, 0.004f);
    return 0;
}

static int make_click(SfxSound *d)
{
    if (alloc_sound(d, 0.04f))
        return -1;
    for (int i = 0; i < d->n; i++) {
        float t = (float)i / SFX_RATE;
        d->s[i] = sinf(2 * PI * 1800.0f * t) * expf(-t * 120.0f);
    }
    normalise(d, 0.4f);
    fade_ends(d, 0.001f);
    return 0;
}

/* A gate: a metal clank (inharmonic partials with fast decays) and a rumble
 * as it slides away. */
static int make_gate(SfxSound *d)
{
    if (alloc_sound(d, 0.6f))
        return -1;
    static const float f[] = {220.0f, 347.0f, 523.0f, 811.0f};
    Noise g = {0xFEEDu};
    float lp = 0;
    for (int i = 0; i < d->n; i++) {
        float t = (float)i / SFX_RATE, y = 0;
        for (int k = 0; k < 4; k++)
            y += sinf(2 * PI * f[k] * t) * expf(-t * (8.0f + 6.0f * k)) / (1 + k);
        lp += 0.03f * (noise(&g) - lp);
        y += 2.0f * lp * sinf(PI * t / 0.6f);
        d->s[i] = y;
    }
    normalise(d, 0.6f);
    fade_ends(d, 0.003f);
    return 0;
}

/* A seamless loop of running water: brown-ish noise with bubbles (short blips
 * of rising pitch) between lo and hi Hz, `per_s` of them per second. The last
 * tenth of a second is cross-faded into the start. */
static int make_water_loop(SfxSound *d, float seconds, float lo, float hi, float per_s, float rush, uint32_t seed)
{
    int n = (int)(seconds * SFX_RATE), x = SFX_RATE / 10;
    float *tmp = calloc((size_t)(n + x), sizeof(float));
    if (!tmp)
        return -1;
    Noise g = {seed};
    float lp = 0, lp2 = 0;
    for (int i = 0; i < n + x; i++) {
        lp += 0.08f * (noise(&g) - lp);
        lp2 += 0.3f * (lp - lp2);
        tmp[i] = rush * lp2 * 3.0f;
    }
    int bubbles = (int)(per_s * seconds);
    for (int b = 0; b < bubbles; b++) {
        float u = (noise(&g) + 1) * 0.5f, v = (noise(&g) + 1) * 0.5f;
        int start = (int)(u * n);
        float f0 = lo + (hi - lo) * v, len = 0.02f + 0.05f * (1 - v);
        int m = (int)(len * SFX_RATE);
        float ph = 0, amp = 0.3f + 0.4f * (noise(&g) + 1) * 0.5f;
        for (int i = 0; i < m && start + i < n + x; i++) {
            float t = (float)i / SFX_RATE;
            ph += 2 * PI * f0 * (1.0f + 1.5f * t / len) / SFX_RATE;
            tmp[start + i] += amp * sinf(ph) * sinf(PI * t / len);
        }
    }
    d->n = n;
    d->s = malloc(sizeof(float) * (size_t)n);
    if (!d->s) {
        free(tmp);
        return -1;
    }
    memcpy(d->s, tmp, sizeof(float) * (size_t)n);
    for (int i = 0; i < x; i++) {
        float w = (float)i / x;
        d->s[i] = d->s[i] * w + tmp[n + i] * (1 - w);
    }
    free(tmp);
    normalise(d, 0.5f);
    return 0;
}

int sfx_bank_make(SfxBank *b)
{
    memset(b, 0, sizeof *b);
    static const float win_f[] = {523.25f, 659.25f, 783.99f, 1046.5f, 1318.5f};
    static const float win_d[] = {0.11f, 0.11f, 0.11f, 0.14f, 0.5f};
    static const float lose_f[] = {392.0f, 369.99f, 349.23f, 293.66f};
    static const float lose_d[] = {0.2f, 0.2f, 0.2f, 0.6f};
    int rc = 0;
    rc |= make_dig(&b->sound[SFX_DIG]);
    rc |= make_squeak(&b->sound[SFX_SQUEAK]);
    rc |= make_tune(&b->sound[SFX_WIN], win_f, win_d, 5, 0.6f);
    rc |= make_tune(&b->sound[SFX_LOSE], lose_f, lose_d, 4, 0.25f);
    rc |= make_poison(&b->sound[SFX_POISON]);
    rc |= make_click(&b->sound[SFX_CLICK]);
    rc |= make_gate(&b->sound[SFX_GATE]);
    rc |= make_water_loop(&b->loop[SFX_LOOP_WATER], 1.6f, 500.0f, 1400.0f, 14.0f, 0.25f, 0xBADC0DEu);
    rc |= make_water_loop(&b->loop[SFX_LOOP_PIPE], 1.2f, 140.0f, 420.0f, 22.0f, 0.5f, 0xC0FFEEu);
    if (rc) {
        sfx_bank_free(b);
        return -1;
    }
    return 0;
}

void sfx_bank_free(SfxBank *b)
{
    for (int i = 0; i < SFX_COUNT; i++)
        free(b->sound[i].s);
    for (int i = 0; i < SFX_LOOP_COUNT; i++)
        free(b->loop[i].s);
    memset(b, 0, sizeof *b);
}

/* ---- the mixer ------------------------------------------------------------------------- */

void sfx_mixer_init(SfxMixer *m, const SfxBank *bank)
{
    memset(m, 0, sizeof *m);
    m->bank = bank;
    m->volume = 1.0f;
    for (int i = 0; i < SFX_VOICES; i++)
        m->voice[i].id = -1;
}

void sfx_play(SfxMixer *m, SfxId id, float gain)
{
    if ((int)id < 0 || id >= SFX_COUNT || !m->bank || !m->bank->sound[id].s)
        return;
    int pick = -1;
    for (int i = 0; i < SFX_VOICES; i++)
        if (m->voice[i].id < 0) {
            pick = i;
            break;
        }
    if (pick < 0) { /* all busy: the oldest gives way */
        pick = 0;
        for (int i = 1; i < SFX_VOICES; i++)
            if (m->voice[i].age < m->voice[pick].age)
                pick = i;
    }
    m->voice[pick].id = id;
    m->voice[pick].pos = 0;
    m->voice[pick].gain = gain < 0 ? 0 : gain > 1 ? 1 : gain;
    m->voice[pick].age = ++m->started;
}

void sfx_loop(SfxMixer *m, SfxLoop loop, float target)
{
    if ((int)loop < 0 || loop >= SFX_LOOP_COUNT)
        return;
    m->loop_target[loop] = target < 0 ? 0 : target > 1 ? 1 : target;
}

int sfx_active(const SfxMixer *m)
{
    int n = 0;
    for (int i = 0; i < SFX_VOICES; i++)
        n += m->voice[i].id >= 0;
    return n;
}

void sfx_mix(SfxMixer *m, int16_t *out, int n)
{
    /* loops ease towards their targets over about 50 ms */
    const float ease = 1.0f / (0.05f * SFX_RATE);
    float master = m->muted ? 0.0f : m->volume;
    for (int i = 0; i < n; i++) {
        float acc = 0;
        for (int v = 0; v < SFX_VOICES; v++) {
            SfxVoice *vo = &m->voice[v];
            if (vo->id < 0)
                continue;
            const SfxSound *s = &m->bank->sound[vo->id];
            acc += s->s[vo->pos] * vo->gain;
            if (++vo->pos >= s->n)
                vo->id = -1;
        }
        for (int l = 0; l < SFX_LOOP_COUNT; l++) {
            float d = m->loop_target[l] - m->loop_gain[l];
            m->loop_gain[l] += d > ease ? ease : d < -ease ? -ease : d;
            const SfxSound *s = &m->bank->loop[l];
            if (!s->s)
                continue;
            if (m->loop_gain[l] > 0)
                acc += s->s[m->loop_pos[l]] * m->loop_gain[l];
            if (++m->loop_pos[l] >= s->n)
                m->loop_pos[l] = 0;
        }
        float y = acc * master;
        /* soft limit above 0.8, hard clip at 1 */
        if (y > 0.8f)
            y = 0.8f + 0.2f * tanhf((y - 0.8f) / 0.2f);
        else if (y < -0.8f)
            y = -0.8f - 0.2f * tanhf((-y - 0.8f) / 0.2f);
        if (y > 1.0f) y = 1.0f;
        if (y < -1.0f) y = -1.0f;
        out[i] = (int16_t)lrintf(y * 32767.0f);
    }
}
