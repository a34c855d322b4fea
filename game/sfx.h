/*
 * TaiCro's sounds: synthesised at start-up (no sound files) and mixed in
 * software. No SDL here, so the synthesis and the mixer are unit-tested on their
 * own (game/test_units.c); game/audio.c plays the mix through an SDL audio
 * device.
 *
 * One-shot sounds (SFX_DIG ... SFX_CLICK) play on one of SFX_VOICES voices;
 * the two loops (water running, water entering the pipe) play all the time at
 * a gain the game sets every frame, and the mixer eases each loop's gain
 * towards its target so that changes do not click.
 */
#ifndef TAICRO_SFX_H
#define TAICRO_SFX_H

#include <stdint.h>

#define SFX_RATE 22050 /* samples per second, mono */
#define SFX_VOICES 8

typedef enum {
    SFX_DIG = 0, /* a crunch of dirt or sand */
    SFX_SQUEAK,  /* a duck collected */
    SFX_WIN,     /* the bath is full */
    SFX_LOSE,    /* not enough water left */
    SFX_POISON,  /* poison in the pipe or on a duck */
    SFX_CLICK,   /* a button or menu choice */
    SFX_GATE,    /* a gate opens */
    SFX_COUNT
} SfxId;

typedef enum {
    SFX_LOOP_WATER = 0, /* water on the move */
    SFX_LOOP_PIPE,      /* water going down the pipe */
    SFX_LOOP_COUNT
} SfxLoop;

typedef struct SfxSound {
    float *s; /* samples in [-1, 1] */
    int n;
} SfxSound;

typedef struct SfxBank {
    SfxSound sound[SFX_COUNT];
    SfxSound loop[SFX_LOOP_COUNT]; /* seamless loops */
} SfxBank;

/* Synthesise every sound at SFX_RATE. Returns 0, or -1 (out of memory; the
 * bank is then empty). Deterministic: the same samples every time. */
int sfx_bank_make(SfxBank *b);
void sfx_bank_free(SfxBank *b);

typedef struct SfxVoice {
    int id;     /* SfxId, or -1 when free */
    int pos;    /* next sample */
    float gain;
    unsigned age;
} SfxVoice;

typedef struct SfxMixer {
    const SfxBank *bank;
    SfxVoice voice[SFX_VOICES];
    float loop_gain[SFX_LOOP_COUNT], loop_target[SFX_LOOP_COUNT];
    int loop_pos[SFX_LOOP_COUNT];
    float volume; /* 0..1, applied to the whole mix */
    int muted;
    unsigned started;
} SfxMixer;

void sfx_mixer_init(SfxMixer *m, const SfxBank *bank);
/* Start a one-shot sound at gain (0..1); with every voice busy, the oldest
 * one is replaced. */
void sfx_play(SfxMixer *m, SfxId id, float gain);
/* Set the gain (0..1) a loop eases towards. */
void sfx_loop(SfxMixer *m, SfxLoop loop, float target);
/* Mix n samples into out (16-bit signed, mono), clipped to the 16-bit range. */
void sfx_mix(SfxMixer *m, int16_t *out, int n);
/* Voices playing now. */
int sfx_active(const SfxMixer *m);

#endif
