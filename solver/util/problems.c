/* SPDX-License-Identifier: MIT */
/* util/problems.c: the list of spec problems (JSON Pointer + message) and pointer building. */
#include "velum/problems.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void vl_problems_init(struct vl_problems *p)
{
    memset(p, 0, sizeof *p);
}

void vl_problems_free(struct vl_problems *p)
{
    if (p == NULL)
        return;
    for (size_t i = 0; i < p->n; i++) {
        free(p->items[i].pointer);
        free(p->items[i].message);
    }
    free(p->items);
    memset(p, 0, sizeof *p);
}

void vl_problems_add(struct vl_problems *p, const char *pointer, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    for (size_t i = 0; i < p->n; i++) {
        if (strcmp(p->items[i].pointer, pointer) == 0 && strcmp(p->items[i].message, msg) == 0)
            return;
    }
    if (p->n == p->cap) {
        size_t cap = p->cap ? 2 * p->cap : 8;
        struct vl_problem *items = realloc(p->items, cap * sizeof *items);
        if (items == NULL) {
            p->oom = 1;
            return;
        }
        p->items = items;
        p->cap = cap;
    }
    char *ptr = strdup(pointer);
    char *m = strdup(msg);
    if (ptr == NULL || m == NULL) {
        free(ptr);
        free(m);
        p->oom = 1;
        return;
    }
    p->items[p->n].pointer = ptr;
    p->items[p->n].message = m;
    p->n++;
}

static int cmp_problem(const void *a, const void *b)
{
    const struct vl_problem *x = a;
    const struct vl_problem *y = b;
    int c = strcmp(x->pointer, y->pointer);
    if (c != 0)
        return c;
    return strcmp(x->message, y->message);
}

void vl_problems_sort(struct vl_problems *p)
{
    if (p->n > 1)
        qsort(p->items, p->n, sizeof *p->items, cmp_problem);
}

void vl_problems_print(const struct vl_problems *p, void *file)
{
    FILE *f = file;
    for (size_t i = 0; i < p->n; i++)
        fprintf(f, "%s: %s\n", p->items[i].pointer[0] ? p->items[i].pointer : "/",
                p->items[i].message);
    if (p->oom)
        fprintf(f, "(out of memory: further problems were not recorded)\n");
}

char *vl_pointer_join(const char *ptr, const char *token)
{
    size_t n = strlen(ptr), extra = 0;
    for (const char *c = token; *c; c++)
        extra += (*c == '~' || *c == '/') ? 2 : 1;
    char *out = malloc(n + 1 + extra + 1);
    if (out == NULL)
        return NULL;
    memcpy(out, ptr, n);
    char *w = out + n;
    *w++ = '/';
    for (const char *c = token; *c; c++) {
        if (*c == '~') {
            *w++ = '~';
            *w++ = '0';
        } else if (*c == '/') {
            *w++ = '~';
            *w++ = '1';
        } else {
            *w++ = *c;
        }
    }
    *w = '\0';
    return out;
}

char *vl_pointer_join_index(const char *ptr, size_t index)
{
    char tok[32];
    snprintf(tok, sizeof tok, "%zu", index);
    return vl_pointer_join(ptr, tok);
}
