/*
 * libmpm - 2D MLS-MPM (moving least squares material point method) in C99.
 *
 * The one public header. Units are SI throughout: metres, seconds, kilograms,
 * pascals. A world is a rectangle [0, width*cell] x [0, height*cell] metres,
 * y pointing up; the outermost ring of cells is always solid.
 *
 * Conventions (after Box2D v3):
 *   - opaque handles, a *_default() constructor for every definition struct;
 *   - every call that can fail returns an mpmStatus (0 = MPM_OK) or a count
 *     >= 0, and a negative mpmStatus on error;
 *   - a call that fails changes nothing, and mpm_world_last_error() says why;
 *   - no global mutable state: worlds are independent and may be used from
 *     different threads at once (one thread per world at a time).
 *
 * Regions: the rectangle and disk arguments of the fill, erase, convert, count
 * and solid calls must be finite, with x0 < x1 and y0 < y1, or r > 0. A point
 * (x, y) lies in the rectangle if x0 <= x <= x1 and y0 <= y <= y1, and in the
 * disk if (x - cx)^2 + (y - cy)^2 <= r^2, both evaluated in double precision
 * on the double positions the library keeps (mpm_particles_get_positions_f64):
 * exact for any finite region, so one far outside the domain holds nothing.
 *
 * The algorithm is MLS-MPM (Hu et al. 2018) with quadratic B-splines; see
 * libmpm/src/step.c for the phases of a substep and the files of its four stages.
 */
#ifndef MPM_H
#define MPM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32) && defined(MPM_BUILD_SHARED)
#define MPM_API __declspec(dllexport)
#elif defined(__GNUC__)
#define MPM_API __attribute__((visibility("default")))
#else
#define MPM_API
#endif

#define MPM_VERSION_MAJOR 0
#define MPM_VERSION_MINOR 2
#define MPM_VERSION_PATCH 0
/** Defined: the library has sleeping blocks (mpmWorldDef.sleep, mpm_world_set_sleep). */
#define MPM_HAS_SLEEP 1

/** Number of material slots in a world (material ids are 0 .. MPM_MAX_MATERIALS-1). */
#define MPM_MAX_MATERIALS 16
/** Material mask selecting every material: bit i selects material id i. */
#define MPM_MASK_ALL 0xFFFFFFFFu
/** Solid tag of the domain border ring; edits never change border cells. */
#define MPM_SOLID_BORDER 31
/** Solid tag mask selecting every tag: bit t selects cells whose tag is t (0 = empty). */
#define MPM_SOLID_ANY 0xFFFFFFFFu

/** Status codes. Negative values are errors. */
typedef enum mpmStatus {
    MPM_OK = 0,
    MPM_ERR_NULL = -1,          /**< a required pointer argument was NULL */
    MPM_ERR_INVALID = -2,       /**< a value was NaN, Inf, negative, zero or out of its range */
    MPM_ERR_OUT_OF_DOMAIN = -3, /**< a point lies outside the domain interior or inside a solid cell */
    MPM_ERR_CAPACITY = -4,      /**< the particle capacity (or a caller buffer) is too small */
    MPM_ERR_MATERIAL = -5,      /**< unknown or unset material id */
    MPM_ERR_NOMEM = -6,         /**< memory allocation failed */
    MPM_ERR_UNSTABLE = -7,      /**< the step could not keep the state finite; see last error */
    MPM_ERR_STOPPED = -8        /**< a step's progress callback asked it to stop (mpm_world_step_with_progress) */
} mpmStatus;

/** Constitutive models. */
typedef enum mpmModel {
    MPM_MODEL_NONE = 0,    /**< slot unused */
    MPM_MODEL_FLUID = 1,   /**< weakly compressible fluid: tracks the volume ratio J only */
    MPM_MODEL_ELASTIC = 2, /**< fixed-corotated hyperelastic solid (jelly) */
    MPM_MODEL_SNOW = 3,    /**< fixed-corotated with Stomakhin et al. 2013 plasticity */
    MPM_MODEL_SAND = 4     /**< Drucker-Prager elastoplasticity, Klar et al. 2016 */
} mpmModel;

/** Grid boundary condition applied at solid cells (and the border). */
typedef enum mpmBoundary {
    MPM_BOUNDARY_SLIP = 0,    /**< remove the normal velocity, keep the tangential */
    MPM_BOUNDARY_STICKY = 1,  /**< velocity set to zero */
    MPM_BOUNDARY_SEPARATE = 2 /**< remove only velocity into the wall; Coulomb friction on the rest */
} mpmBoundary;

