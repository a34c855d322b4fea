/*
 * TaiCro's sound output: the mix of sfx.c played through an SDL audio device.
 * audio_open never fails the game: with no audio device (or SDL's audio not
 * working) it leaves the Audio closed and every call below does nothing, so
 * the game plays silently. Headless runs and --no-audio never call it, so they
 * open no device.
 */
#ifndef TAICRO_AUDIO_H
#define TAICRO_AUDIO_H

#include "sfx.h"

typedef struct Audio {
    int open;          /* a device is playing */
    unsigned device;   /* SDL_AudioDeviceID */
    int own_subsystem; /* audio_open initialised SDL's audio subsystem */
    SfxBank bank;
    SfxMixer mixer;
    char status[160];  /* what happened, for the log: "audio: ..." */
} Audio;

/* Synthesise the sounds and open the default output device. Returns 1 if a
 * device is open, 0 if the game goes on silently (status says why). */
int audio_open(Audio *a);
void audio_close(Audio *a);
void audio_play(Audio *a, SfxId id, float gain);
void audio_loop(Audio *a, SfxLoop loop, float target);
/* volume 0..10, muted 0/1 */
void audio_settings(Audio *a, int volume, int muted);

#endif
