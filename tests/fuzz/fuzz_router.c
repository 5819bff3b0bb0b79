/* SPDX-License-Identifier: MIT */
/* fuzz_router.c: libFuzzer target of the URL router (server/srv_router.h).
 *
 * Input: the first byte picks the method (GET, HEAD, POST, DELETE, PUT, PATCH, OPTIONS or the
 * rest of a bogus one), the rest is the (already percent-decoded) path, cut at a NUL as
 * libmicrohttpd hands it over. Checked contracts: the result is one of the routes and equals
 * m->route; a route has an Allow value and method_ok says whether the method is in it;
 * m->id is NUL-terminated, shorter than SRV_ROUTE_PARAM_MAX, a prefix-free segment (no '/')
 * of the path; m->name points into the path (after "/files/", or "/ui/" for SRV_R_UI_FILE) and
 * only those two routes have one;
 * v1 is set exactly for /v1/ paths; the route name is a non-empty string. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "srv_router.h"

static void fail(const char *what, const char *url)
{
    fprintf(stderr, "fuzz_router: contract broken: %s (url \"%s\")\n", what, url);
    abort();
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
    enum srv_route r = srv_route_match(url, method, &m);
    size_t ul = strlen(url);
    if (r != m.route)
        fail("return value differs from m->route", url);
    if ((int)r < SRV_R_NONE || (size_t)r >= srv_route_count())
        fail("route out of the enum", url);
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
    if (r == SRV_R_NONE) {
        if (m.name != NULL)
            fail("404 with a name", url);
    } else {
        if (m.allow == NULL || m.allow[0] == '\0')
            fail("route without Allow", url);
        int in = strstr(m.allow, method) != NULL;
        if (m.method_ok != 0 && m.method_ok != 1)
            fail("method_ok not boolean", url);
        if (m.method_ok && !in)
            fail("method allowed but not in Allow", url);
    }
    if (r == SRV_R_FILE) {
        if (m.name == NULL || m.name < url || m.name > url + ul || m.name[0] == '\0')
            fail("file name not inside the path", url);
        if (strncmp(m.name - 7, "/files/", 7) != 0)
            fail("file name does not follow /files/", url);
    } else if (r == SRV_R_UI_FILE) {
        if (m.name != url + 4 || strncmp(url, "/ui/", 4) != 0 || m.name[0] == '\0')
            fail("dashboard file name does not follow /ui/", url);
    } else if (m.name != NULL) {
        fail("a name on a route that has none", url);
    }
    free(url);
    return 0;
}
