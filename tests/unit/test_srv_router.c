/* SPDX-License-Identifier: MIT */
/* test_srv_router.c: every path of docs/api.md maps to its route and methods; other
 * methods give 405 with the Allow list computed from the route table; anything else is 404;
 * the rights each route needs; the matcher on a table registered here. */
#include <string.h>

#include "srv_router.h"
#include "unit.h"

/* The name of the route (url, method) matches, "none" for 404. */
static const char *m(const char *url, const char *method, struct srv_match *x)
{
    const struct srv_route *r = srv_route_match(url, method, x);
    if (r != x->route)
        return "(return value differs from x->route)";
    return srv_route_name(r);
}

static int eq(const char *a, const char *b)
{
    return a != NULL && b != NULL && strcmp(a, b) == 0;
}

/* 1 when m() found a route. */
static int hit(const char *name)
{
    return !eq(name, "none") && name[0] != '(';
}

TEST(routes)
{
    struct srv_match x;
    EXPECT(eq(m("/health", "GET", &x), "health") && x.method_ok && !x.v1);
    EXPECT(eq(m("/metrics", "GET", &x), "metrics") && x.method_ok);
    EXPECT(eq(m("/v1/jobs", "POST", &x), "jobs") && x.method_ok && x.v1);
    EXPECT(eq(m("/v1/jobs", "GET", &x), "jobs") && x.method_ok);
    EXPECT(eq(m("/v1/jobs/abc", "GET", &x), "job") && strcmp(x.id, "abc") == 0);
    EXPECT(eq(m("/v1/jobs/abc", "DELETE", &x), "job") && x.method_ok);
    EXPECT(eq(m("/v1/jobs/abc/cancel", "POST", &x), "cancel") && x.method_ok);
    EXPECT(eq(m("/v1/jobs/abc/files", "HEAD", &x), "files") && x.method_ok);
    EXPECT(eq(m("/v1/jobs/abc/files/result.h5", "GET", &x), "file"));
    EXPECT(strcmp(x.name, "result.h5") == 0 && strcmp(x.id, "abc") == 0);
    EXPECT(eq(m("/v1/jobs/abc/files/../../etc/passwd", "GET", &x), "file"));
    EXPECT(strcmp(x.name, "../../etc/passwd") == 0);
    EXPECT(eq(m("/v1/jobs/abc/result", "GET", &x), "result"));
    EXPECT(eq(m("/v1/jobs/abc/report", "HEAD", &x), "report") && x.method_ok);
    EXPECT(eq(m("/v1/jobs/abc/log", "GET", &x), "log"));
    EXPECT(eq(m("/v1/validate", "POST", &x), "validate") && x.method_ok);
    EXPECT(eq(m("/v1/schemas/job-spec.json", "GET", &x), "schema"));
    EXPECT(eq(m("/v1/service-info", "GET", &x), "service_info"));
    EXPECT(eq(m("/v1/sweeps", "POST", &x), "sweeps") && x.method_ok && x.v1);
    EXPECT(eq(m("/v1/sweeps", "GET", &x), "sweeps") && !x.method_ok);
    EXPECT(eq(m("/v1/sweeps/abc", "GET", &x), "sweep") && strcmp(x.id, "abc") == 0);
    EXPECT(eq(m("/v1/sweeps/abc/table", "GET", &x), "sweep_table") && x.method_ok);
    EXPECT(eq(m("/v1/sweeps/abc/cancel", "POST", &x), "sweep_cancel") && x.method_ok);
    EXPECT(eq(m("/v1/sweeps/abc/other", "GET", &x), "none"));
    EXPECT(eq(m("/v1/sweeps/", "GET", &x), "none"));
}

TEST(methods)
{
    struct srv_match x;
    EXPECT(eq(m("/v1/jobs", "PUT", &x), "jobs") && !x.method_ok);
    EXPECT(strcmp(x.allow, "GET, HEAD, POST") == 0);
    EXPECT(eq(m("/v1/jobs/abc", "POST", &x), "job") && !x.method_ok);
    EXPECT(strcmp(x.allow, "GET, HEAD, DELETE") == 0);
    EXPECT(eq(m("/v1/jobs/abc/cancel", "GET", &x), "cancel") && !x.method_ok);
    EXPECT(strcmp(x.allow, "POST") == 0);
    EXPECT(eq(m("/v1/validate", "GET", &x), "validate") && !x.method_ok);
    EXPECT(eq(m("/health", "POST", &x), "health") && !x.method_ok);
    EXPECT(eq(m("/v1/jobs/abc/files/x", "DELETE", &x), "file") && !x.method_ok);
    /* method names are case-sensitive (RFC 9110 9.1) */
    EXPECT(eq(m("/v1/jobs", "get", &x), "jobs") && !x.method_ok);
}

TEST(dashboard)
{
    struct srv_match x;
    EXPECT(eq(m("/", "GET", &x), "ui") && x.method_ok && !x.v1);
    EXPECT(eq(m("/", "POST", &x), "ui") && !x.method_ok);
    EXPECT(eq(m("/ui/app.js", "HEAD", &x), "ui_file") && x.method_ok && !x.v1 &&
           strcmp(x.name, "app.js") == 0);
    EXPECT(eq(m("/v1/openapi.json", "GET", &x), "openapi") && x.method_ok && x.v1);
}

