/* The bottom of the library (core.c): sizes that cannot overflow, the
 * per-world error message, the lanes allocator and a few small helpers that
 * every file uses. Includes nothing of libmpm but the public header. */
#ifndef MPM_CORE_H
#define MPM_CORE_H

#include "mpm.h"
#include <stddef.h>
#include <stdint.h>

/* The batch loops vectorise only if everything they call is inlined; GCC's
 * size heuristics would keep the larger models out of line. */
#if defined(__GNUC__)
#define MPM_INLINE static inline __attribute__((always_inline))
#else
#define MPM_INLINE static inline
#endif

/* n * size bytes, saturating at PTRDIFF_MAX (the largest object C allows): a
 * request that would overflow then fails in malloc (MPM_ERR_NOMEM) instead of
 * allocating a wrapped, too-small block. Every allocation sized by a product
 * goes through it (calloc checks its own product). docs/RELIABILITY.md lists
 * each size and its bound. */
#define MPM_SIZE_LIMIT ((size_t)PTRDIFF_MAX)
static inline size_t mpm__bytes(size_t n, size_t size) {
    return size != 0 && n > MPM_SIZE_LIMIT / size ? MPM_SIZE_LIMIT : n * size;
}

/* Set w's last error (printf-style) and return status. */
int mpm__fail(mpmWorld *w, int status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
void mpm__ok(mpmWorld *w); /* clear w's last error */

/* Per-particle arrays ("lanes": the particles, key, perm, and the step's
 * stencil cache and sort spares) are carved from one block, each starting on
 * its own 64-byte line of a 4 KiB page. Allocated one by one, large arrays
 * come from mmap and all start at the same page offset: element i of the ~30
 * arrays a particle pass or the sort's gather streams then falls in one L1 set
 * (12 ways), and loads alias stores 4 KiB apart, which slows the sort's gather
 * severalfold. mpm__lanes_take with base NULL only counts, so that a first
 * pass sizes the block. */
typedef struct mpmLanes {
    char *base; /* page-aligned block, or NULL: count only */
    size_t off; /* bytes used */
    unsigned n; /* lanes taken */
} mpmLanes;
void *mpm__lanes_take(mpmLanes *l, size_t bytes);

static inline int mpm__finite(float v) { return v - v == 0.0f; }

/* FNV-1a, 64 bits: h folded over n bytes of data (start from
 * 14695981039346656037). The state hash and the snapshot checksum. */
uint64_t mpm__fnv(uint64_t h, const void *data, size_t n);

#endif
