/* SPDX-License-Identifier: MIT */
/* test_srv_hdr.c: Range (RFC 9110 14.1.2), entity tags, If-Range, media type, bearer parsing,
 * ids, base64url and HTTP dates. Expected values are the RFC's own examples where it has them
 * (a 10000-byte representation: bytes=-500 is 9500-9999, bytes=9500- likewise). */
#include <string.h>

#include "srv_hdr.h"
#include "srv_util.h"
#include "unit.h"

TEST(range)
{
    uint64_t a = 0, b = 0;
    EXPECT(srv_range_parse(NULL, 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("bytes=0-499", 10000, &a, &b) == SRV_RANGE_OK);
    EXPECT(a == 0 && b == 499);
    EXPECT(srv_range_parse("bytes=500-999", 10000, &a, &b) == SRV_RANGE_OK);
    EXPECT(a == 500 && b == 999);
    EXPECT(srv_range_parse("bytes=-500", 10000, &a, &b) == SRV_RANGE_OK);
    EXPECT(a == 9500 && b == 9999);
    EXPECT(srv_range_parse("bytes=9500-", 10000, &a, &b) == SRV_RANGE_OK);
    EXPECT(a == 9500 && b == 9999);
    EXPECT(srv_range_parse("bytes=0-0", 10000, &a, &b) == SRV_RANGE_OK);
    EXPECT(a == 0 && b == 0);
    /* last past the end is clipped; suffix longer than the file is the whole file */
    EXPECT(srv_range_parse("bytes=10-1000000", 100, &a, &b) == SRV_RANGE_OK);
    EXPECT(a == 10 && b == 99);
    EXPECT(srv_range_parse("bytes=-1000", 100, &a, &b) == SRV_RANGE_OK);
    EXPECT(a == 0 && b == 99);
    EXPECT(srv_range_parse("BYTES = 1-2", 100, &a, &b) == SRV_RANGE_OK);
    /* unsatisfiable */
    EXPECT(srv_range_parse("bytes=100-", 100, &a, &b) == SRV_RANGE_UNSATISFIABLE);
    EXPECT(srv_range_parse("bytes=200-300", 100, &a, &b) == SRV_RANGE_UNSATISFIABLE);
    EXPECT(srv_range_parse("bytes=-0", 100, &a, &b) == SRV_RANGE_UNSATISFIABLE);
    EXPECT(srv_range_parse("bytes=0-", 0, &a, &b) == SRV_RANGE_UNSATISFIABLE);
    /* ignored: malformed, other units, several ranges, reversed, suffix of an empty file */
    EXPECT(srv_range_parse("bytes=5-1", 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("bytes=0-1,5-6", 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("items=0-1", 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("bytes=abc", 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("bytes=1-2x", 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("bytes=-", 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("bytes=99999999999999999999-", 100, &a, &b) == SRV_RANGE_NONE);
    EXPECT(srv_range_parse("bytes=-10", 0, &a, &b) == SRV_RANGE_NONE);
}

TEST(etags)
{
    EXPECT(srv_etag_match_weak("W/\"v3\"", "W/\"v3\"") == 1);
    EXPECT(srv_etag_match_weak("\"v3\"", "W/\"v3\"") == 1);
    EXPECT(srv_etag_match_weak("\"a\", W/\"v3\"", "W/\"v3\"") == 1);
    EXPECT(srv_etag_match_weak("W/\"v4\"", "W/\"v3\"") == 0);
    EXPECT(srv_etag_match_weak("*", "W/\"v3\"") == 1);
    EXPECT(srv_etag_match_weak("garbage", "W/\"v3\"") == 0);
    EXPECT(srv_etag_match_weak(NULL, "W/\"v3\"") == 0);
    /* If-Range: strong compare only, or an exact date */
    EXPECT(srv_if_range_ok(NULL, "\"x\"", 0) == 1);
    EXPECT(srv_if_range_ok("\"x\"", "\"x\"", 0) == 1);
    EXPECT(srv_if_range_ok("\"y\"", "\"x\"", 0) == 0);
    EXPECT(srv_if_range_ok("W/\"x\"", "\"x\"", 0) == 0);
    EXPECT(srv_if_range_ok("Sun, 06 Nov 1994 08:49:37 GMT", "\"x\"", 784111777) == 1);
    EXPECT(srv_if_range_ok("Sun, 06 Nov 1994 08:49:38 GMT", "\"x\"", 784111777) == 0);
}

TEST(dates)
{
    char d[SRV_HTTP_DATE_LEN];
    srv_http_date(784111777, d);
    EXPECT(strcmp(d, "Sun, 06 Nov 1994 08:49:37 GMT") == 0);
    time_t t = 0;
    EXPECT(srv_http_date_parse(d, &t) == 0);
    EXPECT(t == 784111777);
    EXPECT(srv_http_date_parse("Sunday, 06-Nov-94 08:49:37 GMT", &t) == -1);
    EXPECT(srv_http_date_parse("Sun, 06 Nov 1994 08:49:37 UTC", &t) == -1);
    char r[SRV_RFC3339_LEN];
    srv_rfc3339(784111777123LL, r);
    EXPECT(strcmp(r, "1994-11-06T08:49:37.123Z") == 0);
}

TEST(media_and_bearer)
{
    EXPECT(srv_is_json_type("application/json") == 1);
    EXPECT(srv_is_json_type("Application/JSON; charset=UTF-8") == 1);
    EXPECT(srv_is_json_type("application/json;charset=\"utf-8\"") == 1);
    EXPECT(srv_is_json_type("application/json; charset=latin1") == 0);
    EXPECT(srv_is_json_type("text/plain") == 0);
    EXPECT(srv_is_json_type("application/jsonx") == 0);
    EXPECT(srv_is_json_type(NULL) == 0);
    const char *t;
    size_t n;
    EXPECT(srv_bearer("Bearer abc.def", &t, &n) == 1);
    EXPECT(n == 7 && memcmp(t, "abc.def", 7) == 0);
    EXPECT(srv_bearer("bearer   tok  ", &t, &n) == 1);
    EXPECT(n == 3);
    EXPECT(srv_bearer("Basic dXNlcg==", &t, &n) == 0);
    EXPECT(srv_bearer("Bearer", &t, &n) == 0);
    EXPECT(srv_bearer("Bearertok", &t, &n) == 0);
}

TEST(ids_and_b64)
{
    char a[SRV_ID_LEN + 1], b[SRV_ID_LEN + 1];
    EXPECT(srv_id_new(a, NULL) == VL_OK);
    EXPECT(srv_id_new(b, NULL) == VL_OK);
    EXPECT(strlen(a) == SRV_ID_LEN);
    EXPECT(srv_id_valid(a) && srv_id_valid(b));
    EXPECT(strcmp(a, b) != 0);
    /* across several refills of the per-thread pool of random bytes (32 ids each): every id
     * well formed and none repeated (a repeat of 80 random bits within a millisecond would be a
     * reused byte) */
    static char many[200][SRV_ID_LEN + 1];
    int distinct = 1;
    for (int i = 0; i < 200; i++) {
        EXPECT(srv_id_new(many[i], NULL) == VL_OK && srv_id_valid(many[i]));
        for (int k = 0; k < i; k++)
            distinct = distinct && strcmp(many[i], many[k]) != 0;
    }
    EXPECT(distinct);
    /* the first 10 characters are the creation time in Unix milliseconds (50 bits), so that
     * ids made close in time share their leading characters (the id index's locality) */
    int64_t t0 = srv_now_ms();
    char c[SRV_ID_LEN + 1];
    EXPECT(srv_id_new(c, NULL) == VL_OK);
    int64_t t1 = srv_now_ms();
    static const char alpha[] = "abcdefghijklmnopqrstuvwxyz234567";
    int64_t t = 0;
    for (int k = 0; k < 10; k++)
        t = t * 32 + (int64_t)(strchr(alpha, c[k]) - alpha);
    EXPECT(t >= t0 && t <= t1);
    EXPECT(!srv_id_valid("../../etc/passwd"));
    EXPECT(!srv_id_valid("ABCDEFGHIJKLMNOPQRSTUVWXYZ"));
    EXPECT(!srv_id_valid(""));
    char e[64];
    unsigned char back[64];
    EXPECT(srv_b64url_encode("hello?>", 7, e, sizeof e) == 10);
    EXPECT(strcmp(e, "aGVsbG8_Pg") == 0);
    EXPECT(srv_b64url_decode(e, strlen(e), back, sizeof back) == 7);
    EXPECT(memcmp(back, "hello?>", 7) == 0);
    EXPECT(srv_b64url_decode("a$", 2, back, sizeof back) == -1);
    EXPECT(srv_b64url_decode("a", 1, back, sizeof back) == -1);
}

int main(void)
{
    RUN(range);
    RUN(etags);
    RUN(dates);
    RUN(media_and_bearer);
    RUN(ids_and_b64);
    UNIT_END();
}
