/* SPDX-License-Identifier: MIT */
/* output/xdmf.c: result.xdmf, the XDMF 3 description of result.h5 that ParaView opens, and the
 * per-frame views inside result.h5 that it points at.
 *
 * One temporal collection with a uniform grid per frame (Time = x->times[k]). Every DataItem is
 * a plain HDF item naming a dataset of exactly the frame's shape: ParaView 5.11's XDMF 3 readers
 * (Xdmf3ReaderS, Xdmf3ReaderT) read a HyperSlab item into HDF5 as nothing (0 points, arrays
 * skipped as "unrecognized array type"); only its XDMF 2 reader (XDMFReader) takes it. A frame
 * of an F x N x C dataset is therefore given a dataset of its own, /xdmf/frame_K/NAME: an HDF5
 * virtual dataset mapped onto that frame (vl_h5_view), so the F x ... datasets of the contract
 * stay as they are and no value is stored twice; a view costs 0.1-0.7 KB of metadata.
 * vl_xdmf_views() writes them before vl_h5_publish(), vl_xdmf_write() the XML after.
 *
 * Topology: the topo_kinds table (Quadrilateral, Triangle; Polyvertex for peridynamic node
 * clouds, whose vertex list /xdmf/vertices the XDMF 3 readers need). Geometry: XYZ from the
 * per-frame positions, or XY from /mesh/reference. Attributes: 1 component = Scalar, 3 = Vector,
 * and a 2-component field (the principal tensions and stretches) as two Scalars NAME_1 and
 * NAME_2 (larger first): XDMF has no 2-vector, and two scalars open in every reader.
 *
 * The XDMF must only point at what exists: it is written after vl_h5_publish(), and every
 * dataset it names is first opened in DIR/result.h5 and its shape and type checked against what
 * the XML claims; the NumberType/Precision in the XML are the dataset's own. */

#include "velum-internal/sbuf.h"

#include "velum/common.h"
#include "velum/output.h"
#include "velum/output_extra.h"

#include <ctype.h>
#include <hdf5.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define XDMF_NAME "result.xdmf"
#define XDMF_H5_NAME "result.h5"
#define XDMF_BYTES_MAX (512u << 20) /* a description larger than this is a bug */
#define XDMF_RANK_MAX 4
#define XDMF_FIELDS_MAX 16 /* attributes per grid */
#define XDMF_NAME_MAX 64   /* longest array name */
#define VIEW_ROOT "/xdmf"
#define VERTICES_PATH VIEW_ROOT "/vertices"
#define VIEW_PATH_MAX VL_OUT_PATH_MAX /* a contract path, or a view path (much shorter) */

