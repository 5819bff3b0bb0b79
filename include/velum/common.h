/* SPDX-License-Identifier: MIT */
/* velum/common.h: the error convention shared by every module of libvelum.
 *
 * Functions that can fail return an int status (VL_OK or one of the VL_E* codes) and write a
 * human message into a caller-owned struct vl_error. CHECK() propagates a failure to the
 * function's cleanup label, PETSc style; the first failure's file and line are kept. */
#ifndef VELUM_COMMON_H
#define VELUM_COMMON_H

#include <stddef.h>

#include "velum/version.h"

enum vl_status {
    VL_OK = 0,
    VL_ESPEC = 2,     /* invalid job spec (velum-solve exit 2) */
    VL_ENUMERIC = 3,  /* diverged / not converged (exit 3) */
    VL_EIO = 4,       /* file or system error (exit 4) */
    VL_ECANCELED = 5, /* stopped by a signal (exit 5) */
    VL_ENOMEM = 6,    /* allocation failed (reported as an I/O-class failure, exit 4) */
    VL_EINTERNAL = 7  /* a broken invariant: a bug */
};

#define VL_ERRMSG_MAX 512

struct vl_error {
    int code;
    const char *file; /* where it was first raised (static string) */
    int line;
    char msg[VL_ERRMSG_MAX];
};

/* Records the first failure in err (later ones are ignored so the root cause is kept) and
 * returns code. err may be NULL. */
int vl_error_set(struct vl_error *err, int code, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

/* Raise a failure with file and line: return VL_FAIL(err, VL_EIO, "cannot open %s", path); */
#define VL_FAIL(err, code, ...) vl_error_set((err), (code), __FILE__, __LINE__, __VA_ARGS__)

/* Propagate: the enclosing function has `int rc` and a `cleanup:` label. */
#define CHECK(expr)              \
    do {                         \
        rc = (expr);             \
        if (rc != VL_OK)         \
            goto cleanup;        \
    } while (0)

/* Fail into cleanup with a message. */
#define FAIL(err, code, ...)                         \
    do {                                             \
        rc = VL_FAIL((err), (code), __VA_ARGS__);    \
        goto cleanup;                                \
    } while (0)

/* Checked allocation helpers: return NULL on overflow of n*size or on failure. */
void *vl_calloc(size_t n, size_t size);
void *vl_malloc_array(size_t n, size_t size);

/* Wall and CPU clocks in seconds (monotonic; process CPU time). */
double vl_wall_seconds(void);
double vl_cpu_seconds(void);

#endif
