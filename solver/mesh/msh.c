/* SPDX-License-Identifier: MIT */
/* mesh/msh.c: the reader of gmsh's .msh 4.1 files, ASCII and binary (velum/mesh_msh.h).
 *
 * The sections read are $MeshFormat, $PhysicalNames, $Entities (which physical group each curve
 * belongs to), $Nodes and $Elements; others are skipped. Both encodings go through one cursor
 * whose readers take a text token (ASCII) or the bytes of an int, a size_t of the file's data
 * size, or a double (binary, little-endian as the file's endianness marker must say). */

#include "velum/common.h"
#include "velum/mesh_msh.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_TAG_FACTOR 16 /* node tags may be sparse up to this factor of the node count */

struct cur {
    const char *p, *end;
    int binary;
    size_t dsize; /* bytes of a size_t in a binary file */
    int bad;      /* set by a read past the end or a malformed token */
};

static void skip_space(struct cur *c)
{
    while (c->p < c->end && (*c->p == ' ' || *c->p == '\t' || *c->p == '\r' || *c->p == '\n'))
        c->p++;
}

/* A text token into buf (at most len - 1 bytes); empty at the end. */
static void token(struct cur *c, char *buf, size_t len)
{
    skip_space(c);
    size_t n = 0;
    while (c->p < c->end && !(*c->p == ' ' || *c->p == '\t' || *c->p == '\r' || *c->p == '\n')) {
        if (n + 1 < len)
            buf[n++] = *c->p;
        c->p++;
    }
    buf[n] = '\0';
    if (n == 0)
        c->bad = 1;
}

static int bytes(struct cur *c, void *out, size_t n)
{
    if ((size_t)(c->end - c->p) < n) {
        c->bad = 1;
        memset(out, 0, n);
        return 0;
    }
    memcpy(out, c->p, n);
    c->p += n;
    return 1;
}

static long long read_int(struct cur *c)
{
    if (c->binary) {
        int32_t v = 0;
        bytes(c, &v, 4);
        return v;
    }
    char t[64];
    token(c, t, sizeof t);
    char *e;
    errno = 0;
    long long v = strtoll(t, &e, 10);
    if (*e != '\0' || errno != 0)
        c->bad = 1;
    return v;
}

static unsigned long long read_size(struct cur *c)
{
    if (c->binary) {
        uint64_t v = 0;
        if (c->dsize == 4) {
            uint32_t w = 0;
            bytes(c, &w, 4);
            v = w;
        } else {
            bytes(c, &v, 8);
        }
        return v;
    }
    long long v = read_int(c);
    if (v < 0)
        c->bad = 1;
    return (unsigned long long)v;
}

static double read_double(struct cur *c)
{
    if (c->binary) {
        double v = 0.0;
        bytes(c, &v, 8);
        return v;
    }
    char t[64];
    token(c, t, sizeof t);
    char *e;
    double v = strtod(t, &e);
    if (*e != '\0')
        c->bad = 1;
    return v;
}

/* The next "$Name" line: copies Name; 0 at the end of the document. */
static int section(struct cur *c, char *name, size_t len)
{
    skip_space(c);
    if (c->p >= c->end)
        return 0;
    if (*c->p != '$') {
        c->bad = 1;
        return 0;
    }
    c->p++;
    token(c, name, len);
    if (c->p < c->end && *c->p == '\r')
        c->p++;
    if (c->p < c->end && *c->p == '\n')
        c->p++; /* binary data starts right after the header's newline */
    return !c->bad;
}

/* Moves past "$EndName" (skipping an unread section's contents). */
static int end_section(struct cur *c, const char *name)
{
    char want[80];
    snprintf(want, sizeof want, "$End%s", name);
    size_t n = strlen(want);
    for (const char *q = c->p; q + n <= c->end; q++) {
        if (memcmp(q, want, n) == 0 && (q == c->p || q[-1] == '\n' || q[-1] == ' ' ||
                                        q[-1] == '\r')) {
            c->p = q + n;
            return 1;
        }
    }
    return 0;
}

