/* SPDX-License-Identifier: MIT */
/* util/files.c: all-or-nothing file writes (velum/files.h): DIR/.NAME.tmp is written, fsynced
 * and renamed to DIR/NAME, then the directory is fsynced. A reader of DIR/NAME sees the old file
 * or the complete new one, never a prefix; a failed write (full disk, file-size limit, no
 * permission) leaves no temporary behind. */

#include "velum/common.h"
#include "velum/fault.h"
#include "velum/files.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PATH_MAX_BYTES 4096

ssize_t vl_sys_write(int fd, const void *buf, size_t n)
{
    if (vl_fault_sim(VL_FAULT_FILE_WRITE)) {
        errno = ENOSPC;
        return -1;
    }
    return write(fd, buf, n);
}

int vl_sys_fsync(int fd)
{
    if (vl_fault_sim(VL_FAULT_FILE_FSYNC)) {
        errno = EIO;
        return -1;
    }
    return fsync(fd);
}

int vl_sys_rename(const char *from, const char *to)
{
    if (vl_fault_sim(VL_FAULT_FILE_RENAME)) {
        errno = EIO;
        return -1;
    }
    return rename(from, to);
}

int vl_fsync_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    int r = vl_sys_fsync(fd);
    int e = errno;
    close(fd);
    if (r != 0 && e != EINVAL && e != ENOTSUP) {
        errno = e;
        return -1;
    }
    return 0;
}

/* A plain file name: not empty, no '/', not "." or "..". */
static int name_valid(const char *name)
{
    return name != NULL && name[0] != '\0' && strchr(name, '/') == NULL && strcmp(name, ".") != 0 &&
           strcmp(name, "..") != 0;
}

static int write_all(int fd, const char *tmp, const char *p, size_t left, struct vl_error *err)
{
    while (left > 0) {
        ssize_t w = vl_sys_write(fd, p, left);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            return VL_FAIL(err, VL_EIO, "cannot write %s: %s", tmp, strerror(errno));
        if (w == 0) {
            errno = EIO;
            return VL_FAIL(err, VL_EIO, "cannot write %s: no progress", tmp);
        }
        p += w;
        left -= (size_t)w;
    }
    return VL_OK;
}

int vl_file_write(const char *dir, const char *name, const void *data, size_t len, int flags,
                  struct vl_error *err)
{
    int rc = VL_OK;
    int fd = -1;
    int made = 0;
    char tmp[PATH_MAX_BYTES], final[PATH_MAX_BYTES];

    if (dir == NULL || dir[0] == '\0' || !name_valid(name) || (len > 0 && data == NULL)) {
        errno = EINVAL;
        VL_FAIL_GOTO(err, VL_EINTERNAL, "vl_file_write: bad arguments (%s)", name != NULL ? name : "(null)");
    }
    int n1 = snprintf(tmp, sizeof tmp, "%s/.%s.tmp", dir, name);
    int n2 = snprintf(final, sizeof final, "%s/%s", dir, name);
    if (n1 < 0 || (size_t)n1 >= sizeof tmp || n2 < 0 || (size_t)n2 >= sizeof final) {
        errno = ENAMETOOLONG;
        VL_FAIL_GOTO(err, VL_EIO, "path too long: %.200s/%s", dir, name);
    }
    fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot create %s: %s", tmp, strerror(errno));
    made = 1;
    VL_CHECK(write_all(fd, tmp, data, len, err));
    if ((flags & VL_WRITE_SYNC) && vl_sys_fsync(fd) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot fsync %s: %s", tmp, strerror(errno));
    int closed = close(fd);
    fd = -1;
    if (closed != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot close %s: %s", tmp, strerror(errno));
    if (vl_sys_rename(tmp, final) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot rename %s to %s: %s", tmp, final, strerror(errno));
    made = 0;
    if ((flags & VL_WRITE_SYNC) && vl_fsync_dir(dir) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot fsync directory %s after writing %s: %s", dir, name,
                     strerror(errno));
cleanup:;
    int e = errno;
    if (fd >= 0)
        close(fd);
    if (made)
        unlink(tmp);
    errno = e;
    return rc;
}

int vl_file_write_atomic(const char *dir, const char *name, const void *data, size_t len,
                         struct vl_error *err)
{
    return vl_file_write(dir, name, data, len, VL_WRITE_SYNC, err);
}
