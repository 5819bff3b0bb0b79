/* SPDX-License-Identifier: MIT */
/* srv_util.c: ids, clocks, time formats, base64url, constant-time compare and file helpers of
 * the daemon (see srv_util.h for each contract). */
#include "srv_util.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sha256.h"
#include "velum/files.h"

static const char b32[] = "abcdefghijklmnopqrstuvwxyz234567";

/* The kernel's random bytes, fetched about 50 ids at a time per thread (one getrandom call
 * instead of one per id); each byte is used once. */
#define ID_POOL 512
#define ID_RANDOM 10 /* 80 bits: the 16 characters after the time */
#define ID_TIME_CHARS 10 /* 50 bits, of which the milliseconds use 48 */
static _Thread_local unsigned char id_pool[ID_POOL];
static _Thread_local size_t id_pool_left;

static int id_random(unsigned char r[ID_RANDOM], struct vl_error *err)
{
    if (id_pool_left < ID_RANDOM) {
        size_t got = 0;
        while (got < ID_POOL) {
            ssize_t n = getrandom(id_pool + got, ID_POOL - got, 0);
            if (n < 0 && errno == EINTR)
                continue;
            if (n <= 0)
                return VL_FAIL(err, VL_EIO, "the kernel's random source failed: %s",
                               n < 0 ? strerror(errno) : "no bytes");
            got += (size_t)n;
        }
        id_pool_left = ID_POOL;
    }
    memcpy(r, id_pool + ID_POOL - id_pool_left, ID_RANDOM);
    memset(id_pool + ID_POOL - id_pool_left, 0, ID_RANDOM);
    id_pool_left -= ID_RANDOM;
    return VL_OK;
}

/* The creation time first: ids made close in time share their leading characters, so the
 * jobs table's index on id takes a group commit's new ids into one or two pages (with 128
 * random bits every new id went to a random page of the index: one more page written to the
 * WAL, and later to the database, per submission). */
int srv_id_new(char out[SRV_ID_LEN + 1], struct vl_error *err)
{
    unsigned char r[ID_RANDOM];
    if (id_random(r, err) != VL_OK)
        return VL_EIO;
    uint64_t t = (uint64_t)srv_now_ms() & ((UINT64_C(1) << 48) - 1);
    for (int k = 0; k < ID_TIME_CHARS; k++)
        out[k] = b32[(t >> (5 * (ID_TIME_CHARS - 1 - k))) & 31u];
    /* 80 bits = 16 groups of 5 */
    unsigned acc = 0;
    int bits = 0;
    size_t o = ID_TIME_CHARS;
    for (size_t i = 0; i < ID_RANDOM; i++) {
        acc = (acc << 8) | r[i];
        bits += 8;
        while (bits >= 5) {
            out[o++] = b32[(acc >> (bits - 5)) & 31u];
            bits -= 5;
        }
    }
    memset(r, 0, sizeof r);
    out[SRV_ID_LEN] = '\0';
    return 0;
}

int srv_id_valid(const char *s)
{
    if (s == NULL)
        return 0;
    size_t n = 0;
    for (; s[n] != '\0'; n++) {
        if (n >= SRV_ID_LEN)
            return 0;
        if (strchr(b32, s[n]) == NULL)
            return 0;
    }
    return n == SRV_ID_LEN;
}

int64_t srv_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