/* Appends s with the five XML special characters escaped. */
static void sb_xml(struct vl_sb *b, const char *s)
{
    for (; *s != '\0'; s++) {
        switch (*s) {
        case '<':
            vl_sb_printf(b, "&lt;");
            break;
        case '>':
            vl_sb_printf(b, "&gt;");
            break;
        case '&':
            vl_sb_printf(b, "&amp;");
            break;
        case '"':
            vl_sb_printf(b, "&quot;");
            break;
        case '\'':
            vl_sb_printf(b, "&apos;");
            break;
        default:
            vl_sb_printf(b, "%c", *s);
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
        VL_FAIL_GOTO(err, VL_EINTERNAL, "result.xdmf: dataset path must be absolute (%s)",
                     path != NULL ? path : "(null)");
    htri_t ex = H5Lexists(file, path, H5P_DEFAULT);
    if (ex <= 0)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "result.xdmf would reference %s, which %s does not hold", path,
                     h5path);
    ds = H5Dopen2(file, path, H5P_DEFAULT);
    if (ds < 0)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "result.xdmf: %s in %s is not a dataset", path, h5path);
    sp = H5Dget_space(ds);
    tp = H5Dget_type(ds);
    if (sp < 0 || tp < 0)
        VL_FAIL_GOTO(err, VL_EIO, "result.xdmf: cannot read the shape of %s in %s", path, h5path);
    d->rank = H5Sget_simple_extent_ndims(sp);
    if (d->rank < 1 || d->rank > XDMF_RANK_MAX || H5Sget_simple_extent_dims(sp, d->dims, NULL) < 0)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "result.xdmf: %s in %s has rank %d (1..%d expected)", path,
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
        VL_FAIL_GOTO(err, VL_EINTERNAL, "result.xdmf: %s in %s is not a numeric array", path, h5path);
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

static void item_hdf(struct vl_sb *b, const char *indent, const char *path, const struct dsinfo *d)
{
    char dims[128];
    dims_text(dims, sizeof dims, d->rank, d->dims);
    vl_sb_printf(b, "%s<DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">"
                 XDMF_H5_NAME ":",
              indent, dims, d->numtype, d->precision);
    sb_xml(b, path);
    vl_sb_printf(b, "</DataItem>\n");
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

/* ---- the topology: the one place that knows the kinds of cells ----------------------------- */

/* Every kind takes its connectivity from one integer dataset: /mesh/cells (M x nodes_per_cell)
 * for a cell mesh, or for a node cloud /xdmf/vertices (N: vertex i is node i), which
 * vl_xdmf_views writes because the XDMF 3 readers build no cells from a Polyvertex topology
 * without one, and points without cells draw nothing. Triangles are a row already; a mixed
 * mesh is a row with its own connectivity shape in conn_shape() (XDMF "Mixed": one flat list
 * of cells, each its XDMF type code followed by its nodes). */
struct topo_kind {
    enum vl_xdmf_topology kind;
    const char *xdmf_name;
    int nodes_per_cell; /* columns of /mesh/cells; 1 for a node cloud */
    int cloud;          /* 1: one vertex per node, connectivity VERTICES_PATH */
};

static const struct topo_kind topo_kinds[] = {
    {VL_XDMF_QUAD, "Quadrilateral", 4, 0},
    {VL_XDMF_TRIANGLE, "Triangle", 3, 0},
    {VL_XDMF_POLYVERTEX, "Polyvertex", 1, 1},
};

static const struct topo_kind *topo_of(enum vl_xdmf_topology t)
{
    for (size_t i = 0; i < sizeof topo_kinds / sizeof topo_kinds[0]; i++)
        if (topo_kinds[i].kind == t)
            return &topo_kinds[i];
    return NULL;
}

/* The connectivity dataset of kind tk and the shape it must have. */
static const char *conn_shape(const struct vl_xdmf *x, const struct topo_kind *tk, int *rank,
                              hsize_t dims[2])
{
    if (tk->cloud) {
        *rank = 1;
        dims[0] = (hsize_t)x->nodes;
        return VERTICES_PATH;
    }
    *rank = 2;
    dims[0] = (hsize_t)x->cells;
    dims[1] = (hsize_t)tk->nodes_per_cell;
    return "/mesh/cells";
}

static void topology_xml(struct vl_sb *b, const struct vl_xdmf *x, const struct topo_kind *tk,
                         const char *conn_path, const struct dsinfo *conn)
{
    vl_sb_printf(b, "        <Topology TopologyType=\"%s\" NumberOfElements=\"%zu\"%s>\n",
              tk->xdmf_name, tk->cloud ? x->nodes : x->cells,
              tk->cloud ? " NodesPerElement=\"1\"" : "");
    item_hdf(b, "          ", conn_path, conn);
    vl_sb_printf(b, "        </Topology>\n");
}

/* ---- the arrays of a frame and where each one lives ---------------------------------------- */

/* One array of every frame grid: the geometry or an attribute (a 2-component field gives two,
 * one per component). Both vl_xdmf_views and vl_xdmf_write walk the same list. */
struct arr {
    const char *name; /* attribute name (with "_1"/"_2" added for a component) or view name */
    const char *src;  /* the contract dataset holding it (F x ... when per_frame) */
    int comp;         /* -1: every component; 0 or 1: that component of a 2-component field */
    int per_frame;
    int geometry;
    int shown;        /* components the XDMF shows: 1 or 3 (2 for XY geometry) */
    enum vl_xdmf_center center;
    enum vl_dtype type;
};
#define ARR_MAX (1 + 2 * XDMF_FIELDS_MAX)

/* A name usable in an HDF5 path and an XML attribute as it is: [A-Za-z0-9_]+. */
static int name_ok(const char *s)
{
    if (s == NULL || s[0] == '\0' || strlen(s) > XDMF_NAME_MAX)
        return 0;
    for (; *s != '\0'; s++)
        if (!isalnum((unsigned char)*s) && *s != '_')
            return 0;
    return 1;
}

static const char *base_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash != NULL ? slash + 1 : path;
}

static int describe_check(const struct vl_xdmf *x, struct vl_error *err)
{
    if (x == NULL || x->frames == 0 || x->times == NULL || x->n_fields < 0 ||
        x->n_fields > XDMF_FIELDS_MAX || (x->n_fields > 0 && x->fields == NULL))
        return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: needs frames >= 1, their times and 0..%d "
                       "fields", XDMF_FIELDS_MAX);
    if (topo_of(x->topology) == NULL)
        return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: unknown topology %d", (int)x->topology);
    for (size_t k = 0; k < x->frames; k++)
        if (!isfinite(x->times[k]))
            return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: time of frame %zu is not finite", k);
    if (x->geometry_path != NULL && !name_ok(base_name(x->geometry_path)))
        return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: geometry path %s", x->geometry_path);
    for (int i = 0; i < x->n_fields; i++) {
        const struct vl_xdmf_field *f = &x->fields[i];
        if (!name_ok(f->name) || f->path == NULL || f->components < 1 || f->components > 3 ||
            (f->center != VL_XDMF_NODE && f->center != VL_XDMF_CELL))
            return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: field %d needs a name of [A-Za-z0-9_], "
                           "a path, 1..3 components and a center", i);
        if (f->center == VL_XDMF_CELL && topo_of(x->topology)->cloud)
            return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: cell field %s on a node cloud", f->name);
        if (f->components == 2 && !f->per_frame) /* its two scalars are views of frames */
            return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: 2-component field %s must be per frame",
                           f->name);
        int clash = x->geometry_path != NULL && strcmp(f->name, base_name(x->geometry_path)) == 0;
        for (int j = 0; j < i; j++)
            clash |= strcmp(f->name, x->fields[j].name) == 0;
        if (clash)
            return VL_FAIL(err, VL_EINTERNAL, "vl_xdmf: two arrays are named %s", f->name);
    }
    return VL_OK;
}

