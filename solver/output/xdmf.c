/* SPDX-License-Identifier: MIT */
/* output/xdmf.c: result.xdmf, the XDMF 3 description of result.h5 that ParaView and VisIt open.
 *
 * One temporal collection with a uniform grid per frame (Time = x->times[k]). Per-frame data
 * (F x N x C datasets) is picked out with HyperSlab DataItems, so no data is copied. Topology:
 * Quadrilateral / Triangle from /mesh/cells, or Polyvertex (one vertex per node, no connectivity
 * array) for peridynamic node clouds. Geometry: XYZ from the per-frame positions, or XY from
 * /mesh/reference. Attributes: 1 component = Scalar, 3 = Vector, and a 2-component field (the
 * principal tensions and stretches) as two Scalars NAME_1 and NAME_2 (larger first): XDMF has no
 * 2-vector, and two scalars open in every reader.
 *
 * The XDMF must only point at what exists: it is written after vl_h5_publish(), and every
 * dataset it names is first opened in DIR/result.h5 and its shape and type checked against what
 * the XML claims; the NumberType/Precision in the XML are the dataset's own. */

#include "velum-internal/check.h"
#include "velum/output.h"
#include "velum/output_extra.h"

#include <hdf5.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define XDMF_NAME "result.xdmf"
#define XDMF_H5_NAME "result.h5"
#define XDMF_BYTES_MAX (512u << 20) /* a description larger than this is a bug */
#define XDMF_RANK_MAX 4

/* ---- a growing text buffer ----------------------------------------------------------------- */

struct sb {
    char *p;
    size_t len, cap;
    int bad; /* out of memory or over XDMF_BYTES_MAX */
};

