#include <mpm.h>
#include <stdio.h>

int main(void) {
    mpmWorldDef def = mpm_world_default();           /* 1 m x 1 m, 128 x 128 cells */
    mpmWorld *world = NULL;
    if (mpm_world_create(&def, &world) != MPM_OK) return 1;
    mpm_solid_set_rect(world, 0.45f, 0.0f, 0.55f, 0.3f, 1, MPM_SOLID_ANY);  /* a rock wall */
    mpm_particles_fill_rect(world, MPM_WATER, 0.05f, 0.05f, 0.4f, 0.6f, 4, 0, 0, 1);
    mpm_particles_fill_rect(world, MPM_SAND, 0.6f, 0.01f, 0.9f, 0.2f, 4, 0, 0, 2);
    for (int frame = 0; frame < 60; frame++) {        /* one second at 60 fps */
        int substeps = mpm_world_step(world, 1.0f / 60.0f);
        if (substeps < 0) { fprintf(stderr, "%s\n", mpm_world_last_error(world)); return 1; }
    }
    int dug = mpm_particles_erase_circle(world, 0.75f, 0.1f, 0.05f, 1u << MPM_SAND);
    mpmStats s;
    mpm_world_get_stats(world, &s);
    printf("%d particles, %d sand erased, max speed %.2f m/s\n", s.particle_count, dug, s.max_speed);
    mpm_world_destroy(world);
    return 0;
}
