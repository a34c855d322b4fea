/* Reproducibility, capacity and memory cases, public API only. */
#define _GNU_SOURCE /* mallinfo2 */
#include "stress.h"

#include <malloc.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A mixed scene with solids and edits: the hash after `frames` frames. */
static uint64_t scene_hash(int threads, int n, int frames, int *status) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = n;
    d.cell_size = 1.0f / (float)n;
    d.capacity = 16 * n * n;
    d.threads = threads;
    mpmWorld *w = NULL;
    *status = mpm_world_create(&d, &w);
    if (*status != MPM_OK) return 0;
    mpm_solid_set_rect(w, 0.45f, 0.0f, 0.5f, 0.3f, 1, MPM_SOLID_ANY);
    mpm_solid_set_circle(w, 0.75f, 0.45f, 0.05f, 2, MPM_SOLID_ANY);
    mpm_particles_fill_rect(w, MPM_WATER, 0.05f, 0.05f, 0.4f, 0.6f, 4, 1.0f, 0.0f, 1u);
    mpm_particles_fill_rect(w, MPM_SAND, 0.55f, 0.05f, 0.9f, 0.3f, 4, 0.0f, 0.0f, 2u);
    mpm_particles_fill_circle(w, MPM_JELLY, 0.3f, 0.8f, 0.08f, 4, 2.0f, -1.0f, 3u);
    mpm_particles_fill_circle(w, MPM_SNOW, 0.7f, 0.8f, 0.08f, 4, -1.0f, -3.0f, 4u);
    for (int f = 0; f < frames; f++) {
        int r = mpm_world_step(w, 1.0f / 60.0f);
        if (r < 0) {
            *status = r;
            break;
        }
        if (f == frames / 3) {
            mpm_particles_erase_circle(w, 0.7f, 0.2f, 0.06f, 1u << MPM_SAND);
            mpm_solid_set_rect(w, 0.45f, 0.0f, 0.5f, 0.15f, 0, MPM_SOLID_ANY);
        }
        if (f == frames / 2) mpm_particles_convert_circle(w, 0.2f, 0.2f, 0.1f, 1u << MPM_WATER, MPM_SNOW);
    }
    uint64_t h = mpm_world_hash(w);
    mpm_world_destroy(w);
    return h;
}

static int repro(StressCtx *ctx) {
    int n = ctx->long_mode ? 128 : 48, frames = ctx->long_mode ? 120 : 15;
    const int threads[5] = {1, 2, 4, 2, 1};
    uint64_t h[5];
    for (int k = 0; k < 5; k++) {
        int st;
        h[k] = scene_hash(threads[k], n, frames, &st);
        if (st != MPM_OK) {
            snprintf(ctx->detail, sizeof ctx->detail, "run at %d threads failed: %s", threads[k], mpm_status_string(st));
            return 0;
        }
    }
    for (int k = 1; k < 5; k++)
        if (h[k] != h[0]) {
            snprintf(ctx->detail, sizeof ctx->detail, "hash at %d threads (run %d) %016llx != %016llx at 1 thread", threads[k], k,
                     (unsigned long long)h[k], (unsigned long long)h[0]);
            return 0;
        }
    snprintf(ctx->detail, sizeof ctx->detail,
             "mixed scene %dx%d, %d frames with edits: hash %016llx identical at 1, 2, 4 threads and on repeat runs", n, n,
             frames, (unsigned long long)h[0]);
    return 1;
}

static size_t heap_in_use(void) {
    struct mallinfo2 mi = mallinfo2();
    return mi.uordblks + mi.hblkhd;
}

/* A full world refuses more particles with MPM_ERR_CAPACITY, changes nothing,
 * and keeps working; memory is bounded by the capacity. */
static int capacity(StressCtx *ctx) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = d.grid_height = 64;
    d.cell_size = 1.0f / 64.0f;
    d.capacity = 3000;
    mpmWorld *w = stress_world(&d);
    if (!w) return 0;
