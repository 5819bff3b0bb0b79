/* SPDX-License-Identifier: MIT */
/* mesh/mesh_shape.c: an imported mesh as a sheet's shape (velum/mesh_shape.h): its boundary
 * edges (cell edges of one cell only), group lines turned to run as their cells do, lengths,
 * area, box, and buckets that keep the inside, crossing and distance queries local. */

#include "velum/mesh_shape.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* One cell edge: its sorted key, its nodes in the cell's order. */
struct cedge {
    int32_t key[2];
    int32_t a, b;
};

static int cedge_cmp(const void *x, const void *y)
{
    const struct cedge *p = x, *q = y;
    if (p->key[0] != q->key[0])
        return p->key[0] < q->key[0] ? -1 : 1;
    return (p->key[1] > q->key[1]) - (p->key[1] < q->key[1]);
}

static int nv_of(const struct vl_mesh *m, size_t k)
{
    return m->cells[4 * k + 3] < 0 ? 3 : 4;
}

static void set_key(struct cedge *e, int32_t a, int32_t b)
{
    e->a = a;
    e->b = b;
    e->key[0] = a < b ? a : b;
    e->key[1] = a < b ? b : a;
}

/* Every cell edge, sorted by key (*n of them; caller frees). */
static struct cedge *cell_edges(const struct vl_mesh *m, size_t *n)
{
    struct cedge *all = vl_malloc_array(4 * m->n_cells, sizeof *all);
    *n = 0;
    if (all == NULL)
        return NULL;
    for (size_t k = 0; k < m->n_cells; k++) {
        int nv = nv_of(m, k);
        for (int q = 0; q < nv; q++)
            set_key(&all[(*n)++], m->cells[4 * k + q], m->cells[4 * k + (q + 1) % nv]);
    }
    qsort(all, *n, sizeof *all, cedge_cmp);
    return all;
}

/* The edges that occur once; group lines turned to match them (vl_mesh_check put every group
 * line on the boundary). */
static int boundary(struct vl_mesh_shape *s, struct vl_error *err)
{
    size_t n;
    struct cedge *all = cell_edges(&s->m, &n);
    if (all == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the mesh's edges");
    s->bnd = vl_malloc_array(2 * n + 2, sizeof *s->bnd);
    if (s->bnd == NULL) {
        free(all);
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the mesh's boundary");
    }
    size_t w = 0;
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && cedge_cmp(&all[i], &all[j]) == 0)
            j++;
        if (j == i + 1) {
            all[w] = all[i];
            s->bnd[2 * w] = all[i].a;
            s->bnd[2 * w + 1] = all[i].b;
            w++;
        }
        i = j;
    }
    s->n_bnd = w;
    for (size_t e = 0; e < s->m.n_edges; e++) {
        struct cedge key;
        set_key(&key, s->m.edges[2 * e], s->m.edges[2 * e + 1]);
        const struct cedge *hit = bsearch(&key, all, w, sizeof *all, cedge_cmp);
        if (hit != NULL) {
            s->m.edges[2 * e] = hit->a;
            s->m.edges[2 * e + 1] = hit->b;
        }
    }
    free(all);
    return VL_OK;
}

static double seg_len(const double *X, const int32_t *e)
{
    return hypot(X[2 * e[1]] - X[2 * e[0]], X[2 * e[1] + 1] - X[2 * e[0] + 1]);
}