/** Parameters of one material. Fields a model does not use are ignored (an MPM_MODEL_NONE slot
 *  uses none: any values, NaN included, are accepted there). */
typedef struct mpmMaterialDef {
    mpmModel model;        /**< constitutive model */
    float density;         /**< rest density, kg/m^2 (2D) */
    float youngs_modulus;  /**< E, Pa (ELASTIC, SNOW, SAND) */
    float poisson_ratio;   /**< nu, in [0, 0.5) (ELASTIC, SNOW, SAND) */
    float bulk_modulus;    /**< K, Pa (FLUID) */
    float viscosity;       /**< dynamic viscosity, Pa s (FLUID; 0 = inviscid) */
    float critical_compression; /**< theta_c (SNOW), e.g. 2.5e-2 */
    float critical_stretch;     /**< theta_s (SNOW), e.g. 7.5e-3 */
    float hardening;       /**< xi (SNOW), e.g. 10 */
    float plastic_j_min;   /**< lower clamp of the plastic volume ratio Jp (SNOW), bounds hardening */
    float plastic_j_max;   /**< upper clamp of Jp (SNOW) */
    float friction_angle;  /**< phi, degrees (SAND), in [0, 90) */
    float cohesion;        /**< c, Pa (SAND; 0 = cohesionless) */
    float friction_delta;  /**< mu(I) rheology (SAND): mu_2 - mu_s, the rise of |tau|/p (sin phi at rest) at large I, in [0, 1); 0 = rate-independent */
    float friction_i0;     /**< mu(I) rheology (SAND): I0, the inertial number of half the rise, > 0 if friction_delta > 0 */
    float grain_diameter;  /**< mu(I) rheology (SAND): grain diameter d in I = gamma_dot d / sqrt(p / rho), m, > 0 if friction_delta > 0 */
    float wall_friction;   /**< Coulomb friction coefficient against solids (MPM_BOUNDARY_SEPARATE), >= 0 */
} mpmMaterialDef;

/** Preset: water, rho 1000, K 2e5 Pa (sound speed ~14 m/s: weakly compressible). */
MPM_API mpmMaterialDef mpm_material_water(void);
/** Preset: dry sand, rho 1600, E 3.5e5 Pa, nu 0.3, friction angle 30 degrees, wall friction 0.6,
 *  mu(I) rise 0.26 with I0 0.279 (Jop, Forterre & Pouliquen 2006) for 2 mm grains. */
MPM_API mpmMaterialDef mpm_material_sand(void);
/** Preset: jelly, rho 1000, E 1e5 Pa, nu 0.3. */
MPM_API mpmMaterialDef mpm_material_jelly(void);
/** Preset: snow, rho 400, E 1.4e5 Pa, nu 0.2, theta_c 2.5e-2, theta_s 7.5e-3, xi 10. */
MPM_API mpmMaterialDef mpm_material_snow(void);

/** Everything needed to create a world. */
typedef struct mpmWorldDef {
    int grid_width;        /**< cells along x, >= 8 */
    int grid_height;       /**< cells along y, >= 8 */
    float cell_size;       /**< dx, metres, > 0 */
    float gravity[2];      /**< m/s^2 */
    int capacity;          /**< most particles the world can hold, > 0 */
    float cfl;             /**< CFL number in (0, 1]: substep = cfl * dx / (speed + wave speed) */
    float max_substep;     /**< upper bound on a substep, s (> 0) */
    int max_substeps;      /**< most substeps one mpm_world_step may take, > 0 */
    int threads;           /**< OpenMP threads for this world, 0..1024; 0 = OpenMP default */
    mpmBoundary boundary;  /**< boundary condition at solid cells */
    float friction;        /**< friction added to every material's wall_friction (SEPARATE boundary), >= 0 */
    uint32_t seed;         /**< seed of the jitter used by the fill calls */
    mpmMaterialDef materials[MPM_MAX_MATERIALS]; /**< material table, indexed by material id */
    int sleep;             /**< 1: blocks of matter at rest sleep (skip the step's work until woken), 0: never */
    float sleep_speed;     /**< m/s, >= 0: a block is at rest while every particle's |v| and dx |C| stay below it; 0 = 0.1 dx per second */
    float sleep_time;      /**< s, > 0: how long a block and its neighbours must stay at rest before it sleeps */
} mpmWorldDef;

