/* SPDX-License-Identifier: MIT */
/* srv_router.h: the route table of the REST API (docs/api.md).
 *
 * A route is one row: method, path template, handler. Each handler file (server/srv_h_*.c)
 * lists its rows in a static table and registers it with SRV_ROUTES(table), which runs when the
 * program is loaded (a constructor), so that the file itself is the whole registration, in the
 * way LAMMPS's style macros register a class under its name. The path template is the path of
 * the OpenAPI document (docs/openapi.json; the unit test test_srv_openapi checks that both list
 * the same paths and methods):
 *
 *   literal segments match themselves; "{x}" matches one non-empty segment (no '/'); with
 *   SRV_ROUTE_REST the last "{x}" takes the rest of the path ('/' allowed, not empty).
 *
 * The first one-segment parameter is copied into m->id, the rest-of-path one is m->name. A GET
 * row also takes HEAD. A path that no row has is 404 (m->route NULL); a path that rows have but
 * not for this method is 405 with the Allow value computed from those rows (methods in the order
 * GET, HEAD, POST, PUT, PATCH, DELETE). Path parameters point into the URL (borrowed). */
#ifndef VELUM_SRV_ROUTER_H
#define VELUM_SRV_ROUTER_H

#include <microhttpd.h>
#include <stddef.h>

#include "srv_auth.h"

struct srv_req;

typedef enum MHD_Result (*srv_handler_fn)(struct srv_req *r, struct MHD_Connection *c);

enum {
    SRV_ROUTE_BODY = 1u, /* the request carries a JSON body (read up to max_body) */
    SRV_ROUTE_REST = 2u, /* the last parameter takes the rest of the path */
    SRV_ROUTE_RAW = 4u,  /* the request carries a body of any media type, read up to max_mesh
                            (an uploaded mesh) */
};

struct srv_route {
    const char *method;     /* "GET" (also HEAD), "POST", "PUT", "PATCH" or "DELETE" */
    const char *path;       /* template as in the OpenAPI document, e.g. "/v1/jobs/{id}" */
    const char *name;       /* short stable name for logs ("jobs", "job", "file", ...) */
    enum srv_right right;   /* what a token's role must allow */
    unsigned flags;         /* SRV_ROUTE_* */
    srv_handler_fn handler; /* queues exactly one response */
};

/* Adds n rows (static storage; borrowed for the program's life). A row whose method and path
 * are already registered, an unknown method or a full table is a programming error: it is
 * reported on stderr and the program aborts at load time. */
void srv_route_register(const struct srv_route *rows, size_t n);

#define SRV_ROUTES(table)                                                                    \
    __attribute__((constructor)) static void srv_routes_register_(void)                      \
    {                                                                                        \
        srv_route_register((table), sizeof(table) / sizeof((table)[0]));                     \
    }

#define SRV_ROUTE_PARAM_MAX 128

struct srv_match {
    const struct srv_route *route; /* the row for (path, method); NULL = 404 */
    int method_ok;       /* 0: answer 405 with allow (route is then a row of the same path) */
    const char *allow;   /* e.g. "GET, HEAD, DELETE" (static) */
    char id[SRV_ROUTE_PARAM_MAX]; /* first one-segment parameter; "" when none or too long */
    const char *name;    /* the rest-of-path parameter (may contain '/'), NULL when none */
    int v1;              /* the path is under /v1/ (authentication applies) */
};

/* Fills m for (url, method). Returns m->route. */
const struct srv_route *srv_route_match(const char *url, const char *method,
                                        struct srv_match *m);
/* The name of a matched route for logs, "none" for NULL. */
const char *srv_route_name(const struct srv_route *r);
/* The registered rows, in registration order, and the Allow value of a row's path. */
size_t srv_route_count(void);
const struct srv_route *srv_route_at(size_t i);
const char *srv_route_allow(const struct srv_route *r);

#endif
