/* TaiCro's sound output through SDL, see audio.h. */
#define _POSIX_C_SOURCE 200809L
#include "audio.h"

#include <SDL.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* ALSA's library prints its own lines on stderr when it finds no sound card
 * ("ALSA lib confmisc.c:855:(parse_card) cannot find card '0'" and seven
 * more). SDL reports the failure too (SDL_GetError), so while SDL looks for a
 * device stderr goes to /dev/null and the game prints one line of its own. */
static int hush_stderr(void)
{
    fflush(stderr);
    int saved = dup(2);
    int null = open("/dev/null", O_WRONLY);
    if (saved >= 0 && null >= 0)
        dup2(null, 2);
    if (null >= 0)
        close(null);
    return saved;
}

static void restore_stderr(int saved)
{
    if (saved < 0)
        return;
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
}

static void callback(void *user, Uint8 *stream, int len)
{
    Audio *a = user;
    sfx_mix(&a->mixer, (int16_t *)(void *)stream, len / (int)sizeof(int16_t));
}

int audio_open(Audio *a)
{
    memset(a, 0, sizeof *a);
    if (!SDL_WasInit(SDL_INIT_AUDIO)) {
        int saved = hush_stderr();
        int rc = SDL_InitSubSystem(SDL_INIT_AUDIO);
        restore_stderr(saved);
        if (rc != 0) {
            snprintf(a->status, sizeof a->status, "audio: none (%s); playing silently", SDL_GetError());
            return 0;
        }
        a->own_subsystem = 1;
    }
    if (sfx_bank_make(&a->bank) != 0) {
        snprintf(a->status, sizeof a->status, "audio: out of memory for the sounds; playing silently");
        audio_close(a);
        return 0;
    }
    sfx_mixer_init(&a->mixer, &a->bank);
    SDL_AudioSpec want, have;
    SDL_zero(want);
    want.freq = SFX_RATE;
    want.format = AUDIO_S16SYS;
    want.channels = 1;
    want.samples = 512; /* 23 ms: sounds follow the picture closely */
    want.callback = callback;
    want.userdata = a;
    int saved = hush_stderr();
    SDL_AudioDeviceID dev = SDL_OpenAudioDevice(NULL, 0, &want, &have, 0);
    restore_stderr(saved);
    if (dev == 0) {
        snprintf(a->status, sizeof a->status, "audio: no output device (%s); playing silently", SDL_GetError());
        audio_close(a);
        return 0;
    }
    a->device = dev;
    a->open = 1;
    snprintf(a->status, sizeof a->status, "audio: %d Hz mono on the %s driver", have.freq,
             SDL_GetCurrentAudioDriver() ? SDL_GetCurrentAudioDriver() : "?");
    SDL_PauseAudioDevice(dev, 0);
    return 1;
}

void audio_close(Audio *a)
{
    if (a->open)
        SDL_CloseAudioDevice(a->device);
    a->open = 0;
    if (a->own_subsystem)
        SDL_QuitSubSystem(SDL_INIT_AUDIO);
    a->own_subsystem = 0;
    sfx_bank_free(&a->bank);
}

void audio_play(Audio *a, SfxId id, float gain)
{
    if (!a->open)
        return;
    SDL_LockAudioDevice(a->device);
    sfx_play(&a->mixer, id, gain);
    SDL_UnlockAudioDevice(a->device);
}

void audio_loop(Audio *a, SfxLoop loop, float target)
{
    if (!a->open)
        return;
    SDL_LockAudioDevice(a->device);
    sfx_loop(&a->mixer, loop, target);
    SDL_UnlockAudioDevice(a->device);
}

void audio_settings(Audio *a, int volume, int muted)
{
    if (!a->open)
        return;
    SDL_LockAudioDevice(a->device);
    float v = volume / 10.0f;
    a->mixer.volume = v * v; /* the ear hears loudness roughly as the square */
    a->mixer.muted = muted;
    SDL_UnlockAudioDevice(a->device);
}
