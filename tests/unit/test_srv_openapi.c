/* SPDX-License-Identifier: MIT */
/* test_srv_openapi.c: the OpenAPI document embedded in velumd (docs/openapi.json) and the
 * route table (what the handler files srv_h_*.c register) list the same API: every route's path
 * template is a path of the document with exactly the methods of that path's rows (its Allow
 * value) as operations, every path of the document is a route, and the router really maps each
 * template (with sample values in its {parameters}) to a row of that template. */
#include <ctype.h>
#include <jansson.h>
#include <stdio.h>
#include <string.h>

#include "srv_router.h"
#include "srv_static.h"
#include "unit.h"

static const char *const http_methods[] = {"get", "put", "post", "delete",
                                           "options", "head", "patch", "trace"};

static json_t *load_doc(void)
{
    const struct srv_static *d = srv_static_get("openapi.json");
    if (d == NULL)
        return NULL;
    json_error_t je;
    json_t *doc = json_loadb(d->body, d->len, 0, &je);
    if (doc == NULL)
        fprintf(stderr, "openapi.json:%d:%d: %s\n", je.line, je.column, je.text);
    return doc;
}

/* 1 when method (lowercase) is in the route's Allow list. */
static int in_allow(const char *allow, const char *method)
{
    char up[16];
    size_t n = strlen(method);
    if (n >= sizeof up)
        return 0;
    for (size_t i = 0; i <= n; i++)
        up[i] = (char)toupper((unsigned char)method[i]);
    for (const char *p = strstr(allow, up); p != NULL; p = strstr(p + 1, up)) {
        int start = p == allow || p[-1] == ' ';
        int end = p[n] == '\0' || p[n] == ',';
        if (start && end)
            return 1;
    }
    return 0;
}

/* The template with sample values: {id} a valid job id, {name} and {file} real file names. */
static void instantiate(const char *tmpl, char *out, size_t cap)
{
    size_t o = 0;
    for (const char *p = tmpl; *p != '\0' && o + 32 < cap;) {
        const char *v = NULL;
        if (strncmp(p, "{id}", 4) == 0)
            v = "abcdefghijklmnopqrstuvwxyz";
        else if (strncmp(p, "{name}", 6) == 0)
            v = "log.txt";
        else if (strncmp(p, "{file}", 6) == 0)
            v = "app.js";
        if (v != NULL) {
            o += (size_t)snprintf(out + o, cap - o, "%s", v);
            p = strchr(p, '}') + 1;
        } else {
            out[o++] = *p++;
        }
    }
    out[o] = '\0';
}

TEST(every_route_is_documented)
{
    json_t *doc = load_doc();
    EXPECT(doc != NULL);
    json_t *paths = json_object_get(doc, "paths");
    EXPECT(json_is_object(paths));
    EXPECT(srv_route_count() > 0);
    for (size_t r = 0; r < srv_route_count(); r++) {
        const struct srv_route *row = srv_route_at(r);
        const char *path = row->path;
        const char *allow = srv_route_allow(row);
        json_t *item = json_object_get(paths, path);
        if (item == NULL)
            fprintf(stderr, "route %s (%s) is not in the document\n", path, allow);
        EXPECT(item != NULL);
        for (size_t k = 0; k < sizeof http_methods / sizeof http_methods[0]; k++) {
            int doc_has = json_object_get(item, http_methods[k]) != NULL;
            int route_has = in_allow(allow, http_methods[k]);
            if (doc_has != route_has)
                fprintf(stderr, "%s %s: the router %s it, the document %s it\n",
                        http_methods[k], path, route_has ? "takes" : "refuses",
                        doc_has ? "lists" : "does not list");
            EXPECT(doc_has == route_has);
        }
        char url[256];
        struct srv_match m;
        instantiate(path, url, sizeof url);
        EXPECT(srv_route_match(url, row->method, &m) == row && m.method_ok);
        EXPECT(srv_route_match(url, "GET", &m) != NULL && strcmp(m.route->path, path) == 0);
    }
    json_decref(doc);
}

TEST(every_documented_path_is_a_route)
{
    json_t *doc = load_doc();
    const char *path;
    json_t *item;
    json_object_foreach(json_object_get(doc, "paths"), path, item) {
        int found = 0;
        for (size_t r = 0; r < srv_route_count() && !found; r++)
            found = strcmp(srv_route_at(r)->path, path) == 0;
        if (!found)
            fprintf(stderr, "the document has %s, the router does not\n", path);
        EXPECT(found);
    }
    EXPECT(json_object_size(json_object_get(doc, "paths")) > 0);
    json_decref(doc);
}

int main(void)
{
    RUN(every_route_is_documented);
    RUN(every_documented_path_is_a_route);
    UNIT_END();
}
