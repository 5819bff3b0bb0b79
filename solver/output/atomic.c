/* SPDX-License-Identifier: MIT */
/* output/atomic.c: small result files written all-or-nothing (report.json, result.xdmf,
 * preview.svg): DIR/.NAME.tmp is written, fsynced and renamed to DIR/NAME, then the directory is
 * fsynced. A reader of DIR/NAME sees the old file or the complete new one, never a prefix; a
 * failed write (full disk, file-size limit, no permission) leaves no temporary behind. */

#include "velum-internal/check.h"
#include "velum/output.h"
#include "velum/output_extra.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* A plain file name: not empty, no '/', not "." or "..". */
static int name_valid(const char *name)
{
    return name != NULL && name[0] != '\0' && strchr(name, '/') == NULL && strcmp(name, ".") != 0 &&
           strcmp(name, "..") != 0;
}

static int fsync_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    int r = fsync(fd);
    int e = errno;
    close(fd);
    if (r != 0 && e != EINVAL && e != ENOTSUP) {
        errno = e;
        return -1;
    }
    return 0;
}

int vl_file_write_atomic(const char *dir, const char *name, const void *data, size_t len,
                         struct vl_error *err)
{
    int rc = VL_OK;
    int fd = -1;
    int made = 0;
    char tmp[VL_OUT_PATH_MAX], final[VL_OUT_PATH_MAX];

    if (dir == NULL || dir[0] == '\0' || !name_valid(name) || (len > 0 && data == NULL))
        FAIL(err, VL_EINTERNAL, "vl_file_write_atomic: bad arguments (%s)",
             name != NULL ? name : "(null)");
    int n1 = snprintf(tmp, sizeof tmp, "%s/.%s.tmp", dir, name);
    int n2 = snprintf(final, sizeof final, "%s/%s", dir, name);
    if (n1 < 0 || (size_t)n1 >= sizeof tmp || n2 < 0 || (size_t)n2 >= sizeof final)
        FAIL(err, VL_EIO, "path too long: %.200s/%s", dir, name);

    fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        FAIL(err, VL_EIO, "cannot create %s: %s", tmp, strerror(errno));
    made = 1;
    const char *p = data;
    size_t left = len;
    while (left > 0) {
        ssize_t w = write(fd, p, left);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            FAIL(err, VL_EIO, "cannot write %s: %s", tmp, strerror(errno));
        if (w == 0)
            FAIL(err, VL_EIO, "cannot write %s: no progress", tmp);
        p += w;
        left -= (size_t)w;
    }
    if (fsync(fd) != 0)
        FAIL(err, VL_EIO, "cannot fsync %s: %s", tmp, strerror(errno));
    int closed = close(fd);
    fd = -1;
    if (closed != 0)
        FAIL(err, VL_EIO, "cannot close %s: %s", tmp, strerror(errno));
    if (rename(tmp, final) != 0)
        FAIL(err, VL_EIO, "cannot rename %s to %s: %s", tmp, final, strerror(errno));
    made = 0;
    if (fsync_dir(dir) != 0)
        FAIL(err, VL_EIO, "cannot fsync directory %s after writing %s: %s", dir, name,
             strerror(errno));
cleanup:
    if (fd >= 0)
        close(fd);
    if (made)
        unlink(tmp);
    return rc;
}

int vl_json_write_atomic(const char *dir, const char *name, const json_t *j,
                         struct vl_error *err)
{
    int rc = VL_OK;
    char *text = NULL;

    if (j == NULL)
        FAIL(err, VL_EINTERNAL, "vl_json_write_atomic: no JSON value for %s",
             name != NULL ? name : "(null)");
    /* UTF-8 is kept as it is (no JSON_ENSURE_ASCII); 17 digits make every double round-trip.
     * json_dumpb into our own buffer: jansson's allocator may not be free(). */
    size_t flags = JSON_INDENT(1) | JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY;
    size_t len = json_dumpb(j, NULL, 0, flags);
    if (len == 0)
        FAIL(err, VL_EINTERNAL, "cannot encode %s as JSON", name != NULL ? name : "(null)");
    text = malloc(len + 1);
    if (text == NULL)
        FAIL(err, VL_ENOMEM, "out of memory encoding %s", name != NULL ? name : "(null)");
    if (json_dumpb(j, text, len, flags) != len)
        FAIL(err, VL_EINTERNAL, "JSON encoding of %s changed size", name != NULL ? name : "(null)");
    text[len] = '\n';
    CHECK(vl_file_write_atomic(dir, name, text, len + 1, err));
cleanup:
    free(text);
    return rc;
}
