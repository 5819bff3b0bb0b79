/* SPDX-License-Identifier: MIT */
/* velum/files.h: files written all-or-nothing, for the solver (report.json, result.xdmf,
 * preview.svg, result.h5's publication) and the daemon (spec.json, slurm.sh, velumd.addr).
 *
 * The system calls go through vl_sys_write / vl_sys_fsync / vl_sys_rename, which are the
 * fault-injection sites file_write, file_fsync and file_rename (velum/fault.h). */
#ifndef VELUM_FILES_H
#define VELUM_FILES_H

#include <stddef.h>
#include <sys/types.h>

#include "velum/common.h"

#define VL_WRITE_SYNC 1 /* vl_file_write: fsync the file and its directory (durable) */

/* Writes len bytes of data to DIR/NAME atomically: DIR/.NAME.tmp is written, (with
 * VL_WRITE_SYNC: fsynced,) closed and renamed to DIR/NAME, (with VL_WRITE_SYNC: then the
 * directory is fsynced, so the rename itself survives a crash). NAME is a plain file name (no
 * '/'). On any failure (ENOSPC, EFBIG, EACCES, ...) the temporary is removed, DIR/NAME is left
 * as it was, VL_EIO is returned with the path and the errno text, and errno still holds the
 * failing call's error. Borrows data. */
int vl_file_write(const char *dir, const char *name, const void *data, size_t len, int flags,
                  struct vl_error *err);

/* vl_file_write with VL_WRITE_SYNC. */
int vl_file_write_atomic(const char *dir, const char *name, const void *data, size_t len,
                         struct vl_error *err);

/* fsync of a directory (after a rename in it); 0 also where the file system cannot fsync a
 * directory (EINVAL, ENOTSUP: nothing to do), else -1 with errno. */
int vl_fsync_dir(const char *dir);

/* write(2), fsync(2), rename(2) behind the fault sites: an armed site fails the call with
 * ENOSPC (write) or EIO (fsync, rename) without making it. */
ssize_t vl_sys_write(int fd, const void *buf, size_t n);
int vl_sys_fsync(int fd);
int vl_sys_rename(const char *from, const char *to);

#endif
