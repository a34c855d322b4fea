/* PNG / BMP / PPM writers, see image.h. */
#include "image.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

uint32_t image_crc32(const unsigned char *p, size_t n, uint32_t crc)
{
    static uint32_t table[256];
    static int ready = 0;
    if (!ready) {
        for (uint32_t i = 0; i < 256; i++) {
            uint32_t c = i;
            for (int k = 0; k < 8; k++)
                c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            table[i] = c;
        }
        ready = 1;
    }
    crc = ~crc;
    for (size_t i = 0; i < n; i++)
        crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
    return ~crc;
}

uint32_t image_adler32(const unsigned char *p, size_t n)
{
    uint32_t a = 1, b = 0;
    while (n > 0) {
        size_t chunk = n < 5552 ? n : 5552;
        n -= chunk;
        while (chunk--) {
            a += *p++;
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    return (b << 16) | a;
}

/* ---- deflate, fixed Huffman code (RFC 1951 3.2.6) ------------------------------ */

typedef struct Bits {
    unsigned char *out;
    size_t n;
    uint32_t acc;
    int nacc;
} Bits;

static void put_bits(Bits *b, uint32_t v, int n)
{
    b->acc |= v << b->nacc;
    b->nacc += n;
    while (b->nacc >= 8) {
        b->out[b->n++] = (unsigned char)(b->acc & 0xFF);
        b->acc >>= 8;
        b->nacc -= 8;
    }
}

static void put_huff(Bits *b, uint32_t code, int n)
{
    uint32_t r = 0; /* Huffman codes go most significant bit first */
    for (int i = 0; i < n; i++)
        r |= ((code >> i) & 1u) << (n - 1 - i);
    put_bits(b, r, n);
}

static void put_litlen(Bits *b, int v)
{
    if (v < 144)
        put_huff(b, 0x30u + (uint32_t)v, 8);
    else if (v < 256)
        put_huff(b, 0x190u + (uint32_t)(v - 144), 9);
    else if (v < 280)
        put_huff(b, (uint32_t)(v - 256), 7);
    else
        put_huff(b, 0xC0u + (uint32_t)(v - 280), 8);
}

static const int len_base[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
static const int len_extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
static const int dist_base[30] = {1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
                                  193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
static const int dist_extra[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

static void put_match(Bits *b, int len, int dist)
{
    int c = 28;
    while (len_base[c] > len)
        c--;
    put_litlen(b, 257 + c);
    if (len_extra[c])
        put_bits(b, (uint32_t)(len - len_base[c]), len_extra[c]);
    int d = 29;
    while (dist_base[d] > dist)
        d--;
    put_huff(b, (uint32_t)d, 5);
    if (dist_extra[d])
        put_bits(b, (uint32_t)(dist - dist_base[d]), dist_extra[d]);
}

#define HASH_BITS 15
#define WINDOW 32768
#define MAX_CHAIN 24

static uint32_t hash3(const unsigned char *p)
{
    return ((uint32_t)p[0] * 506832829u ^ (uint32_t)p[1] * 2654435761u ^ (uint32_t)p[2] * 40503u) >> (32 - HASH_BITS);
}

unsigned char *image_zlib_compress(const unsigned char *data, size_t n, size_t *len)
{
    size_t cap = n + n / 8 + 64;
    unsigned char *out = malloc(cap);
    int32_t *head = malloc(sizeof(int32_t) << HASH_BITS);
    int32_t *prev = malloc(sizeof(int32_t) * (n ? n : 1));
    if (!out || !head || !prev) {
        free(out);
        free(head);
        free(prev);
        return NULL;
    }
    for (size_t i = 0; i < ((size_t)1 << HASH_BITS); i++)
        head[i] = -1;
    Bits b = {out, 0, 0, 0};
    out[b.n++] = 0x78; /* deflate, 32K window */
    out[b.n++] = 0x01; /* (0x7801 % 31 == 0) */
    put_bits(&b, 1, 1); /* BFINAL */
    put_bits(&b, 1, 2); /* BTYPE = 01, fixed Huffman */
    size_t i = 0;
    while (i < n) {
        int best = 0, bdist = 0;
        if (i + 3 <= n) {
            uint32_t h = hash3(data + i);
            int32_t cand = head[h];
            int chain = MAX_CHAIN;
            size_t maxlen = n - i < 258 ? n - i : 258;
            while (cand >= 0 && (size_t)cand + WINDOW > i && chain-- > 0) {
                const unsigned char *a = data + cand, *c = data + i;
                size_t l = 0;
                while (l < maxlen && a[l] == c[l])
                    l++;
                if ((int)l > best) {
                    best = (int)l;
                    bdist = (int)(i - (size_t)cand);
                    if (l == maxlen)
                        break;
                }
                cand = prev[cand];
            }
        }
        size_t adv = best >= 3 ? (size_t)best : 1;
        if (best >= 3)
            put_match(&b, best, bdist);
        else
            put_litlen(&b, data[i]);
        for (size_t k = 0; k < adv; k++, i++) {
            if (i + 3 <= n) {
                uint32_t h = hash3(data + i);
                prev[i] = head[h];
                head[h] = (int32_t)i;
            }
        }
    }
    put_litlen(&b, 256); /* end of block */
    if (b.nacc > 0)
        put_bits(&b, 0, 8 - b.nacc);
    uint32_t ad = image_adler32(data, n);
    out[b.n++] = (unsigned char)(ad >> 24);
    out[b.n++] = (unsigned char)(ad >> 16);
    out[b.n++] = (unsigned char)(ad >> 8);
    out[b.n++] = (unsigned char)ad;
    free(head);
    free(prev);
    *len = b.n;
    return out;
}

/* ---- PNG ------------------------------------------------------------------------- */

static void be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24);
    p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8);
    p[3] = (unsigned char)v;
}

static int paeth(int a, int b, int c)
{
    int p = a + b - c;
    int pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);
    if (pa <= pb && pa <= pc)
        return a;
    return pb <= pc ? b : c;
}

unsigned char *image_png_encode(const uint32_t *px, int w, int h, size_t *len)
{
    if (w <= 0 || h <= 0 || !px)
        return NULL;
    size_t stride = (size_t)w * 3;
    unsigned char *raw = malloc((stride + 1) * (size_t)h);
    unsigned char *rgb = malloc(stride * 2);
    unsigned char *cand = malloc(stride * 5);
    if (!raw || !rgb || !cand) {
        free(raw);
        free(rgb);
        free(cand);
        return NULL;
    }
    unsigned char *prevrow = rgb, *row = rgb + stride;
    memset(prevrow, 0, stride);
    for (int y = 0; y < h; y++) {
        for (int x = 0; x < w; x++) {
            uint32_t c = px[(size_t)y * w + x];
            row[3 * x] = (unsigned char)(c >> 16);
            row[3 * x + 1] = (unsigned char)(c >> 8);
            row[3 * x + 2] = (unsigned char)c;
        }
        /* try the five filters, keep the one with the smallest sum of |signed bytes| */
        long bestsum = -1;
        int bestf = 0;
        for (int f = 0; f < 5; f++) {
            unsigned char *o = cand + (size_t)f * stride;
            long sum = 0;
            for (size_t i = 0; i < stride; i++) {
                int a = i >= 3 ? row[i - 3] : 0, b = prevrow[i], c = i >= 3 ? prevrow[i - 3] : 0;
                int pred = f == 0 ? 0 : f == 1 ? a : f == 2 ? b : f == 3 ? (a + b) / 2 : paeth(a, b, c);
                unsigned char v = (unsigned char)(row[i] - pred);
                o[i] = v;
                sum += v < 128 ? v : 256 - v;
            }
            if (bestsum < 0 || sum < bestsum) {
                bestsum = sum;
                bestf = f;
            }
        }
        unsigned char *dst = raw + (size_t)y * (stride + 1);
        dst[0] = (unsigned char)bestf;
        memcpy(dst + 1, cand + (size_t)bestf * stride, stride);
        unsigned char *t = prevrow;
        prevrow = row;
        row = t;
    }
    free(rgb);
    free(cand);
    size_t zlen = 0;
    unsigned char *z = image_zlib_compress(raw, (stride + 1) * (size_t)h, &zlen);
    free(raw);
    if (!z)
        return NULL;
    size_t total = 8 + (12 + 13) + (12 + zlen) + 12;
    unsigned char *png = malloc(total);
    if (!png) {
        free(z);
        return NULL;
    }
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    unsigned char *p = png;
    memcpy(p, sig, 8);
    p += 8;
    /* IHDR */
    be32(p, 13);
    memcpy(p + 4, "IHDR", 4);
    be32(p + 8, (uint32_t)w);
    be32(p + 12, (uint32_t)h);
    p[16] = 8; /* bit depth */
    p[17] = 2; /* colour type: RGB */
    p[18] = 0;
    p[19] = 0;
    p[20] = 0;
    be32(p + 21, image_crc32(p + 4, 17, 0));
    p += 25;
    /* IDAT */
    be32(p, (uint32_t)zlen);
    memcpy(p + 4, "IDAT", 4);
    memcpy(p + 8, z, zlen);
    be32(p + 8 + zlen, image_crc32(p + 4, zlen + 4, 0));
    p += 12 + zlen;
    free(z);
    /* IEND */
    be32(p, 0);
    memcpy(p + 4, "IEND", 4);
    be32(p + 8, image_crc32(p + 4, 4, 0));
    p += 12;
    *len = (size_t)(p - png);
    return png;
}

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

static void le32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16);
    p[3] = (unsigned char)(v >> 24);
}