double srv_mono(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void srv_rfc3339(int64_t ms, char out[SRV_RFC3339_LEN])
{
    time_t t = (time_t)(ms / 1000);
    struct tm tm;
    gmtime_r(&t, &tm);
    snprintf(out, SRV_RFC3339_LEN, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
             tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, (int)(ms % 1000));
}

static const char *wday[] = {"Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"};
static const char *mon[] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                            "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};

void srv_http_date(time_t t, char out[SRV_HTTP_DATE_LEN])
{
    struct tm tm;
    gmtime_r(&t, &tm);
    snprintf(out, SRV_HTTP_DATE_LEN, "%s, %02d %s %04d %02d:%02d:%02d GMT", wday[tm.tm_wday],
             tm.tm_mday, mon[tm.tm_mon], tm.tm_year + 1900, tm.tm_hour, tm.tm_min, tm.tm_sec);
}

int srv_http_date_parse(const char *s, time_t *t)
{
    char wd[4], mo[4], gmt[4];
    int d, y, hh, mm, ss;
    int used = 0;
    if (s == NULL)
        return -1;
    if (sscanf(s, "%3s, %d %3s %d %d:%d:%d %3s%n", wd, &d, mo, &y, &hh, &mm, &ss, gmt, &used) != 8)
        return -1;
    if (strlen(wd) != 3 || s[3] != ',' || strcmp(gmt, "GMT") != 0 || s[used] != '\0')
        return -1;
    int m = -1;
    for (int i = 0; i < 12; i++) {
        if (strcmp(mo, mon[i]) == 0)
            m = i;
    }
    if (m < 0 || d < 1 || d > 31 || y < 1970 || hh > 23 || mm > 59 || ss > 60 || hh < 0 ||
        mm < 0 || ss < 0)
        return -1;
    struct tm tm;
    memset(&tm, 0, sizeof tm);
    tm.tm_year = y - 1900;
    tm.tm_mon = m;
    tm.tm_mday = d;
    tm.tm_hour = hh;
    tm.tm_min = mm;
    tm.tm_sec = ss;
    *t = timegm(&tm);
    return 0;
}

static const char b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

int srv_b64url_encode(const void *data, size_t len, char *out, size_t cap)
{
    const unsigned char *p = data;
    size_t o = 0;
    size_t need = (len / 3) * 4 + (len % 3 ? len % 3 + 1 : 0) + 1;
    if (cap < need)
        return -1;
    size_t i = 0;
    for (; i + 3 <= len; i += 3) {
        unsigned v = ((unsigned)p[i] << 16) | ((unsigned)p[i + 1] << 8) | p[i + 2];
        out[o++] = b64[(v >> 18) & 63];
        out[o++] = b64[(v >> 12) & 63];
        out[o++] = b64[(v >> 6) & 63];
        out[o++] = b64[v & 63];
    }
    if (len - i == 1) {
        unsigned v = (unsigned)p[i] << 16;
        out[o++] = b64[(v >> 18) & 63];
        out[o++] = b64[(v >> 12) & 63];
    } else if (len - i == 2) {
        unsigned v = ((unsigned)p[i] << 16) | ((unsigned)p[i + 1] << 8);
        out[o++] = b64[(v >> 18) & 63];
        out[o++] = b64[(v >> 12) & 63];
        out[o++] = b64[(v >> 6) & 63];
    }
    out[o] = '\0';
    return (int)o;
}

int srv_b64url_decode(const char *s, size_t len, void *out, size_t cap)
{
    unsigned char *p = out;
    size_t o = 0;
    unsigned acc = 0;
    int bits = 0;
    if (len % 4 == 1)
        return -1;
    for (size_t i = 0; i < len; i++) {
        const char *q = strchr(b64, s[i]);
        if (s[i] == '\0' || q == NULL)
            return -1;
        acc = (acc << 6) | (unsigned)(q - b64);
        bits += 6;
        if (bits >= 8) {
            if (o >= cap)
                return -1;
            p[o++] = (unsigned char)(acc >> (bits - 8));
            bits -= 8;
        }
    }
    return (int)o;
}

int srv_ct_equal(const void *a, size_t alen, const void *b, size_t blen)
{
    unsigned char da[SRV_SHA256_LEN], db[SRV_SHA256_LEN];
    srv_sha256(a, alen, da);
    srv_sha256(b, blen, db);
    unsigned diff = 0;
    for (int i = 0; i < SRV_SHA256_LEN; i++)
        diff |= (unsigned)(da[i] ^ db[i]);
    return diff == 0;
}

/* mkdir -p: 0, or -1 with errno. */
static int mkdirs_errno(const char *path)
{
    char buf[4096];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] != '/' && buf[i] != '\0')
            continue;
        char c = buf[i];
        buf[i] = '\0';
        if (mkdir(buf, 0755) != 0 && errno != EEXIST)
            return -1;
        buf[i] = c;
    }
    struct stat st;
    if (stat(path, &st) != 0)
        return -1;
    if (!S_ISDIR(st.st_mode)) {
        errno = ENOTDIR;
        return -1;
    }
    return 0;
}