static void sb_printf(struct sb *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_printf(struct sb *b, const char *fmt, ...)
{
    if (b->bad)
        return;
    for (;;) {
        size_t room = b->cap - b->len;
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(b->p != NULL ? b->p + b->len : NULL, room, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->bad = 1;
            return;
        }
        if ((size_t)n < room) {
            b->len += (size_t)n;
            return;
        }
        size_t cap = b->cap > 0 ? b->cap : 4096;
        while (cap - b->len <= (size_t)n)
            cap *= 2;
        if (cap > XDMF_BYTES_MAX) {
            b->bad = 1;
            return;
        }
        char *q = realloc(b->p, cap);
        if (q == NULL) {
            b->bad = 1;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
}

/* Appends s with the five XML special characters escaped. */
static void sb_xml(struct sb *b, const char *s)
{
    for (; *s != '\0'; s++) {
        switch (*s) {
        case '<':
            sb_printf(b, "&lt;");
            break;
        case '>':
            sb_printf(b, "&gt;");
            break;
        case '&':
            sb_printf(b, "&amp;");
            break;
        case '"':
            sb_printf(b, "&quot;");
            break;
        case '\'':
            sb_printf(b, "&apos;");
            break;
        default:
            sb_printf(b, "%c", *s);
        }
    }
}

/* ---- what result.h5 holds ------------------------------------------------------------------ */

struct dsinfo {
    int rank;
    hsize_t dims[XDMF_RANK_MAX];
    const char *numtype; /* XDMF NumberType */
    int precision;       /* bytes */
    int is_float;
    int is_signed;
};

/* Opens `path` in the published result and describes it; VL_EINTERNAL when it is missing or
 * not a plain numeric array (the caller described a dataset that was never written). */
static int probe(hid_t file, const char *h5path, const char *path, struct dsinfo *d,
                 struct vl_error *err)
{
    int rc = VL_OK;
    hid_t ds = H5I_INVALID_HID, sp = H5I_INVALID_HID, tp = H5I_INVALID_HID;

    memset(d, 0, sizeof *d);
    if (path == NULL || path[0] != '/')
        FAIL(err, VL_EINTERNAL, "result.xdmf: dataset path must be absolute (%s)",
             path != NULL ? path : "(null)");
    htri_t ex = H5Lexists(file, path, H5P_DEFAULT);
    if (ex <= 0)
        FAIL(err, VL_EINTERNAL, "result.xdmf would reference %s, which %s does not hold", path,
             h5path);
    ds = H5Dopen2(file, path, H5P_DEFAULT);
    if (ds < 0)
        FAIL(err, VL_EINTERNAL, "result.xdmf: %s in %s is not a dataset", path, h5path);
    sp = H5Dget_space(ds);
    tp = H5Dget_type(ds);
    if (sp < 0 || tp < 0)
        FAIL(err, VL_EIO, "result.xdmf: cannot read the shape of %s in %s", path, h5path);
    d->rank = H5Sget_simple_extent_ndims(sp);
    if (d->rank < 1 || d->rank > XDMF_RANK_MAX || H5Sget_simple_extent_dims(sp, d->dims, NULL) < 0)
        FAIL(err, VL_EINTERNAL, "result.xdmf: %s in %s has rank %d (1..%d expected)", path,
             h5path, d->rank, XDMF_RANK_MAX);
    H5T_class_t cls = H5Tget_class(tp);
    size_t size = H5Tget_size(tp);
    d->precision = (int)size;
    if (cls == H5T_FLOAT && (size == 4 || size == 8)) {
        d->numtype = "Float";
        d->is_float = 1;
        d->is_signed = 1;
    } else if (cls == H5T_INTEGER && (size == 1 || size == 2 || size == 4 || size == 8)) {
        d->is_signed = H5Tget_sign(tp) == H5T_SGN_2;
        if (size == 1)
            d->numtype = d->is_signed ? "Char" : "UChar";
        else
            d->numtype = d->is_signed ? "Int" : "UInt";
    } else {
        FAIL(err, VL_EINTERNAL, "result.xdmf: %s in %s is not a numeric array", path, h5path);
    }
cleanup:
    if (tp >= 0)
        H5Tclose(tp);
    if (sp >= 0)
        H5Sclose(sp);
    if (ds >= 0)
        H5Dclose(ds);
    return rc;
}

static void dims_text(char *out, size_t cap, int rank, const hsize_t *dims)
{
    size_t used = 0;
    out[0] = '\0';
    for (int i = 0; i < rank && used < cap; i++) {
        int n = snprintf(out + used, cap - used, i == 0 ? "%llu" : " %llu",
                         (unsigned long long)dims[i]);
        if (n < 0)
            return;
        used += (size_t)n;
    }
}

static int expect_shape(const struct dsinfo *d, const char *path, int rank, const hsize_t *dims,
                        struct vl_error *err)
{
    int same = d->rank == rank;
    for (int i = 0; same && i < rank; i++)
        same = d->dims[i] == dims[i];
    if (!same) {
        char want[128], have[128];
        dims_text(want, sizeof want, rank, dims);
        dims_text(have, sizeof have, d->rank, d->dims);
        return VL_FAIL(err, VL_EINTERNAL, "result.xdmf: %s is [%s] in result.h5, but the "
                       "description needs [%s]", path, have, want);
    }
    return VL_OK;
}

/* ---- XML pieces ---------------------------------------------------------------------------- */

static void item_hdf(struct sb *b, const char *indent, const char *path, const struct dsinfo *d)
{
    char dims[128];
    dims_text(dims, sizeof dims, d->rank, d->dims);
    sb_printf(b, "%s<DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">"
                 XDMF_H5_NAME ":",
              indent, dims, d->numtype, d->precision);
    sb_xml(b, path);
    sb_printf(b, "</DataItem>\n");
}

/* A HyperSlab of d: start[i], stride 1, count[i]. */
static void item_slab(struct sb *b, const char *indent, const char *path, const struct dsinfo *d,
                      const hsize_t *start, const hsize_t *count)
{
    char cdims[128], in2[64];
    dims_text(cdims, sizeof cdims, d->rank, count);
    snprintf(in2, sizeof in2, "%s  ", indent);
    sb_printf(b, "%s<DataItem ItemType=\"HyperSlab\" Dimensions=\"%s\" Type=\"HyperSlab\">\n",
              indent, cdims);
    sb_printf(b, "%s<DataItem Dimensions=\"3 %d\" NumberType=\"Int\" Format=\"XML\">", in2,
              d->rank);
    for (int i = 0; i < d->rank; i++)
        sb_printf(b, i == 0 ? "%llu" : " %llu", (unsigned long long)start[i]);
    for (int i = 0; i < d->rank; i++)
        sb_printf(b, " 1");
    for (int i = 0; i < d->rank; i++)
        sb_printf(b, " %llu", (unsigned long long)count[i]);
    sb_printf(b, "</DataItem>\n");
    item_hdf(b, in2, path, d);
    sb_printf(b, "%s</DataItem>\n", indent);
}

/* The data of frame k (per_frame) or the whole dataset, component c of ncomp (c < 0: all). */
static void item_pick(struct sb *b, const char *indent, const char *path, const struct dsinfo *d,
                      int per_frame, size_t k, int c)
{
    if (!per_frame && c < 0) {
        item_hdf(b, indent, path, d);
        return;
    }
    hsize_t start[XDMF_RANK_MAX], count[XDMF_RANK_MAX];
    for (int i = 0; i < d->rank; i++) {
        start[i] = 0;
        count[i] = d->dims[i];
    }
    if (per_frame) {
        start[0] = (hsize_t)k;
        count[0] = 1;
    }
    if (c >= 0) {
        start[d->rank - 1] = (hsize_t)c;
        count[d->rank - 1] = 1;
    }
    item_slab(b, indent, path, d, start, count);
}

/* The shortest of %.15g, %.16g, %.17g that reads back as v: "1e-05", not
 * "1.0000000000000001e-05", in ParaView's time display; exact either way. */
static void round_trip(char *out, size_t cap, double v)
{
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(out, cap, "%.*g", prec, v);
        if (strtod(out, NULL) == v)
            return;
    }
}

/* ---- the writer ---------------------------------------------------------------------------- */

static int field_check(const struct vl_xdmf *x, const struct vl_xdmf_field *f,
                       const struct dsinfo *d, struct vl_error *err)
{
    hsize_t want[XDMF_RANK_MAX];
    int rank = 0;
    if (f->per_frame)
        want[rank++] = (hsize_t)x->frames;
    want[rank++] = (hsize_t)(f->center == VL_XDMF_NODE ? x->nodes : x->cells);
    if (f->components > 1)
        want[rank++] = (hsize_t)f->components;
    int rc = expect_shape(d, f->path, rank, want, err);
    if (rc != VL_OK)
        return rc;
    int type_ok = (f->type == VL_F64 && d->is_float && d->precision == 8) ||
                  (f->type == VL_I8 && !d->is_float && d->precision == 1) ||
                  (f->type == VL_I32 && !d->is_float && d->precision == 4);
    if (!type_ok)
        return VL_FAIL(err, VL_EINTERNAL, "result.xdmf: %s is %s%d in result.h5, not the type "
                       "the field describes", f->path, d->numtype, 8 * d->precision);
    return VL_OK;
}

int vl_xdmf_write(const char *dir, const struct vl_xdmf *x, struct vl_error *err)
{
    int rc = VL_OK;
    hid_t fapl = H5I_INVALID_HID, file = H5I_INVALID_HID;
    struct sb b = {0};
    struct dsinfo *fd = NULL;
    struct dsinfo cells, geom;
    char h5path[VL_OUT_PATH_MAX];

    if (dir == NULL || x == NULL || x->frames == 0 || x->times == NULL ||
        (x->n_fields > 0 && x->fields == NULL) || x->n_fields < 0)
        FAIL(err, VL_EINTERNAL, "vl_xdmf_write: needs a directory, frames >= 1 and their times");
    if (x->topology != VL_XDMF_QUAD && x->topology != VL_XDMF_TRIANGLE &&
        x->topology != VL_XDMF_POLYVERTEX)
        FAIL(err, VL_EINTERNAL, "vl_xdmf_write: unknown topology %d", (int)x->topology);
    for (size_t k = 0; k < x->frames; k++)
        if (!isfinite(x->times[k]))
            FAIL(err, VL_EINTERNAL, "vl_xdmf_write: time of frame %zu is not finite", k);
    for (int i = 0; i < x->n_fields; i++) {
        const struct vl_xdmf_field *f = &x->fields[i];
        if (f->name == NULL || f->name[0] == '\0' || f->path == NULL || f->components < 1 ||
            f->components > 3 || (f->center != VL_XDMF_NODE && f->center != VL_XDMF_CELL))
            FAIL(err, VL_EINTERNAL, "vl_xdmf_write: field %d needs a name, a path, 1..3 "
                 "components and a center", i);
        if (f->center == VL_XDMF_CELL && x->topology == VL_XDMF_POLYVERTEX)
            FAIL(err, VL_EINTERNAL, "vl_xdmf_write: cell field %s on a Polyvertex grid", f->name);
    }
    int n = snprintf(h5path, sizeof h5path, "%s/%s", dir, XDMF_H5_NAME);
    if (n < 0 || (size_t)n >= sizeof h5path)
        FAIL(err, VL_EIO, "path too long: %.200s/%s", dir, XDMF_H5_NAME);

    /* Open what the XDMF will describe. */
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0)
        FAIL(err, VL_EIO, "cannot create HDF5 file-access properties for %s", h5path);
#if H5_VERSION_GE(1, 10, 7)
    H5Pset_file_locking(fapl, 0, 1);
#endif
    file = H5Fopen(h5path, H5F_ACC_RDONLY, fapl);
    if (file < 0)
        FAIL(err, VL_EINTERNAL, "vl_xdmf_write: cannot open %s (write result.xdmf after "
             "vl_h5_publish)", h5path);

    if (x->topology != VL_XDMF_POLYVERTEX) {
        hsize_t want[2] = {(hsize_t)x->cells, x->topology == VL_XDMF_QUAD ? 4 : 3};
        CHECK(probe(file, h5path, "/mesh/cells", &cells, err));
        CHECK(expect_shape(&cells, "/mesh/cells", 2, want, err));
        if (cells.is_float)
            FAIL(err, VL_EINTERNAL, "result.xdmf: /mesh/cells holds floats, not node indices");
    }
    const char *gpath = x->geometry_path != NULL ? x->geometry_path : "/mesh/reference";
    CHECK(probe(file, h5path, gpath, &geom, err));
    if (x->geometry_path != NULL) {
        hsize_t want[3] = {(hsize_t)x->frames, (hsize_t)x->nodes, 3};
        CHECK(expect_shape(&geom, gpath, 3, want, err));
    } else {
        hsize_t want[2] = {(hsize_t)x->nodes, 2};
        CHECK(expect_shape(&geom, gpath, 2, want, err));
    }
    if (!geom.is_float)
        FAIL(err, VL_EINTERNAL, "result.xdmf: geometry %s is not floating point", gpath);
    fd = calloc(x->n_fields > 0 ? (size_t)x->n_fields : 1, sizeof *fd);
    if (fd == NULL)
        FAIL(err, VL_ENOMEM, "vl_xdmf_write: out of memory");
    for (int i = 0; i < x->n_fields; i++) {
        CHECK(probe(file, h5path, x->fields[i].path, &fd[i], err));
        CHECK(field_check(x, &x->fields[i], &fd[i], err));
    }

    sb_printf(&b, "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n");
    sb_printf(&b, "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n");
    sb_printf(&b, "  <Domain>\n");
    sb_printf(&b, "    <Grid Name=\"velum\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    for (size_t k = 0; k < x->frames; k++) {
        const char *in = "          ";
        sb_printf(&b, "      <Grid Name=\"frame_%zu\" GridType=\"Uniform\">\n", k);
        char tv[32];
        round_trip(tv, sizeof tv, x->times[k]);
        sb_printf(&b, "        <Time Value=\"%s\"/>\n", tv);
        if (x->topology == VL_XDMF_POLYVERTEX) {
            sb_printf(&b, "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%zu\" "
                          "NodesPerElement=\"1\"/>\n",
                      x->nodes);
        } else {
            sb_printf(&b, "        <Topology TopologyType=\"%s\" NumberOfElements=\"%zu\">\n",
                      x->topology == VL_XDMF_QUAD ? "Quadrilateral" : "Triangle", x->cells);
            item_hdf(&b, in, "/mesh/cells", &cells);
            sb_printf(&b, "        </Topology>\n");
        }
        sb_printf(&b, "        <Geometry GeometryType=\"%s\">\n",
                  x->geometry_path != NULL ? "XYZ" : "XY");
        item_pick(&b, in, gpath, &geom, x->geometry_path != NULL, k, -1);
        sb_printf(&b, "        </Geometry>\n");
        for (int i = 0; i < x->n_fields; i++) {
            const struct vl_xdmf_field *f = &x->fields[i];
            const char *center = f->center == VL_XDMF_NODE ? "Node" : "Cell";
            if (f->components == 2) {
                for (int c = 0; c < 2; c++) {
                    sb_printf(&b, "        <Attribute Name=\"");
                    sb_xml(&b, f->name);
                    sb_printf(&b, "_%d\" AttributeType=\"Scalar\" Center=\"%s\">\n", c + 1, center);
                    item_pick(&b, in, f->path, &fd[i], f->per_frame, k, c);
                    sb_printf(&b, "        </Attribute>\n");
                }
                continue;
            }
            sb_printf(&b, "        <Attribute Name=\"");
            sb_xml(&b, f->name);
            sb_printf(&b, "\" AttributeType=\"%s\" Center=\"%s\">\n",
                      f->components == 3 ? "Vector" : "Scalar", center);
            item_pick(&b, in, f->path, &fd[i], f->per_frame, k, -1);
            sb_printf(&b, "        </Attribute>\n");
        }
        sb_printf(&b, "      </Grid>\n");
    }
    sb_printf(&b, "    </Grid>\n  </Domain>\n</Xdmf>\n");
    if (b.bad)
        FAIL(err, VL_ENOMEM, "result.xdmf: out of memory (or over %u bytes)", XDMF_BYTES_MAX);
    CHECK(vl_file_write_atomic(dir, XDMF_NAME, b.p, b.len, err));
cleanup:
    free(fd);
    free(b.p);
    if (file >= 0)
        H5Fclose(file);
    if (fapl >= 0)
        H5Pclose(fapl);
    return rc;
}