/* Box, tolerance, area and lengths. */
static int measures(struct vl_mesh_shape *s, struct vl_error *err)
{
    const struct vl_mesh *m = &s->m;
    s->lo[0] = s->lo[1] = HUGE_VAL;
    s->hi[0] = s->hi[1] = -HUGE_VAL;
    for (size_t i = 0; i < m->n_nodes; i++) {
        for (int c = 0; c < 2; c++) {
            s->lo[c] = fmin(s->lo[c], m->X[2 * i + c]);
            s->hi[c] = fmax(s->hi[c], m->X[2 * i + c]);
        }
    }
    s->tol = 1e-9 * hypot(s->hi[0] - s->lo[0], s->hi[1] - s->lo[1]);
    s->area = 0.0;
    for (size_t k = 0; k < m->n_cells; k++) {
        int nv = nv_of(m, k);
        for (int q = 0; q < nv; q++) { /* shoelace */
            const double *p0 = &m->X[2 * m->cells[4 * k + q]];
            const double *p1 = &m->X[2 * m->cells[4 * k + (q + 1) % nv]];
            s->area += 0.5 * (p0[0] * p1[1] - p1[0] * p0[1]);
        }
    }
    s->length = 0.0;
    for (size_t e = 0; e < s->n_bnd; e++)
        s->length += seg_len(m->X, &s->bnd[2 * e]);
    s->group_length = vl_calloc((size_t)m->n_groups + 1, sizeof *s->group_length);
    if (s->group_length == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    for (size_t e = 0; e < m->n_edges; e++)
        s->group_length[m->edge_group[e]] += seg_len(m->X, &m->edges[2 * e]);
    return VL_OK;
}

/* ---------------------------------------------------------------- chains */

/* A group line by one of its nodes, for the walk along a group. */
struct node_line {
    int32_t node;
    uint32_t line;
};

static int nl_cmp(const void *x, const void *y)
{
    const struct node_line *a = x, *b = y;
    if (a->node != b->node)
        return a->node < b->node ? -1 : 1;
    return (a->line > b->line) - (a->line < b->line);
}

/* Index in v (n, sorted) of the entry of node, or -1. */
static long nl_find(const struct node_line *v, size_t n, int32_t node)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (v[mid].node < node)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < n && v[lo].node == node ? (long)lo : -1;
}

/* The k lines of one group (their indices in lines) as one open chain: no node starts or ends
 * two of them, one node starts a line and ends none, and the walk from it meets them all. Then
 * line_s of each is the length of the chain before it and the group is marked one chain. */
static int chain_group(struct vl_mesh_shape *s, const uint32_t *lines, size_t k,
                       struct node_line *st, struct node_line *en)
{
    const int32_t *E = s->m.edges;
    for (size_t i = 0; i < k; i++) {
        st[i] = (struct node_line){E[2 * lines[i]], lines[i]};
        en[i] = (struct node_line){E[2 * lines[i] + 1], lines[i]};
    }
    qsort(st, k, sizeof *st, nl_cmp);
    qsort(en, k, sizeof *en, nl_cmp);
    long first = -1;
    for (size_t i = 0; i < k; i++) {
        if (i > 0 && (st[i].node == st[i - 1].node || en[i].node == en[i - 1].node))
            return 0; /* a branch */
        if (nl_find(en, k, st[i].node) < 0) {
            if (first >= 0)
                return 0; /* two pieces */
            first = (long)st[i].line;
        }
    }
    if (first < 0)
        return 0; /* a closed loop: no start */
    double acc = 0.0;
    size_t seen = 0;
    for (long l = first; l >= 0 && seen < k; seen++) {
        s->line_s[l] = acc;
        acc += seg_len(s->m.X, &E[2 * l]);
        const long next = nl_find(st, k, E[2 * l + 1]);
        l = next >= 0 ? (long)st[next].line : -1;
    }
    return seen == k;
}