/* The arrays of x (after describe_check) into a[ARR_MAX]; returns their count. Component names
 * ("tension_1") live in names[ARR_MAX]. */
static int arrays_of(const struct vl_xdmf *x, struct arr *a, char (*names)[XDMF_NAME_MAX + 3])
{
    int n = 0;
    a[n++] = (struct arr){
        .name = x->geometry_path != NULL ? base_name(x->geometry_path) : "reference",
        .src = x->geometry_path != NULL ? x->geometry_path : "/mesh/reference", .comp = -1,
        .per_frame = x->geometry_path != NULL, .geometry = 1,
        .shown = x->geometry_path != NULL ? 3 : 2, .center = VL_XDMF_NODE, .type = VL_F64};
    for (int i = 0; i < x->n_fields; i++) {
        const struct vl_xdmf_field *f = &x->fields[i];
        int split = f->components == 2;
        for (int c = 0; c < (split ? 2 : 1); c++) {
            a[n] = (struct arr){.name = f->name, .src = f->path, .comp = split ? c : -1,
                                .per_frame = f->per_frame, .shown = split ? 1 : f->components,
                                .center = f->center, .type = f->type};
            if (split) {
                snprintf(names[n], sizeof names[n], "%s_%d", f->name, c + 1);
                a[n].name = names[n];
            }
            n++;
        }
    }
    return n;
}

/* The dataset holding array a in frame k: its view under /xdmf, or the dataset itself. */
static void arr_path(char *out, size_t cap, const struct arr *a, size_t k)
{
    if (a->per_frame)
        snprintf(out, cap, VIEW_ROOT "/frame_%zu/%s", k, a->name);
    else
        snprintf(out, cap, "%s", a->src);
}

/* ---- the views inside result.h5 ------------------------------------------------------------ */

