/* SPDX-License-Identifier: MIT */
/* output/checkpoint.c: the checkpoint container (velum/checkpoint.h). A checkpoint is built in
 * memory section by section and written with one atomic file write; reading checks the whole
 * file before any section is handed out. */

#include "velum/checkpoint.h"
#include "velum/output_extra.h"

#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MAGIC "VELUMCK1"
#define MAGIC_LEN 8
#define HEAD_BYTES (MAGIC_LEN + 16)             /* magic, hash, section count */
#define SECTION_HEAD (VL_CKPT_NAME_MAX + 8)      /* name, size */
#define FILE_MAX ((size_t)64 << 30)             /* no checkpoint is larger (64 GiB) */

struct vl_ckpt {
    unsigned char *buf; /* the file's bytes (without the checksum while being written) */
    size_t len, cap;
    uint64_t hash, count;
};

static uint64_t fnv1a(const unsigned char *p, size_t n, uint64_t h)
{
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 1099511628211ull;
    return h;
}
#define FNV_SEED 1469598103934665603ull

uint64_t vl_ckpt_spec_hash(const struct vl_scene *s)
{
    char *text = json_dumps(s->spec, JSON_COMPACT | JSON_SORT_KEYS | JSON_REAL_PRECISION(17));
    uint64_t h = text != NULL ? fnv1a((const unsigned char *)text, strlen(text), FNV_SEED) : 0;
    free(text);
    return h;
}

static int grow(struct vl_ckpt *c, size_t more)
{
    if (more > FILE_MAX - c->len)
        return -1;
    if (c->len + more <= c->cap)
        return 0;
    size_t cap = c->cap ? c->cap : 4096;
    while (cap < c->len + more)
        cap *= 2;
    unsigned char *nb = realloc(c->buf, cap);
    if (nb == NULL)
        return -1;
    c->buf = nb;
    c->cap = cap;
    return 0;
}

static void put_u64(unsigned char *p, uint64_t v)
{
    memcpy(p, &v, sizeof v);
}

static uint64_t get_u64(const unsigned char *p)
{
    uint64_t v;
    memcpy(&v, p, sizeof v);
    return v;
}

struct vl_ckpt *vl_ckpt_new(uint64_t hash)
{
    struct vl_ckpt *c = vl_calloc(1, sizeof *c);
    if (c == NULL || grow(c, HEAD_BYTES) != 0) {
        vl_ckpt_free(c);
        return NULL;
    }
    memcpy(c->buf, MAGIC, MAGIC_LEN);
    put_u64(c->buf + MAGIC_LEN, hash);
    put_u64(c->buf + MAGIC_LEN + 8, 0);
    c->len = HEAD_BYTES;
    c->hash = hash;
    return c;
}

void vl_ckpt_free(struct vl_ckpt *c)
{
    if (c == NULL)
        return;
    free(c->buf);
    free(c);
}

int vl_ckpt_put(struct vl_ckpt *c, const char *name, const void *data, size_t size,
                struct vl_error *err)
{
    if (strlen(name) >= VL_CKPT_NAME_MAX)
        return VL_FAIL(err, VL_EINTERNAL, "checkpoint section name %s is too long", name);
    if (grow(c, SECTION_HEAD + size) != 0)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the checkpoint (%zu bytes more)", size);
    unsigned char *p = c->buf + c->len;
    memset(p, 0, VL_CKPT_NAME_MAX);
    memcpy(p, name, strlen(name));
    put_u64(p + VL_CKPT_NAME_MAX, (uint64_t)size);
    if (size > 0)
        memcpy(p + SECTION_HEAD, data, size);
    c->len += SECTION_HEAD + size;
    c->count++;
    put_u64(c->buf + MAGIC_LEN + 8, c->count);
    return VL_OK;
}

int vl_ckpt_write(const struct vl_ckpt *c, const char *dir, struct vl_error *err)
{
    struct vl_ckpt *w = (struct vl_ckpt *)c; /* the checksum is appended past len, then dropped */
    if (grow(w, 8) != 0)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the checkpoint");
    put_u64(w->buf + w->len, fnv1a(w->buf, w->len, FNV_SEED));
    return vl_file_write_atomic(dir, VL_CKPT_FILE, w->buf, w->len + 8, err);
}

/* Reads DIR/checkpoint.bin whole into *buf (*len bytes); VL_ESPEC when absent or unreadable. */
static int read_whole(const char *dir, unsigned char **buf, size_t *len, struct vl_error *err)
{
    int rc = VL_OK;
    char path[VL_OUT_PATH_MAX];
    int fd = -1;
    *buf = NULL;
    if (snprintf(path, sizeof path, "%s/%s", dir, VL_CKPT_FILE) >= (int)sizeof path)
        VL_FAIL_GOTO(err, VL_ESPEC, "checkpoint path too long");
    fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat st;
    if (fd < 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "no checkpoint (%s: %s)", path, strerror(errno));
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || (uint64_t)st.st_size > FILE_MAX)
        VL_FAIL_GOTO(err, VL_ESPEC, "checkpoint %s is not a readable file of a usable size", path);
    *len = (size_t)st.st_size;
    *buf = vl_malloc_array(*len > 0 ? *len : 1, 1);
    if (*buf == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a checkpoint of %zu bytes", *len);
    size_t got = 0;
    while (got < *len) {
        ssize_t r = read(fd, *buf + got, *len - got);
        if (r <= 0)
            VL_FAIL_GOTO(err, VL_ESPEC, "checkpoint %s could not be read whole", path);
        got += (size_t)r;
    }
cleanup:
    if (fd >= 0)
        close(fd);
    if (rc != VL_OK) {
        free(*buf);
        *buf = NULL;
    }
    return rc;
}