/* line_s and group_chain of every group (velum/mesh_shape.h). */
static int chains(struct vl_mesh_shape *s, struct vl_error *err)
{
    const struct vl_mesh *m = &s->m;
    const size_t ng = (size_t)m->n_groups, ne = m->n_edges;
    size_t *first = vl_calloc(ng + 2, sizeof *first);
    uint32_t *lines = vl_malloc_array(ne + 1, sizeof *lines);
    struct node_line *st = vl_malloc_array(ne + 1, sizeof *st);
    struct node_line *en = vl_malloc_array(ne + 1, sizeof *en);
    s->line_s = vl_malloc_array(ne + 1, sizeof *s->line_s);
    s->group_chain = vl_calloc(ng + 1, 1);
    int rc = VL_OK;
    if (first == NULL || lines == NULL || st == NULL || en == NULL || s->line_s == NULL ||
        s->group_chain == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the mesh's groups");
    for (size_t e = 0; e < ne; e++) { /* the lines of each group together, in line order */
        s->line_s[e] = NAN;
        first[(size_t)m->edge_group[e] + 2]++;
    }
    for (size_t g = 0; g < ng; g++)
        first[g + 2] += first[g + 1];
    for (size_t e = 0; e < ne; e++)
        lines[first[(size_t)m->edge_group[e] + 1]++] = (uint32_t)e;
    for (size_t g = 0; g < ng; g++) {
        const size_t k = first[g + 1] - first[g];
        s->group_chain[g] = k > 0 && chain_group(s, lines + first[g], k, st, en);
        for (size_t i = first[g]; i < first[g + 1] && !s->group_chain[g]; i++)
            s->line_s[lines[i]] = NAN;
    }
cleanup:
    free(first);
    free(lines);
    free(st);
    free(en);
    return rc;
}

/* ---------------------------------------------------------------- buckets */

static int col_of(const struct vl_mesh_shape *s, const struct vl_mesh_buckets *B, double x)
{
    double f = floor((x - s->lo[0]) / B->cell);
    return f < 0.0 ? 0 : f >= B->gx ? B->gx - 1 : (int)f;
}

static int row_of(const struct vl_mesh_shape *s, const struct vl_mesh_buckets *B, double y)
{
    double f = floor((y - s->lo[1]) / B->cell);
    return f < 0.0 ? 0 : f >= B->gy ? B->gy - 1 : (int)f;
}

/* Bucket range of the box of edge e (nodes e[0], e[1]). */
static void edge_range(const struct vl_mesh_shape *s, const struct vl_mesh_buckets *B,
                       const int32_t *e, int r[4])
{
    const double *p = &s->m.X[2 * e[0]];
    const double *q = &s->m.X[2 * e[1]];
    r[0] = col_of(s, B, fmin(p[0], q[0]));
    r[1] = col_of(s, B, fmax(p[0], q[0]));
    r[2] = row_of(s, B, fmin(p[1], q[1]));
    r[3] = row_of(s, B, fmax(p[1], q[1]));
}

/* Buckets of n edges (2 nodes each): about one edge per bucket row and column. Two passes:
 * count, then fill. */
static int buckets(struct vl_mesh_shape *s, const int32_t *edges, size_t n,
                   struct vl_mesh_buckets *B, struct vl_error *err)
{
    double w = fmax(s->hi[0] - s->lo[0], s->hi[1] - s->lo[1]);
    double g = ceil(sqrt((double)(n > 0 ? n : 1)));
    B->cell = w > 0.0 ? w / g : 1.0;
    B->gx = (int)fmin(g, ceil((s->hi[0] - s->lo[0]) / B->cell)) + 1;
    B->gy = (int)fmin(g, ceil((s->hi[1] - s->lo[1]) / B->cell)) + 1;
    size_t nb = (size_t)B->gx * (size_t)B->gy;
    B->first = vl_calloc(nb + 1, sizeof *B->first);
    if (B->first == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the mesh's buckets");
    for (int pass = 0; pass < 2; pass++) {
        for (size_t e = 0; e < n; e++) {
            int r[4];
            edge_range(s, B, &edges[2 * e], r);
            for (int j = r[2]; j <= r[3]; j++) {
                for (int i = r[0]; i <= r[1]; i++) {
                    size_t b = (size_t)j * (size_t)B->gx + (size_t)i;
                    if (pass == 0)
                        B->first[b + 1]++;
                    else
                        B->item[B->first[b]++] = (uint32_t)e;
                }
            }
        }
        if (pass == 0) {
            for (size_t b = 0; b < nb; b++)
                B->first[b + 1] += B->first[b];
            B->item = vl_malloc_array((size_t)B->first[nb] + 1, sizeof *B->item);
            if (B->item == NULL)
                return VL_FAIL(err, VL_ENOMEM, "out of memory for the mesh's buckets");
        }
    }
    for (size_t b = nb; b > 0; b--) /* the fill moved every start to the next bucket's */
        B->first[b] = B->first[b - 1];
    B->first[0] = 0;
    return VL_OK;
}

int vl_mesh_shape_build(struct vl_mesh *m, struct vl_mesh_shape *s, struct vl_error *err)
{
    int rc = VL_OK;
    memset(s, 0, sizeof *s);
    s->m = *m;
    memset(m, 0, sizeof *m);
    VL_CHECK(boundary(s, err));
    VL_CHECK(measures(s, err));
    VL_CHECK(chains(s, err));
    VL_CHECK(buckets(s, s->bnd, s->n_bnd, &s->bb, err));
    VL_CHECK(buckets(s, s->m.edges, s->m.n_edges, &s->gb, err));
cleanup:
    return rc;
}

void vl_mesh_shape_free(struct vl_mesh_shape *s)
{
    if (s == NULL)
        return;
    vl_mesh_free(&s->m);
    free(s->bnd);
    free(s->group_length);
    free(s->line_s);
    free(s->group_chain);
    free(s->bb.first);
    free(s->bb.item);
    free(s->gb.first);
    free(s->gb.item);
    memset(s, 0, sizeof *s);
}

int vl_mesh_shape_group(const struct vl_mesh_shape *s, const char *name)
{
    for (int g = 0; g < s->m.n_groups; g++) {
        if (strcmp(s->m.group_name[g], name) == 0)
            return g;
    }
    return -1;
}

/* ---------------------------------------------------------------- queries */

int vl_mesh_shape_inside(const struct vl_mesh_shape *s, double x, double y)
{
    const struct vl_mesh_buckets *B = &s->bb;
    if (!(x >= s->lo[0] && x <= s->hi[0] && y >= s->lo[1] && y <= s->hi[1]))
        return 0;
    int j = row_of(s, B, y);
    int inside = 0;
    for (int i = col_of(s, B, x); i < B->gx; i++) {
        size_t b = (size_t)j * (size_t)B->gx + (size_t)i;
        for (uint32_t k = B->first[b]; k < B->first[b + 1]; k++) {
            const int32_t *e = &s->bnd[2 * B->item[k]];
            const double *p = &s->m.X[2 * e[0]];
            const double *q = &s->m.X[2 * e[1]];
            if ((p[1] > y) == (q[1] > y))
                continue;
            double xc = p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1]);
            /* an edge sits in every bucket its box meets: count it in the one holding xc */
            if (x < xc && col_of(s, B, xc) == i)
                inside = !inside;
        }
    }
    return inside;
}