int vl_xdmf_views(struct vl_h5 *h, const struct vl_xdmf *x, struct vl_error *err)
{
    int rc = VL_OK;
    int32_t *ids = NULL;
    struct arr a[ARR_MAX];
    char names[ARR_MAX][XDMF_NAME_MAX + 3];
    char path[VIEW_PATH_MAX];

    VL_CHECK(describe_check(x, err));
    int n = arrays_of(x, a, names);
    for (size_t k = 0; k < x->frames; k++)
        for (int i = 0; i < n; i++)
            if (a[i].per_frame) {
                arr_path(path, sizeof path, &a[i], k);
                VL_CHECK(vl_h5_view(h, path, a[i].src, k, a[i].comp, err));
            }
    if (topo_of(x->topology)->cloud) {
        if (x->nodes > (size_t)INT32_MAX)
            VL_FAIL_GOTO(err, VL_EINTERNAL, "vl_xdmf_views: %zu nodes do not fit int32 vertex ids",
                         x->nodes);
        ids = malloc((x->nodes > 0 ? x->nodes : 1) * sizeof *ids);
        if (ids == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "vl_xdmf_views: out of memory");
        for (size_t i = 0; i < x->nodes; i++)
            ids[i] = (int32_t)i;
        size_t dims[1] = {x->nodes};
        VL_CHECK(vl_h5_write(h, VERTICES_PATH, VL_I32, 1, dims, ids, err));
    }
cleanup:
    free(ids);
    return rc;
}

/* ---- result.xdmf --------------------------------------------------------------------------- */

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
    return expect_shape(d, f->path, rank, want, err);
}

static int type_check(const struct dsinfo *d, const char *path, enum vl_dtype t,
                      struct vl_error *err)
{
    int ok = (t == VL_F64 && d->is_float && d->precision == 8) ||
             (t == VL_I8 && !d->is_float && d->precision == 1) ||
             (t == VL_I32 && !d->is_float && d->precision == 4);
    if (!ok)
        return VL_FAIL(err, VL_EINTERNAL, "result.xdmf: %s is %s%d in result.h5, not the type "
                       "the description says", path, d->numtype, 8 * d->precision);
    return VL_OK;
}

/* Checks the contract datasets the arrays come from: fields as field_check says, the geometry
 * F x N x 3 positions or N x 2 reference coordinates. */
static int sources_check(hid_t file, const char *h5path, const struct vl_xdmf *x,
                         struct vl_error *err)
{
    int rc = VL_OK;
    struct dsinfo d;
    const char *g = x->geometry_path != NULL ? x->geometry_path : "/mesh/reference";
    hsize_t gdims[3] = {(hsize_t)x->frames, (hsize_t)x->nodes, 3};
    hsize_t rdims[2] = {(hsize_t)x->nodes, 2};

    VL_CHECK(probe(file, h5path, g, &d, err));
    if (x->geometry_path != NULL)
        VL_CHECK(expect_shape(&d, g, 3, gdims, err));
    else
        VL_CHECK(expect_shape(&d, g, 2, rdims, err));
    VL_CHECK(type_check(&d, g, VL_F64, err));
    for (int i = 0; i < x->n_fields; i++) {
        VL_CHECK(probe(file, h5path, x->fields[i].path, &d, err));
        VL_CHECK(field_check(x, &x->fields[i], &d, err));
        VL_CHECK(type_check(&d, x->fields[i].path, x->fields[i].type, err));
    }
cleanup:
    return rc;
}

/* One array of frame k: the dataset that holds it must have exactly the per-frame shape. */
static int arr_xml(struct vl_sb *b, hid_t file, const char *h5path, const struct vl_xdmf *x,
                   const struct arr *a, size_t k, struct vl_error *err)
{
    int rc = VL_OK;
    char path[VIEW_PATH_MAX];
    struct dsinfo d;
    hsize_t want[2] = {(hsize_t)(a->center == VL_XDMF_NODE ? x->nodes : x->cells),
                       (hsize_t)a->shown};

    arr_path(path, sizeof path, a, k);
    VL_CHECK(probe(file, h5path, path, &d, err));
    VL_CHECK(expect_shape(&d, path, a->shown > 1 ? 2 : 1, want, err));
    VL_CHECK(type_check(&d, path, a->type, err));
    if (a->geometry) {
        vl_sb_printf(b, "        <Geometry GeometryType=\"%s\">\n", a->shown == 3 ? "XYZ" : "XY");
        item_hdf(b, "          ", path, &d);
        vl_sb_printf(b, "        </Geometry>\n");
        goto cleanup;
    }
    vl_sb_printf(b, "        <Attribute Name=\"");
    sb_xml(b, a->name);
    vl_sb_printf(b, "\" AttributeType=\"%s\" Center=\"%s\">\n", a->shown == 3 ? "Vector" : "Scalar",
              a->center == VL_XDMF_NODE ? "Node" : "Cell");
    item_hdf(b, "          ", path, &d);
    vl_sb_printf(b, "        </Attribute>\n");
cleanup:
    return rc;
}

