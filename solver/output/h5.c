/* SPDX-License-Identifier: MIT */
/* output/h5.c: result.h5 (docs/results.md) through the HDF5 C API.
 *
 * The file is written as DIR/.result.h5.tmp and only vl_h5_publish() makes it DIR/result.h5:
 * flush, close, fsync the file, rename, fsync the directory. Every HDF5 failure becomes VL_EIO
 * with the file, the object and the innermost HDF5 message (which carries the errno text for
 * failed reads and writes). A failure is sticky: once any call on a handle has failed,
 * vl_h5_publish() refuses and removes the temporary, so a half-written file is never published.
 *
 * Layout choices: whole datasets are contiguous; frame datasets (F x N [x C]) are chunked with
 * one frame per chunk and no compression, so each frame is one chunk, written as it is (no copy
 * through the chunk cache: frame_direct); unwritten frames read as the fill value (NaN for
 * float64, -1 for integers) rather than as plausible zeros.
 * Numbers are stored little-endian (IEEE f64, i8, i32) whatever the host. */

#include "velum/common.h"
#include "velum/fault.h"
#include "velum/files.h"
#include "velum/output.h"
#include "velum/output_extra.h"

#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define H5_RANK_MAX 4            /* ranks accepted by vl_h5_write (frames: 1 + 3) */
#define H5_CHUNK_BYTES_MAX 0xFFFFFFFFull /* HDF5's limit on one chunk (4 GiB - 1) */
#define H5_DETAIL_MAX 256        /* HDF5 detail appended to an error message */
#define TMP_NAME ".result.h5.tmp"
#define FINAL_NAME "result.h5"
#define XDMF_NAME "result.xdmf"

struct vl_h5 {
    hid_t file;
    int failed; /* an earlier call failed: publish refuses */
    int jfd;    /* the frame journal (checkpoints), or -1 */
    char tmp[VL_OUT_PATH_MAX];
    char final[VL_OUT_PATH_MAX];
    char dir[VL_OUT_PATH_MAX];
};

/* ---- errors ------------------------------------------------------------------------------ */

struct h5_detail {
    char text[H5_DETAIL_MAX];
};

/* H5Ewalk2 callback, walking upward: entry 0 is the innermost failure (e.g. the failed write). */
static herr_t innermost_cb(unsigned n, const H5E_error2_t *e, void *data)
{
    struct h5_detail *d = data;
    if (n != 0 || e == NULL || e->desc == NULL)
        return 0;
    const char *desc = e->desc;
    /* HDF5's sec2 driver writes "..., errno = 28, error message = 'No space left on device', ...":
     * keep the errno text and the first clause ("file write failed"). */
    const char *em = strstr(desc, "error message = '");
    size_t head = strcspn(desc, ":,");
    if (em != NULL) {
        em += strlen("error message = '");
        size_t elen = strcspn(em, "'");
        snprintf(d->text, sizeof d->text, "%.*s (HDF5: %.*s)", (int)elen, em, (int)head, desc);
    } else {
        snprintf(d->text, sizeof d->text, "HDF5: %s", desc);
    }
    return 0;
}

/* Records VL_EIO with "what" about the temporary file and HDF5's innermost message. Must be
 * called right after the failing HDF5 call, before any other HDF5 call clears the stack. */
