/* SPDX-License-Identifier: MIT */
/* srv_static.c: the embedded documents (see srv_static.h). Their texts are C arrays that the
 * build generates with config/embed.sh. */
#include "srv_static.h"

#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "sha256.h"

extern const char srv_openapi_text[];
extern const char srv_ui_index_html[];
extern const char srv_ui_app_js[];
extern const char srv_ui_app_css[];

static struct srv_static docs[] = {
    {"openapi.json", srv_openapi_text, 0, "application/json", NULL, 0},
    {"index.html", srv_ui_index_html, 0, "text/html; charset=utf-8", NULL, 1},
    {"app.js", srv_ui_app_js, 0, "text/javascript; charset=utf-8", NULL, 1},
    {"app.css", srv_ui_app_css, 0, "text/css; charset=utf-8", NULL, 1},
};
#define N_DOCS (sizeof docs / sizeof docs[0])

static char etags[N_DOCS][40];
static pthread_once_t once = PTHREAD_ONCE_INIT;

static void init(void)
{
    for (size_t i = 0; i < N_DOCS; i++) {
        char hex[SRV_SHA256_HEX_LEN + 1];
        docs[i].len = strlen(docs[i].body);
        srv_sha256_hex_of(docs[i].body, docs[i].len, hex);
        snprintf(etags[i], sizeof etags[i], "\"%.32s\"", hex);
        docs[i].etag = etags[i];
    }
}

const struct srv_static *srv_static_get(const char *name)
{
    pthread_once(&once, init);
    for (size_t i = 0; i < N_DOCS; i++) {
        if (strcmp(docs[i].name, name) == 0)
            return &docs[i];
    }
    return NULL;
}
