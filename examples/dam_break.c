/* Dam break: a water column released against a sand pile, with a rock step.
 * Writes frames a person can look at:  build/dam_break [out_dir] [frames]
 * (default build/dam_break_frames/frame_NNN.ppm, every 10th of 90 frames). PPM needs
 * no encoder; most image viewers open it, and the project venv's Pillow (installed
 * with matplotlib) makes a PNG:
 *   .venv/bin/python -c "from PIL import Image; Image.open('build/dam_break_frames/frame_090.ppm').save('dam.png')"
 * Uses only the public header. */
#include "mpm.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- binary PPM (P6): a text header, then the RGB bytes as they are ------------ */

static int write_ppm(const char *path, const unsigned char *rgb, int w, int h) {
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    int ok = fprintf(f, "P6\n%d %d\n255\n", w, h) > 0 && fwrite(rgb, 3, (size_t)w * h, f) == (size_t)w * h;
    return fclose(f) == 0 && ok ? 0 : -1;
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
            snprintf(path, sizeof path, "%s/frame_%03d.ppm", out, f);
            if (write_ppm(path, img, GW * SCALE, GH * SCALE) != 0) {
                perror(path);
                return 1;
            }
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