/* Checks the layout of buf (len bytes): every section inside it, nothing after the checksum. */
static int check_layout(const unsigned char *buf, size_t len, uint64_t *count,
                        struct vl_error *err)
{
    if (len < HEAD_BYTES + 8 || memcmp(buf, MAGIC, MAGIC_LEN) != 0)
        return VL_FAIL(err, VL_ESPEC, "the checkpoint is not a Velum checkpoint (or is cut short)");
    if (get_u64(buf + len - 8) != fnv1a(buf, len - 8, FNV_SEED))
        return VL_FAIL(err, VL_ESPEC, "the checkpoint's checksum does not match (truncated or corrupt)");
    *count = get_u64(buf + MAGIC_LEN + 8);
    size_t at = HEAD_BYTES;
    for (uint64_t k = 0; k < *count; k++) {
        if (len - 8 - at < SECTION_HEAD)
            return VL_FAIL(err, VL_ESPEC, "the checkpoint's section %llu runs past its end",
                           (unsigned long long)k);
        uint64_t sz = get_u64(buf + at + VL_CKPT_NAME_MAX);
        if (sz > len - 8 - at - SECTION_HEAD || buf[at + VL_CKPT_NAME_MAX - 1] != '\0')
            return VL_FAIL(err, VL_ESPEC, "the checkpoint's section %llu is malformed",
                           (unsigned long long)k);
        at += SECTION_HEAD + (size_t)sz;
    }
    if (at != len - 8)
        return VL_FAIL(err, VL_ESPEC, "the checkpoint has %zu bytes past its sections", len - 8 - at);
    return VL_OK;
}

int vl_ckpt_read(const char *dir, uint64_t hash, struct vl_ckpt **out, struct vl_error *err)
{
    int rc = VL_OK;
    unsigned char *buf = NULL;
    size_t len = 0;
    uint64_t count = 0;
    struct vl_ckpt *c = NULL;
    *out = NULL;
    VL_CHECK(read_whole(dir, &buf, &len, err));
    VL_CHECK(check_layout(buf, len, &count, err));
    if (get_u64(buf + MAGIC_LEN) != hash)
        VL_FAIL_GOTO(err, VL_ESPEC, "the checkpoint was made from another spec (hash %016llx, this spec "
             "%016llx)", (unsigned long long)get_u64(buf + MAGIC_LEN), (unsigned long long)hash);
    c = vl_calloc(1, sizeof *c);
    if (c == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    c->buf = buf;
    c->len = len - 8;
    c->cap = len;
    c->hash = hash;
    c->count = count;
    buf = NULL;
    *out = c;
cleanup:
    free(buf);
    return rc;
}

/* The section `name`: its bytes and size, or NULL. */
static const unsigned char *find(const struct vl_ckpt *c, const char *name, size_t *size)
{
    size_t at = HEAD_BYTES;
    for (uint64_t k = 0; k < c->count; k++) {
        uint64_t sz = get_u64(c->buf + at + VL_CKPT_NAME_MAX);
        if (strncmp((const char *)c->buf + at, name, VL_CKPT_NAME_MAX) == 0) {
            *size = (size_t)sz;
            return c->buf + at + SECTION_HEAD;
        }
        at += SECTION_HEAD + (size_t)sz;
    }
    return NULL;
}

int vl_ckpt_get(const struct vl_ckpt *c, const char *name, void *data, size_t size,
                struct vl_error *err)
{
    size_t have = 0;
    const unsigned char *p = find(c, name, &have);
    if (p == NULL)
        return VL_FAIL(err, VL_ESPEC, "the checkpoint has no section %s", name);
    if (have != size)
        return VL_FAIL(err, VL_ESPEC, "the checkpoint's section %s has %zu bytes, not %zu", name,
                       have, size);
    if (size > 0)
        memcpy(data, p, size);
    return VL_OK;
}

size_t vl_ckpt_size(const struct vl_ckpt *c, const char *name)
{
    size_t have = 0;
    return find(c, name, &have) != NULL ? have : 0;
}

void vl_ckpt_remove(const char *dir)
{
    char path[VL_OUT_PATH_MAX];
    if (snprintf(path, sizeof path, "%s/%s", dir, VL_CKPT_FILE) < (int)sizeof path)
        unlink(path);
}