static int h5_fail(struct vl_h5 *h, struct vl_error *err, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int h5_fail(struct vl_h5 *h, struct vl_error *err, const char *fmt, ...)
{
    struct h5_detail d;
    d.text[0] = '\0';
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_cb, &d);
    char what[VL_ERRMSG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (h != NULL)
        h->failed = 1;
    return VL_FAIL(err, VL_EIO, "%s in %s: %s", what, h != NULL ? h->tmp : "?",
                   d.text[0] != '\0' ? d.text : "HDF5 call failed");
}

/* A bad argument is a bug in the caller: it also poisons the handle. */
static int h5_bad(struct vl_h5 *h, struct vl_error *err, const char *what, const char *path)
{
    if (h != NULL)
        h->failed = 1;
    return VL_FAIL(err, VL_EINTERNAL, "result.h5: %s (%s)", what, path != NULL ? path : "(null)");
}

/* ---- small helpers ----------------------------------------------------------------------- */

static hid_t file_type(enum vl_dtype t)
{
    switch (t) {
    case VL_F64:
        return H5T_IEEE_F64LE;
    case VL_I8:
        return H5T_STD_I8LE;
    case VL_I32:
        return H5T_STD_I32LE;
    }
    return H5I_INVALID_HID;
}

static hid_t mem_type(enum vl_dtype t)
{
    switch (t) {
    case VL_F64:
        return H5T_NATIVE_DOUBLE;
    case VL_I8:
        return H5T_NATIVE_INT8;
    case VL_I32:
        return H5T_NATIVE_INT32;
    }
    return H5I_INVALID_HID;
}

static int dtype_valid(enum vl_dtype t)
{
    return t == VL_F64 || t == VL_I8 || t == VL_I32;
}

static size_t dtype_size(enum vl_dtype t)
{
    return t == VL_F64 ? 8 : t == VL_I32 ? 4 : 1;
}

/* An absolute dataset path: "/a/b", no empty component, no trailing '/'. */
static int path_valid(const char *path)
{
    if (path == NULL || path[0] != '/' || path[1] == '\0')
        return 0;
    size_t n = strlen(path);
    if (n >= VL_OUT_PATH_MAX || path[n - 1] == '/' || strstr(path, "//") != NULL)
        return 0;
    return 1;
}

static int join(char *out, size_t cap, const char *dir, const char *name)
{
    int n = snprintf(out, cap, "%s/%s", dir, name);
    return n >= 0 && (size_t)n < cap;
}

/* Link creation property list that creates missing groups on the way to a dataset. */
static hid_t lcpl_intermediate(void)
{
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    if (lcpl < 0)
        return lcpl;
    if (H5Pset_create_intermediate_group(lcpl, 1) < 0) {
        H5Pclose(lcpl);
        return H5I_INVALID_HID;
    }
    return lcpl;
}

static int usable(struct vl_h5 *h, struct vl_error *err)
{
    if (h == NULL)
        return VL_FAIL(err, VL_EINTERNAL, "result.h5: NULL handle");
    if (h->failed)
        return VL_FAIL(err, VL_EIO, "%s: an earlier write failed; nothing more is written", h->tmp);
    return VL_OK;
}

/* ---- open -------------------------------------------------------------------------------- */

int vl_h5_open(const char *dir, struct vl_h5 **out, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_h5 *h = NULL;
    hid_t fapl = H5I_INVALID_HID;
    char xdmf[VL_OUT_PATH_MAX];

    if (out == NULL || dir == NULL || dir[0] == '\0')
        VL_FAIL_GOTO(err, VL_EINTERNAL, "vl_h5_open: no directory");
    *out = NULL;
    h = calloc(1, sizeof *h);
    if (h == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "vl_h5_open: out of memory");
    h->file = H5I_INVALID_HID;
    h->jfd = -1;
    if (!join(h->tmp, sizeof h->tmp, dir, TMP_NAME) ||
        !join(h->final, sizeof h->final, dir, FINAL_NAME) ||
        !join(xdmf, sizeof xdmf, dir, XDMF_NAME) || strlen(dir) >= sizeof h->dir)
        VL_FAIL_GOTO(err, VL_EIO, "result directory path too long: %.200s...", dir);
    memcpy(h->dir, dir, strlen(dir) + 1);

    /* HDF5 reports through our messages, never on its own. */
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);

    /* Create the temporary ourselves first: the errno of open(2) names the real cause
     * (EACCES, ENOENT, ENOSPC, EROFS) better than HDF5's error stack does. */
    int fd = open(h->tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot create %s: %s", h->tmp, strerror(errno));
    close(fd);

    /* A result left by an earlier run in this folder does not describe this run: remove it so
     * that a failure here never leaves an old result.h5 (or an XDMF pointing at it) behind. */
    if (unlink(h->final) != 0 && errno != ENOENT)
        VL_FAIL_GOTO(err, VL_EIO, "cannot remove old %s: %s", h->final, strerror(errno));
    if (unlink(xdmf) != 0 && errno != ENOENT)
        VL_FAIL_GOTO(err, VL_EIO, "cannot remove old %s: %s", xdmf, strerror(errno));

    fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot create HDF5 file-access properties for %s", h->tmp);
    /* STRONG: H5Fclose closes whatever is still open, so the file really is closed. */
    if (H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot set HDF5 close degree for %s", h->tmp);
#if H5_VERSION_GE(1, 10, 7)
    /* The temporary is private to this process; locks fail on some shared file systems. */
    if (H5Pset_file_locking(fapl, 0, 1) < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot disable HDF5 file locking for %s", h->tmp);
#endif
    h->file = vl_fault_sim(VL_FAULT_H5_CREATE) ? H5I_INVALID_HID
                                               : H5Fcreate(h->tmp, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    if (h->file < 0) {
        rc = h5_fail(h, err, "cannot create HDF5 file");
        goto cleanup;
    }
    *out = h;
    h = NULL;
cleanup:
    if (fapl >= 0)
        H5Pclose(fapl);
    if (h != NULL) {
        if (h->file >= 0)
            H5Fclose(h->file);
        if (h->tmp[0] != '\0')
            unlink(h->tmp);
        free(h);
    }
    return rc;
}

/* ---- attributes -------------------------------------------------------------------------- */

/* Removes root attribute `name` if it exists, so setting it twice replaces the value. */
static int attr_replace(struct vl_h5 *h, const char *name, struct vl_error *err)
{
    htri_t ex = H5Aexists(h->file, name);
    if (ex < 0)
        return h5_fail(h, err, "cannot look up root attribute '%s'", name);
    if (ex > 0 && H5Adelete(h->file, name) < 0)
        return h5_fail(h, err, "cannot replace root attribute '%s'", name);
    return VL_OK;
}

/* Creates root attribute `name` of file type ft (a scalar) and writes *value in memory type mt. */
static int scalar_attr(struct vl_h5 *h, const char *name, hid_t ft, hid_t mt, const void *value,
                       struct vl_error *err)
{
    int rc = VL_OK;
    hid_t sp = H5I_INVALID_HID, at = H5I_INVALID_HID;

    VL_CHECK(attr_replace(h, name, err));
    sp = H5Screate(H5S_SCALAR);
    if (sp < 0) {
        rc = h5_fail(h, err, "cannot make dataspace for attribute '%s'", name);
        goto cleanup;
    }
    at = H5Acreate2(h->file, name, ft, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (at < 0) {
        rc = h5_fail(h, err, "cannot create root attribute '%s'", name);
        goto cleanup;
    }
    if (H5Awrite(at, mt, value) < 0) {
        rc = h5_fail(h, err, "cannot write root attribute '%s'", name);
        goto cleanup;
    }
cleanup:
    if (at >= 0)
        H5Aclose(at);
    if (sp >= 0)
        H5Sclose(sp);
    return rc;
}

int vl_h5_attr_string(struct vl_h5 *h, const char *name, const char *value, struct vl_error *err)
{
    int rc = VL_OK;
    hid_t tp = H5I_INVALID_HID;

    VL_CHECK(usable(h, err));
    if (name == NULL || name[0] == '\0' || value == NULL) {
        rc = h5_bad(h, err, "attribute needs a name and a value", name);
        goto cleanup;
    }
    /* Variable-length UTF-8: no 64 KiB attribute limit (the spec can be long), h5py gives str,
     * h5dump prints the text. */
    tp = H5Tcopy(H5T_C_S1);
    if (tp < 0 || H5Tset_size(tp, H5T_VARIABLE) < 0 || H5Tset_cset(tp, H5T_CSET_UTF8) < 0) {
        rc = h5_fail(h, err, "cannot make string type for attribute '%s'", name);
        goto cleanup;
    }
    VL_CHECK(scalar_attr(h, name, tp, tp, &value, err));
cleanup:
    if (tp >= 0)
        H5Tclose(tp);
    return rc;
}

int vl_h5_attr_int(struct vl_h5 *h, const char *name, long value, struct vl_error *err)
{
    int rc = VL_OK;

    VL_CHECK(usable(h, err));
    if (name == NULL || name[0] == '\0') {
        rc = h5_bad(h, err, "attribute needs a name", name);
        goto cleanup;
    }
    VL_CHECK(scalar_attr(h, name, H5T_STD_I64LE, H5T_NATIVE_LONG, &value, err));
cleanup:
    return rc;
}

/* ---- datasets ---------------------------------------------------------------------------- */

int vl_h5_write(struct vl_h5 *h, const char *path, enum vl_dtype t, int rank, const size_t *dims,
                const void *data, struct vl_error *err)
{
    int rc = VL_OK;
    hid_t sp = H5I_INVALID_HID, lcpl = H5I_INVALID_HID, ds = H5I_INVALID_HID;
    hsize_t hd[H5_RANK_MAX];
    hsize_t count = 1;

    VL_CHECK(usable(h, err));
    if (!path_valid(path) || !dtype_valid(t) || rank < 1 || rank > H5_RANK_MAX || dims == NULL) {
        rc = h5_bad(h, err, "dataset needs an absolute path, a type and rank 1..4", path);
        goto cleanup;
    }
    for (int i = 0; i < rank; i++) {
        hd[i] = (hsize_t)dims[i];
        count *= hd[i];
    }
    if (count > 0 && data == NULL) {
        rc = h5_bad(h, err, "dataset has no data", path);
        goto cleanup;
    }
    sp = H5Screate_simple(rank, hd, NULL);
    lcpl = lcpl_intermediate();
    if (sp < 0 || lcpl < 0) {
        rc = h5_fail(h, err, "cannot prepare dataset %s", path);
        goto cleanup;
    }
    ds = H5Dcreate2(h->file, path, file_type(t), sp, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (ds < 0) {
        rc = h5_fail(h, err, "cannot create dataset %s", path);
        goto cleanup;
    }
    if (count > 0 && (vl_fault_sim(VL_FAULT_H5_WRITE) ||
                      H5Dwrite(ds, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)) {
        rc = h5_fail(h, err, "cannot write dataset %s", path);
        goto cleanup;
    }
cleanup:
    if (ds >= 0 && H5Dclose(ds) < 0 && rc == VL_OK)
        rc = h5_fail(h, err, "cannot close dataset %s", path);
    if (lcpl >= 0)
        H5Pclose(lcpl);
    if (sp >= 0)
        H5Sclose(sp);
    return rc;
}

int vl_h5_frames_create(struct vl_h5 *h, const char *path, enum vl_dtype t, size_t frames,
                        int rank, const size_t *dims, struct vl_error *err)
{
    int rc = VL_OK;
    hid_t sp = H5I_INVALID_HID, lcpl = H5I_INVALID_HID, dcpl = H5I_INVALID_HID;
    hid_t ds = H5I_INVALID_HID;
    hsize_t hd[H5_RANK_MAX], chunk[H5_RANK_MAX];
    unsigned long long frame_bytes = dtype_size(t);

    VL_CHECK(usable(h, err));
    if (!path_valid(path) || !dtype_valid(t) || rank < 1 || rank > H5_RANK_MAX - 1 ||
        dims == NULL) {
        rc = h5_bad(h, err, "frame dataset needs an absolute path, a type and rank 1..3", path);
        goto cleanup;
    }
    hd[0] = (hsize_t)frames;
    chunk[0] = 1;
    for (int i = 0; i < rank; i++) {
        hd[i + 1] = (hsize_t)dims[i];
        chunk[i + 1] = (hsize_t)dims[i];
        frame_bytes *= (unsigned long long)dims[i];
    }
    sp = H5Screate_simple(rank + 1, hd, NULL);
    lcpl = lcpl_intermediate();
    dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (sp < 0 || lcpl < 0 || dcpl < 0) {
        rc = h5_fail(h, err, "cannot prepare frame dataset %s", path);
        goto cleanup;
    }
    /* Chunks cannot have a zero dimension: an empty dataset stays contiguous (nothing to
     * write), any other gets one chunk per frame. */
    if (frames > 0 && frame_bytes > 0) {
        if (frame_bytes > H5_CHUNK_BYTES_MAX) {
            rc = VL_FAIL(err, VL_EIO, "%s in %s: one frame is %llu bytes, over HDF5's 4 GiB chunk "
                         "limit", path, h->tmp, frame_bytes);
            h->failed = 1;
            goto cleanup;
        }
        if (H5Pset_chunk(dcpl, rank + 1, chunk) < 0) {
            rc = h5_fail(h, err, "cannot set chunking of %s", path);
            goto cleanup;
        }
    }
    double fill_f = NAN;
    int8_t fill_i8 = -1;
    int32_t fill_i32 = -1;
    const void *fill = t == VL_F64 ? (const void *)&fill_f
                     : t == VL_I8  ? (const void *)&fill_i8
                                   : (const void *)&fill_i32;
    if (H5Pset_fill_value(dcpl, mem_type(t), fill) < 0) {
        rc = h5_fail(h, err, "cannot set fill value of %s", path);
        goto cleanup;
    }
    ds = H5Dcreate2(h->file, path, file_type(t), sp, lcpl, dcpl, H5P_DEFAULT);
    if (ds < 0) {
        rc = h5_fail(h, err, "cannot create frame dataset %s", path);
        goto cleanup;
    }
cleanup:
    if (ds >= 0 && H5Dclose(ds) < 0 && rc == VL_OK)
        rc = h5_fail(h, err, "cannot close dataset %s", path);
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (lcpl >= 0)
        H5Pclose(lcpl);
    if (sp >= 0)
        H5Sclose(sp);
    return rc;
}

/* ---- the frame journal ----------------------------------------------------------------------
 * With checkpoints on, every frame written is also appended to DIR/.frames.journal: entries of
 * [path length u64, frame u64, bytes u64, path, data, FNV-1a of all of it u64]. A checkpoint
 * records the journal's fsynced length; a resumed run replays that much into its new result
 * file, so the frames written before the checkpoint need not be in the checkpoint itself. */

#define JOURNAL_NAME ".frames.journal"
#define JOURNAL_PATH_MAX 256

static uint64_t fnv(const void *p, size_t n, uint64_t h)
{
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ c[i]) * 1099511628211ull;
    return h;
}

static int write_all(int fd, const void *p, size_t n)
{
    const char *c = p;
    while (n > 0) {
        ssize_t w = write(fd, c, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return -1;
        c += w;
        n -= (size_t)w;
    }
    return 0;
}

static int journal_append(struct vl_h5 *h, const char *path, size_t frame, const void *data,
                          size_t bytes, struct vl_error *err)
{
    uint64_t head[3] = {strlen(path), frame, bytes};
    uint64_t sum = fnv(head, sizeof head, 1469598103934665603ull);
    sum = fnv(path, head[0], sum);
    sum = fnv(data, bytes, sum);
    if (write_all(h->jfd, head, sizeof head) != 0 || write_all(h->jfd, path, head[0]) != 0 ||
        write_all(h->jfd, data, bytes) != 0 || write_all(h->jfd, &sum, sizeof sum) != 0) {
        h->failed = 1;
        return VL_FAIL(err, VL_EIO, "cannot write the frame journal in %s: %s", h->dir,
                       strerror(errno));
    }
    return VL_OK;
}

static int read_all(int fd, void *p, size_t n)
{
    char *c = p;
    while (n > 0) {
        ssize_t r = read(fd, c, n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            return -1;
        c += r;
        n -= (size_t)r;
    }
    return 0;
}

/* Replays the first `length` bytes of the journal on fd into h (the journal itself off). */
static int journal_replay(struct vl_h5 *h, int fd, uint64_t length, struct vl_error *err)
{
    int rc = VL_OK;
    void *data = NULL;
    uint64_t at = 0;
    while (at < length) {
        uint64_t head[3], sum;
        char path[JOURNAL_PATH_MAX];
        if (read_all(fd, head, sizeof head) != 0 || head[0] >= JOURNAL_PATH_MAX ||
            head[2] > length - at || read_all(fd, path, head[0]) != 0)
            VL_FAIL_GOTO(err, VL_ESPEC, "the frame journal is cut short at byte %llu", (unsigned long long)at);
        path[head[0]] = '\0';
        free(data);
        data = vl_malloc_array(head[2] > 0 ? head[2] : 1, 1);
        if (data == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a journalled frame");
        if (read_all(fd, data, head[2]) != 0 || read_all(fd, &sum, sizeof sum) != 0)
            VL_FAIL_GOTO(err, VL_ESPEC, "the frame journal is cut short in frame %llu of %s",
                         (unsigned long long)head[1], path);
        uint64_t want = fnv(head, sizeof head, 1469598103934665603ull);
        want = fnv(path, head[0], want);
        if (fnv(data, head[2], want) != sum)
            VL_FAIL_GOTO(err, VL_ESPEC, "the frame journal's entry for frame %llu of %s is corrupt",
                         (unsigned long long)head[1], path);
        VL_CHECK(vl_h5_frame_write(h, path, (size_t)head[1], data, err));
        at += sizeof head + head[0] + head[2] + sizeof sum;
    }
    if (at != length)
        VL_FAIL_GOTO(err, VL_ESPEC, "the frame journal does not end at the checkpoint's length");
cleanup:
    free(data);
    return rc;
}

int vl_h5_journal_open(struct vl_h5 *h, uint64_t replay, struct vl_error *err)
{
    int rc = VL_OK;
    char path[VL_OUT_PATH_MAX];
    int fd = -1;
    if (!join(path, sizeof path, h->dir, JOURNAL_NAME))
        VL_FAIL_GOTO(err, VL_EIO, "result directory path too long");
    fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC | (replay == 0 ? O_TRUNC : 0), 0644);
    if (fd < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot open %s: %s", path, strerror(errno));
    if (replay > 0) {
        VL_CHECK(journal_replay(h, fd, replay, err));
        if (ftruncate(fd, (off_t)replay) != 0 || lseek(fd, (off_t)replay, SEEK_SET) < 0)
            VL_FAIL_GOTO(err, VL_EIO, "cannot cut %s back to the checkpoint: %s", path, strerror(errno));
    }
    h->jfd = fd;
    fd = -1;
cleanup:
    if (fd >= 0)
        close(fd);
    return rc;
}

int vl_h5_journal_sync(struct vl_h5 *h, uint64_t *length, struct vl_error *err)
{
    off_t at = h->jfd >= 0 ? lseek(h->jfd, 0, SEEK_CUR) : 0;
    if (h->jfd >= 0 && (at < 0 || fsync(h->jfd) != 0))
        return VL_FAIL(err, VL_EIO, "cannot fsync the frame journal in %s: %s", h->dir,
                       strerror(errno));
    *length = (uint64_t)at;
    return VL_OK;
}

void vl_h5_journal_remove(const char *dir)
{
    char path[VL_OUT_PATH_MAX];
    if (join(path, sizeof path, dir, JOURNAL_NAME))
        unlink(path);
}

/* Whether a frame of ds (rank dims hd, file type ftp, memory type mtp) can go to the file as
 * its chunk's raw bytes: one chunk per frame (vl_h5_frames_create), no filter, and the file's
 * bytes those of memory. H5Dwrite would go through the chunk cache (the chunk is larger than the
 * cache, but a chunk with a fill value is filled there first): a buffer of the whole frame,
 * allocated and filled at every frame, at the run's peak. */
static int frame_direct(hid_t ds, hid_t ftp, hid_t mtp, int rank, const hsize_t *hd)
{
    if (vl_fault_sim(VL_FAULT_H5_DIRECT))
        return 0; /* armed: the H5Dwrite path, for the test of that path */
    hsize_t chunk[H5_RANK_MAX];
    hid_t dcpl = H5Dget_create_plist(ds);
    int ok = dcpl >= 0 && H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_nfilters(dcpl) == 0 &&
             H5Pget_chunk(dcpl, rank, chunk) == rank && chunk[0] == 1 && H5Tequal(ftp, mtp) > 0;
    for (int i = 1; ok && i < rank; i++)
        ok = chunk[i] == hd[i];
    if (dcpl >= 0)
        H5Pclose(dcpl);
    return ok;
}

int vl_h5_frame_write(struct vl_h5 *h, const char *path, size_t frame, const void *data,
                      struct vl_error *err)
{
    int rc = VL_OK;
    hid_t ds = H5I_INVALID_HID, fsp = H5I_INVALID_HID, msp = H5I_INVALID_HID;
    hid_t ftp = H5I_INVALID_HID, mtp = H5I_INVALID_HID;
    hsize_t hd[H5_RANK_MAX], start[H5_RANK_MAX], count[H5_RANK_MAX];
    hsize_t n = 1;

    VL_CHECK(usable(h, err));
    if (!path_valid(path)) {
        rc = h5_bad(h, err, "frame dataset needs an absolute path", path);
        goto cleanup;
    }
    ds = H5Dopen2(h->file, path, H5P_DEFAULT);
    if (ds < 0) {
        rc = h5_fail(h, err, "cannot open frame dataset %s (create it with vl_h5_frames_create)",
                     path);
        goto cleanup;
    }
    fsp = H5Dget_space(ds);
    int rank = fsp >= 0 ? H5Sget_simple_extent_ndims(fsp) : -1;
    if (rank < 2 || rank > H5_RANK_MAX || H5Sget_simple_extent_dims(fsp, hd, NULL) < 0) {
        rc = h5_fail(h, err, "%s is not a frame dataset", path);
        goto cleanup;
    }
    if ((hsize_t)frame >= hd[0]) {
        rc = VL_FAIL(err, VL_EINTERNAL, "%s: frame %zu out of range (%llu frames)", path, frame,
                     (unsigned long long)hd[0]);
        h->failed = 1;
        goto cleanup;
    }
    start[0] = (hsize_t)frame;
    count[0] = 1;
    for (int i = 1; i < rank; i++) {
        start[i] = 0;
        count[i] = hd[i];
        n *= hd[i];
    }
    if (n == 0)
        goto cleanup; /* an empty frame: nothing to write */
    if (data == NULL) {
        rc = h5_bad(h, err, "frame has no data", path);
        goto cleanup;
    }
    ftp = H5Dget_type(ds);
    mtp = ftp >= 0 ? H5Tget_native_type(ftp, H5T_DIR_ASCEND) : H5I_INVALID_HID;
    msp = H5Screate_simple(rank, count, NULL);
    if (mtp < 0 || msp < 0 ||
        H5Sselect_hyperslab(fsp, H5S_SELECT_SET, start, NULL, count, NULL) < 0) {
        rc = h5_fail(h, err, "cannot select frame %zu of %s", frame, path);
        goto cleanup;
    }
    const int direct = frame_direct(ds, ftp, mtp, rank, hd);
    if (vl_fault_sim(VL_FAULT_H5_WRITE) ||
        (direct ? H5Dwrite_chunk(ds, H5P_DEFAULT, 0, start, (size_t)n * H5Tget_size(mtp), data)
                : H5Dwrite(ds, mtp, msp, fsp, H5P_DEFAULT, data)) < 0) {
        rc = h5_fail(h, err, "cannot write frame %zu of %s", frame, path);
        goto cleanup;
    }
    if (h->jfd >= 0)
        VL_CHECK(journal_append(h, path, frame, data, (size_t)n * H5Tget_size(mtp), err));
cleanup:
    if (mtp >= 0)
        H5Tclose(mtp);
    if (ftp >= 0)
        H5Tclose(ftp);
    if (msp >= 0)
        H5Sclose(msp);
    if (fsp >= 0)
        H5Sclose(fsp);
    if (ds >= 0 && H5Dclose(ds) < 0 && rc == VL_OK)
        rc = h5_fail(h, err, "cannot close dataset %s", path);
    return rc;
}

/* ---- history ----------------------------------------------------------------------------- */

static const char *const history_names[] = {"step",          "time",           "wall_seconds",
                                            "residual",      "kinetic_energy", "strain_energy",
                                            "external_work", "dt"};
static const size_t history_offsets[] = {
    offsetof(struct vl_history_row, step),           offsetof(struct vl_history_row, time),
    offsetof(struct vl_history_row, wall_seconds),   offsetof(struct vl_history_row, residual),
    offsetof(struct vl_history_row, kinetic_energy), offsetof(struct vl_history_row, strain_energy),
    offsetof(struct vl_history_row, external_work),  offsetof(struct vl_history_row, dt)};
#define HISTORY_MEMBERS (sizeof history_names / sizeof history_names[0])

int vl_h5_history(struct vl_h5 *h, const struct vl_history_row *rows, size_t n,
                  struct vl_error *err)
{
    return vl_h5_history_columns(h, rows, n, 0, NULL, NULL, err);
}

/* The packed rows of /history: the members of each row, then its extra columns. */
static double *history_packed(const struct vl_history_row *rows, size_t n, size_t n_extra,
                              const double *extra)
{
    const size_t w = HISTORY_MEMBERS + n_extra;
    double *buf = vl_malloc_array(n > 0 ? n * w : 1, sizeof *buf);
    if (buf == NULL)
        return NULL;
    for (size_t k = 0; k < n; k++) {
        for (size_t i = 0; i < HISTORY_MEMBERS; i++)
            memcpy(&buf[k * w + i], (const char *)&rows[k] + history_offsets[i], sizeof(double));
        for (size_t j = 0; j < n_extra; j++)
            buf[k * w + HISTORY_MEMBERS + j] = extra[k * n_extra + j];
    }
    return buf;
}

int vl_h5_history_columns(struct vl_h5 *h, const struct vl_history_row *rows, size_t n,
                          size_t n_extra, const char *const *names, const double *extra,
                          struct vl_error *err)
{
    int rc = VL_OK;
    hid_t mt = H5I_INVALID_HID, ft = H5I_INVALID_HID, sp = H5I_INVALID_HID;
    hid_t ds = H5I_INVALID_HID;
    hsize_t dim = (hsize_t)n;
    double *buf = NULL;
    const size_t w = HISTORY_MEMBERS + n_extra;

    VL_CHECK(usable(h, err));
    if (n > 0 && (rows == NULL || (n_extra > 0 && extra == NULL))) {
        rc = h5_bad(h, err, "history has no rows", "/history");
        goto cleanup;
    }
    buf = history_packed(rows, n, n_extra, extra);
    if (buf == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for /history");
    /* Memory layout: packed native doubles; file layout: packed little-endian doubles. */
    mt = H5Tcreate(H5T_COMPOUND, 8 * w);
    ft = H5Tcreate(H5T_COMPOUND, 8 * w);
    if (mt < 0 || ft < 0) {
        rc = h5_fail(h, err, "cannot make the /history row type");
        goto cleanup;
    }
    for (size_t i = 0; i < w; i++) {
        const char *name = i < HISTORY_MEMBERS ? history_names[i] : names[i - HISTORY_MEMBERS];
        if (H5Tinsert(mt, name, 8 * i, H5T_NATIVE_DOUBLE) < 0 ||
            H5Tinsert(ft, name, 8 * i, H5T_IEEE_F64LE) < 0) {
            rc = h5_fail(h, err, "cannot add member %s to the /history row type", name);
            goto cleanup;
        }
    }
    sp = H5Screate_simple(1, &dim, NULL);
    if (sp < 0) {
        rc = h5_fail(h, err, "cannot make the /history dataspace");
        goto cleanup;
    }
    ds = H5Dcreate2(h->file, "/history", ft, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (ds < 0) {
        rc = h5_fail(h, err, "cannot create dataset /history");
        goto cleanup;
    }
    if (n > 0 && (vl_fault_sim(VL_FAULT_H5_WRITE) ||
                  H5Dwrite(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)) {
        rc = h5_fail(h, err, "cannot write dataset /history");
        goto cleanup;
    }
cleanup:
    if (ds >= 0 && H5Dclose(ds) < 0 && rc == VL_OK)
        rc = h5_fail(h, err, "cannot close dataset /history");
    if (sp >= 0)
        H5Sclose(sp);
    if (ft >= 0)
        H5Tclose(ft);
    if (mt >= 0)
        H5Tclose(mt);
    free(buf);
    return rc;
}

/* ---- publish / abort --------------------------------------------------------------------- */

int vl_h5_publish(struct vl_h5 *h, struct vl_error *err)
{
    int rc = VL_OK;
    int renamed = 0;

    if (h == NULL)
        return VL_FAIL(err, VL_EINTERNAL, "vl_h5_publish: NULL handle");
    if (h->failed)
        VL_FAIL_GOTO(err, VL_EIO, "%s not published: an earlier write failed", h->final);
    /* Buffered metadata and raw data reach the file here; a full disk often shows up only now. */
    if (vl_fault_sim(VL_FAULT_H5_CLOSE) || H5Fflush(h->file, H5F_SCOPE_GLOBAL) < 0) {
        rc = h5_fail(h, err, "cannot flush data");
        goto cleanup;
    }
    herr_t closed = H5Fclose(h->file);
    h->file = H5I_INVALID_HID;
    if (vl_fault_sim(VL_FAULT_H5_CLOSE) || closed < 0) {
        rc = h5_fail(h, err, "cannot close the file");
        goto cleanup;
    }
    int fd = open(h->tmp, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot reopen %s to fsync it: %s", h->tmp, strerror(errno));
    if (vl_sys_fsync(fd) != 0) {
        int e = errno;
        close(fd);
        VL_FAIL_GOTO(err, VL_EIO, "cannot fsync %s: %s", h->tmp, strerror(e));
    }
    if (close(fd) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot close %s: %s", h->tmp, strerror(errno));
    if (vl_sys_rename(h->tmp, h->final) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot rename %s to %s: %s", h->tmp, h->final, strerror(errno));
    renamed = 1;
    if (vl_fsync_dir(h->dir) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot fsync directory %s after publishing %s: %s", h->dir, h->final,
                     strerror(errno));
cleanup:
    if (rc != VL_OK) {
        if (h->file >= 0)
            H5Fclose(h->file);
        /* All or nothing: a result whose publication failed is not left behind. */
        unlink(renamed ? h->final : h->tmp);
        if (h->jfd >= 0)
            close(h->jfd);
    } else if (h->jfd >= 0) {
        close(h->jfd); /* the run removes it once it has finished (vl_h5_journal_remove) */
    }
    free(h);
    return rc;
}

void vl_h5_abort(struct vl_h5 *h)
{
    if (h == NULL)
        return;
    if (h->file >= 0)
        H5Fclose(h->file); /* may fail on a full disk: the file is removed either way */
    unlink(h->tmp);
    if (h->jfd >= 0)
        close(h->jfd); /* the journal stays: a checkpoint of this run may still need it */
    free(h);
}

/* ---- views --------------------------------------------------------------------------------- */

/* Frame `frame` (and component `component` >= 0 of the last axis) of the frame dataset `src`
 * as its own dataset `path`: an HDF5 virtual dataset whose source is `src` in this same file
 * ("."), so no value is copied and reading `path` reads `src`. */
int vl_h5_view(struct vl_h5 *h, const char *path, const char *src, size_t frame, int component,
               struct vl_error *err)
{
    int rc = VL_OK;
    hid_t sds = H5I_INVALID_HID, ssp = H5I_INVALID_HID, tp = H5I_INVALID_HID;
    hid_t vsp = H5I_INVALID_HID, dcpl = H5I_INVALID_HID, lcpl = H5I_INVALID_HID;
    hid_t ds = H5I_INVALID_HID;
    hsize_t sd[H5_RANK_MAX], start[H5_RANK_MAX], count[H5_RANK_MAX], vd[H5_RANK_MAX];

    VL_CHECK(usable(h, err));
    if (!path_valid(path) || !path_valid(src)) {
        rc = h5_bad(h, err, "a view needs absolute paths", path);
        goto cleanup;
    }
    sds = H5Dopen2(h->file, src, H5P_DEFAULT);
    ssp = sds >= 0 ? H5Dget_space(sds) : H5I_INVALID_HID;
    tp = sds >= 0 ? H5Dget_type(sds) : H5I_INVALID_HID;
    if (ssp < 0 || tp < 0) {
        rc = h5_fail(h, err, "cannot open %s, the source of view %s", src, path);
        goto cleanup;
    }
    int rank = H5Sget_simple_extent_ndims(ssp);
    int shape_ok = rank >= 2 && rank <= H5_RANK_MAX && H5Sget_simple_extent_dims(ssp, sd, NULL) >= 0;
    if (!shape_ok || (hsize_t)frame >= sd[0] ||
        (component >= 0 && (rank < 3 || (hsize_t)component >= sd[rank - 1]))) {
        rc = h5_bad(h, err, "view of a frame or component the source does not have", path);
        goto cleanup;
    }
    int vrank = 0;
    for (int i = 0; i < rank; i++) {
        int picked = i == 0 || (component >= 0 && i == rank - 1);
        start[i] = i == 0 ? (hsize_t)frame : picked ? (hsize_t)component : 0;
        count[i] = picked ? 1 : sd[i];
        if (!picked)
            vd[vrank++] = sd[i];
    }
    vsp = H5Screate_simple(vrank, vd, NULL);
    dcpl = H5Pcreate(H5P_DATASET_CREATE);
    lcpl = lcpl_intermediate();
    if (vsp < 0 || dcpl < 0 || lcpl < 0 ||
        H5Sselect_hyperslab(ssp, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
        H5Pset_virtual(dcpl, vsp, ".", src, ssp) < 0) {
        rc = h5_fail(h, err, "cannot map view %s onto %s", path, src);
        goto cleanup;
    }
    ds = H5Dcreate2(h->file, path, tp, vsp, lcpl, dcpl, H5P_DEFAULT);
    if (ds < 0) {
        rc = h5_fail(h, err, "cannot create view %s", path);
        goto cleanup;
    }
cleanup:
    if (ds >= 0 && H5Dclose(ds) < 0 && rc == VL_OK)
        rc = h5_fail(h, err, "cannot close view %s", path);
    if (lcpl >= 0)
        H5Pclose(lcpl);
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (vsp >= 0)
        H5Sclose(vsp);
    if (tp >= 0)
        H5Tclose(tp);
    if (ssp >= 0)
        H5Sclose(ssp);
    if (sds >= 0)
        H5Dclose(sds);
    return rc;
}
