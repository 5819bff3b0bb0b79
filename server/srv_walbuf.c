/* SPDX-License-Identifier: MIT */
/* srv_walbuf.c: an SQLite VFS that gathers the writes to a WAL file into one write per sync
 * (see srv_walbuf.h).
 *
 * It is the default VFS (unix) with one change: a file opened as a WAL gets a buffer, and a
 * write that continues the buffered run is appended to it instead of going to the kernel. Any
 * other call on that file (sync, read, size, truncate, close, file control, ...) writes the run
 * out first, so everything SQLite reads or syncs is what it wrote, in the order it wrote it.
 * The file object is the unix VFS's own with a tail of ours after it: a file that is not a WAL
 * keeps the unix methods untouched, and the WAL file's methods hand the same pointer on. */
#include "srv_walbuf.h"

#include <pthread.h>
#include <stdatomic.h>
#include <string.h>

/* Bytes gathered at most (a longer run goes out in pieces): 29 frames of 4 KiB pages. The unix
 * VFS hands at most 128 KiB - 1 to one pwrite (it masks the count to 17 bits), so no more. */
#define WB_CAP (120 * 1024)

struct wb_tail {
    const sqlite3_io_methods *real; /* the unix methods of this file */
    unsigned char *buf;             /* NULL until the first write */
    size_t len;                     /* bytes in buf */
    sqlite3_int64 off;              /* file offset of buf[0] */
};

static sqlite3_vfs wb_vfs;
static sqlite3_io_methods wb_methods;
static size_t wb_tail_at; /* offset of struct wb_tail in a file object */
static atomic_ullong wb_writes, wb_runs;

static struct wb_tail *tail_of(sqlite3_file *f)
{
    return (struct wb_tail *)((char *)f + wb_tail_at);
}

/* Writes the buffered run out (one write call). */
static int wb_flush(sqlite3_file *f)
{
    struct wb_tail *t = tail_of(f);
    if (t->len == 0)
        return SQLITE_OK;
    int rc = t->real->xWrite(f, t->buf, (int)t->len, t->off);
    t->len = 0;
    atomic_fetch_add(&wb_runs, 1);
    return rc;
}

static int wb_write(sqlite3_file *f, const void *p, int n, sqlite3_int64 off)
{
    struct wb_tail *t = tail_of(f);
    atomic_fetch_add(&wb_writes, 1);
    if (t->len > 0 && (off != t->off + (sqlite3_int64)t->len || t->len + (size_t)n > WB_CAP)) {
        int rc = wb_flush(f);
        if (rc != SQLITE_OK)
            return rc;
    }
    if ((size_t)n > WB_CAP || (t->buf == NULL && (t->buf = sqlite3_malloc(WB_CAP)) == NULL)) {
        atomic_fetch_add(&wb_runs, 1);
        return t->real->xWrite(f, p, n, off);
    }
    if (t->len == 0)
        t->off = off;
    memcpy(t->buf + t->len, p, (size_t)n);
    t->len += (size_t)n;
    return SQLITE_OK;
}

static int wb_close(sqlite3_file *f)
{
    struct wb_tail *t = tail_of(f);
    int rc = wb_flush(f);
    int rc2 = t->real->xClose(f);
    sqlite3_free(t->buf);
    t->buf = NULL;
    return rc != SQLITE_OK ? rc : rc2;
}

/* The methods that only hand on, after writing the run out. */
#define FLUSH_RC(f)                    \
    do {                               \
        int frc_ = wb_flush(f);        \
        if (frc_ != SQLITE_OK)         \
            return frc_;               \
    } while (0)

static int wb_read(sqlite3_file *f, void *p, int n, sqlite3_int64 off)
{
    FLUSH_RC(f);
    return tail_of(f)->real->xRead(f, p, n, off);
}
static int wb_truncate(sqlite3_file *f, sqlite3_int64 size)
{
    FLUSH_RC(f);
    return tail_of(f)->real->xTruncate(f, size);
}
static int wb_sync(sqlite3_file *f, int flags)
{
    FLUSH_RC(f);
    return tail_of(f)->real->xSync(f, flags);
}
static int wb_size(sqlite3_file *f, sqlite3_int64 *size)
{
    FLUSH_RC(f);
    return tail_of(f)->real->xFileSize(f, size);
}
static int wb_lock(sqlite3_file *f, int level)
{
    return tail_of(f)->real->xLock(f, level);
}
static int wb_unlock(sqlite3_file *f, int level)
{
    FLUSH_RC(f);
    return tail_of(f)->real->xUnlock(f, level);
}
static int wb_reserved(sqlite3_file *f, int *out)
{
    return tail_of(f)->real->xCheckReservedLock(f, out);
}
static int wb_control(sqlite3_file *f, int op, void *arg)
{
    FLUSH_RC(f);
    return tail_of(f)->real->xFileControl(f, op, arg);
}
static int wb_sector(sqlite3_file *f)
{
    return tail_of(f)->real->xSectorSize(f);
}
static int wb_device(sqlite3_file *f)
{
    return tail_of(f)->real->xDeviceCharacteristics(f);
}
static int wb_shm_map(sqlite3_file *f, int pg, int sz, int ext, void volatile **pp)
{
    return tail_of(f)->real->xShmMap(f, pg, sz, ext, pp);
}
static int wb_shm_lock(sqlite3_file *f, int off, int n, int flags)
{
    return tail_of(f)->real->xShmLock(f, off, n, flags);
}
static void wb_shm_barrier(sqlite3_file *f)
{
    tail_of(f)->real->xShmBarrier(f);
}
static int wb_shm_unmap(sqlite3_file *f, int del)
{
    return tail_of(f)->real->xShmUnmap(f, del);
}
static int wb_fetch(sqlite3_file *f, sqlite3_int64 off, int n, void **pp)
{
    FLUSH_RC(f);
    return tail_of(f)->real->xFetch(f, off, n, pp);
}
static int wb_unfetch(sqlite3_file *f, sqlite3_int64 off, void *p)
{
    return tail_of(f)->real->xUnfetch(f, off, p);
}