/** Material ids of the default table of mpm_world_default(). */
enum { MPM_WATER = 0, MPM_SAND = 1, MPM_JELLY = 2, MPM_SNOW = 3 };

/** Defaults: 128x128 cells of 1/128 m, g = (0, -9.81), capacity 1<<16, CFL 0.5,
 *  max substep 1e-3 s, 100000 max substeps, separate boundary with friction 0,
 *  materials 0..3 = water, sand, jelly, snow presets, the rest unused; sleep off,
 *  sleep_speed 0 (0.1 dx per second), sleep_time 0.5 s. */
MPM_API mpmWorldDef mpm_world_default(void);

/** Opaque world handle. */
typedef struct mpmWorld mpmWorld;

/** Statistics of a world, refreshed by every call that changes particles. */
typedef struct mpmStats {
    int particle_count;    /**< particles in the world */
    int substeps;          /**< substeps taken by the last mpm_world_step */
    long long total_substeps; /**< substeps taken since creation */
    double time;           /**< simulated time since creation, s */
    float last_substep;    /**< size of the last substep, s */
    float max_speed;       /**< largest particle speed, m/s (saturates at FLT_MAX, never +Inf) */
    double kinetic_energy; /**< sum of m v^2 / 2 over particles (translational), J per metre of depth */
    double total_mass;     /**< sum of particle masses, kg per metre of depth */
    float min_j;           /**< smallest volume ratio J (as mpm_particles_get_j reports it) */
    float max_j;           /**< largest volume ratio J */
    int awake_count;       /**< particles the step moves (the rest sleep, mpmWorldDef.sleep) */
    int sleeping_count;    /**< particles in sleeping blocks, at rest until woken */
} mpmStats;

/** Library version as "major.minor.patch". Never fails. */
MPM_API const char *mpm_version(void);
/** Short English name of a status code (e.g. "invalid argument"). Never fails. */
MPM_API const char *mpm_status_string(int status);

/** Check a definition without creating a world; on error writes the reason into why (n bytes, may be NULL). */
MPM_API int mpm_world_def_check(const mpmWorldDef *def, char *why, size_t n);
/** Create a world from def; *out receives the handle. Returns MPM_OK or an error (then *out = NULL;
 *  mpm_world_def_check tells why). */
MPM_API int mpm_world_create(const mpmWorldDef *def, mpmWorld **out);
/** Free a world and everything it owns. NULL is ignored. */
MPM_API void mpm_world_destroy(mpmWorld *world);
/** Message describing the last error on this world ("" if none). Valid until the next call on it. */
MPM_API const char *mpm_world_last_error(const mpmWorld *world);
/** Copy the definition the world runs with (materials included) into *out. */
MPM_API int mpm_world_get_def(const mpmWorld *world, mpmWorldDef *out);
/** Replace the parameters of material slot id (0..15). A slot in use by particles must keep its model. */
MPM_API int mpm_world_set_material(mpmWorld *world, int id, const mpmMaterialDef *material);
/** Set gravity, m/s^2. */
MPM_API int mpm_world_set_gravity(mpmWorld *world, float gx, float gy);
/** Set the OpenMP threads of the world's steps, 0..1024 (0 = OpenMP default); results do not depend on it. */
MPM_API int mpm_world_set_threads(mpmWorld *world, int threads);
/** Turn sleeping blocks on (1) or off (0) at run time (mpmWorldDef.sleep); off wakes every block. */
MPM_API int mpm_world_set_sleep(mpmWorld *world, int on);

/** Advance the world by dt seconds (> 0), in as many substeps as stability needs.
 *  An empty world only advances its clock (0 substeps).
 *  Returns the number of substeps taken or a negative status; MPM_ERR_UNSTABLE
 *  means the state stayed finite but a check failed (named in the last error). */
MPM_API int mpm_world_step(mpmWorld *world, float dt);
/** A step's progress callback: done of total seconds of the step are simulated; return
 *  nonzero to stop the step after the substep just taken. */
typedef int (*mpmProgressFn)(void *user, double done, double total);
/** mpm_world_step, calling progress(user, ...) on the calling thread between substeps, at
 *  most once per interval seconds (>= 0; 0: after every substep). If it returns nonzero the
 *  step stops there and returns MPM_ERR_STOPPED: the substeps taken are kept (the world's
 *  time advanced by what was done, stats.substeps says how many). */
