/* SPDX-License-Identifier: MIT */
/* srv_router.c: path and method dispatch of the REST API (see srv_router.h). The table is the
 * whole API surface: adding an endpoint is one row here and one handler in srv_http.c. */
#include "srv_router.h"

#include <string.h>

struct row {
    enum srv_route route;
    const char *name;
    const char *allow;
};

static const struct row rows[] = {
    {SRV_R_NONE, "none", ""},
    {SRV_R_HEALTH, "health", "GET, HEAD"},
    {SRV_R_METRICS, "metrics", "GET, HEAD"},
    {SRV_R_JOBS, "jobs", "GET, HEAD, POST"},
    {SRV_R_JOB, "job", "GET, HEAD, DELETE"},
    {SRV_R_CANCEL, "cancel", "POST"},
    {SRV_R_FILES, "files", "GET, HEAD"},
    {SRV_R_FILE, "file", "GET, HEAD"},
    {SRV_R_RESULT, "result", "GET, HEAD"},
    {SRV_R_REPORT, "report", "GET, HEAD"},
    {SRV_R_LOG, "log", "GET, HEAD"},
    {SRV_R_VALIDATE, "validate", "POST"},
    {SRV_R_SCHEMA, "schema", "GET, HEAD"},
    {SRV_R_SERVICE_INFO, "service_info", "GET, HEAD"},
    {SRV_R_HISTORY, "history", "GET, HEAD"},
};

const char *srv_route_name(enum srv_route r)
{
    if ((size_t)r >= sizeof rows / sizeof rows[0])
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

enum srv_route srv_route_match(const char *url, const char *method, struct srv_match *m)
{
    memset(m, 0, sizeof *m);
    enum srv_route r = SRV_R_NONE;
    const char *q = url;
    if (strcmp(url, "/health") == 0) {
        r = SRV_R_HEALTH;
    } else if (strcmp(url, "/metrics") == 0) {
        r = SRV_R_METRICS;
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
