/* SPDX-License-Identifier: MIT */
/* srv_static.h: the documents embedded in velumd at build time: the OpenAPI document
 * (docs/openapi.json) and the dashboard's page, script and style sheet (server/ui/). */
#ifndef VELUM_SRV_STATIC_H
#define VELUM_SRV_STATIC_H

#include <stddef.h>

struct srv_static {
    const char *name;  /* "openapi.json", "index.html", "app.js", "app.css" */
    const char *body;
    size_t len;
    const char *ctype;
    const char *etag;  /* strong: the first 32 hex digits of the body's SHA-256, quoted */
    int ui;            /* a dashboard file: served with the Content-Security-Policy */
};

/* The embedded document of that name, or NULL. Thread-safe (the ETags are computed once). */
const struct srv_static *srv_static_get(const char *name);

/* The dashboard's Content-Security-Policy: everything from this origin only, no inline script
 * or style, no eval, no plugins, no framing; images may also be blob: URLs (a preview fetched
 * with the bearer token). */
#define SRV_UI_CSP                                                                          \
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; "      \
    "connect-src 'self'; form-action 'none'; frame-ancestors 'none'; base-uri 'none'"

#endif
