/*
 * TaiCro's screenshot writer (image.c): a test pattern written as PNG
 * (SDL2_image) and BMP (SDL) must read back pixel for pixel with IMG_Load and
 * SDL_LoadBMP; the PPM must have its exact size; an unwritable path must fail.
 * No SDL_Init, as in a headless run. Usage: taicro_image_test [tmpdir]
 */
#include <SDL.h>
#include <SDL_image.h>
#include <stdio.h>
#include <stdlib.h>

#include "image.h"

static int failures = 0;

static void check(int ok, const char *what, const char *path)
{
    if (!ok) {
        failures++;
        printf("FAIL %s (%s): %s\n", what, path, SDL_GetError());
    }
}

/* 1 if the surface s (freed here) holds exactly the pixels px, alpha ignored */
static int same_pixels(SDL_Surface *s, const uint32_t *px, int w, int h)
{
    SDL_Surface *c = s ? SDL_ConvertSurfaceFormat(s, SDL_PIXELFORMAT_ARGB8888, 0) : NULL;
    int same = c && c->w == w && c->h == h;
    for (int y = 0; same && y < h; y++) {
        const uint32_t *row = (const uint32_t *)((const unsigned char *)c->pixels + (size_t)y * (size_t)c->pitch);
        for (int x = 0; x < w; x++)
            if ((row[x] & 0xFFFFFFu) != (px[(size_t)y * w + x] & 0xFFFFFFu))
                same = 0;
    }
    SDL_FreeSurface(c);
    SDL_FreeSurface(s);
    return same;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "/tmp";
    int w = 123, h = 77; /* odd sizes: BMP rows are padded */
    uint32_t *px = malloc(sizeof(uint32_t) * (size_t)w * h);
    unsigned s = 7;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            s = s * 1103515245u + 12345u;
            /* flat areas, gradients and noise; the alpha byte varies and must be ignored */
            uint32_t c = x < 40 ? 0xFF336699u : x < 80 ? (0xFF000000u | (uint32_t)(x * 2) << 16 | (uint32_t)(y * 3) << 8) : (s >> 8);
            px[(size_t)y * w + x] = c;
        }
    char path[512];
    snprintf(path, sizeof path, "%s/taicro-image-test.png", dir);
    check(image_write(path, px, w, h) == 0, "write PNG", path);
    check(same_pixels(IMG_Load(path), px, w, h), "PNG reads back the same pixels", path);
    remove(path);
    snprintf(path, sizeof path, "%s/taicro-image-test.bmp", dir);
    check(image_write(path, px, w, h) == 0, "write BMP", path);
    check(same_pixels(SDL_LoadBMP(path), px, w, h), "BMP reads back the same pixels", path);
    remove(path);
    snprintf(path, sizeof path, "%s/taicro-image-test.ppm", dir);
    check(image_write(path, px, w, h) == 0, "write PPM", path);
    FILE *f = fopen(path, "rb");
    long size = -1;
    if (f && fseek(f, 0, SEEK_END) == 0)
        size = ftell(f);
    if (f)
        fclose(f);
    check(size == (long)sizeof "P6\n123 77\n255\n" - 1 + 3L * w * h, "PPM size", path);
    remove(path);
    check(image_write("/nonexistent/dir/x.png", px, w, h) == -1, "unwritable path fails", "/nonexistent/dir/x.png");
    free(px);
    IMG_Quit();
    SDL_Quit();
    printf("image tests: %s\n", failures ? "FAILED" : "passed");
    return failures ? 1 : 0;
}
