/* SPDX-License-Identifier: MIT */
/* fuzz_router.c: libFuzzer target of the URL router (server/srv_router.h).
 *
 * The fuzz build links the router alone (no handler files), so this target registers a table of
 * its own with the shapes the API uses (literal paths, one and two parameters, rest-of-path
 * parameters, several methods on one path); the real table is checked by test_srv_router and
 * test_srv_openapi.
 *
 * Input: the first byte picks the method (GET, HEAD, POST, DELETE, PUT, PATCH, OPTIONS or the
 * bogus "get"), the rest is the (already percent-decoded) path, cut at a NUL as libmicrohttpd
 * hands it over. Checked contracts: the result equals m->route and is a registered row; a route
 * has a name and an Allow value, and method_ok says whether the row takes the method; m->id is
 * NUL-terminated, shorter than SRV_ROUTE_PARAM_MAX, a segment (no '/') of the path; m->name is
 * set exactly for rest-of-path rows, points into the path right after the template's literal
 * before its last parameter, and is not empty; v1 is set exactly for /v1/ paths. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "srv_router.h"

static const struct srv_route rows[] = {
    {"GET", "/health", "health", SRV_RIGHT_READ, 0, NULL},
    {"POST", "/v1/jobs", "jobs", SRV_RIGHT_SUBMIT, SRV_ROUTE_BODY, NULL},
    {"GET", "/v1/jobs", "jobs", SRV_RIGHT_READ, 0, NULL},
    {"GET", "/v1/jobs/{id}", "job", SRV_RIGHT_READ, 0, NULL},
    {"DELETE", "/v1/jobs/{id}", "job", SRV_RIGHT_ADMIN, 0, NULL},
    {"POST", "/v1/jobs/{id}/cancel", "cancel", SRV_RIGHT_CANCEL, 0, NULL},
    {"GET", "/v1/jobs/{id}/files/{name}", "file", SRV_RIGHT_READ, SRV_ROUTE_REST, NULL},
    {"GET", "/v1/schemas/job-spec.json", "schema", SRV_RIGHT_READ, 0, NULL},
    {"GET", "/v1/sweeps/{id}/table", "sweep_table", SRV_RIGHT_READ, 0, NULL},
    {"GET", "/", "ui", SRV_RIGHT_READ, 0, NULL},
    {"GET", "/ui/{file}", "ui_file", SRV_RIGHT_READ, SRV_ROUTE_REST, NULL},
    {"PUT", "/t/{a}/{b}", "two", SRV_RIGHT_ADMIN, 0, NULL},
    {"PATCH", "/t/{a}/{b}", "two", SRV_RIGHT_ADMIN, 0, NULL},
};
SRV_ROUTES(rows)

static void fail(const char *what, const char *url)
{
    fprintf(stderr, "fuzz_router: contract broken: %s (url \"%s\")\n", what, url);
    abort();
}

/* The literal of tmpl between its second-to-last parameter (or its start) and its last one. */
static void last_literal(const char *tmpl, const char **lit, size_t *n)
{
    const char *open = strrchr(tmpl, '{');
    const char *start = tmpl;
    for (const char *p = tmpl; p < open; p++) {
        if (*p == '}')
            start = p + 1;
    }
    *lit = start;
    *n = (size_t)(open - start);
}

static void check_name(const struct srv_match *m, const char *url, size_t ul)
{
    const struct srv_route *r = m->route;
    int rest = r != NULL && (r->flags & SRV_ROUTE_REST);
    if (!rest) {
        if (m->name != NULL)
            fail("a name on a route that has none", url);
        return;
    }
    if (m->name == NULL || m->name < url || m->name > url + ul || m->name[0] == '\0')
        fail("rest-of-path parameter not inside the path", url);
    const char *lit;
    size_t n;
    last_literal(r->path, &lit, &n);
    if ((size_t)(m->name - url) < n || strncmp(m->name - n, lit, n) != 0)
        fail("rest-of-path parameter does not follow its template's literal", url);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const methods[] = {"GET", "HEAD", "POST", "DELETE", "PUT", "PATCH",
                                          "OPTIONS", "get"};
    if (size < 1 || size > 16384)
        return 0;
    char *url = malloc(size);
    if (url == NULL)
        return 0;
    memcpy(url, data + 1, size - 1);
    url[size - 1] = '\0';
    const char *method = methods[data[0] & 7];
    struct srv_match m;
    memset(&m, 0xa5, sizeof m); /* the router must set every field */
    const struct srv_route *r = srv_route_match(url, method, &m);
    size_t ul = strlen(url);
    if (r != m.route)
        fail("return value differs from m->route", url);
    if (r != NULL && (r < rows || r >= rows + sizeof rows / sizeof rows[0]))
        fail("route not a registered row", url);
    const char *nm = srv_route_name(r);
    if (nm == NULL || nm[0] == '\0')
        fail("route without a name", url);
    if (m.v1 != (strncmp(url, "/v1/", 4) == 0))
        fail("v1 flag wrong", url);
    if (memchr(m.id, '\0', sizeof m.id) == NULL)
        fail("id not NUL-terminated", url);
    if (strchr(m.id, '/') != NULL)
        fail("id holds a '/'", url);
    if (m.id[0] != '\0' && strstr(url, m.id) == NULL)
        fail("id is not part of the path", url);
    if (r != NULL) {
        if (m.allow == NULL || m.allow[0] == '\0')
            fail("route without Allow", url);
        if (m.method_ok != 0 && m.method_ok != 1)
            fail("method_ok not boolean", url);
        int takes = strcmp(r->method, method) == 0 ||
                    (strcmp(r->method, "GET") == 0 && strcmp(method, "HEAD") == 0);
        if (m.method_ok != takes)
            fail("method_ok differs from the row's method", url);
        if (m.method_ok && strstr(m.allow, method) == NULL)
            fail("method allowed but not in Allow", url);
    }
    check_name(&m, url, ul);
    free(url);
    return 0;
}