static int wb_open(sqlite3_vfs *vfs, const char *name, sqlite3_file *f, int flags, int *out)
{
    sqlite3_vfs *real = vfs->pAppData;
    struct wb_tail *t = tail_of(f);
    memset(t, 0, sizeof *t);
    int rc = real->xOpen(real, name, f, flags, out);
    if (rc != SQLITE_OK || f->pMethods == NULL || f->pMethods->iVersion < 3 ||
        !(flags & SQLITE_OPEN_WAL))
        return rc;
    t->real = f->pMethods;
    f->pMethods = &wb_methods;
    return SQLITE_OK;
}

/* The rest of the VFS is the unix one's. */
static int wb_delete(sqlite3_vfs *v, const char *n, int sync)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xDelete(r, n, sync);
}
static int wb_access(sqlite3_vfs *v, const char *n, int flags, int *out)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xAccess(r, n, flags, out);
}
static int wb_full(sqlite3_vfs *v, const char *n, int len, char *out)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xFullPathname(r, n, len, out);
}
static int wb_random(sqlite3_vfs *v, int n, char *out)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xRandomness(r, n, out);
}
static int wb_sleep(sqlite3_vfs *v, int us)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xSleep(r, us);
}
static int wb_time(sqlite3_vfs *v, double *out)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xCurrentTime(r, out);
}
static int wb_error(sqlite3_vfs *v, int n, char *out)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xGetLastError(r, n, out);
}
static int wb_time64(sqlite3_vfs *v, sqlite3_int64 *out)
{
    sqlite3_vfs *r = v->pAppData;
    return r->xCurrentTimeInt64(r, out);
}
static pthread_once_t wb_once = PTHREAD_ONCE_INIT;
static int wb_ok;

static void wb_register(void)
{
    sqlite3_vfs *real = sqlite3_vfs_find(NULL);
    if (real == NULL || real->iVersion < 2)
        return;
    wb_tail_at = ((size_t)real->szOsFile + 15) & ~(size_t)15;
    wb_vfs = (sqlite3_vfs){
        .iVersion = 2,
        .szOsFile = (int)(wb_tail_at + sizeof(struct wb_tail)),
        .mxPathname = real->mxPathname,
        .zName = SRV_WALBUF_VFS,
        .pAppData = real,
        .xOpen = wb_open,
        .xDelete = wb_delete,
        .xAccess = wb_access,
        .xFullPathname = wb_full,
        .xDlOpen = real->xDlOpen,
        .xDlError = real->xDlError,
        .xDlSym = real->xDlSym,
        .xDlClose = real->xDlClose,
        .xRandomness = wb_random,
        .xSleep = wb_sleep,
        .xCurrentTime = wb_time,
        .xGetLastError = wb_error,
        .xCurrentTimeInt64 = wb_time64,
    };
    wb_methods = (sqlite3_io_methods){
        .iVersion = 3,
        .xClose = wb_close,
        .xRead = wb_read,
        .xWrite = wb_write,
        .xTruncate = wb_truncate,
        .xSync = wb_sync,
        .xFileSize = wb_size,
        .xLock = wb_lock,
        .xUnlock = wb_unlock,
        .xCheckReservedLock = wb_reserved,
        .xFileControl = wb_control,
        .xSectorSize = wb_sector,
        .xDeviceCharacteristics = wb_device,
        .xShmMap = wb_shm_map,
        .xShmLock = wb_shm_lock,
        .xShmBarrier = wb_shm_barrier,
        .xShmUnmap = wb_shm_unmap,
        .xFetch = wb_fetch,
        .xUnfetch = wb_unfetch,
    };
    wb_ok = sqlite3_vfs_register(&wb_vfs, 0) == SQLITE_OK;
}

const char *srv_walbuf_vfs(void)
{
    pthread_once(&wb_once, wb_register);
    return wb_ok ? SRV_WALBUF_VFS : NULL;
}

void srv_walbuf_counts(unsigned long long *writes, unsigned long long *runs)
{
    *writes = atomic_load(&wb_writes);
    *runs = atomic_load(&wb_runs);
}
