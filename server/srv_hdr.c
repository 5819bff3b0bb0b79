/* SPDX-License-Identifier: MIT */
/* srv_hdr.c: Range, entity-tag, media-type and bearer parsing (see srv_hdr.h). */
#include "srv_hdr.h"

#include <ctype.h>
#include <string.h>
#include <strings.h>

#include "srv_util.h"

static const char *skip_ows(const char *p)
{
    while (*p == ' ' || *p == '\t')
        p++;
    return p;
}

/* Parses digits into *v; returns the end or NULL when there are none or on overflow. */
static const char *parse_u64(const char *p, uint64_t *v)
{
    uint64_t x = 0;
    const char *s = p;
    while (*p >= '0' && *p <= '9') {
        unsigned d = (unsigned)(*p - '0');
        if (x > (UINT64_MAX - d) / 10)
            return NULL;
        x = x * 10 + d;
        p++;
    }
    if (p == s)
        return NULL;
    *v = x;
    return p;
}

enum srv_range_result srv_range_parse(const char *hdr, uint64_t size, uint64_t *first,
                                      uint64_t *last)
{
    if (hdr == NULL)
        return SRV_RANGE_NONE;
    const char *p = skip_ows(hdr);
    if (strncasecmp(p, "bytes", 5) != 0)
        return SRV_RANGE_NONE;
    p = skip_ows(p + 5);
    if (*p != '=')
        return SRV_RANGE_NONE;
    p = skip_ows(p + 1);
    if (strchr(p, ',') != NULL)
        return SRV_RANGE_NONE; /* several ranges: RFC 9110 lets us ignore Range */
    uint64_t a = 0, b = 0;
    if (*p == '-') {
        p = parse_u64(p + 1, &b);
        if (p == NULL || *skip_ows(p) != '\0')
            return SRV_RANGE_NONE;
        if (size == 0)
            return SRV_RANGE_NONE;
        if (b == 0)
            return SRV_RANGE_UNSATISFIABLE;
        *first = b >= size ? 0 : size - b;
        *last = size - 1;
        return SRV_RANGE_OK;
    }
    p = parse_u64(p, &a);
    if (p == NULL || *p != '-')
        return SRV_RANGE_NONE;
    p++;
    int open_end = 1;
    if (*p >= '0' && *p <= '9') {
        p = parse_u64(p, &b);
        if (p == NULL)
            return SRV_RANGE_NONE;
        open_end = 0;
    }
    if (*skip_ows(p) != '\0')
        return SRV_RANGE_NONE;
    if (!open_end && b < a)
        return SRV_RANGE_NONE; /* invalid range-spec: ignore the header */
    if (a >= size)
        return SRV_RANGE_UNSATISFIABLE;
    *first = a;
    *last = (open_end || b >= size) ? size - 1 : b;
    return SRV_RANGE_OK;
}

/* Next entity tag in a list: sets (*t, *n) to the opaque quoted part including quotes, *weak
 * to whether W/ preceded it. Returns the position after it, or NULL at the end or on junk. */
static const char *next_etag(const char *p, const char **t, size_t *n, int *weak)
{
    while (*p == ' ' || *p == '\t' || *p == ',')
        p++;
    if (*p == '\0')
        return NULL;
    *weak = 0;
    if (p[0] == 'W' && p[1] == '/') {
        *weak = 1;
        p += 2;
    }
    if (*p != '"')
        return NULL;
    const char *q = strchr(p + 1, '"');
    if (q == NULL)
        return NULL;
    *t = p;
    *n = (size_t)(q - p + 1);
    return q + 1;
}

static void strip_weak(const char *etag, const char **t, size_t *n, int *weak)
{
    *weak = 0;
    if (etag[0] == 'W' && etag[1] == '/') {
        *weak = 1;
        etag += 2;
    }
    *t = etag;
    *n = strlen(etag);
}

int srv_etag_match_weak(const char *header, const char *etag)
{
    if (header == NULL || etag == NULL)
        return 0;
    if (strcmp(skip_ows(header), "*") == 0)
        return 1;
    const char *et;
    size_t en;
    int ew;
    strip_weak(etag, &et, &en, &ew);
    const char *p = header;
    const char *t;
    size_t n;
    int w;
    while ((p = next_etag(p, &t, &n, &w)) != NULL) {
        if (n == en && memcmp(t, et, n) == 0)
            return 1;
    }
    return 0;
}

int srv_if_range_ok(const char *header, const char *etag, time_t mtime)
{
    if (header == NULL)
        return 1;
    const char *h = skip_ows(header);
    if (h[0] == '"' || (h[0] == 'W' && h[1] == '/')) {
        if (h[0] == 'W')
            return 0;
        if (etag == NULL || etag[0] == 'W')
            return 0;
        size_t hl = strlen(h);
        while (hl > 0 && (h[hl - 1] == ' ' || h[hl - 1] == '\t'))
            hl--;
        return hl == strlen(etag) && memcmp(h, etag, hl) == 0;
    }
    /* A date applies only when it is exactly the Last-Modified we would send (RFC 9110
     * 13.1.5): the parser alone lets a wrong weekday or "31 Feb" through (found by
     * tests/fuzz/fuzz_hdr), so the text must also be the canonical form of its time. */
    time_t t;
    if (srv_http_date_parse(h, &t) != 0 || t != mtime)
        return 0;
    char canon[SRV_HTTP_DATE_LEN];
    srv_http_date(t, canon);
    return strcmp(canon, h) == 0;
}

int srv_is_json_type(const char *ct)
{
    if (ct == NULL)
        return 0;
    const char *p = skip_ows(ct);
    static const char mt[] = "application/json";
    if (strncasecmp(p, mt, sizeof mt - 1) != 0)
        return 0;
    p = skip_ows(p + sizeof mt - 1);
    while (*p == ';') {
        p = skip_ows(p + 1);
        const char *eq = strchr(p, '=');
        if (eq == NULL)
            return 0;
        size_t kn = (size_t)(eq - p);
        while (kn > 0 && (p[kn - 1] == ' ' || p[kn - 1] == '\t'))
            kn--;
        const char *v = skip_ows(eq + 1);
        const char *end = strchr(v, ';');
        size_t vn = end ? (size_t)(end - v) : strlen(v);
        while (vn > 0 && (v[vn - 1] == ' ' || v[vn - 1] == '\t'))
            vn--;
        if (vn >= 2 && v[0] == '"' && v[vn - 1] == '"') {
            v++;
            vn -= 2;
        }
        if (kn == 7 && strncasecmp(p, "charset", 7) == 0) {
            if (!(vn == 5 && strncasecmp(v, "utf-8", 5) == 0) &&
                !(vn == 4 && strncasecmp(v, "utf8", 4) == 0))
                return 0;
        }
        p = end ? end : v + strlen(v);
    }
    return *skip_ows(p) == '\0';
}

int srv_bearer(const char *hdr, const char **tok, size_t *len)
{
    if (hdr == NULL)
        return 0;
    const char *p = skip_ows(hdr);
    if (strncasecmp(p, "Bearer", 6) != 0 || (p[6] != ' ' && p[6] != '\t'))
        return 0;
    p = skip_ows(p + 6);
    size_t n = strlen(p);
    while (n > 0 && (p[n - 1] == ' ' || p[n - 1] == '\t'))
        n--;
    if (n == 0)
        return 0;
    *tok = p;
    *len = n;
    return 1;
}
