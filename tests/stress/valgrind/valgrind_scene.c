/* A small representative libmpm program for valgrind memcheck (make valgrind):
 * every public call, good and bad arguments, a few steps of all four materials
 * with solids and edits, then teardown. Exit 0 if every call behaved. */
#include "mpm.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define CHECK(c) do { if (!(c)) { fprintf(stderr, "valgrind_scene: %s failed (line %d)\n", #c, __LINE__); return 1; } } while (0)

int main(void) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = 48;
    d.cell_size = 1.0f / 48.0f;
    d.capacity = 6000;
    mpmWorld *w = NULL;
    mpmWorldDef bad = d;
    bad.cell_size = NAN;
    CHECK(mpm_world_create(&bad, &w) == MPM_ERR_INVALID && w == NULL);
    CHECK(mpm_world_create(&d, &w) == MPM_OK);
    CHECK(mpm_solid_set_rect(w, 0.45f, 0.0f, 0.5f, 0.3f, 1, MPM_SOLID_ANY) > 0);
    CHECK(mpm_particles_fill_rect(w, MPM_WATER, 0.05f, 0.05f, 0.4f, 0.5f, 4, 0, 0, 1) > 0);
    CHECK(mpm_particles_fill_rect(w, MPM_SAND, 0.55f, 0.05f, 0.9f, 0.3f, 4, 0, 0, 2) > 0);
    CHECK(mpm_particles_fill_circle(w, MPM_JELLY, 0.3f, 0.75f, 0.08f, 4, 1, -1, 3) > 0);
    CHECK(mpm_particles_fill_circle(w, MPM_SNOW, 0.7f, 0.75f, 0.08f, 4, -1, -1, 4) > 0);
    float xy[4] = {0.5f, 0.9f, NAN, 0.5f};
    CHECK(mpm_particles_add(w, MPM_WATER, 2, xy, NULL) == MPM_ERR_INVALID);
    CHECK(mpm_particles_add(w, MPM_WATER, 1, xy, NULL) == 1);
    CHECK(mpm_particles_add(w, 9, 1, xy, NULL) == MPM_ERR_MATERIAL);
    for (int f = 0; f < 12; f++) {
        CHECK(mpm_world_step(w, 1.0f / 60.0f) >= 0);
        if (f == 4) CHECK(mpm_particles_erase_circle(w, 0.7f, 0.15f, 0.08f, 1u << MPM_SAND) >= 0);
        if (f == 6) CHECK(mpm_particles_convert_rect(w, 0.0f, 0.0f, 0.3f, 0.3f, 1u << MPM_WATER, MPM_SNOW) >= 0);
        if (f == 8) CHECK(mpm_solid_set_circle(w, 0.2f, 0.2f, 0.05f, 2, MPM_SOLID_ANY) >= 0);
    }
    int n = mpm_particles_count(w, MPM_MASK_ALL);
    float *pos = malloc(sizeof(float) * 4 * (size_t)n);
    uint8_t *mat = malloc((size_t)n);
    float *mass = malloc(sizeof(float) * 48 * 48);
    uint8_t *map = malloc(48 * 48);
    CHECK(mpm_particles_get_positions(w, pos, n) == n);
    CHECK(mpm_particles_get_velocities(w, pos, n) == n);
    CHECK(mpm_particles_get_j(w, pos, n) == n);
    CHECK(mpm_particles_get_deformation(w, pos, n) == n);
    CHECK(mpm_particles_get_materials(w, mat, n) == n);
    CHECK(mpm_particles_get_positions(w, pos, n - 1) == MPM_ERR_CAPACITY);
    CHECK(mpm_grid_mass(w, MPM_MASK_ALL, mass, 48 * 48) == MPM_OK);
    CHECK(mpm_solid_get_map(w, map, 48 * 48) == MPM_OK);
    CHECK(mpm_solid_set_map(w, map, 48 * 48) == MPM_OK);
    CHECK(mpm_particles_count_in_rect(w, 0, 0, 1, 1, MPM_MASK_ALL) >= 0);
    CHECK(mpm_particles_count_in_circle(w, 0.5f, 0.5f, 0.3f, MPM_MASK_ALL) >= 0);
    mpmStats s;
    CHECK(mpm_world_get_stats(w, &s) == MPM_OK && isfinite(s.kinetic_energy));
    printf("valgrind_scene: %d particles, %lld substeps, hash %016llx\n", n, s.total_substeps,
           (unsigned long long)mpm_world_hash(w));
    free(pos);
    free(mat);
    free(mass);
    free(map);
    mpm_world_destroy(w);
    return 0;
}