static double orient(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static int on_span(const double *a, const double *b, const double *c)
{
    return fmin(a[0], b[0]) <= c[0] && c[0] <= fmax(a[0], b[0]) && fmin(a[1], b[1]) <= c[1] &&
           c[1] <= fmax(a[1], b[1]);
}

/* Do the segments a-b and p-q meet (touching included)? */
static int meet(const double *a, const double *b, const double *p, const double *q)
{
    double o1 = orient(p, q, a), o2 = orient(p, q, b);
    double o3 = orient(a, b, p), o4 = orient(a, b, q);
    if (((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0)) &&
        ((o3 > 0.0 && o4 < 0.0) || (o3 < 0.0 && o4 > 0.0)))
        return 1;
    return (o1 == 0.0 && on_span(p, q, a)) || (o2 == 0.0 && on_span(p, q, b)) ||
           (o3 == 0.0 && on_span(a, b, p)) || (o4 == 0.0 && on_span(a, b, q));
}

int vl_mesh_shape_crosses(const struct vl_mesh_shape *s, const double a[2], const double b[2])
{
    const struct vl_mesh_buckets *B = &s->bb;
    if (fmax(a[0], b[0]) < s->lo[0] || fmin(a[0], b[0]) > s->hi[0] ||
        fmax(a[1], b[1]) < s->lo[1] || fmin(a[1], b[1]) > s->hi[1])
        return 0;
    int i0 = col_of(s, B, fmin(a[0], b[0])), i1 = col_of(s, B, fmax(a[0], b[0]));
    int j0 = row_of(s, B, fmin(a[1], b[1])), j1 = row_of(s, B, fmax(a[1], b[1]));
    for (int j = j0; j <= j1; j++) {
        for (int i = i0; i <= i1; i++) {
            size_t bk = (size_t)j * (size_t)B->gx + (size_t)i;
            for (uint32_t k = B->first[bk]; k < B->first[bk + 1]; k++) {
                const int32_t *e = &s->bnd[2 * B->item[k]];
                if (meet(a, b, &s->m.X[2 * e[0]], &s->m.X[2 * e[1]]))
                    return 1;
            }
        }
    }
    return 0;
}

/* Distance from (x, y) to the segment p-q. */
static double seg_distance(const double *p, const double *q, double x, double y)
{
    double dx = q[0] - p[0], dy = q[1] - p[1];
    double L2 = dx * dx + dy * dy;
    double t = L2 > 0.0 ? ((x - p[0]) * dx + (y - p[1]) * dy) / L2 : 0.0;
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    return hypot(x - (p[0] + t * dx), y - (p[1] + t * dy));
}

double vl_mesh_shape_distance(const struct vl_mesh_shape *s, int g, double x, double y,
                              double radius, long *edge)
{
    const struct vl_mesh_buckets *B = g < 0 ? &s->bb : &s->gb;
    const int32_t *E = g < 0 ? s->bnd : s->m.edges;
    double r = radius; /* HUGE_VAL: every bucket (col_of and row_of clamp) */
    int i0 = col_of(s, B, x - r), i1 = col_of(s, B, x + r);
    int j0 = row_of(s, B, y - r), j1 = row_of(s, B, y + r);
    double best = HUGE_VAL;
    *edge = -1;
    for (int j = j0; j <= j1; j++) {
        for (int i = i0; i <= i1; i++) {
            size_t b = (size_t)j * (size_t)B->gx + (size_t)i;
            for (uint32_t k = B->first[b]; k < B->first[b + 1]; k++) {
                uint32_t e = B->item[k];
                if (g >= 0 && s->m.edge_group[e] != g)
                    continue;
                double d = seg_distance(&s->m.X[2 * E[2 * e]], &s->m.X[2 * E[2 * e + 1]], x, y);
                if (d < best || (d == best && (long)e < *edge)) {
                    best = d;
                    *edge = (long)e;
                }
            }
        }
    }
    if (!(best <= radius)) {
        *edge = -1;
        return HUGE_VAL;
    }
    return best;
}

void vl_mesh_shape_normal(const struct vl_mesh_shape *s, int g, long e, double n[2])
{
    n[0] = n[1] = 0.0;
    if (e < 0)
        return;
    const int32_t *E = g < 0 ? &s->bnd[2 * e] : &s->m.edges[2 * e];
    const double *p = &s->m.X[2 * E[0]];
    const double *q = &s->m.X[2 * E[1]];
    double L = hypot(q[0] - p[0], q[1] - p[1]);
    if (L > 0.0) { /* the sheet lies to the left of p -> q: outward is to the right */
        n[0] = (q[1] - p[1]) / L;
        n[1] = -(q[0] - p[0]) / L;
    }
}

double vl_mesh_shape_parameter(const struct vl_mesh_shape *s, int g, double x, double y)
{
    if (g < 0 || g >= s->m.n_groups || !s->group_chain[g])
        return NAN;
    const double diag = hypot(s->hi[0] - s->lo[0], s->hi[1] - s->lo[1]);
    double r = s->gb.cell > 0.0 ? s->gb.cell : HUGE_VAL;
    long e = -1;
    /* a radius that doubles until a line lies within it: that line is the nearest */
    while (vl_mesh_shape_distance(s, g, x, y, r, &e) == HUGE_VAL && r < HUGE_VAL)
        r = r > diag ? HUGE_VAL : 2.0 * r;
    if (e < 0)
        return NAN;
    const double *p = &s->m.X[2 * s->m.edges[2 * e]], *q = &s->m.X[2 * s->m.edges[2 * e + 1]];
    const double dx = q[0] - p[0], dy = q[1] - p[1], L2 = dx * dx + dy * dy;
    double t = L2 > 0.0 ? ((x - p[0]) * dx + (y - p[1]) * dy) / L2 : 0.0;
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    return s->line_s[e] + t * sqrt(L2);
}