MPM_API int mpm_world_step_with_progress(mpmWorld *world, float dt, mpmProgressFn progress, void *user,
                                         double interval);
/** Size of the next substep the stability bound allows, s. */
MPM_API float mpm_world_stable_substep(const mpmWorld *world);
/** Copy the world statistics into *out. A step refused before it starts leaves them unchanged. */
MPM_API int mpm_world_get_stats(const mpmWorld *world, mpmStats *out);
/** 64-bit FNV-1a hash of the particle state (positions, velocities, C, F, J, materials), for replays. */
MPM_API uint64_t mpm_world_hash(const mpmWorld *world);

/** Bytes a snapshot of world takes (mpm_world_snapshot); 0 for NULL. */
MPM_API size_t mpm_world_snapshot_size(const mpmWorld *world);
/** Write the world's whole state (definition, materials, solids, particles with their ids,
 *  stats) into buf, of size bytes (at least mpm_world_snapshot_size): a versioned,
 *  checksummed format of this build's byte order. A world made from it steps
 *  bit-identically to this one. MPM_OK, or MPM_ERR_CAPACITY if buf is too small. */
MPM_API int mpm_world_snapshot(const mpmWorld *world, void *buf, size_t size);
/** Create a world from a snapshot of size bytes. Bad, truncated or foreign bytes give
 *  MPM_ERR_INVALID (and no world); every field is checked as the calls that set it check it. */
MPM_API int mpm_world_create_from_snapshot(const void *buf, size_t size, mpmWorld **out);
/** Replace world's whole state by a snapshot's (any definition); on any error, including
 *  MPM_ERR_INVALID for bad bytes, the world is unchanged. */
MPM_API int mpm_world_restore(mpmWorld *world, const void *buf, size_t size);

/** Add count particles of one material at xy (count*2 floats, metres), with velocities vxy
 *  (count*2 floats, m/s) or at rest if vxy is NULL. Each particle gets the volume of
 *  one cell / 4 (4 particles per cell is the rest density). A velocity must be finite with
 *  a speed |v| <= FLT_MAX (so that stats.max_speed is finite). All or nothing: returns
 *  count or an error. */
MPM_API int mpm_particles_add(mpmWorld *world, int material, int count, const float *xy, const float *vxy);
/** Add count particles, each of its own material (count ids) and with its own rest volume
 *  (count floats, m^2, > 0; NULL: one cell / 4 each), at xy (count*2 floats, m) with
 *  velocities vxy (count*2 floats, m/s; NULL: at rest). All or nothing, checked as
 *  mpm_particles_add; returns count or an error. */
MPM_API int mpm_particles_add_each(mpmWorld *world, int count, const float *xy, const float *vxy,
                                   const uint8_t *materials, const float *volumes);
/** Like mpm_particles_add with an explicit per-particle volume, m^2 (> 0). */
MPM_API int mpm_particles_add_with_volume(mpmWorld *world, int material, int count, const float *xy,
                                          const float *vxy, float volume);
/** Fill the rectangle [x0,x1] x [y0,y1] (metres) with particles, per_cell per cell (1..64),
 *  jittered within sub-cells by the world seed and the call's seed, at velocity (vx, vy).
 *  Points in solid cells are skipped. Returns the number added, or MPM_ERR_CAPACITY (adding
 *  nothing) if they would not all fit. */
MPM_API int mpm_particles_fill_rect(mpmWorld *world, int material, float x0, float y0, float x1, float y1,
                                    int per_cell, float vx, float vy, uint32_t seed);
/** Fill the disk of centre (cx, cy) and radius r (metres) like mpm_particles_fill_rect. */
MPM_API int mpm_particles_fill_circle(mpmWorld *world, int material, float cx, float cy, float r,
                                      int per_cell, float vx, float vy, uint32_t seed);
/** Remove particles whose material is in mask and position in the disk. Returns how many. */
MPM_API int mpm_particles_erase_circle(mpmWorld *world, float cx, float cy, float r, uint32_t mask);
/** Remove particles whose material is in mask and position in [x0,x1] x [y0,y1]. Returns how many. */
MPM_API int mpm_particles_erase_rect(mpmWorld *world, float x0, float y0, float x1, float y1, uint32_t mask);
/** Change the material of particles of mask inside the disk to material (same model keeps its state;
 *  otherwise the deformation restarts from J). Returns how many changed. */
MPM_API int mpm_particles_convert_circle(mpmWorld *world, float cx, float cy, float r, uint32_t mask,
                                         int material);
