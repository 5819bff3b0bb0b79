/* SPDX-License-Identifier: MIT */
/* test_srv_router.c: every path of docs/api.md maps to its route and methods; other
 * methods give 405 with the route's Allow list; anything else is 404. */
#include <string.h>

#include "srv_router.h"
#include "unit.h"

static enum srv_route m(const char *url, const char *method, struct srv_match *x)
{
    return srv_route_match(url, method, x);
}

TEST(routes)
{
    struct srv_match x;
    EXPECT(m("/health", "GET", &x) == SRV_R_HEALTH && x.method_ok && !x.v1);
    EXPECT(m("/metrics", "GET", &x) == SRV_R_METRICS && x.method_ok);
    EXPECT(m("/v1/jobs", "POST", &x) == SRV_R_JOBS && x.method_ok && x.v1);
    EXPECT(m("/v1/jobs", "GET", &x) == SRV_R_JOBS && x.method_ok);
    EXPECT(m("/v1/jobs/abc", "GET", &x) == SRV_R_JOB && strcmp(x.id, "abc") == 0);
    EXPECT(m("/v1/jobs/abc", "DELETE", &x) == SRV_R_JOB && x.method_ok);
    EXPECT(m("/v1/jobs/abc/cancel", "POST", &x) == SRV_R_CANCEL && x.method_ok);
    EXPECT(m("/v1/jobs/abc/files", "HEAD", &x) == SRV_R_FILES && x.method_ok);
    EXPECT(m("/v1/jobs/abc/files/result.h5", "GET", &x) == SRV_R_FILE);
    EXPECT(strcmp(x.name, "result.h5") == 0 && strcmp(x.id, "abc") == 0);
    EXPECT(m("/v1/jobs/abc/files/../../etc/passwd", "GET", &x) == SRV_R_FILE);
    EXPECT(strcmp(x.name, "../../etc/passwd") == 0);
    EXPECT(m("/v1/jobs/abc/result", "GET", &x) == SRV_R_RESULT);
    EXPECT(m("/v1/jobs/abc/report", "HEAD", &x) == SRV_R_REPORT && x.method_ok);
    EXPECT(m("/v1/jobs/abc/log", "GET", &x) == SRV_R_LOG);
    EXPECT(m("/v1/validate", "POST", &x) == SRV_R_VALIDATE && x.method_ok);
    EXPECT(m("/v1/schemas/job-spec.json", "GET", &x) == SRV_R_SCHEMA);
    EXPECT(m("/v1/service-info", "GET", &x) == SRV_R_SERVICE_INFO);
    EXPECT(m("/v1/sweeps", "POST", &x) == SRV_R_SWEEPS && x.method_ok && x.v1);
    EXPECT(m("/v1/sweeps", "GET", &x) == SRV_R_SWEEPS && !x.method_ok);
    EXPECT(m("/v1/sweeps/abc", "GET", &x) == SRV_R_SWEEP && strcmp(x.id, "abc") == 0);
    EXPECT(m("/v1/sweeps/abc/table", "GET", &x) == SRV_R_SWEEP_TABLE && x.method_ok);
    EXPECT(m("/v1/sweeps/abc/cancel", "POST", &x) == SRV_R_SWEEP_CANCEL && x.method_ok);
    EXPECT(m("/v1/sweeps/abc/other", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/sweeps/", "GET", &x) == SRV_R_NONE);
}

TEST(methods)
{
    struct srv_match x;
    EXPECT(m("/v1/jobs", "PUT", &x) == SRV_R_JOBS && !x.method_ok);
    EXPECT(strcmp(x.allow, "GET, HEAD, POST") == 0);
    EXPECT(m("/v1/jobs/abc", "POST", &x) == SRV_R_JOB && !x.method_ok);
    EXPECT(strcmp(x.allow, "GET, HEAD, DELETE") == 0);
    EXPECT(m("/v1/jobs/abc/cancel", "GET", &x) == SRV_R_CANCEL && !x.method_ok);
    EXPECT(strcmp(x.allow, "POST") == 0);
    EXPECT(m("/v1/validate", "GET", &x) == SRV_R_VALIDATE && !x.method_ok);
    EXPECT(m("/health", "POST", &x) == SRV_R_HEALTH && !x.method_ok);
    EXPECT(m("/v1/jobs/abc/files/x", "DELETE", &x) == SRV_R_FILE && !x.method_ok);
    /* method names are case-sensitive (RFC 9110 9.1) */
    EXPECT(m("/v1/jobs", "get", &x) == SRV_R_JOBS && !x.method_ok);
}

TEST(dashboard)
{
    struct srv_match x;
    EXPECT(m("/", "GET", &x) == SRV_R_UI && x.method_ok && !x.v1);
    EXPECT(m("/", "POST", &x) == SRV_R_UI && !x.method_ok);
    EXPECT(m("/ui/app.js", "HEAD", &x) == SRV_R_UI_FILE && x.method_ok && !x.v1 &&
           strcmp(x.name, "app.js") == 0);
    EXPECT(m("/v1/openapi.json", "GET", &x) == SRV_R_OPENAPI && x.method_ok && x.v1);
}

TEST(not_found)
{
    struct srv_match x;
    EXPECT(m("", "GET", &x) == SRV_R_NONE);
    EXPECT(m("//", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/ui/", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/ui", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/jobs/", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/jobs/abc/", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/jobs/abc/files/", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/jobs/abc/bogus", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v2/jobs", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/healthz", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/jobsx", "GET", &x) == SRV_R_NONE);
    EXPECT(m("/v1/schemas/other.json", "GET", &x) == SRV_R_NONE);
}

int main(void)
{
    RUN(routes);
    RUN(methods);
    RUN(dashboard);
    RUN(not_found);
    UNIT_END();
}