#define FAILC(...) do { snprintf(ctx->detail, sizeof ctx->detail, __VA_ARGS__); mpm_world_destroy(w); return 0; } while (0)
    int r = mpm_particles_fill_rect(w, MPM_WATER, 0.0f, 0.0f, 1.0f, 1.0f, 4, 0, 0, 1u); /* needs ~15876 */
    if (r != MPM_ERR_CAPACITY || mpm_particles_count(w, MPM_MASK_ALL) != 0) FAILC("oversized fill returned %d", r);
    int got = mpm_particles_fill_rect(w, MPM_WATER, 0.1f, 0.1f, 0.5f, 0.5f, 4, 0, 0, 1u);
    if (got <= 0) FAILC("fill failed: %d", got);
    int left = d.capacity - got;
    float *xy = malloc(sizeof(float) * 2 * (size_t)(left + 1));
    for (int i = 0; i <= left; i++) {
        xy[2 * i] = 0.55f + 0.4f * (float)(i % 50) / 50.0f;
        xy[2 * i + 1] = 0.1f + 0.8f * (float)(i / 50) / (float)(left / 50 + 1);
    }
    r = mpm_particles_add(w, MPM_SAND, left + 1, xy, NULL);
    if (r != MPM_ERR_CAPACITY || mpm_particles_count(w, MPM_MASK_ALL) != got) {
        free(xy);
        FAILC("adding one over capacity returned %d (count %d)", r, mpm_particles_count(w, MPM_MASK_ALL));
    }
    r = mpm_particles_add(w, MPM_SAND, left, xy, NULL);
    if (r != left || mpm_particles_count(w, MPM_MASK_ALL) != d.capacity) {
        free(xy);
        FAILC("filling to capacity returned %d", r);
    }
    uint64_t h = mpm_world_hash(w);
    float one[2] = {0.3f, 0.7f};
    int r1 = mpm_particles_add(w, MPM_WATER, 1, one, NULL);
    int r2 = mpm_particles_fill_circle(w, MPM_JELLY, 0.3f, 0.8f, 0.05f, 4, 0, 0, 9u);
    if (r1 != MPM_ERR_CAPACITY || r2 != MPM_ERR_CAPACITY || mpm_world_hash(w) != h || !*mpm_world_last_error(w)) {
        free(xy);
        FAILC("full world: add returned %d, fill %d, state %s", r1, r2, mpm_world_hash(w) == h ? "kept" : "CHANGED");
    }
    /* keeps working: step, erase, add again */
    int unstable;
    long long sub;
    char why[512];
    if (!stress_run(w, 30, 1.0f / 60.0f, stress_budget(w, 0.0), &unstable, &sub, why, sizeof why) || unstable) {
        free(xy);
        FAILC("full world step: %s", why);
    }
    int e = mpm_particles_erase_rect(w, 0.0f, 0.0f, 1.0f, 0.5f, MPM_MASK_ALL);
    int again = mpm_particles_fill_circle(w, MPM_JELLY, 0.5f, 0.8f, 0.1f, 2, 0, 0, 9u);
    if (e <= 0 || again <= 0 || again > e) {
        free(xy);
        FAILC("after erasing %d, refill returned %d", e, again);
    }
    if (!stress_run(w, 10, 1.0f / 60.0f, stress_budget(w, 0.0), &unstable, &sub, why, sizeof why) || unstable) {
        free(xy);
        FAILC("after refill: %s", why);
    }
    free(xy);
    mpm_world_destroy(w);

    /* Memory: bytes per unit of capacity, and no growth while stepping. */
    size_t base = heap_in_use();
    mpmWorldDef a = mpm_world_default();
    a.capacity = 10000;
    mpmWorld *wa = stress_world(&a);
    size_t used_a = heap_in_use() - base;
    mpm_world_destroy(wa);
    base = heap_in_use();
    a.capacity = 210000;
    wa = stress_world(&a);
    size_t used_b = heap_in_use() - base;
    double per = (double)(used_b - used_a) / 200000.0;
    /* stepping, erasing and filling a world must not grow the heap */
    mpm_particles_fill_rect(wa, MPM_WATER, 0.05f, 0.05f, 0.3f, 0.3f, 4, 0, 0, 1u);
    mpm_world_step(wa, 1.0f / 60.0f); /* warm-up: OpenMP's thread pool */
    size_t before = heap_in_use();
    for (int f = 0; f < 15; f++) {
        mpm_world_step(wa, 1.0f / 60.0f);
        mpm_particles_erase_circle(wa, 0.3f, 0.2f, 0.05f, MPM_MASK_ALL);
        mpm_particles_fill_circle(wa, MPM_SAND, 0.7f, 0.7f, 0.05f, 4, 0, 0, (uint32_t)f);
        mpm_solid_set_circle(wa, 0.8f, 0.3f, 0.03f, (f & 1) ? 1 : 0, MPM_SOLID_ANY);
    }
    size_t after = heap_in_use();
    mpm_world_destroy(wa);
    long long growth = (long long)after - (long long)before;
    /* bounded: linear in the capacity at a fixed cost per particle (the SoA arrays
     * and the sort scratch, ~81 bytes in 0.1.0 plus what the step keeps), and
     * nothing that grows while the world runs */
    int ok = per > 0.0 && per <= 256.0 && growth <= 4096;
    snprintf(ctx->detail, sizeof ctx->detail,
             "full world refuses add/fill with CAPACITY and keeps its state; steps, erases, refills. Memory %.1f bytes per "
             "particle of capacity (grid 128x128: %zu bytes at capacity 1e4); heap growth over 15 frames of steps and edits %lld bytes",
             per, used_a, growth);
    return ok;
}