/** Like mpm_particles_convert_circle over the rectangle [x0,x1] x [y0,y1]. */
MPM_API int mpm_particles_convert_rect(mpmWorld *world, float x0, float y0, float x1, float y1,
                                       uint32_t mask, int material);

/** Number of particles whose material is in mask. */
MPM_API int mpm_particles_count(const mpmWorld *world, uint32_t mask);
/** Number of particles of mask inside [x0,x1] x [y0,y1] (metres), e.g. for goal detection. */
MPM_API int mpm_particles_count_in_rect(const mpmWorld *world, float x0, float y0, float x1, float y1,
                                        uint32_t mask);
/** Number of particles of mask inside the disk of centre (cx, cy), radius r (metres). */
MPM_API int mpm_particles_count_in_circle(const mpmWorld *world, float cx, float cy, float r, uint32_t mask);
/* Particle order: the library keeps particles sorted by grid block, so mpm_world_step may
 * permute them. Arrays read between two steps line up row for row; erasing keeps the
 * survivors' order; a row index does not identify a particle across steps. */

/** Copy positions (2 floats each, metres) of all particles into out (room for max particles).
 *  Returns the particle count, or MPM_ERR_CAPACITY if max is too small. */
MPM_API int mpm_particles_get_positions(const mpmWorld *world, float *out, int max);
/** Copy positions (2 doubles each, metres: the precision the library keeps and tests regions in)
 *  like mpm_particles_get_positions. */
MPM_API int mpm_particles_get_positions_f64(const mpmWorld *world, double *out, int max);
/** Copy velocities (2 floats each, m/s) like mpm_particles_get_positions. */
MPM_API int mpm_particles_get_velocities(const mpmWorld *world, float *out, int max);
/** Copy material ids (one byte each) like mpm_particles_get_positions. */
MPM_API int mpm_particles_get_materials(const mpmWorld *world, uint8_t *out, int max);
/** Stable particle ids, one per particle in the current order: every added particle gets
 *  the next id of its world (0, 1, 2, ...; a world gives at most 2^32, after which adds
 *  fail with MPM_ERR_CAPACITY) and keeps it through steps, erases and converts, so a
 *  caller can follow a particle although the step reorders them. */
MPM_API int mpm_particles_get_ids(const mpmWorld *world, uint32_t *out, int max);
/** Copy volume ratios J like mpm_particles_get_positions: the tracked J of a fluid, det F of an
 *  elastic or sand particle, det F times the plastic Jp of snow. */
MPM_API int mpm_particles_get_j(const mpmWorld *world, float *out, int max);
/** Copy deformation gradients (4 floats each, row-major F00 F01 F10 F11; identity for fluids). */
MPM_API int mpm_particles_get_deformation(const mpmWorld *world, float *out, int max);

/** Splat the mass of particles of mask onto cells (quadratic B-spline, kg per cell) into out,
 *  grid_width*grid_height floats, row-major from the bottom row (index = y*width + x). */
MPM_API int mpm_grid_mass(const mpmWorld *world, uint32_t mask, float *out, size_t count);

/** Set solid cells whose centre lies in [x0,x1] x [y0,y1] (metres) to tag (0 = clear,
 *  1..30 = solid with a caller-chosen tag), changing only cells whose current tag t has
 *  bit (1u << t) in where. Particles inside cells that become solid are removed.
 *  Border cells never change. Returns the number of cells changed. */
MPM_API int mpm_solid_set_rect(mpmWorld *world, float x0, float y0, float x1, float y1, int tag, uint32_t where);
/** Like mpm_solid_set_rect over the cells whose centre lies in the disk. */
MPM_API int mpm_solid_set_circle(mpmWorld *world, float cx, float cy, float r, int tag, uint32_t where);
/** Replace the whole solid map (grid_width*grid_height tags, row-major from the bottom row;
 *  border cells are ignored). Returns MPM_OK. */
MPM_API int mpm_solid_set_map(mpmWorld *world, const uint8_t *tags, size_t count);
/** Copy the solid map (tags, MPM_SOLID_BORDER on the border) into out. */
MPM_API int mpm_solid_get_map(const mpmWorld *world, uint8_t *out, size_t count);
/** Tag of the cell containing (x, y) metres, or a negative status if outside the domain. */
MPM_API int mpm_solid_get(const mpmWorld *world, float x, float y);

#ifdef __cplusplus
}
#endif
#endif /* MPM_H */