int image_write(const char *path, const uint32_t *px, int w, int h)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    int ok = 1;
    if (ends_with(path, ".ppm")) {
        fprintf(f, "P6\n%d %d\n255\n", w, h);
        for (size_t i = 0; ok && i < (size_t)w * h; i++) {
            unsigned char c[3] = {(unsigned char)(px[i] >> 16), (unsigned char)(px[i] >> 8), (unsigned char)px[i]};
            ok = fwrite(c, 1, 3, f) == 3;
        }
    } else if (ends_with(path, ".bmp")) {
        size_t stride = ((size_t)w * 3 + 3) & ~(size_t)3;
        unsigned char hdr[54] = {'B', 'M'};
        le32(hdr + 2, (uint32_t)(54 + stride * h));
        le32(hdr + 10, 54);
        le32(hdr + 14, 40);
        le32(hdr + 18, (uint32_t)w);
        le32(hdr + 22, (uint32_t)h); /* bottom-up */
        hdr[26] = 1;
        hdr[28] = 24;
        le32(hdr + 34, (uint32_t)(stride * h));
        ok = fwrite(hdr, 1, 54, f) == 54;
        unsigned char *row = calloc(stride, 1);
        ok = ok && row;
        for (int y = h - 1; ok && y >= 0; y--) {
            for (int x = 0; x < w; x++) {
                uint32_t c = px[(size_t)y * w + x];
                row[3 * x] = (unsigned char)c;
                row[3 * x + 1] = (unsigned char)(c >> 8);
                row[3 * x + 2] = (unsigned char)(c >> 16);
            }
            ok = fwrite(row, 1, stride, f) == stride;
        }
        free(row);
    } else {
        size_t len = 0;
        unsigned char *png = image_png_encode(px, w, h, &len);
        ok = png && fwrite(png, 1, len, f) == len;
        free(png);
    }
    if (fclose(f) != 0)
        ok = 0;
    return ok ? 0 : -1;
}
