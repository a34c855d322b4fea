/* The reference scene of tests/python/test_c_parity.py, built and stepped
 * through libmpm's public C API only. The Python test builds the very same
 * scene through the bindings and compares the raw float32 output byte for byte.
 *
 *   usage: c_scene THREADS STEPS OUT.bin
 *
 * OUT.bin gets positions (N*2 float32) then velocities (N*2 float32); stdout
 * gets "N HASH" (HASH = mpm_world_hash in hex). Keep in sync with build_scene()
 * in test_c_parity.py. */
#include <stdio.h>
#include <stdlib.h>
#include <inttypes.h>
#include "mpm.h"

#define CHECK(call)                                                                   \
    do {                                                                              \
        int rc_ = (call);                                                             \
        if (rc_ < 0) {                                                                \
            fprintf(stderr, "%s failed: %d %s\n", #call, rc_, mpm_world_last_error(w)); \
            return 1;                                                                 \
        }                                                                             \
    } while (0)

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s THREADS STEPS OUT.bin\n", argv[0]);
        return 2;
    }
    int threads = atoi(argv[1]), steps = atoi(argv[2]);
    mpmWorldDef def = mpm_world_default();
    def.grid_width = 64;
    def.grid_height = 48;
    def.cell_size = 1.0f / 64.0f;
    def.capacity = 20000;
    def.threads = threads;
    def.seed = 12345u;
    def.friction = 0.25f;
    mpmWorld *w = NULL;
    if (mpm_world_create(&def, &w) != MPM_OK) {
        fprintf(stderr, "create failed\n");
        return 1;
    }
    /* a rock step, a water column, a sand pile, a flying jelly block */
    CHECK(mpm_solid_set_rect(w, 0.45f, 0.0f, 0.6f, 0.12f, 3, MPM_SOLID_ANY));
    CHECK(mpm_particles_fill_rect(w, MPM_WATER, 0.05f, 0.05f, 0.3f, 0.55f, 4, 0.0f, 0.0f, 7u));
    CHECK(mpm_particles_fill_circle(w, MPM_SAND, 0.8f, 0.15f, 0.1f, 4, 0.0f, 0.0f, 8u));
    CHECK(mpm_particles_fill_rect(w, MPM_JELLY, 0.5f, 0.4f, 0.6f, 0.5f, 6, -0.5f, 0.0f, 9u));
    /* explicit snow particles at exact binary fractions, with velocities */
    float xy[2 * 40], v[2 * 40];
    for (int i = 0; i < 40; i++) {
        xy[2 * i] = (float)(40 + (i % 10)) / 64.0f;
        xy[2 * i + 1] = (float)(36 + i / 10) / 64.0f;
        v[2 * i] = 0.25f;
        v[2 * i + 1] = (float)(i % 3) * 0.5f;
    }
    CHECK(mpm_particles_add(w, MPM_SNOW, 40, xy, v));
    for (int s = 0; s < steps; s++) {
        CHECK(mpm_world_step(w, 1.0f / 240.0f));
        if (s == steps / 2) {
            CHECK(mpm_particles_erase_circle(w, 0.2f, 0.1f, 0.05f, MPM_MASK_ALL));
            CHECK(mpm_particles_convert_rect(w, 0.7f, 0.0f, 1.0f, 0.2f, 1u << MPM_SAND, MPM_SNOW));
        }
    }
    int n = mpm_particles_count(w, MPM_MASK_ALL);
    float *buf = malloc(sizeof(float) * 2 * (size_t)(n > 0 ? n : 1));
    FILE *f = fopen(argv[3], "wb");
    if (!buf || !f) return 1;
    CHECK(mpm_particles_get_positions(w, buf, n));
    fwrite(buf, sizeof(float), 2 * (size_t)n, f);
    CHECK(mpm_particles_get_velocities(w, buf, n));
    fwrite(buf, sizeof(float), 2 * (size_t)n, f);
    fclose(f);
    printf("%d %016" PRIx64 "\n", n, mpm_world_hash(w));
    free(buf);
    mpm_world_destroy(w);
    return 0;
}