TEST(not_found)
{
    struct srv_match x;
    EXPECT(eq(m("", "GET", &x), "none"));
    EXPECT(eq(m("//", "GET", &x), "none"));
    EXPECT(eq(m("/ui/", "GET", &x), "none"));
    EXPECT(eq(m("/ui", "GET", &x), "none"));
    EXPECT(eq(m("/v1", "GET", &x), "none"));
    EXPECT(eq(m("/v1/", "GET", &x), "none"));
    EXPECT(eq(m("/v1/jobs/", "GET", &x), "none"));
    EXPECT(eq(m("/v1/jobs/abc/", "GET", &x), "none"));
    EXPECT(eq(m("/v1/jobs/abc/files/", "GET", &x), "none"));
    EXPECT(eq(m("/v1/jobs/abc/bogus", "GET", &x), "none"));
    EXPECT(eq(m("/v2/jobs", "GET", &x), "none"));
    EXPECT(eq(m("/healthz", "GET", &x), "none"));
    EXPECT(eq(m("/v1/jobsx", "GET", &x), "none"));
    EXPECT(eq(m("/v1/schemas/other.json", "GET", &x), "none"));
}

TEST(allow_and_rights)
{
    struct srv_match x;
    EXPECT(eq(m("/v1/jobs", "PUT", &x), "jobs") && eq(x.allow, "GET, HEAD, POST"));
    EXPECT(eq(m("/v1/jobs/abc", "PATCH", &x), "job") && eq(x.allow, "GET, HEAD, DELETE"));
    EXPECT(eq(m("/v1/jobs/abc/cancel", "GET", &x), "cancel") && eq(x.allow, "POST"));
    EXPECT(eq(m("/v1/jobs/abc/files/a/b", "POST", &x), "file") && eq(x.allow, "GET, HEAD"));
    EXPECT(eq(x.name, "a/b") && eq(x.id, "abc"));
    EXPECT(hit(m("/v1/jobs", "POST", &x)) && x.route->right == SRV_RIGHT_SUBMIT &&
           (x.route->flags & SRV_ROUTE_BODY));
    EXPECT(hit(m("/v1/jobs", "GET", &x)) && x.route->right == SRV_RIGHT_READ &&
           !(x.route->flags & SRV_ROUTE_BODY));
    EXPECT(hit(m("/v1/jobs/abc", "DELETE", &x)) && x.route->right == SRV_RIGHT_ADMIN);
    EXPECT(hit(m("/v1/jobs/abc/cancel", "POST", &x)) && x.route->right == SRV_RIGHT_CANCEL);
    EXPECT(hit(m("/v1/sweeps/abc/cancel", "POST", &x)) && x.route->right == SRV_RIGHT_CANCEL);
    EXPECT(hit(m("/v1/validate", "POST", &x)) && x.route->right == SRV_RIGHT_SUBMIT &&
           (x.route->flags & SRV_ROUTE_BODY));
    EXPECT(hit(m("/v1/sweeps", "POST", &x)) && (x.route->flags & SRV_ROUTE_BODY));
    EXPECT(hit(m("/v1/jobs/abc/cancel", "POST", &x)) && !(x.route->flags & SRV_ROUTE_BODY));
    /* an id longer than the buffer still routes (the handler answers 404 for it) */
    char url[300];
    memset(url, 0, sizeof url);
    memcpy(url, "/v1/jobs/", 9);
    memset(url + 9, 'a', 200);
    EXPECT(eq(m(url, "GET", &x), "job") && x.id[0] == '\0');
}

static enum MHD_Result nothing(struct srv_req *r, struct MHD_Connection *c)
{
    (void)r;
    (void)c;
    return MHD_NO;
}

/* A table of this test's own: two parameters, a rest-of-path one, methods registered out of
 * order (the Allow value keeps GET, HEAD, POST, PUT, PATCH, DELETE). */
static const struct srv_route extra[] = {
    {"DELETE", "/t/{a}/x/{b}", "t_x", SRV_RIGHT_ADMIN, 0, nothing},
    {"PUT", "/t/{a}/x/{b}", "t_x", SRV_RIGHT_ADMIN, 0, nothing},
    {"GET", "/t/{a}/x/{b}", "t_x", SRV_RIGHT_READ, 0, nothing},
    {"PATCH", "/t/{a}/rest/{p}", "t_rest", SRV_RIGHT_ADMIN, SRV_ROUTE_REST, nothing},
};

TEST(registered_here)
{
    size_t n0 = srv_route_count();
    srv_route_register(extra, sizeof extra / sizeof extra[0]);
    EXPECT(srv_route_count() == n0 + 4);
    EXPECT(srv_route_at(n0) == &extra[0] && srv_route_at(n0 + 4) == NULL);
    EXPECT(eq(srv_route_allow(&extra[0]), "GET, HEAD, PUT, DELETE"));
    struct srv_match x;
    EXPECT(eq(m("/t/one/x/two", "HEAD", &x), "t_x") && x.method_ok && eq(x.id, "one"));
    EXPECT(x.name == NULL && x.route == &extra[2]);
    EXPECT(eq(m("/t/one/x/two", "PUT", &x), "t_x") && x.route == &extra[1]);
    EXPECT(eq(m("/t/one/x/two", "POST", &x), "t_x") && !x.method_ok);
    EXPECT(eq(x.allow, "GET, HEAD, PUT, DELETE"));
    EXPECT(eq(m("/t/one/x/two/three", "GET", &x), "none"));
    EXPECT(eq(m("/t/one/x/", "GET", &x), "none"));
    EXPECT(eq(m("/t//x/two", "GET", &x), "none"));
    EXPECT(eq(m("/t/one/rest/a/b/c", "PATCH", &x), "t_rest") && eq(x.name, "a/b/c"));
    EXPECT(eq(x.id, "one") && eq(x.allow, "PATCH"));
    EXPECT(eq(m("/t/one/rest/", "PATCH", &x), "none"));
}

int main(void)
{
    RUN(routes);
    RUN(methods);
    RUN(dashboard);
    RUN(not_found);
    RUN(allow_and_rights);
    RUN(registered_here);
    UNIT_END();
}