/* ---------------------------------------------------------------- sections */

struct reader {
    struct cur c;
    size_t max_nodes;
    struct vl_mesh *m;
    int phys_tag[VL_MESH_MAX_GROUPS]; /* physical tag of group k (dimension 1) */
    int64_t *curve_group;   /* per curve entity tag: the group index, -1 none */
    size_t n_curve_tags;
    int64_t *node_index;    /* per node tag: index, -1 none */
    size_t n_node_tags;
};

static int read_format(struct reader *r, struct vl_error *err)
{
    char ver[32];
    token(&r->c, ver, sizeof ver);
    long long type = read_int(&r->c);
    long long dsize = read_int(&r->c);
    if (r->c.bad || strcmp(ver, "4.1") != 0)
        return VL_FAIL(err, VL_ESPEC, "not a .msh 4.1 file (format version %s); write it with "
                                      "gmsh -format msh41", r->c.bad ? "unreadable" : ver);
    if (dsize != 8 && dsize != 4)
        return VL_FAIL(err, VL_ESPEC, ".msh data size %lld (4 or 8 expected)", dsize);
    r->c.binary = type == 1;
    r->c.dsize = (size_t)dsize;
    if (r->c.binary) {
        if (r->c.p < r->c.end && *r->c.p == '\n')
            r->c.p++;
        int32_t one = 0;
        bytes(&r->c, &one, 4);
        if (one != 1)
            return VL_FAIL(err, VL_ESPEC, "binary .msh of the other endianness (marker %d)", one);
    }
    return VL_OK;
}

static int read_names(struct reader *r, struct vl_error *err)
{
    struct cur *c = &r->c;
    int binary = c->binary;
    c->binary = 0; /* $PhysicalNames is text in binary files too */
    long long n = read_int(c);
    for (long long k = 0; k < n && !c->bad; k++) {
        long long dim = read_int(c);
        long long tag = read_int(c);
        skip_space(c);
        char name[VL_MESH_NAME_LEN] = "";
        if (c->p < c->end && *c->p == '"') {
            const char *q = memchr(c->p + 1, '"', (size_t)(c->end - c->p - 1));
            if (q == NULL) {
                c->bad = 1;
                break;
            }
            snprintf(name, sizeof name, "%.*s", (int)(q - c->p - 1), c->p + 1);
            c->p = q + 1;
        } else {
            c->bad = 1;
        }
        if (dim != 1 || c->bad)
            continue;
        if (r->m->n_groups >= VL_MESH_MAX_GROUPS) {
            c->binary = binary;
            return VL_FAIL(err, VL_ESPEC, "more than %d physical curve groups", VL_MESH_MAX_GROUPS);
        }
        r->phys_tag[r->m->n_groups] = (int)tag;
        snprintf(r->m->group_name[r->m->n_groups], VL_MESH_NAME_LEN, "%s", name);
        r->m->n_groups++;
    }
    c->binary = binary;
    if (c->bad)
        return VL_FAIL(err, VL_ESPEC, "malformed $PhysicalNames section");
    return VL_OK;
}

static int group_of_tag(const struct reader *r, long long tag)
{
    for (int k = 0; k < r->m->n_groups; k++) {
        if (r->phys_tag[k] == tag)
            return k;
    }
    return -1;
}

/* One entity of $Entities: its tag and (curves) the group of its first named physical tag. */
static void read_entity(struct reader *r, int dim, long long *tag, int *group)
{
    struct cur *c = &r->c;
    *tag = read_int(c);
    for (int q = 0; q < (dim == 0 ? 3 : 6); q++)
        read_double(c);
    unsigned long long np = read_size(c);
    *group = -1;
    for (unsigned long long q = 0; q < np && !c->bad; q++) {
        int g = group_of_tag(r, read_int(c));
        if (*group < 0)
            *group = g;
    }
    if (dim == 0)
        return;
    unsigned long long nb = read_size(c);
    for (unsigned long long q = 0; q < nb && !c->bad; q++)
        read_int(c);
}