/* Fills whose sample count passes 32 bits, at full size: the refused fill of
 * the Check suite's safety tcase (8195 x 8194 cells at 64 per cell: 2^32 + 2^19
 * samples, capacity 2^20), then a world that really holds 2^24 particles
 * (4096 x 4096 cells, one per cell) filled to its capacity, counted by the
 * region queries, refused one more fill, and stepped once. */
static int fill_full_size(StressCtx *ctx) {
    mpmWorldDef d = mpm_world_default();
    d.grid_width = 8195;
    d.grid_height = 8194;
    d.capacity = 1 << 20;
    mpmWorld *w = stress_world(&d);
    if (!w) return snprintf(ctx->detail, sizeof ctx->detail, "create 8195 x 8194 failed"), 0;
    const float X = 8195 * d.cell_size, Y = 8194 * d.cell_size;
    int r = mpm_particles_fill_rect(w, MPM_WATER, 0.0f, 0.0f, X, Y, 64, 0, 0, 1);
    int n = mpm_particles_count(w, MPM_MASK_ALL);
    mpm_world_destroy(w);
    if (r != MPM_ERR_CAPACITY || n != 0)
        return snprintf(ctx->detail, sizeof ctx->detail, "8195 x 8194 at 64 per cell: %d (count %d), want CAPACITY", r, n), 0;
    d = mpm_world_default();
    d.grid_width = d.grid_height = 4096;
    d.cell_size = 1.0f / 4096.0f;
    d.capacity = 1 << 24;
    if (!(w = stress_world(&d))) return snprintf(ctx->detail, sizeof ctx->detail, "create 4096^2 failed"), 0;
    const int interior = 4094 * 4094;
    int a = mpm_particles_fill_rect(w, MPM_SAND, 0.0f, 0.0f, 1.0f, 1.0f, 1, 0, 0, 2);
    int b = mpm_particles_count_in_rect(w, -1.0f, -1.0f, 2.0f, 2.0f, MPM_MASK_ALL);
    int c = mpm_particles_count_in_circle(w, 0.5f, 0.5f, 1.0f, MPM_MASK_ALL);
    int e = mpm_particles_fill_rect(w, MPM_SAND, 0.0f, 0.0f, 1.0f, 1.0f, 64, 0, 0, 3);
    int s = mpm_world_step(w, 1e-4f);
    int ok = a == interior && b == a && c == a && e == MPM_ERR_CAPACITY && s > 0 &&
             mpm_particles_count(w, MPM_MASK_ALL) == a;
    snprintf(ctx->detail, sizeof ctx->detail,
             "8195 x 8194 x 64 refused; 4096^2 filled %d (want %d), counted %d and %d, refill %d, step %d", a, interior, b, c,
             e, s);
    mpm_world_destroy(w);
    return ok;
}

const StressCase stress_cases_api[] = {
    {"repro-threads-hash", "same scene, same hash at 1, 2, 4 threads and run to run", repro, 0},
    {"capacity-memory", "full world refuses with CAPACITY, keeps working; memory bounded", capacity, 0},
    {"fill-full-size", "fills past 2^32 samples refused; 2^24 particles filled, counted, stepped", fill_full_size, 1},
    {NULL, NULL, NULL, 0}};
