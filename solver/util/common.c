/* SPDX-License-Identifier: MIT */
/* util/common.c: the error record, checked allocation and clocks shared by all modules. */
#include "velum/common.h"
#include "velum/fault.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static int error_vset(struct vl_error *err, int code, const char *file, int line,
                      const char *fmt, va_list ap)
{
    if (err == NULL || err->code != VL_OK)
        return code;
    err->code = code;
    err->file = file;
    err->line = line;
    err->n_frames = 0;
    err->frames_lost = 0;
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    return code;
}

int vl_error_set(struct vl_error *err, int code, const char *file, int line, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    error_vset(err, code, file, line, fmt, ap);
    va_end(ap);
    return code;
}

int vl_error_raise(struct vl_error *err, int code, const char *file, int line, const char *func,
                   const char *fmt, ...)
{
    if (err == NULL || err->code != VL_OK)
        return code;
    va_list ap;
    va_start(ap, fmt);
    error_vset(err, code, file, line, fmt, ap);
    va_end(ap);
    return vl_error_frame(err, code, func, line);
}

int vl_error_frame(struct vl_error *err, int code, const char *func, int line)
{
    if (err == NULL || err->code == VL_OK)
        return code;
    if (err->n_frames < 0 || err->n_frames >= VL_ERR_FRAMES) {
        err->frames_lost++;
        return code;
    }
    err->frames[err->n_frames].func = func;
    err->frames[err->n_frames].line = line;
    err->n_frames++;
    return code;
}

const char *vl_error_trace(const struct vl_error *err, char *buf, size_t size)
{
    if (size == 0)
        return buf;
    buf[0] = '\0';
    size_t used = 0;
    int n = err == NULL ? 0 : err->n_frames;
    for (int i = 0; i < n && i < VL_ERR_FRAMES && used < size; i++) {
        int w = snprintf(buf + used, size - used, "%s%s:%d", i ? " <- " : "", err->frames[i].func,
                         err->frames[i].line);
        used += w > 0 ? (size_t)w : 0;
    }
    if (n > 0 && err->frames_lost > 0 && used < size)
        snprintf(buf + used, size - used, " <- ... (%d more)", err->frames_lost);
    return buf;
}

void *vl_calloc(size_t n, size_t size)
{
    if (vl_fault_sim(VL_FAULT_ALLOC))
        return NULL;
    if (n == 0 || size == 0)
        return calloc(1, 1);
    if (n > SIZE_MAX / size)
        return NULL;
    return calloc(n, size);
}

void *vl_malloc_array(size_t n, size_t size)
{
    if (vl_fault_sim(VL_FAULT_ALLOC))
        return NULL;
    if (n == 0 || size == 0)
        return malloc(1);
    if (n > SIZE_MAX / size)
        return NULL;
    return malloc(n * size);
}

double vl_wall_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double vl_cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