static int rmtree_at(int dfd, const char *name)
{
    int fd = openat(dfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOTDIR || errno == ELOOP)
            return unlinkat(dfd, name, 0);
        return errno == ENOENT ? 0 : -1;
    }
    DIR *d = fdopendir(fd);
    if (d == NULL) {
        close(fd);
        return -1;
    }
    int rc = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (rmtree_at(dirfd(d), e->d_name) != 0)
            rc = -1;
    }
    closedir(d);
    if (unlinkat(dfd, name, AT_REMOVEDIR) != 0 && errno != ENOENT)
        rc = -1;
    return rc;
}

int srv_mkdirs(const char *path, struct vl_error *err)
{
    if (mkdirs_errno(path) != 0)
        return VL_FAIL(err, VL_EIO, "cannot create the folder %s: %s", path, strerror(errno));
    return VL_OK;
}

int srv_rmtree(const char *path, struct vl_error *err)
{
    if (rmtree_at(AT_FDCWD, path) != 0)
        return VL_FAIL(err, VL_EIO, "cannot remove %s: %s", path, strerror(errno));
    return VL_OK;
}

int srv_write_file(const char *dir, const char *name, const void *data, size_t len, int sync,
                   struct vl_error *err)
{
    return vl_file_write(dir, name, data, len, sync ? VL_WRITE_SYNC : 0, err);
}

/* Reads path whole (see srv_read_file): 0, or -1 with errno. */
static int read_errno(const char *path, size_t max, char **out, size_t *len)
{
    *out = NULL;
    *len = 0;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    struct stat st;
    if (fstat(fd, &st) != 0) {
        close(fd);
        return -1;
    }
    if ((uint64_t)st.st_size > max) {
        close(fd);
        errno = EFBIG;
        return -1;
    }
    size_t cap = (size_t)st.st_size;
    char *buf = malloc(cap + 1);
    if (buf == NULL) {
        close(fd);
        errno = ENOMEM;
        return -1;
    }
    size_t off = 0;
    while (off < cap) {
        ssize_t n = read(fd, buf + off, cap - off);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            int e = errno;
            free(buf);
            close(fd);
            errno = e;
            return -1;
        }
        if (n == 0)
            break;
        off += (size_t)n;
    }
    close(fd);
    buf[off] = '\0';
    *out = buf;
    *len = off;
    return 0;
}

int srv_read_file(const char *path, size_t max, char **out, size_t *len, struct vl_error *err)
{
    if (read_errno(path, max, out, len) == 0)
        return VL_OK;
    if (errno == ENOMEM)
        return VL_FAIL(err, VL_ENOMEM, "out of memory reading %s", path);
    if (errno == EFBIG)
        return VL_FAIL(err, VL_EIO, "%s is larger than %zu bytes", path, max);
    return VL_FAIL(err, VL_EIO, "cannot read %s: %s", path, strerror(errno));
}

int srv_fmt(char *buf, size_t cap, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, cap, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= cap)
        return -1;
    return 0;
}

void srv_problems_init(struct srv_problems *p)
{
    *p = (struct srv_problems){json_array(), 0, {0}};
    if (p->list == NULL)
        vl_jb_fail(&p->jb, "errors");
}

void srv_problems_free(struct srv_problems *p)
{
    json_decref(p->list);
    p->list = NULL;
}

void srv_problem_append(struct srv_problems *p, json_t *item)
{
    p->n++;
    vl_jb_append(&p->jb, p->list, item);
}

void srv_problem_add(struct srv_problems *p, const char *key, const char *value, const char *fmt,
                     ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    srv_problem_append(p, json_pack("{s:s, s:s}", key, value, "message", msg));
}

json_t *srv_problems_take(struct srv_problems *p)
{
    json_t *list = vl_jb_take(&p->jb, p->list);
    p->list = NULL;
    return list != NULL ? json_pack("{s:o}", "errors", list) : NULL;
}
