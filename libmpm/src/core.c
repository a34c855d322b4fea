/* The bottom of the library: the version, status names, the per-world error
 * message and the lanes allocator. Calls nothing else in libmpm. */
#include "core.h"
#include "world.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>

#define MPM_STR_(x) #x
#define MPM_XSTR_(x) MPM_STR_(x)
const char *mpm_version(void) {
    return MPM_XSTR_(MPM_VERSION_MAJOR) "." MPM_XSTR_(MPM_VERSION_MINOR) "." MPM_XSTR_(MPM_VERSION_PATCH);
}

const char *mpm_status_string(int status) {
    switch (status) {
    case MPM_OK: return "ok";
    case MPM_ERR_NULL: return "null pointer";
    case MPM_ERR_INVALID: return "invalid argument";
    case MPM_ERR_OUT_OF_DOMAIN: return "out of domain";
    case MPM_ERR_CAPACITY: return "capacity exceeded";
    case MPM_ERR_MATERIAL: return "unknown material";
    case MPM_ERR_NOMEM: return "out of memory";
    case MPM_ERR_UNSTABLE: return "simulation unstable";
    case MPM_ERR_STOPPED: return "stopped by the progress callback";
    default: return status > 0 ? "ok (count)" : "unknown status";
    }
}

int mpm__fail(mpmWorld *w, int status, const char *fmt, ...) {
    if (w) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(w->error, sizeof w->error, fmt, ap);
        va_end(ap);
    }
    return status;
}

void mpm__ok(mpmWorld *w) { w->error[0] = '\0'; }

const char *mpm_world_last_error(const mpmWorld *w) { return w ? w->error : "world is NULL"; }

uint64_t mpm__fnv(uint64_t h, const void *data, size_t n) {
    const unsigned char *b = data;
    for (size_t i = 0; i < n; i++) {
        h ^= b[i];
        h *= 1099511628211ull;
    }
    return h;
}

void *mpm__lanes_take(mpmLanes *l, size_t bytes) {
    if (l->off > SIZE_MAX / 2 || bytes > SIZE_MAX / 4) { /* a 32-bit size_t: sizes nothing can allocate */
        l->off = SIZE_MAX;
        return NULL;
    }
    size_t at = (l->off + 4095) / 4096 * 4096 + 64 * (l->n++ % 64);
    l->off = at + bytes;
    return l->base ? l->base + at : NULL;
}
