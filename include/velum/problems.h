/* SPDX-License-Identifier: MIT */
/* velum/problems.h: a list of spec problems, each a JSON Pointer into the submitted spec and a
 * message. Validation collects every problem at once; the list owns its strings. */
#ifndef VELUM_PROBLEMS_H
#define VELUM_PROBLEMS_H

#include <stddef.h>

struct vl_problem {
    char *pointer; /* RFC 6901 pointer, "" for the whole document */
    char *message;
};

struct vl_problems {
    size_t n, cap;
    struct vl_problem *items;
    int oom; /* set when an allocation failed while recording (the list is then incomplete) */
    int syntax; /* set when the text was not JSON at all (HTTP 400 rather than 422) */
};

void vl_problems_init(struct vl_problems *p);
void vl_problems_free(struct vl_problems *p); /* frees the items; p itself is the caller's */
/* Adds a problem; an identical pointer+message pair already present is not added twice. */
void vl_problems_add(struct vl_problems *p, const char *pointer, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Appends "pointer: message\n" lines, sorted by pointer, to a FILE*. */
void vl_problems_print(const struct vl_problems *p, void *file);
/* Sorts by pointer (stable for equal pointers). */
void vl_problems_sort(struct vl_problems *p);

/* Appends an escaped reference token to a pointer: ptr + "/" + escape(token). Caller frees. */
char *vl_pointer_join(const char *ptr, const char *token);
char *vl_pointer_join_index(const char *ptr, size_t index);

#endif
