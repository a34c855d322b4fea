/* Dam break: a water column released against a sand pile, with a rock step.
 * Writes PNG frames a person can look at:  build/dam_break [out_dir] [frames]
 * Uses only the public header. */
#include "mpm.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- a minimal PNG writer: stored (uncompressed) deflate blocks ---------------- */

static unsigned long crc_table[256];
static void crc_init(void) {
    for (unsigned n = 0; n < 256; n++) {
        unsigned long c = n;
        for (int k = 0; k < 8; k++) c = (c & 1) ? 0xEDB88320UL ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}
static unsigned long crc(unsigned long c, const unsigned char *b, size_t n) {
    c ^= 0xFFFFFFFFUL;
    for (size_t i = 0; i < n; i++) c = crc_table[(c ^ b[i]) & 0xFF] ^ (c >> 8);
    return c ^ 0xFFFFFFFFUL;
}
static void be32(unsigned char *p, unsigned long v) {
    p[0] = (unsigned char)(v >> 24); p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8); p[3] = (unsigned char)v;
}
static void chunk(FILE *f, const char *type, const unsigned char *data, size_t n) {
    unsigned char h[8];
    be32(h, (unsigned long)n);
    memcpy(h + 4, type, 4);
    fwrite(h, 1, 8, f);
    if (n) fwrite(data, 1, n, f);
    unsigned long c = crc(crc(0, (const unsigned char *)type, 4), data, n);
    be32(h, c);
    fwrite(h, 1, 4, f);
}
static int write_png(const char *path, const unsigned char *rgb, int w, int h) {
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    static const unsigned char sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    fwrite(sig, 1, 8, f);
    unsigned char ihdr[13];
    be32(ihdr, (unsigned long)w);
    be32(ihdr + 4, (unsigned long)h);
    ihdr[8] = 8; ihdr[9] = 2; ihdr[10] = ihdr[11] = ihdr[12] = 0;
    chunk(f, "IHDR", ihdr, 13);
    size_t raw_n = (size_t)h * (3 * (size_t)w + 1), nblocks = (raw_n + 65534) / 65535;
    unsigned char *z = malloc(2 + raw_n + 5 * nblocks + 4), *raw = malloc(raw_n);
    if (!z || !raw) { fclose(f); free(z); free(raw); return -1; }
    for (int y = 0; y < h; y++) {
        raw[(size_t)y * (3 * (size_t)w + 1)] = 0;
        memcpy(raw + (size_t)y * (3 * (size_t)w + 1) + 1, rgb + (size_t)y * 3 * (size_t)w, 3 * (size_t)w);
    }
    size_t o = 0;
    z[o++] = 0x78; z[o++] = 0x01;
    unsigned long a = 1, b = 0;
    for (size_t i = 0; i < raw_n; i++) { a = (a + raw[i]) % 65521; b = (b + a) % 65521; }
    for (size_t p = 0; p < raw_n; p += 65535) {
        size_t n = raw_n - p < 65535 ? raw_n - p : 65535;
        z[o++] = p + n == raw_n;
        z[o++] = (unsigned char)n; z[o++] = (unsigned char)(n >> 8);
        z[o++] = (unsigned char)~n; z[o++] = (unsigned char)(~n >> 8);
        memcpy(z + o, raw + p, n);
        o += n;
    }
    be32(z + o, (b << 16) | a);
    o += 4;
    chunk(f, "IDAT", z, o);
    chunk(f, "IEND", NULL, 0);
    free(z); free(raw);
    return fclose(f);
}

/* ---- the scene -------------------------------------------------------------------- */

#define GW 192
#define GH 108
#define SCALE 4