static int read_entities(struct reader *r, struct vl_error *err)
{
    struct cur *c = &r->c;
    unsigned long long count[4];
    for (int d = 0; d < 4; d++)
        count[d] = read_size(c);
    if (c->bad || count[1] > (unsigned long long)(c->end - c->p))
        return VL_FAIL(err, VL_ESPEC, "malformed $Entities section");
    r->n_curve_tags = 0;
    free(r->curve_group);
    r->curve_group = NULL;
    for (int d = 0; d < 4 && !c->bad; d++) {
        for (unsigned long long k = 0; k < count[d] && !c->bad; k++) {
            long long tag;
            int group;
            read_entity(r, d, &tag, &group);
            if (d != 1 || group < 0 || tag <= 0)
                continue;
            if ((size_t)tag >= r->n_curve_tags) {
                size_t n = (size_t)tag + 1;
                int64_t *g = realloc(r->curve_group, n * sizeof *g);
                if (g == NULL)
                    return VL_FAIL(err, VL_ENOMEM, "out of memory");
                for (size_t q = r->n_curve_tags; q < n; q++)
                    g[q] = -1;
                r->curve_group = g;
                r->n_curve_tags = n;
            }
            r->curve_group[tag] = group;
        }
    }
    if (c->bad)
        return VL_FAIL(err, VL_ESPEC, "malformed $Entities section");
    return VL_OK;
}

