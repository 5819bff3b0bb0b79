/* SPDX-License-Identifier: MIT */
/* velum-internal/sbuf.h: a growing text buffer (util/sbuf.c), in the core layer so that both
 * programs can use it; the output module builds preview.svg and result.xdmf in it.
 *
 * A failure is sticky: once an append runs out of memory or would take the text past `max`
 * bytes, `failed` is set and every later append is ignored, so a writer appends without
 * checking and looks at `failed` once before it writes the file. The text is always
 * NUL-terminated (p is NULL while nothing has been appended). */
#ifndef VELUM_INTERNAL_SBUF_H
#define VELUM_INTERNAL_SBUF_H

#include <stdarg.h>
#include <stddef.h>

struct vl_sb {
    char *p;
    size_t len, cap;
    size_t max; /* most bytes of text the buffer takes (a larger text is a bug of its writer) */
    int failed; /* 1: out of memory or over max; later appends are ignored */
};

void vl_sb_put(struct vl_sb *b, const char *s, size_t n);
void vl_sb_puts(struct vl_sb *b, const char *s);
/* Formatted text. The output module prints integers and strings this way only: doubles go
 * through their own locale-free printers (velum's %.17g in result.xdmf, svg.h's in the SVG). */
void vl_sb_printf(struct vl_sb *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void vl_sb_vprintf(struct vl_sb *b, const char *fmt, va_list ap)
    __attribute__((format(printf, 2, 0)));
/* Frees the text; the buffer is empty again (max kept). */
void vl_sb_free(struct vl_sb *b);

#endif
