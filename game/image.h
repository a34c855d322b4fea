/*
 * Image files from a 0xAARRGGBB pixel buffer, without any library: PNG (our own
 * deflate with LZ77 and the fixed Huffman code, plus per-row PNG filters), BMP
 * and binary PPM. No SDL.
 */
#ifndef TAICRO_IMAGE_H
#define TAICRO_IMAGE_H

#include <stddef.h>
#include <stdint.h>

/* Write pixels (w*h, row-major from the top, 0xAARRGGBB, alpha ignored) to path;
 * the format follows the extension (.png, .bmp, .ppm; anything else is PNG).
 * Returns 0 or -1 (errno set by stdio). */
int image_write(const char *path, const uint32_t *px, int w, int h);

/* Encode as a PNG in memory: returns a malloc'd buffer, *len its size, or NULL. */
unsigned char *image_png_encode(const uint32_t *px, int w, int h, size_t *len);

/* zlib stream (RFC 1950) of data, compressed with fixed-Huffman deflate. */
unsigned char *image_zlib_compress(const unsigned char *data, size_t n, size_t *len);

uint32_t image_crc32(const unsigned char *p, size_t n, uint32_t crc);
uint32_t image_adler32(const unsigned char *p, size_t n);

#endif
