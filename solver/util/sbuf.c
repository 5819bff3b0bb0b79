/* SPDX-License-Identifier: MIT */
/* util/sbuf.c: the growing text buffer (velum-internal/sbuf.h). */

#include "velum-internal/sbuf.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SB_FIRST_CAP 4096

/* Room for n more bytes and the terminating NUL; 0 when there is none (failed set). */
static int reserve(struct vl_sb *b, size_t n)
{
    if (b->failed)
        return 0;
    if (n > b->max - b->len) {
        b->failed = 1;
        return 0;
    }
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : SB_FIRST_CAP;
        while (cap < b->len + n + 1)
            cap *= 2;
        char *q = realloc(b->p, cap);
        if (q == NULL) {
            b->failed = 1;
            return 0;
        }
        b->p = q;
        b->cap = cap;
    }
    return 1;
}

void vl_sb_put(struct vl_sb *b, const char *s, size_t n)
{
    if (!reserve(b, n))
        return;
    memcpy(b->p + b->len, s, n);
    b->len += n;
    b->p[b->len] = '\0';
}

void vl_sb_puts(struct vl_sb *b, const char *s)
{
    vl_sb_put(b, s, strlen(s));
}

void vl_sb_vprintf(struct vl_sb *b, const char *fmt, va_list ap)
{
    va_list again;
    va_copy(again, ap);
    int n = vsnprintf(NULL, 0, fmt, ap);
    if (n < 0) {
        b->failed = 1;
    } else if (reserve(b, (size_t)n)) {
        vsnprintf(b->p + b->len, (size_t)n + 1, fmt, again);
        b->len += (size_t)n;
    }
    va_end(again);
}

void vl_sb_printf(struct vl_sb *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vl_sb_vprintf(b, fmt, ap);
    va_end(ap);
}

void vl_sb_free(struct vl_sb *b)
{
    free(b->p);
    b->p = NULL;
    b->len = b->cap = 0;
    b->failed = 0;
}
