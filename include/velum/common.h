/* SPDX-License-Identifier: MIT */
/* velum/common.h: the error convention shared by every module of libvelum.
 *
 * Functions that can fail return an int status (VL_OK or one of the VL_E* codes) and write a
 * human message into a caller-owned struct vl_error. VL_FAIL raises a failure (message, file,
 * line, function); VL_CHECK propagates one to the function's cleanup label, PETSc style, and
 * records its function and line in the error's trace, so a message can show the chain of calls
 * it passed through (vl_error_trace). The first failure's message is kept. */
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
#define VL_ERR_FRAMES 16 /* frames of the trace kept: the raise and the first 15 it passed */

struct vl_error_frame {
    const char *func; /* __func__ (static string) */
    int line;
};

struct vl_error {
    int code;
    const char *file; /* where it was first raised (static string) */
    int line;
    char msg[VL_ERRMSG_MAX];
    int n_frames;     /* frames recorded: [0] is the raise, then each VL_CHECK it passed */
    int frames_lost;  /* frames passed beyond VL_ERR_FRAMES (not recorded) */
    struct vl_error_frame frames[VL_ERR_FRAMES];
};

/* Records the first failure in err (later ones are ignored so the root cause is kept) and
 * returns code. err may be NULL. */
int vl_error_set(struct vl_error *err, int code, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
/* vl_error_set that also records func:line as the trace's first frame (what VL_FAIL calls). */
int vl_error_raise(struct vl_error *err, int code, const char *file, int line, const char *func,
                   const char *fmt, ...) __attribute__((format(printf, 6, 7)));
/* Appends func:line to the trace of a recorded failure (nothing when err is NULL or holds no
 * failure); returns code. */
int vl_error_frame(struct vl_error *err, int code, const char *func, int line);
/* Writes the trace, innermost first, as "f:12 <- g:40 <- main:88" (with "<- ... (N more)" when
 * frames were lost) into buf and returns buf; "" when no frame was recorded. */
const char *vl_error_trace(const struct vl_error *err, char *buf, size_t size);

/* Raise a failure: return VL_FAIL(err, VL_EIO, "cannot open %s", path); */
#define VL_FAIL(err, code, ...) \
    vl_error_raise((err), (code), __FILE__, __LINE__, __func__, __VA_ARGS__)

/* The error record VL_CHECK adds its frame to: the enclosing function's `err`, which is either a
 * struct vl_error * (the usual parameter) or a struct vl_error (a local record). */
#define VL_ERR_PTR_(e) _Generic((e), struct vl_error *: (e), default: (struct vl_error *)&(e))

/* Propagate: the enclosing function has `int rc`, a `cleanup:` label and its error record
 * named `err`; on failure the function and line are added to err's trace. */
#define VL_CHECK(expr)                                                      \
    do {                                                                    \
        rc = (expr);                                                        \
        if (rc != VL_OK) {                                                  \
            vl_error_frame(VL_ERR_PTR_(err), rc, __func__, __LINE__);       \
            goto cleanup;                                                   \
        }                                                                   \
    } while (0)

/* Fail into cleanup with a message. */
#define VL_FAIL_GOTO(err, code, ...)                 \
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