static int nodes_alloc(struct reader *r, unsigned long long n, unsigned long long max_tag,
                       struct vl_error *err)
{
    if (n == 0 || n > r->max_nodes)
        return VL_FAIL(err, VL_ESPEC, "the mesh has %llu nodes (allowed 1 to %zu)", n,
                       r->max_nodes);
    if (max_tag > MAX_TAG_FACTOR * n + 16)
        return VL_FAIL(err, VL_ESPEC, "node tags up to %llu for %llu nodes: too sparse", max_tag, n);
    r->m->X = vl_malloc_array(2 * (size_t)n, sizeof *r->m->X);
    r->node_index = vl_malloc_array((size_t)max_tag + 1, sizeof *r->node_index);
    if (r->m->X == NULL || r->node_index == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %llu nodes", n);
    for (size_t q = 0; q <= max_tag; q++)
        r->node_index[q] = -1;
    r->n_node_tags = (size_t)max_tag + 1;
    return VL_OK;
}

static int read_nodes(struct reader *r, struct vl_error *err)
{
    struct cur *c = &r->c;
    unsigned long long blocks = read_size(c), n = read_size(c);
    read_size(c); /* the smallest tag */
    unsigned long long max_tag = read_size(c);
    if (c->bad)
        return VL_FAIL(err, VL_ESPEC, "malformed $Nodes section");
    int rc = nodes_alloc(r, n, max_tag, err);
    if (rc != VL_OK)
        return rc;
    size_t k = 0;
    for (unsigned long long b = 0; b < blocks && !c->bad; b++) {
        read_int(c); /* entity dimension */
        read_int(c); /* entity tag */
        long long param = read_int(c);
        unsigned long long m = read_size(c);
        if (c->bad || m > n - k || param != 0)
            return VL_FAIL(err, VL_ESPEC, "malformed $Nodes block %llu%s", b,
                           param ? " (parametric nodes are not supported)" : "");
        for (unsigned long long q = 0; q < m; q++) {
            unsigned long long tag = read_size(c);
            if (tag == 0 || tag > max_tag || r->node_index[tag] >= 0)
                return VL_FAIL(err, VL_ESPEC, "node tag %llu out of range or repeated", tag);
            r->node_index[tag] = (int64_t)(k + q);
        }
        for (unsigned long long q = 0; q < m; q++) {
            r->m->X[2 * (k + q)] = read_double(c);
            r->m->X[2 * (k + q) + 1] = read_double(c);
            double z = read_double(c);
            if (z != 0.0)
                return VL_FAIL(err, VL_ESPEC, "node %zu is off the plane (z = %g): a sheet's "
                                              "mesh lies in z = 0", (size_t)(k + q), z);
        }
        k += (size_t)m;
    }
    if (c->bad || k != n)
        return VL_FAIL(err, VL_ESPEC, "the $Nodes section is truncated (%zu of %llu nodes)", k, n);
    r->m->n_nodes = (size_t)n;
    return VL_OK;
}

static int node_of(const struct reader *r, unsigned long long tag, int32_t *out)
{
    if (tag >= r->n_node_tags || r->node_index[tag] < 0)
        return 0;
    *out = (int32_t)r->node_index[tag];
    return 1;
}

/* One element of gmsh type t (1 line, 2 triangle, 3 quadrangle, 15 point) on entity (dim, tag). */
static int add_element(struct reader *r, int type, int dim, long long entity, struct vl_error *err)
{
    struct cur *c = &r->c;
    struct vl_mesh *m = r->m;
    static const int nv[16] = {0, 2, 3, 4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
    read_size(c); /* element tag */
    int32_t v[4] = {-1, -1, -1, -1};
    for (int q = 0; q < nv[type]; q++) {
        unsigned long long tag = read_size(c);
        if (!c->bad && !node_of(r, tag, &v[q]))
            return VL_FAIL(err, VL_ESPEC, "an element names node tag %llu, which is not a node",
                           tag);
    }
    if (type == 2 || type == 3) {
        memcpy(&m->cells[4 * m->n_cells], v, sizeof v);
        m->n_cells++;
        if (type == 2)
            m->n_tri++;
        else
            m->n_quad++;
    } else if (type == 1 && dim == 1 && entity > 0 && (size_t)entity < r->n_curve_tags &&
               r->curve_group[entity] >= 0) {
        m->edges[2 * m->n_edges] = v[0];
        m->edges[2 * m->n_edges + 1] = v[1];
        m->edge_group[m->n_edges] = (int32_t)r->curve_group[entity];
        m->n_edges++;
    }
    return VL_OK;
}

static int read_elements(struct reader *r, struct vl_error *err)
{
    struct cur *c = &r->c;
    struct vl_mesh *m = r->m;
    unsigned long long blocks = read_size(c), n = read_size(c);
    read_size(c);
    read_size(c);
    if (c->bad || m->n_nodes == 0)
        return VL_FAIL(err, VL_ESPEC, "malformed $Elements section (or before $Nodes)");
    if (n > 8 * (unsigned long long)r->max_nodes + 64)
        return VL_FAIL(err, VL_ESPEC, "%llu elements for at most %zu nodes", n, r->max_nodes);
    m->cells = vl_malloc_array(4 * (size_t)n, sizeof *m->cells);
    m->edges = vl_malloc_array(2 * (size_t)n, sizeof *m->edges);
    m->edge_group = vl_malloc_array((size_t)n, sizeof *m->edge_group);
    if (m->cells == NULL || m->edges == NULL || m->edge_group == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %llu elements", n);
    unsigned long long seen = 0;
    for (unsigned long long b = 0; b < blocks && !c->bad; b++) {
        long long dim = read_int(c), entity = read_int(c), type = read_int(c);
        unsigned long long k = read_size(c);
        if (c->bad || k > n - seen)
            return VL_FAIL(err, VL_ESPEC, "malformed $Elements block %llu", b);
        if (!(type == 1 || type == 2 || type == 3 || type == 15))
            return VL_FAIL(err, VL_ESPEC, "element type %lld in block %llu: only lines, "
                                          "3-node triangles and 4-node quadrangles are read "
                                          "(mesh with order 1)", type, b);
        for (unsigned long long q = 0; q < k && !c->bad; q++) {
            int rc = add_element(r, (int)type, (int)dim, entity, err);
            if (rc != VL_OK)
                return rc;
        }
        seen += k;
    }
    if (c->bad || seen != n)
        return VL_FAIL(err, VL_ESPEC, "the $Elements section is truncated");
    return VL_OK;
}

static int dispatch(struct reader *r, const char *name, struct vl_error *err)
{
    if (strcmp(name, "PhysicalNames") == 0)
        return read_names(r, err);
    if (strcmp(name, "Entities") == 0)
        return read_entities(r, err);
    if (strcmp(name, "Nodes") == 0) {
        if (r->m->X != NULL)
            return VL_FAIL(err, VL_ESPEC, "two $Nodes sections");
        return read_nodes(r, err);
    }
    if (strcmp(name, "Elements") == 0) {
        if (r->m->cells != NULL)
            return VL_FAIL(err, VL_ESPEC, "two $Elements sections");
        return read_elements(r, err);
    }
    return VL_OK; /* skipped up to its end */
}

static int cell_nv(const struct vl_mesh *m, size_t k)
{
    return m->cells[4 * k + 3] < 0 ? 3 : 4;
}

/* Twice the signed area of cell k (shoelace). */
static double cell_area2(const struct vl_mesh *m, size_t k)
{
    int nv = cell_nv(m, k);
    double a = 0.0;
    for (int q = 0; q < nv; q++) {
        const double *p0 = &m->X[2 * m->cells[4 * k + q]];
        const double *p1 = &m->X[2 * m->cells[4 * k + (q + 1) % nv]];
        a += p0[0] * p1[1] - p1[0] * p0[1];
    }
    return a;
}

/* Cells counter-clockwise: a surface meshed with its normal along -z comes out clockwise;
 * then every cell is reversed (an inverted cell stays inverted relative to the others). */
static void orient(struct vl_mesh *m)
{
    double total = 0.0;
    for (size_t k = 0; k < m->n_cells; k++)
        total += cell_area2(m, k);
    if (total >= 0.0)
        return;
    for (size_t k = 0; k < m->n_cells; k++) {
        int32_t *c = &m->cells[4 * k];
        int nv = cell_nv(m, k);
        int32_t t = c[1];
        c[1] = c[nv - 1];
        c[nv - 1] = t;
    }
}

/* Drops the nodes no cell uses (geometry points such as arc centres), keeping the order. */
static int compact(struct vl_mesh *m, struct vl_error *err)
{
    int32_t *map = vl_malloc_array(m->n_nodes, sizeof *map);
    if (map == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    for (size_t i = 0; i < m->n_nodes; i++)
        map[i] = -1;
    for (size_t k = 0; k < 4 * m->n_cells; k++) {
        if (m->cells[k] >= 0)
            map[m->cells[k]] = 0;
    }
    size_t n = 0;
    for (size_t i = 0; i < m->n_nodes; i++) {
        if (map[i] < 0)
            continue;
        map[i] = (int32_t)n;
        m->X[2 * n] = m->X[2 * i];
        m->X[2 * n + 1] = m->X[2 * i + 1];
        n++;
    }
    for (size_t k = 0; k < 4 * m->n_cells; k++) {
        if (m->cells[k] >= 0)
            m->cells[k] = map[m->cells[k]];
    }
    size_t e = 0;
    for (size_t k = 0; k < m->n_edges; k++) {
        int32_t a = map[m->edges[2 * k]], b = map[m->edges[2 * k + 1]];
        if (a < 0 || b < 0) {
            free(map);
            return VL_FAIL(err, VL_ESPEC, "a line of group %s is on no cell",
                           m->group_name[m->edge_group[k]]);
        }
        m->edges[2 * e] = a;
        m->edges[2 * e + 1] = b;
        m->edge_group[e++] = m->edge_group[k];
    }
    m->n_edges = e;
    m->n_nodes = n;
    free(map);
    return VL_OK;
}

int vl_mesh_read_msh(const char *buf, size_t len, size_t max_nodes, struct vl_mesh *m,
                     struct vl_error *err)
{
    int rc = VL_OK;
    memset(m, 0, sizeof *m);
    struct reader r = {.c = {buf, buf + len, 0, 8, 0}, .max_nodes = max_nodes, .m = m};
    char name[64];
    if (!section(&r.c, name, sizeof name) || strcmp(name, "MeshFormat") != 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "not a gmsh .msh file (it does not start with $MeshFormat)");
    VL_CHECK(read_format(&r, err));
    if (!end_section(&r.c, name))
        VL_FAIL_GOTO(err, VL_ESPEC, "$MeshFormat has no $EndMeshFormat");
    while (section(&r.c, name, sizeof name)) {
        VL_CHECK(dispatch(&r, name, err));
        if (!end_section(&r.c, name))
            VL_FAIL_GOTO(err, VL_ESPEC, "$%s has no $End%s", name, name);
    }
    if (r.c.bad)
        VL_FAIL_GOTO(err, VL_ESPEC, "malformed .msh file near byte %zu", (size_t)(r.c.p - buf));
    if (m->X == NULL || m->cells == NULL)
        VL_FAIL_GOTO(err, VL_ESPEC, "the .msh file has no %s section", m->X == NULL ? "$Nodes" : "$Elements");
    if (m->n_cells == 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "the mesh has no triangles or quadrangles");
    VL_CHECK(compact(m, err));
    orient(m);
cleanup:
    free(r.curve_group);
    free(r.node_index);
    return rc;
}

int vl_mesh_read_msh_file(const char *path, size_t max_nodes, struct vl_mesh *m,
                          struct vl_error *err)
{
    int rc = VL_OK;
    char *buf = NULL;
    memset(m, 0, sizeof *m);
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        VL_FAIL_GOTO(err, VL_EIO, "cannot open %s: %s", path, strerror(errno));
    if (fseek(f, 0, SEEK_END) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot read %s: %s", path, strerror(errno));
    long n = ftell(f);
    if (n < 0 || fseek(f, 0, SEEK_SET) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot read %s: %s", path, strerror(errno));
    buf = malloc((size_t)n + 1);
    if (buf == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %s (%ld bytes)", path, n);
    if (fread(buf, 1, (size_t)n, f) != (size_t)n)
        VL_FAIL_GOTO(err, VL_EIO, "cannot read %s", path);
    VL_CHECK(vl_mesh_read_msh(buf, (size_t)n, max_nodes, m, err));
cleanup:
    if (f != NULL)
        fclose(f);
    free(buf);
    return rc;
}

void vl_mesh_free(struct vl_mesh *m)
{
    if (m == NULL)
        return;
    free(m->X);
    free(m->cells);
    free(m->edges);
    free(m->edge_group);
    m->X = NULL;
    m->cells = m->edges = m->edge_group = NULL;
}

/* ---------------------------------------------------------------- checks */

static int edge_cmp(const void *a, const void *b)
{
    const int32_t *x = a, *y = b;
    if (x[0] != y[0])
        return x[0] < y[0] ? -1 : 1;
    return (x[1] > y[1]) - (x[1] < y[1]);
}

static void edge_key(int32_t a, int32_t b, int32_t key[2])
{
    key[0] = a < b ? a : b;
    key[1] = a < b ? b : a;
}

static int32_t find(int32_t *parent, int32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

static int check_areas(const struct vl_mesh *m, struct vl_error *err)
{
    double mean = 0.0;
    for (size_t k = 0; k < m->n_cells; k++)
        mean += cell_area2(m, k) / (double)m->n_cells;
    for (size_t k = 0; k < m->n_cells; k++) {
        int nv = cell_nv(m, k);
        for (int q = 0; q < nv; q++) { /* every corner turns left: convex, not inverted */
            const double *a = &m->X[2 * m->cells[4 * k + q]];
            const double *b = &m->X[2 * m->cells[4 * k + (q + 1) % nv]];
            const double *c = &m->X[2 * m->cells[4 * k + (q + 2) % nv]];
            double t = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if (t < 0.0)
                return VL_FAIL(err, VL_ESPEC, "cell %zu is inverted (or, a quadrangle, not "
                                              "convex) at its corner %d", k, (q + 1) % nv);
            if (t <= 1e-12 * mean)
                return VL_FAIL(err, VL_ESPEC, "cell %zu has zero area at its corner %d", k,
                               (q + 1) % nv);
        }
    }
    return VL_OK;
}

static int check_connected(const struct vl_mesh *m, struct vl_error *err)
{
    int32_t *parent = vl_malloc_array(m->n_nodes, sizeof *parent);
    if (parent == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    for (size_t i = 0; i < m->n_nodes; i++)
        parent[i] = (int32_t)i;
    for (size_t k = 0; k < m->n_cells; k++) {
        int32_t r0 = find(parent, m->cells[4 * k]);
        for (int q = 1; q < cell_nv(m, k); q++) {
            int32_t r = find(parent, m->cells[4 * k + q]);
            parent[r] = r0;
        }
    }
    size_t parts = 0, first_other = 0;
    int32_t root = find(parent, m->cells[0]);
    for (size_t k = 0; k < m->n_cells; k++) {
        if (find(parent, m->cells[4 * k]) != root && parts++ == 0)
            first_other = k;
    }
    free(parent);
    if (parts > 0)
        return VL_FAIL(err, VL_ESPEC, "the mesh is not connected: cell %zu is not joined to "
                                      "cell 0 (%zu cells apart)", first_other, parts);
    return VL_OK;
}

/* Every line of a group must be an edge of exactly one cell. */
static int check_groups(const struct vl_mesh *m, struct vl_error *err)
{
    size_t n = 0;
    int32_t *all = vl_malloc_array(8 * m->n_cells, sizeof *all);
    if (all == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    for (size_t k = 0; k < m->n_cells; k++) {
        int nv = cell_nv(m, k);
        for (int q = 0; q < nv; q++, n++)
            edge_key(m->cells[4 * k + q], m->cells[4 * k + (q + 1) % nv], &all[2 * n]);
    }
    qsort(all, n, 2 * sizeof *all, edge_cmp);
    int rc = VL_OK;
    for (size_t e = 0; e < m->n_edges && rc == VL_OK; e++) {
        int32_t key[2];
        edge_key(m->edges[2 * e], m->edges[2 * e + 1], key);
        int32_t *hit = bsearch(key, all, n, 2 * sizeof *all, edge_cmp);
        size_t count = 0;
        if (hit != NULL) {
            while (hit > all && edge_cmp(hit - 2, key) == 0)
                hit -= 2;
            for (; hit < all + 2 * n && edge_cmp(hit, key) == 0; hit += 2)
                count++;
        }
        if (count != 1)
            rc = VL_FAIL(err, VL_ESPEC, "group %s has a line (nodes %d, %d) that is %s",
                         m->group_name[m->edge_group[e]], key[0], key[1],
                         count == 0 ? "no edge of a cell" : "inside the mesh, not on its boundary");
    }
    free(all);
    return rc;
}

int vl_mesh_check(const struct vl_mesh *m, struct vl_error *err)
{
    if (m->n_cells == 0)
        return VL_FAIL(err, VL_ESPEC, "the mesh has no cells");
    int rc = check_areas(m, err);
    if (rc == VL_OK)
        rc = check_connected(m, err);
    if (rc == VL_OK)
        rc = check_groups(m, err);
    return rc;
}
