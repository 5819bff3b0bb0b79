/* SPDX-License-Identifier: MIT */
/* srv_hdr.h: parsing of the HTTP request headers the API honours: Range (one byte range),
 * entity tags for If-None-Match / If-Range, the JSON media type and bearer credentials.
 * Pure functions on strings; no allocation. */
#ifndef VELUM_SRV_HDR_H
#define VELUM_SRV_HDR_H

#include <stddef.h>
#include <stdint.h>
#include <time.h>

enum srv_range_result {
    SRV_RANGE_NONE,         /* absent, malformed, several ranges, or ignored: send 200 */
    SRV_RANGE_OK,           /* [*first, *last] inclusive, within the file: send 206 */
    SRV_RANGE_UNSATISFIABLE /* send 416 with Content-Range: bytes * / size */
};

/* Interprets a Range header value against a representation of `size` bytes (RFC 9110 14.1):
 * "bytes=a-b", "bytes=a-", "bytes=-n". A last position past the end is clipped; a first
 * position at or past the end is unsatisfiable; a suffix range of a non-empty file longer than
 * the file is the whole file; a suffix range of an empty file is ignored (200 with an empty
 * body, so tailing a log that has nothing yet is not an error). hdr may be NULL. */
enum srv_range_result srv_range_parse(const char *hdr, uint64_t size, uint64_t *first,
                                      uint64_t *last);

/* 1 when an If-None-Match value (a list of entity tags or "*") matches etag by the weak
 * comparison (RFC 9110 8.8.3.2): W/ prefixes are ignored on both sides. */
int srv_etag_match_weak(const char *header, const char *etag);
/* 1 when an If-Range value lets the range apply: either a strong entity tag identical to
 * etag (a weak one never matches), or an HTTP date exactly equal to mtime. */
int srv_if_range_ok(const char *header, const char *etag, time_t mtime);

/* 1 when a Content-Type value is application/json (any case), with an optional charset
 * parameter that, when present, is utf-8. */
int srv_is_json_type(const char *ct);

/* Finds the credentials of "Authorization: Bearer TOKEN". Returns 1 and (*tok, *len) pointing
 * into hdr, or 0 when hdr is NULL or of another scheme. */
int srv_bearer(const char *hdr, const char **tok, size_t *len);

#endif
