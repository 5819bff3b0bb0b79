/* SPDX-License-Identifier: MIT */
/* srv_router.c: path and method dispatch of the REST API (see srv_router.h). The table is the
 * whole API surface: adding an endpoint is one row here and one handler in srv_http.c. Each
 * row's path template is the path of the OpenAPI document (docs/openapi.json); the unit test
 * test_srv_openapi checks that the two list the same paths and methods. */
#include "srv_router.h"

#include <string.h>

struct row {
    enum srv_route route;
    const char *name;
    const char *allow;
    const char *path; /* template as in the OpenAPI document */
};

static const struct row rows[] = {
    {SRV_R_NONE, "none", "", NULL},
    {SRV_R_HEALTH, "health", "GET, HEAD", "/health"},
    {SRV_R_METRICS, "metrics", "GET, HEAD", "/metrics"},
    {SRV_R_JOBS, "jobs", "GET, HEAD, POST", "/v1/jobs"},
    {SRV_R_JOB, "job", "GET, HEAD, DELETE", "/v1/jobs/{id}"},
    {SRV_R_CANCEL, "cancel", "POST", "/v1/jobs/{id}/cancel"},
    {SRV_R_FILES, "files", "GET, HEAD", "/v1/jobs/{id}/files"},
    {SRV_R_FILE, "file", "GET, HEAD", "/v1/jobs/{id}/files/{name}"},
    {SRV_R_RESULT, "result", "GET, HEAD", "/v1/jobs/{id}/result"},
    {SRV_R_REPORT, "report", "GET, HEAD", "/v1/jobs/{id}/report"},
    {SRV_R_LOG, "log", "GET, HEAD", "/v1/jobs/{id}/log"},
    {SRV_R_VALIDATE, "validate", "POST", "/v1/validate"},
    {SRV_R_SCHEMA, "schema", "GET, HEAD", "/v1/schemas/job-spec.json"},
    {SRV_R_SERVICE_INFO, "service_info", "GET, HEAD", "/v1/service-info"},
    {SRV_R_SWEEPS, "sweeps", "POST", "/v1/sweeps"},
    {SRV_R_SWEEP, "sweep", "GET, HEAD", "/v1/sweeps/{id}"},
    {SRV_R_SWEEP_TABLE, "sweep_table", "GET, HEAD", "/v1/sweeps/{id}/table"},
    {SRV_R_SWEEP_CANCEL, "sweep_cancel", "POST", "/v1/sweeps/{id}/cancel"},
    {SRV_R_OPENAPI, "openapi", "GET, HEAD", "/v1/openapi.json"},
    {SRV_R_UI, "ui", "GET, HEAD", "/"},
    {SRV_R_UI_FILE, "ui_file", "GET, HEAD", "/ui/{file}"},
    {SRV_R_HISTORY, "history", "GET, HEAD", "/v1/jobs/{id}/history"},
};

_Static_assert(sizeof rows / sizeof rows[0] == SRV_R_N, "one row per route");

#define N_ROWS (sizeof rows / sizeof rows[0])

size_t srv_route_count(void)
{
    return N_ROWS;
}

const char *srv_route_path(enum srv_route r)
{
    return (size_t)r < N_ROWS ? rows[r].path : NULL;
}

const char *srv_route_allow(enum srv_route r)
{
    return (size_t)r < N_ROWS ? rows[r].allow : "";
}

const char *srv_route_name(enum srv_route r)
{
    if ((size_t)r >= N_ROWS)
        return "none";
    return rows[r].name;
}

/* 1 when method is one of the comma-separated names in allow. */
static int allowed(const char *allow, const char *method)
{
    size_t ml = strlen(method);
    const char *p = allow;
    while (*p != '\0') {
        const char *e = strchr(p, ',');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (n == ml && memcmp(p, method, n) == 0)
            return 1;
        if (e == NULL)
            break;
        p = e + 1;
        while (*p == ' ')
            p++;
    }
    return 0;
}

