/*
 * Screenshot files from a 0xAARRGGBB pixel buffer: PNG through SDL2_image
 * (IMG_SavePNG), BMP through SDL (SDL_SaveBMP) and binary PPM (a header and the
 * raw bytes). Needs no SDL_Init, so headless runs use it too.
 */
#ifndef TAICRO_IMAGE_H
#define TAICRO_IMAGE_H

#include <stdint.h>

/* Write pixels (w*h, row-major from the top, 0xAARRGGBB, alpha ignored) to path;
 * the format follows the extension (.png, .bmp, .ppm; anything else is PNG).
 * Returns 0, or -1 with the reason in SDL_GetError(). */
int image_write(const char *path, const uint32_t *px, int w, int h);

#endif
