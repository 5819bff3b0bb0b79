/* SPDX-License-Identifier: MIT */
/* fuzz_hdr.c: libFuzzer target of the request-header parsers (server/srv_hdr.h) and of the
 * two helpers that read client-supplied header and query text (srv_http_date_parse for
 * If-Range, srv_b64url_decode for page_token).
 *
 * Input layout: 8 bytes of representation size (little endian, only for Range), 8 bytes of
 * file mtime, then the header value; the value is also split at its first NUL-free '\n' into
 * (header, entity tag) for the entity-tag functions. Checked contracts: a satisfiable range
 * lies inside the file (first <= last < size); a suffix or open range never reaches past the
 * end; bearer credentials point into the header, are non-empty and carry no surrounding
 * blanks; a decoded page token never exceeds its buffer; an If-Range date applies only when it
 * is exactly the Last-Modified text of the file's mtime. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "srv_hdr.h"
#include "srv_util.h"

#define MAX_VALUE 8192

static void fail(const char *what)
{
    fprintf(stderr, "fuzz_hdr: contract broken: %s\n", what);
    abort();
}

static uint64_t le64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--)
        v = (v << 8) | p[i];
    return v;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 16 || size - 16 > MAX_VALUE)
        return 0;
    uint64_t fsize = le64(data);
    time_t mtime = (time_t)(le64(data + 8) & 0xffffffffffull);
    size_t n = size - 16;
    /* Header values reach us as NUL-terminated strings (libmicrohttpd): cut at a NUL. */
    char *v = malloc(n + 1);
    if (v == NULL)
        return 0;
    memcpy(v, data + 16, n);
    v[n] = '\0';

    uint64_t a = 0, b = 0;
    enum srv_range_result rr = srv_range_parse(v, fsize, &a, &b);
    if (rr == SRV_RANGE_OK && !(a <= b && b < fsize))
        fail("Range outside the file");
    if (rr != SRV_RANGE_OK && rr != SRV_RANGE_NONE && rr != SRV_RANGE_UNSATISFIABLE)
        fail("Range result out of its enum");
    /* the small sizes are where the edge cases are */
    rr = srv_range_parse(v, fsize & 0xff, &a, &b);
    if (rr == SRV_RANGE_OK && !(a <= b && b < (fsize & 0xff)))
        fail("Range outside a small file");

    const char *tok = NULL;
    size_t tl = 0;
    if (srv_bearer(v, &tok, &tl)) {
        size_t vl = strlen(v);
        if (tok < v || tok + tl > v + vl || tl == 0)
            fail("bearer token not inside the header");
        if (tok[0] == ' ' || tok[0] == '\t' || tok[tl - 1] == ' ' || tok[tl - 1] == '\t')
            fail("bearer token with surrounding blanks");
        if (srv_ct_equal(tok, tl, tok, tl) != 1)
            fail("constant-time compare of a token with itself");
    }
    (void)srv_is_json_type(v);

    /* entity tags: header before the first '\n', our tag after it */
    char *nl = strchr(v, '\n');
    const char *etag = "\"5-1f-0\"";
    if (nl != NULL) {
        *nl = '\0';
        etag = nl + 1;
    }
    int m1 = srv_etag_match_weak(v, etag);
    if (m1 != 0 && m1 != 1)
        fail("etag match not boolean");
    if (srv_etag_match_weak(etag, etag) != 1 && etag[0] == '"' && strchr(etag + 1, '"') != NULL &&
        strchr(etag + 1, '"')[1] == '\0')
        fail("a well-formed entity tag does not match itself");
    (void)srv_if_range_ok(v, etag, mtime);
    (void)srv_if_range_ok(v, NULL, mtime);

    /* If-Range with a date applies only to the exact Last-Modified text of mtime */
    const char *h = v;
    while (*h == ' ' || *h == '\t')
        h++;
    if (h[0] != '"' && !(h[0] == 'W' && h[1] == '/') && srv_if_range_ok(v, etag, mtime)) {
        char lm[SRV_HTTP_DATE_LEN];
        srv_http_date(mtime, lm);
        if (strcmp(lm, h) != 0) {
            fprintf(stderr, "If-Range \"%s\" applied to a file modified \"%s\"\n", h, lm);
            fail("If-Range date applied without being the exact Last-Modified");
        }
    }
    time_t t = 0;
    if (srv_http_date_parse(v, &t) == 0) {
        char back[SRV_HTTP_DATE_LEN];
        srv_http_date(t, back);
        if (srv_if_range_ok(v, etag, t) != (strcmp(back, h) == 0))
            fail("If-Range with a parsed date: applies iff the text is canonical");
    }

    char raw[64];
    int dn = srv_b64url_decode(v, strlen(v), raw, sizeof raw - 1);
    if (dn > (int)(sizeof raw - 1))
        fail("base64url decode past its buffer");
    if (dn >= 0) {
        char enc[128];
        int en = srv_b64url_encode(raw, (size_t)dn, enc, sizeof enc);
        if (en < 0)
            fail("re-encode of decoded data failed");
    }
    free(v);
    return 0;
}
