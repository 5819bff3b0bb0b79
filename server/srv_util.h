/* SPDX-License-Identifier: MIT */
/* srv_util.h: small helpers shared by the daemon's modules: job ids, clocks and time formats,
 * base64url, constant-time comparison, and file-system helpers for job folders.
 *
 * Every function is thread-safe and allocation-free unless it says otherwise. */
#ifndef VELUM_SRV_UTIL_H
#define VELUM_SRV_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include <jansson.h>

#include "velum/common.h"
#include "velum/jsonb.h"

/* Room for a path under the data folder. */
#define SRV_PATH_BYTES 2048

/* A job id in lowercase RFC 4648 base32, no padding: 10 characters of the creation time (Unix
 * milliseconds, 48 bits) and 16 of 80 random bits from getrandom(2). */
#define SRV_ID_LEN 26
/* Writes a new id into out (SRV_ID_LEN + 1 bytes). Returns VL_OK, or VL_EIO when the kernel's
 * random source failed. */
int srv_id_new(char out[SRV_ID_LEN + 1], struct vl_error *err);
/* 1 when s has the exact shape of an id (length and alphabet); used to reject anything else
 * before it touches the database or the file system. */
int srv_id_valid(const char *s);

/* Wall-clock milliseconds since the Unix epoch (CLOCK_REALTIME). */
int64_t srv_now_ms(void);
/* Monotonic seconds (CLOCK_MONOTONIC). */
double srv_mono(void);

#define SRV_RFC3339_LEN 96
/* "2026-01-02T03:04:05.678Z" for ms since the epoch. */
void srv_rfc3339(int64_t ms, char out[SRV_RFC3339_LEN]);
#define SRV_HTTP_DATE_LEN 40
/* IMF-fixdate (RFC 9110 5.6.7): "Sun, 06 Nov 1994 08:49:37 GMT". */
void srv_http_date(time_t t, char out[SRV_HTTP_DATE_LEN]);
/* Parses an IMF-fixdate; returns 0 and *t, or -1 when s is not one. */
int srv_http_date_parse(const char *s, time_t *t);

/* base64url without padding. Encode writes at most 4*ceil(len/3)+1 bytes (NUL included) and
 * returns the length, or -1 when out is too small. Decode returns the length or -1 on a bad
 * character or a too small buffer. */
int srv_b64url_encode(const void *data, size_t len, char *out, size_t cap);
int srv_b64url_decode(const char *s, size_t len, void *out, size_t cap);

/* Compares two byte strings in time that depends only on their lengths' maximum (SHA-256 of
 * both, then a constant-time compare of the digests). Returns 1 when equal. */
int srv_ct_equal(const void *a, size_t alen, const void *b, size_t blen);

/* The file-system helpers return VL_OK or a VL_E* code with the reason (path and errno text) in
 * err (which may be NULL), as every function of the daemon does (docs/dev/house.md, "Errors").
 * The parsers and srv_fmt below answer -1 for "not of this shape" or "did not fit", which is
 * the caller's to word. */

/* mkdir -p with mode 0755; VL_EIO when a part cannot be made or is not a folder. */
int srv_mkdirs(const char *path, struct vl_error *err);
/* Removes a folder tree (no symlink is followed); a missing one is removed already. */
int srv_rmtree(const char *path, struct vl_error *err);
/* Writes (data, len) to dir/name through a temporary name and rename (vl_file_write of
 * velum/files.h, the solver's own); when sync, fsyncs the file and then the directory. */
int srv_write_file(const char *dir, const char *name, const void *data, size_t len, int sync,
                   struct vl_error *err);
/* Reads a whole file up to max bytes into a new NUL-terminated buffer (caller frees): VL_EIO
 * when it cannot be read or is larger than max, VL_ENOMEM. */
int srv_read_file(const char *path, size_t max, char **out, size_t *len, struct vl_error *err);

/* snprintf that returns 0, or -1 when the output was truncated or failed. */
int srv_fmt(char *buf, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* A problem list being built (the items of a 422's errors[]): the JSON array, the number of
 * problems added, and the record of a failed append (velum/jsonb.h), so that a problem that
 * could not be listed fails the answer (500) instead of going missing from it. */
struct srv_problems {
    json_t *list;
    size_t n;        /* problems added, listed or not */
    struct vl_jb jb; /* the first failed append */
};
/* An empty list (a failed json_array is recorded). */
void srv_problems_init(struct srv_problems *p);
void srv_problems_free(struct srv_problems *p);
/* Appends {"<key>": value, "message": printf(fmt, ...)} to p (key "pointer" for a place in the
 * body, "parameter" for a query parameter). The message is cut at 511 bytes. */
void srv_problem_add(struct srv_problems *p, const char *key, const char *value, const char *fmt,
                     ...) __attribute__((format(printf, 4, 5)));
/* Appends item (stolen; NULL: it could not be made) to p as one problem. */
void srv_problem_append(struct srv_problems *p, json_t *item);
/* {"errors": [the problems]}, the list moved into it (p is empty after), or NULL when a problem
 * could not be listed or the object cannot be made: a 422's extra (srv_problem_x). */
json_t *srv_problems_take(struct srv_problems *p);

#endif
