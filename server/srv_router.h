/* SPDX-License-Identifier: MIT */
/* srv_router.h: maps a request path and method to one of the API's routes (docs/api.md).
 * A path no route has is 404; a known path with another method is 405 and the
 * route's Allow value. Path parameters point into the URL (borrowed). */
#ifndef VELUM_SRV_ROUTER_H
#define VELUM_SRV_ROUTER_H

#include <stddef.h>

enum srv_route {
    SRV_R_NONE = 0,
    SRV_R_HEALTH,
    SRV_R_METRICS,
    SRV_R_JOBS,        /* /v1/jobs */
    SRV_R_JOB,         /* /v1/jobs/{id} */
    SRV_R_CANCEL,      /* /v1/jobs/{id}/cancel */
    SRV_R_FILES,       /* /v1/jobs/{id}/files */
    SRV_R_FILE,        /* /v1/jobs/{id}/files/{name} */
    SRV_R_RESULT,      /* /v1/jobs/{id}/result */
    SRV_R_REPORT,      /* /v1/jobs/{id}/report */
    SRV_R_LOG,         /* /v1/jobs/{id}/log */
    SRV_R_VALIDATE,    /* /v1/validate */
    SRV_R_SCHEMA,      /* /v1/schemas/job-spec.json */
    SRV_R_SERVICE_INFO, /* /v1/service-info */
    SRV_R_SWEEPS,       /* /v1/sweeps */
    SRV_R_SWEEP,        /* /v1/sweeps/{id} */
    SRV_R_SWEEP_TABLE,  /* /v1/sweeps/{id}/table */
    SRV_R_SWEEP_CANCEL, /* /v1/sweeps/{id}/cancel */
    SRV_R_OPENAPI,      /* /v1/openapi.json */
    SRV_R_UI,           /* / (the dashboard) */
    SRV_R_UI_FILE,      /* /ui/{file} */
    SRV_R_HISTORY,      /* /v1/jobs/{id}/history (?format=csv) */
    SRV_R_N             /* the number of routes (not a route) */
};

#define SRV_ROUTE_PARAM_MAX 128

struct srv_match {
    enum srv_route route;
    int method_ok;       /* 0: answer 405 with allow */
    const char *allow;   /* e.g. "GET, HEAD, DELETE" (static) */
    char id[SRV_ROUTE_PARAM_MAX]; /* {id}, "" when the route has none or it is too long */
    const char *name;    /* {name} of SRV_R_FILE, {file} of SRV_R_UI_FILE: the rest of the path
                          * (may contain '/') */
    int v1;              /* the path is under /v1 (authentication applies) */
};

/* Fills m for (url, method). Returns m->route (SRV_R_NONE = 404). */
enum srv_route srv_route_match(const char *url, const char *method, struct srv_match *m);
/* A short stable name of a route for logs and metrics ("jobs", "job", "file", ...). */
const char *srv_route_name(enum srv_route r);
/* The table, for the test that compares it with the OpenAPI document: routes are 0 (none) to
 * srv_route_count() - 1; the path template ("/v1/jobs/{id}", NULL for none) and the Allow value
 * of each. */
size_t srv_route_count(void);
const char *srv_route_path(enum srv_route r);
const char *srv_route_allow(enum srv_route r);

#endif