static void render(mpmWorld *w, unsigned char *img, float *pos, uint8_t *mat, uint8_t *solid, int cap) {
    const int W = GW * SCALE, H = GH * SCALE;
    mpmWorldDef d;
    mpm_world_get_def(w, &d);
    mpm_solid_get_map(w, solid, (size_t)GW * GH);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int cx = x / SCALE, cy = GH - 1 - y / SCALE;
            unsigned char *px = img + 3 * ((size_t)y * W + x);
            int t = solid[cy * GW + cx];
            int sky = 200 + 40 * y / H;
            if (t) {
                int n = ((cx * 7 + cy * 13) ^ (cx * cy)) & 15;
                px[0] = px[1] = px[2] = (unsigned char)(90 + n * 3);
            } else {
                px[0] = (unsigned char)(sky - 60); px[1] = (unsigned char)(sky - 25); px[2] = (unsigned char)sky;
            }
        }
    int n = mpm_particles_get_positions(w, pos, cap);
    mpm_particles_get_materials(w, mat, cap);
    for (int i = 0; i < n; i++) {
        int x = (int)(pos[2 * i] / d.cell_size * SCALE), y = H - 1 - (int)(pos[2 * i + 1] / d.cell_size * SCALE);
        unsigned char c[3];
        if (mat[i] == MPM_WATER) { c[0] = 30; c[1] = 110; c[2] = 230; }
        else { c[0] = 214; c[1] = 180; c[2] = 110; }
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                int X = x + dx, Y = y + dy;
                if (X < 0 || Y < 0 || X >= W || Y >= H) continue;
                memcpy(img + 3 * ((size_t)Y * W + X), c, 3);
            }
    }
}

int main(int argc, char **argv) {
    const char *out = argc > 1 ? argv[1] : "build/dam_break_frames";
    int frames = argc > 2 ? atoi(argv[2]) : 90;
    crc_init();

    mpmWorldDef def = mpm_world_default();
    def.grid_width = GW;
    def.grid_height = GH;
    def.cell_size = 1.0f / 64.0f; /* a 3 m x 1.7 m tank */
    def.capacity = 100000;
    mpmWorld *w = NULL;
    int st = mpm_world_create(&def, &w);
    if (st != MPM_OK) {
        fprintf(stderr, "create: %s\n", mpm_status_string(st));
        return 1;
    }
    const float dx = def.cell_size;
    /* a rock step in the middle of the floor, then the sand pile leaning on it */
    mpm_solid_set_rect(w, 100 * dx, 0, 116 * dx, 14 * dx, 1, MPM_SOLID_ANY);
    int nw = mpm_particles_fill_rect(w, MPM_WATER, dx, dx, 40 * dx, 80 * dx, 4, 0, 0, 1);
    int ns = mpm_particles_fill_rect(w, MPM_SAND, 70 * dx, dx, 100 * dx, 24 * dx, 4, 0, 0, 2);
    if (nw < 0 || ns < 0) {
        fprintf(stderr, "fill: %s\n", mpm_world_last_error(w));
        return 1;
    }
    printf("water %d particles, sand %d particles, grid %dx%d\n", nw, ns, GW, GH);

    int cap = nw + ns;
    float *pos = malloc(sizeof(float) * 2 * (size_t)cap);
    uint8_t *mat = malloc((size_t)cap), *solid = malloc((size_t)GW * GH);
    unsigned char *img = malloc((size_t)3 * GW * SCALE * GH * SCALE);
    char path[512];
    snprintf(path, sizeof path, "mkdir -p '%s'", out);
    if (system(path) != 0) return 1;
    for (int f = 0; f <= frames; f++) {
        if (f % 10 == 0) {
            render(w, img, pos, mat, solid, cap);
            snprintf(path, sizeof path, "%s/frame_%03d.png", out, f);
            write_png(path, img, GW * SCALE, GH * SCALE);
            mpmStats s;
            mpm_world_get_stats(w, &s);
            printf("t=%.2f s  substeps/frame %d  max speed %.2f m/s  -> %s\n", s.time, s.substeps, s.max_speed, path);
        }
        if (f == frames) break;
        int k = mpm_world_step(w, 1.0f / 60.0f);
        if (k < 0) {
            fprintf(stderr, "step: %s\n", mpm_world_last_error(w));
            return 1;
        }
    }
    free(pos); free(mat); free(solid); free(img);
    mpm_world_destroy(w);
    return 0;
}
