/* SPDX-License-Identifier: MIT */
/* srv_router.c: the route table and path matching of the REST API (see srv_router.h). The
 * table holds what the handler files register; nothing here names a route. */
#include "srv_router.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_ROUTES 128
#define ALLOW_LEN 64

/* The methods a row may name, in the order an Allow value lists them. */
static const char *const methods[] = {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE"};
#define N_METHODS (sizeof methods / sizeof methods[0])

struct entry {
    const struct srv_route *row;
    char allow[ALLOW_LEN]; /* of every row with this path */
};

static struct entry table[MAX_ROUTES];
static size_t n_table;

static void die(const struct srv_route *r, const char *why)
{
    fprintf(stderr, "velumd: route %s %s: %s\n", r->method ? r->method : "(null)",
            r->path ? r->path : "(null)", why);
    abort();
}

/* 1 when a row of method `row_method` answers a request of method `method`. */
static int takes(const char *row_method, const char *method)
{
    return strcmp(row_method, method) == 0 ||
           (strcmp(row_method, "GET") == 0 && strcmp(method, "HEAD") == 0);
}

static int known_method(const char *m)
{
    for (size_t k = 0; k < N_METHODS; k++) {
        if (strcmp(methods[k], m) == 0 && strcmp(m, "HEAD") != 0)
            return 1;
    }
    return 0;
}

/* 1 when the template is well formed: starts with '/', every '{' closes before the next '/'
 * with a non-empty name. */
static int good_template(const char *p)
{
    if (p == NULL || p[0] != '/')
        return 0;
    for (; *p != '\0'; p++) {
        if (*p != '{')
            continue;
        size_t n = strcspn(p + 1, "}/{");
        if (n == 0 || p[1 + n] != '}')
            return 0;
        p += n + 1;
    }
    return 1;
}

/* The Allow value of path, from every registered row. */
static void compute_allow(const char *path, char out[ALLOW_LEN])
{
    size_t o = 0;
    out[0] = '\0';
    for (size_t k = 0; k < N_METHODS; k++) {
        int has = 0;
        for (size_t i = 0; i < n_table && !has; i++) {
            const struct srv_route *r = table[i].row;
            has = strcmp(r->path, path) == 0 && takes(r->method, methods[k]);
        }
        if (has)
            o += (size_t)snprintf(out + o, ALLOW_LEN - o, "%s%s", o ? ", " : "", methods[k]);
    }
}

void srv_route_register(const struct srv_route *rows, size_t n)
{
    for (size_t k = 0; k < n; k++) {
        const struct srv_route *r = &rows[k];
        if (r->method == NULL || !known_method(r->method))
            die(r, "unknown method (GET, POST, PUT, PATCH or DELETE)");
        if (!good_template(r->path))
            die(r, "bad path template");
        if (r->name == NULL || r->name[0] == '\0')
            die(r, "no name");
        for (size_t i = 0; i < n_table; i++) {
            if (strcmp(table[i].row->path, r->path) == 0 &&
                strcmp(table[i].row->method, r->method) == 0)
                die(r, "registered twice");
        }
        if (n_table == MAX_ROUTES)
            die(r, "the route table is full (MAX_ROUTES)");
        table[n_table++].row = r;
    }
    for (size_t i = 0; i < n_table; i++)
        compute_allow(table[i].row->path, table[i].allow);
}

size_t srv_route_count(void)
{
    return n_table;
}

const struct srv_route *srv_route_at(size_t i)
{
    return i < n_table ? table[i].row : NULL;
}

const char *srv_route_allow(const struct srv_route *r)
{
    for (size_t i = 0; r != NULL && i < n_table; i++) {
        if (table[i].row == r)
            return table[i].allow;
    }
    return "";
}

const char *srv_route_name(const struct srv_route *r)
{
    return r != NULL ? r->name : "none";
}

/* Matches url against the row's template; on a match fills id and *name. */
static int match_path(const struct srv_route *rt, const char *url, char id[SRV_ROUTE_PARAM_MAX],
                      const char **name)
{
    const char *p = rt->path, *u = url;
    int have_id = 0;
    id[0] = '\0';
    *name = NULL;
    while (*p != '\0') {
        if (*p != '{') {
            if (*u != *p)
                return 0;
            p++;
            u++;
            continue;
        }
        const char *close = strchr(p, '}');
        int rest = (rt->flags & SRV_ROUTE_REST) && close[1] == '\0';
        size_t n = rest ? strlen(u) : strcspn(u, "/");
        if (n == 0)
            return 0;
        if (rest) {
            *name = u;
        } else if (!have_id) {
            have_id = 1;
            if (n < SRV_ROUTE_PARAM_MAX) {
                memcpy(id, u, n);
                id[n] = '\0';
            }
        }
        u += n;
        p = close + 1;
    }
    return *u == '\0';
}

const struct srv_route *srv_route_match(const char *url, const char *method,
                                        struct srv_match *m)
{
    memset(m, 0, sizeof *m);
    m->v1 = strncmp(url, "/v1/", 4) == 0;
    const struct entry *first = NULL;
    char id[SRV_ROUTE_PARAM_MAX];
    const char *name;
    for (size_t i = 0; i < n_table; i++) {
        const struct entry *e = &table[i];
        if (!match_path(e->row, url, id, &name))
            continue;
        int ok = takes(e->row->method, method);
        if (first != NULL && !ok)
            continue;
        first = e;
        memcpy(m->id, id, sizeof m->id);
        m->name = name;
        if (ok) {
            m->method_ok = 1;
            break;
        }
    }
    if (first == NULL)
        return NULL;
    m->route = first->row;
    m->allow = first->allow;
    return m->route;
}