static int grid_xml(struct vl_sb *b, hid_t file, const char *h5path, const struct vl_xdmf *x,
                    const struct arr *a, int n, size_t k, struct vl_error *err)
{
    int rc = VL_OK;
    const struct topo_kind *tk = topo_of(x->topology);
    struct dsinfo conn;
    int crank;
    hsize_t cdims[2];
    const char *cpath = conn_shape(x, tk, &crank, cdims);
    char tv[32];

    VL_CHECK(probe(file, h5path, cpath, &conn, err));
    VL_CHECK(expect_shape(&conn, cpath, crank, cdims, err));
    if (conn.is_float)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "result.xdmf: %s holds floats, not node indices", cpath);
    round_trip(tv, sizeof tv, x->times[k]);
    vl_sb_printf(b, "      <Grid Name=\"frame_%zu\" GridType=\"Uniform\">\n", k);
    vl_sb_printf(b, "        <Time Value=\"%s\"/>\n", tv);
    topology_xml(b, x, tk, cpath, &conn);
    for (int i = 0; i < n; i++)
        VL_CHECK(arr_xml(b, file, h5path, x, &a[i], k, err));
    vl_sb_printf(b, "      </Grid>\n");
cleanup:
    return rc;
}

int vl_xdmf_write(const char *dir, const struct vl_xdmf *x, struct vl_error *err)
{
    int rc = VL_OK;
    hid_t fapl = H5I_INVALID_HID, file = H5I_INVALID_HID;
    struct vl_sb b = {.max = XDMF_BYTES_MAX};
    struct arr a[ARR_MAX];
    char names[ARR_MAX][XDMF_NAME_MAX + 3];
    char h5path[VL_OUT_PATH_MAX];

    if (dir == NULL)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "vl_xdmf_write: no directory");
    VL_CHECK(describe_check(x, err));
    int n = arrays_of(x, a, names);
    int len = snprintf(h5path, sizeof h5path, "%s/%s", dir, XDMF_H5_NAME);
    if (len < 0 || (size_t)len >= sizeof h5path)
        VL_FAIL_GOTO(err, VL_EIO, "path too long: %.200s/%s", dir, XDMF_H5_NAME);

    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot create HDF5 file-access properties for %s", h5path);
#if H5_VERSION_GE(1, 10, 7)
    H5Pset_file_locking(fapl, 0, 1);
#endif
    file = H5Fopen(h5path, H5F_ACC_RDONLY, fapl);
    if (file < 0)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "vl_xdmf_write: cannot open %s (write result.xdmf after "
                     "vl_h5_publish)", h5path);
    VL_CHECK(sources_check(file, h5path, x, err));

    vl_sb_printf(&b, "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n");
    vl_sb_printf(&b, "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n");
    vl_sb_printf(&b, "  <Domain>\n");
    vl_sb_printf(&b, "    <Grid Name=\"velum\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    for (size_t k = 0; k < x->frames; k++)
        VL_CHECK(grid_xml(&b, file, h5path, x, a, n, k, err));
    vl_sb_printf(&b, "    </Grid>\n  </Domain>\n</Xdmf>\n");
    if (b.failed)
        VL_FAIL_GOTO(err, VL_ENOMEM, "result.xdmf: out of memory (or over %u bytes)", XDMF_BYTES_MAX);
    VL_CHECK(vl_file_write_atomic(dir, XDMF_NAME, b.p, b.len, err));
cleanup:
    free(b.p);
    if (file >= 0)
        H5Fclose(file);
    if (fapl >= 0)
        H5Pclose(fapl);
    return rc;
}