/* /v1/sweeps/{id}[/table|/cancel]: the route, with m->id set. */
static enum srv_route match_sweep(const char *id, struct srv_match *m)
{
    const char *slash = strchr(id, '/');
    size_t idn = slash ? (size_t)(slash - id) : strlen(id);
    enum srv_route r = SRV_R_NONE;
    if (idn == 0 || idn >= sizeof m->id)
        return SRV_R_NONE;
    if (slash == NULL)
        r = SRV_R_SWEEP;
    else if (strcmp(slash + 1, "table") == 0)
        r = SRV_R_SWEEP_TABLE;
    else if (strcmp(slash + 1, "cancel") == 0)
        r = SRV_R_SWEEP_CANCEL;
    if (r != SRV_R_NONE) {
        memcpy(m->id, id, idn);
        m->id[idn] = '\0';
    }
    return r;
}

enum srv_route srv_route_match(const char *url, const char *method, struct srv_match *m)
{
    memset(m, 0, sizeof *m);
    enum srv_route r = SRV_R_NONE;
    const char *q = url;
    if (strcmp(url, "/health") == 0) {
        r = SRV_R_HEALTH;
    } else if (strcmp(url, "/metrics") == 0) {
        r = SRV_R_METRICS;
    } else if (strcmp(url, "/") == 0) {
        r = SRV_R_UI;
    } else if (strncmp(url, "/ui/", 4) == 0 && url[4] != '\0') {
        r = SRV_R_UI_FILE;
        m->name = url + 4;
    } else if (strncmp(url, "/v1/", 4) == 0) {
        m->v1 = 1;
        q = url + 4;
        if (strcmp(q, "jobs") == 0) {
            r = SRV_R_JOBS;
        } else if (strcmp(q, "validate") == 0) {
            r = SRV_R_VALIDATE;
        } else if (strcmp(q, "schemas/job-spec.json") == 0) {
            r = SRV_R_SCHEMA;
        } else if (strcmp(q, "service-info") == 0) {
            r = SRV_R_SERVICE_INFO;
        } else if (strcmp(q, "sweeps") == 0) {
            r = SRV_R_SWEEPS;
        } else if (strncmp(q, "sweeps/", 7) == 0) {
            r = match_sweep(q + 7, m);
        } else if (strcmp(q, "openapi.json") == 0) {
            r = SRV_R_OPENAPI;
        } else if (strncmp(q, "jobs/", 5) == 0) {
            const char *id = q + 5;
            const char *slash = strchr(id, '/');
            size_t idn = slash ? (size_t)(slash - id) : strlen(id);
            if (idn > 0) {
                const char *rest = slash ? slash + 1 : NULL;
                if (rest == NULL)
                    r = SRV_R_JOB;
                else if (strcmp(rest, "cancel") == 0)
                    r = SRV_R_CANCEL;
                else if (strcmp(rest, "files") == 0)
                    r = SRV_R_FILES;
                else if (strcmp(rest, "result") == 0)
                    r = SRV_R_RESULT;
                else if (strcmp(rest, "report") == 0)
                    r = SRV_R_REPORT;
                else if (strcmp(rest, "log") == 0)
                    r = SRV_R_LOG;
                else if (strcmp(rest, "history") == 0)
                    r = SRV_R_HISTORY;
                else if (strncmp(rest, "files/", 6) == 0 && rest[6] != '\0') {
                    r = SRV_R_FILE;
                    m->name = rest + 6;
                }
                if (r != SRV_R_NONE && idn < sizeof m->id) {
                    memcpy(m->id, id, idn);
                    m->id[idn] = '\0';
                }
            }
        }
    }
    m->route = r;
    if (r == SRV_R_NONE)
        return r;
    m->allow = rows[r].allow;
    m->method_ok = allowed(m->allow, method);
    return r;
}
