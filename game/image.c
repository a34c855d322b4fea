/* PNG / BMP / PPM screenshots, see image.h. */
#include "image.h"

#include <SDL.h>
#include <SDL_image.h>
#include <errno.h>
#include <stdio.h>
#include <string.h>

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    if (a < b)
        return 0;
    for (size_t i = 0; i < b; i++) {
        char c = s[a - b + i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != suf[i])
            return 0;
    }
    return 1;
}

static int write_ppm(const char *path, const uint32_t *px, int w, int h)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return SDL_SetError("%s: %s", path, strerror(errno));
    int ok = fprintf(f, "P6\n%d %d\n255\n", w, h) > 0;
    for (size_t i = 0; ok && i < (size_t)w * h; i++) {
        unsigned char c[3] = {(unsigned char)(px[i] >> 16), (unsigned char)(px[i] >> 8), (unsigned char)px[i]};
        ok = fwrite(c, 1, 3, f) == 3;
    }
    if (fclose(f) != 0)
        ok = 0;
    return ok ? 0 : SDL_SetError("%s: %s", path, strerror(errno));
}

int image_write(const char *path, const uint32_t *px, int w, int h)
{
    if (ends_with(path, ".ppm"))
        return write_ppm(path, px, w, h);
    /* RGB888 is 0x00RRGGBB in 32 bits: the alpha byte is ignored, so the PNG is RGB */
    SDL_Surface *s = SDL_CreateRGBSurfaceWithFormatFrom((void *)px, w, h, 32, 4 * w, SDL_PIXELFORMAT_RGB888);
    if (!s)
        return -1;
    int rc = ends_with(path, ".bmp") ? SDL_SaveBMP(s, path) : IMG_SavePNG(s, path);
    SDL_FreeSurface(s);
    return rc == 0 ? 0 : -1;
}
