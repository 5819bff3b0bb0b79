/* SPDX-License-Identifier: MIT */
/* membrane/grid_mesh.c: membrane grids on unstructured quadrilateral meshes and their nested
 * hierarchy (velum/membrane.h; docs/membrane.md, "Meshes").
 *
 * A gmsh mesh of a region (all quadrilaterals: Frontal-Delaunay triangles recombined and split
 * by gmsh) is the coarsest level; each finer level splits every quadrilateral into four through
 * its edge midpoints and its centre, with the new nodes on a region's arcs moved onto the arc.
 * Every cell is a bilinear quadrilateral integrated by the curved cells' four-point rule of
 * degree 3 in its four slots (vl_mem_grid_bilinear), so forces, laws and loads are the same
 * code as on the structured grids (whose cells keep their crossed sub-triangles). Grid sequencing and the FAS corrections prolong bilinearly in the
 * parent cell of each fine node, as on the structured grids. */
#include "velum/membrane.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "velum/mesh.h"
#include "velum/mesh_gmsh.h"

#include "grid_internal.h"

#define COARSE_CELLS 64   /* the coarsest level keeps about this many cells or more */
#define MAX_SPLITS 5      /* levels above gmsh's mesh at most */
#define MESH_MAX_NODES 50000000
#define GROW_CELLS 8.0    /* a refinement grows back to the target size over 8 target sizes */
#define MAX_GRADE 0.5   /* gmsh's coarsest sizes grow at most half as fast as the distance */

/* ---------------------------------------------------------------- the edges of a mesh */

struct edge_key {
    int32_t a, b; /* a < b */
    int32_t slot; /* 4 c + k: side k of cell c, from corner k to corner k + 1 */
};

/* The distinct edges of a mesh, numbered in the order of their sorted end nodes. */
struct edges {
    size_t n;
    int32_t *of;    /* per slot 4 c + k: the edge's number (-1: a triangle's missing side) */
    int32_t *end;   /* 2 per edge: its end nodes, lower first */
    int32_t *slot;  /* per edge: the first slot that has it */
    uint8_t *count; /* per edge: cells that have it (1: a boundary edge), at most 255 */
};

static void edges_free(struct edges *E)
{
    free(E->of);
    free(E->end);
    free(E->slot);
    free(E->count);
    memset(E, 0, sizeof *E);
}

static int corners(const struct vl_mesh *m, size_t c)
{
    return m->cells[4 * c + 3] < 0 ? 3 : 4;
}

static int key_cmp(const void *pa, const void *pb)
{
    const struct edge_key *a = pa, *b = pb;
    if (a->a != b->a)
        return a->a < b->a ? -1 : 1;
    if (a->b != b->b)
        return a->b < b->b ? -1 : 1;
    return (a->slot > b->slot) - (a->slot < b->slot);
}

static int edges_build(const struct vl_mesh *m, struct edges *E)
{
    memset(E, 0, sizeof *E);
    size_t ns = 4 * m->n_cells, nk = 0;
    struct edge_key *key = vl_malloc_array(ns, sizeof *key);
    E->of = vl_malloc_array(ns, sizeof *E->of);
    E->end = vl_malloc_array(2 * ns, sizeof *E->end);
    E->slot = vl_malloc_array(ns, sizeof *E->slot);
    E->count = vl_calloc(ns, sizeof *E->count);
    if (key == NULL || E->of == NULL || E->end == NULL || E->slot == NULL || E->count == NULL) {
        free(key);
        edges_free(E);
        return -1;
    }
    for (size_t c = 0; c < m->n_cells; c++) {
        const int32_t *n = m->cells + 4 * c;
        int nv = corners(m, c);
        E->of[4 * c + 3] = -1;
        for (int k = 0; k < nv; k++) {
            int32_t a = n[k], b = n[(k + 1) % nv];
            key[nk].a = a < b ? a : b;
            key[nk].b = a < b ? b : a;
            key[nk].slot = (int32_t)(4 * c + (size_t)k);
            nk++;
        }
    }
    qsort(key, nk, sizeof *key, key_cmp);
    for (size_t i = 0; i < nk; i++) {
        if (i == 0 || key[i].a != key[i - 1].a || key[i].b != key[i - 1].b) {
            E->end[2 * E->n] = key[i].a;
            E->end[2 * E->n + 1] = key[i].b;
            E->slot[E->n] = key[i].slot;
            E->n++;
        }
        E->of[key[i].slot] = (int32_t)(E->n - 1);
        if (E->count[E->n - 1] < 255)
            E->count[E->n - 1]++;
    }
    free(key);
    return 0;
}

/* The number of the edge between nodes a and b, or -1 (binary search in the sorted ends). */
static int32_t edge_find(const struct edges *E, int32_t a, int32_t b)
{
    int32_t lo_n = a < b ? a : b, hi_n = a < b ? b : a;
    size_t lo = 0, hi = E->n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        const int32_t *e = E->end + 2 * mid;
        if (e[0] < lo_n || (e[0] == lo_n && e[1] < hi_n))
            lo = mid + 1;
        else
            hi = mid;
    }
    if (lo < E->n && E->end[2 * lo] == lo_n && E->end[2 * lo + 1] == hi_n)
        return (int32_t)lo;
    return -1;
}

/* ---------------------------------------------------------------- the grid of a mesh */

/* seg_name of the boundary edge e: the listed name of the group of the mesh line on it. */
static void name_segments(const struct vl_mesh *m, const struct edges *E, const int32_t *seg_of,
                          const char *const *names, int n_names, struct vl_mem_grid *g)
{
    for (size_t s = 0; s < g->n_segs; s++)
        g->seg_name[s] = -1;
    for (size_t j = 0; j < m->n_edges; j++) {
        int32_t e = edge_find(E, m->edges[2 * j], m->edges[2 * j + 1]);
        if (e < 0 || seg_of[e] < 0)
            continue;
        int grp = m->edge_group[j], idx = -1;
        if (names == NULL) {
            idx = grp;
        } else {
            for (int i = 0; i < n_names && idx < 0; i++) {
                if (grp >= 0 && grp < m->n_groups && strcmp(names[i], m->group_name[grp]) == 0)
                    idx = i;
            }
        }
        g->seg_name[seg_of[e]] = idx;
    }
}

int vl_mem_grid_from_mesh(const struct vl_mesh *m, const char *const *names, int n_names,
                          struct vl_mem_grid *g, struct vl_error *err)
{
    int rc = VL_OK;
    struct edges E;
    int32_t *seg_of = NULL;
    memset(g, 0, sizeof *g);
    memset(&E, 0, sizeof E);
    if (m->n_tri > 0 || m->n_cells == 0)
        return VL_FAIL(err, VL_EINTERNAL, "a membrane grid needs quadrilaterals only (the mesh "
                                          "has %zu triangles and %zu cells)", m->n_tri, m->n_cells);
    if (edges_build(m, &E) != 0)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the edges of %zu cells", m->n_cells);
    seg_of = vl_malloc_array(E.n, sizeof *seg_of);
    if (seg_of == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the edges of %zu cells", m->n_cells);
    size_t ns = 0;
    for (size_t e = 0; e < E.n; e++)
        seg_of[e] = E.count[e] == 1 ? (int32_t)ns++ : -1;
    if (!vl_mem_grid_alloc(g, m->n_nodes, m->n_cells, ns))
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a grid of %zu nodes", m->n_nodes);
    g->seg_name = vl_malloc_array(ns, sizeof *g->seg_name);
    if (g->seg_name == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu boundary segments", ns);
    memcpy(g->X, m->X, 2 * m->n_nodes * sizeof *g->X);
    memcpy(g->cells, m->cells, 4 * m->n_cells * sizeof *g->cells);
    for (size_t e = 0; e < E.n; e++) {
        if (seg_of[e] < 0)
            continue;
        /* the cell's side k runs counter-clockwise: the domain is on its left */
        size_t c = (size_t)E.slot[e] / 4, k = (size_t)E.slot[e] % 4;
        int32_t a = m->cells[4 * c + k], b = m->cells[4 * c + (k + 1) % 4];
        size_t s = (size_t)seg_of[e];
        g->segs[2 * s] = a;
        g->segs[2 * s + 1] = b;
        g->seg_edge[s] = VL_EDGE_ALL;
        g->edge_mask[a] |= (uint8_t)(1u << VL_EDGE_ALL);
        g->edge_mask[b] |= (uint8_t)(1u << VL_EDGE_ALL);
    }
    name_segments(m, &E, seg_of, names, n_names, g);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t i = 0; i < m->n_nodes; i++) {
        for (int d = 0; d < 2; d++) {
            lo[d] = fmin(lo[d], m->X[2 * i + (size_t)d]);
            hi[d] = fmax(hi[d], m->X[2 * i + (size_t)d]);
        }
    }
    g->size = hypot(hi[0] - lo[0], hi[1] - lo[1]);
    rc = vl_mem_grid_finish(g, err); /* frees g on failure */
    if (rc == VL_OK)
        rc = vl_mem_grid_bilinear(g, err);
cleanup:
    if (rc != VL_OK)
        vl_mem_grid_free(g);
    free(seg_of);
    edges_free(&E);
    return rc;
}

/* ---------------------------------------------------------------- splitting */

/* Moves X onto the arc of region r that the mesh group grp names (if it names an arc). */
static void onto_curve(const struct vl_mesh *m, int grp, const struct vl_region *r, double *X)
{
    if (r == NULL || grp < 0 || grp >= m->n_groups)
        return;
    int k = vl_region_segment(r, m->group_name[grp]);
    if (k < 0 || r->seg[k].kind != VL_SEGMENT_ARC)
        return;
    const struct vl_segment *s = &r->seg[k];
    double dx = X[0] - s->center[0], dy = X[1] - s->center[1], d = hypot(dx, dy);
    if (d > 0) {
        X[0] = s->center[0] + s->radius * dx / d;
        X[1] = s->center[1] + s->radius * dy / d;
    }
}

static int split_alloc(const struct vl_mesh *c, const struct edges *E, struct vl_mesh *f,
                       int32_t **parent, size_t *ncf)
{
    memset(f, 0, sizeof *f);
    *ncf = 0;
    for (size_t k = 0; k < c->n_cells; k++)
        *ncf += (size_t)corners(c, k);
    f->n_nodes = c->n_nodes + E->n + c->n_cells;
    f->n_cells = *ncf;
    f->n_quad = *ncf;
    f->n_edges = 2 * c->n_edges;
    f->X = vl_malloc_array(2 * f->n_nodes, sizeof *f->X);
    f->cells = vl_malloc_array(4 * f->n_cells, sizeof *f->cells);
    f->edges = vl_malloc_array(2 * f->n_edges + 1, sizeof *f->edges);
    f->edge_group = vl_malloc_array(f->n_edges + 1, sizeof *f->edge_group);
    *parent = vl_malloc_array(f->n_nodes, sizeof **parent);
    f->n_groups = c->n_groups;
    memcpy(f->group_name, c->group_name, sizeof f->group_name);
    return f->X && f->cells && f->edges && f->edge_group && *parent ? 0 : -1;
}

/* The fine cells of coarse cell k: one per corner q, (n_q, the midpoint of side q, the centre
 * o, the midpoint of side q - 1): four for a quadrilateral, three for a triangle (o its
 * centroid), all counter-clockwise as their parent. */
static void split_cell(const struct vl_mesh *c, const struct edges *E, size_t k, int32_t *out)
{
    const int32_t *n = c->cells + 4 * k;
    int nv = corners(c, k);
    int32_t o = (int32_t)(c->n_nodes + E->n + k);
    for (int q = 0; q < nv; q++) {
        int32_t before = (int32_t)c->n_nodes + E->of[4 * k + (size_t)((q + nv - 1) % nv)];
        int32_t after = (int32_t)c->n_nodes + E->of[4 * k + (size_t)q];
        int32_t *cell = out + 4 * q;
        cell[0] = n[q];
        cell[1] = after;
        cell[2] = o;
        cell[3] = before;
    }
}

/* Splits every cell of c: quadrilaterals into four, triangles into three quadrilaterals.
 * parent (per fine node) receives the coarse cell that holds it. */
static int split_mesh(const struct vl_mesh *c, const struct vl_region *r, struct vl_mesh *f,
                      int32_t **parent, struct vl_error *err)
{
    int rc = VL_OK;
    struct edges E;
    size_t ncf;
    *parent = NULL;
    if (edges_build(c, &E) != 0)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the edges of %zu cells", c->n_cells);
    if (split_alloc(c, &E, f, parent, &ncf) != 0)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a mesh of %zu cells", ncf);
    if (f->n_nodes > MESH_MAX_NODES)
        VL_FAIL_GOTO(err, VL_ESPEC, "a refined mesh of %zu nodes is beyond the limit of %d",
                     f->n_nodes, MESH_MAX_NODES);
    int32_t *P = *parent;
    memcpy(f->X, c->X, 2 * c->n_nodes * sizeof *f->X);
    for (size_t i = 0; i < c->n_nodes; i++)
        P[i] = -1;
    for (size_t e = 0; e < E.n; e++) {
        const double *A = c->X + 2 * E.end[2 * e], *B = c->X + 2 * E.end[2 * e + 1];
        size_t i = c->n_nodes + e;
        vl_split_mid(A, B, f->X + 2 * i);
        P[i] = E.slot[e] / 4;
    }
    size_t at = 0;
    for (size_t k = 0; k < c->n_cells; k++) {
        const int32_t *n = c->cells + 4 * k;
        int nv = corners(c, k);
        size_t o = c->n_nodes + E.n + k;
        const double *corner[4] = {NULL, NULL, NULL, NULL};
        for (int q = 0; q < nv; q++) {
            corner[q] = c->X + 2 * n[q];
            if (P[n[q]] < 0)
                P[n[q]] = (int32_t)k;
        }
        vl_split_centre(corner, nv, f->X + 2 * o);
        P[o] = (int32_t)k;
        split_cell(c, &E, k, f->cells + 4 * at);
        at += (size_t)nv;
    }
    for (size_t j = 0; j < c->n_edges; j++) {
        int32_t a = c->edges[2 * j], b = c->edges[2 * j + 1], e = edge_find(&E, a, b);
        if (e < 0)
            VL_FAIL_GOTO(err, VL_EINTERNAL, "mesh line %zu is no cell edge", j);
        int32_t mid = (int32_t)c->n_nodes + e;
        onto_curve(c, c->edge_group[j], r, f->X + 2 * mid);
        f->edges[4 * j] = a;
        f->edges[4 * j + 1] = mid;
        f->edges[4 * j + 2] = mid;
        f->edges[4 * j + 3] = b;
        f->edge_group[2 * j] = f->edge_group[2 * j + 1] = c->edge_group[j];
    }
cleanup:
    edges_free(&E);
    if (rc != VL_OK) {
        vl_mesh_free(f);
        free(*parent);
        *parent = NULL;
    }
    return rc;
}

/* ---------------------------------------------------------------- the hierarchy */

void vl_mem_levels_free(struct vl_mem_levels *lv)
{
    if (lv == NULL)
        return;
    for (int l = 0; l < lv->n; l++) {
        vl_mesh_free(&lv->mesh[l]);
        free(lv->parent[l]);
    }
    free(lv->mesh);
    free(lv->parent);
    memset(lv, 0, sizeof *lv);
}

/* A deep copy of mesh a into b. */
static int mesh_copy(const struct vl_mesh *a, struct vl_mesh *b)
{
    *b = *a;
    b->X = vl_malloc_array(2 * a->n_nodes, sizeof *b->X);
    b->cells = vl_malloc_array(4 * a->n_cells, sizeof *b->cells);
    b->edges = vl_malloc_array(2 * a->n_edges + 1, sizeof *b->edges);
    b->edge_group = vl_malloc_array(a->n_edges + 1, sizeof *b->edge_group);
    if (!b->X || !b->cells || !b->edges || !b->edge_group)
        return -1;
    memcpy(b->X, a->X, 2 * a->n_nodes * sizeof *b->X);
    memcpy(b->cells, a->cells, 4 * a->n_cells * sizeof *b->cells);
    memcpy(b->edges, a->edges, 2 * a->n_edges * sizeof *b->edges);
    memcpy(b->edge_group, a->edge_group, a->n_edges * sizeof *b->edge_group);
    return 0;
}

int vl_mem_levels_build(const struct vl_mesh *base, const struct vl_region *r, int n_split,
                        struct vl_mem_levels *lv, struct vl_error *err)
{
    int rc = VL_OK;
    int32_t *scratch = NULL;
    memset(lv, 0, sizeof *lv);
    lv->mesh = vl_calloc((size_t)n_split + 1, sizeof *lv->mesh);
    lv->parent = vl_calloc((size_t)n_split + 1, sizeof *lv->parent);
    if (lv->mesh == NULL || lv->parent == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %d mesh levels", n_split + 1);
    if (base->n_tri == 0) {
        lv->n = 1;
        if (mesh_copy(base, &lv->mesh[0]) != 0)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a mesh of %zu nodes", base->n_nodes);
    } else {
        VL_CHECK(split_mesh(base, r, &lv->mesh[0], &scratch, err));
        lv->n = 1;
    }
    for (int l = 1; l <= n_split; l++) {
        VL_CHECK(split_mesh(&lv->mesh[l - 1], r, &lv->mesh[l], &lv->parent[l], err));
        lv->n = l + 1;
    }
cleanup:
    free(scratch);
    return rc;
}

void vl_mem_levels_prolong_weights(const struct vl_mem_levels *lv, int l,
                                   const struct vl_mem_grid *gf, const struct vl_mem_grid *gc,
                                   int32_t *idx, double *w)
{
    for (size_t i = 0; i < gf->n_nodes; i++)
        vl_mem_grid_point_weights(gc, (size_t)lv->parent[l][i], gf->X + 2 * i, idx + 4 * i,
                                  w + 4 * i);
}

/* ---------------------------------------------------------------- meshing a region */

/* Splits above gmsh's mesh of a region without refinements: as many as keep the coarsest
 * level at COARSE_CELLS cells or more, and its cells no larger than a quarter turn of any arc
 * (gmsh's pieces of an arc each need a cell or two). */
static int uniform_splits(const struct vl_region *r, double size)
{
    double cells = vl_region_area(r) / (size * size);
    double arc = INFINITY;
    for (int k = 0; k < r->n_segments; k++) {
        const struct vl_segment *s = &r->seg[k];
        if (s->kind == VL_SEGMENT_ARC)
            arc = fmin(arc, s->radius * fmin(fabs(s->sweep), 0.5 * M_PI));
    }
    int L = 0;
    while (L < MAX_SPLITS && cells / pow(4.0, L + 1) >= COARSE_CELLS &&
           size * pow(2.0, L + 1) <= 0.5 * arc)
        L++;
    return L;
}

/* The cell size the finest level has at (x, y): gmsh's Min of Thresholds (velum/mesh_gmsh.h)
 * with every size scaled back. Each refinement holds its size within its distance and grows to
 * the target over GROW_CELLS target sizes (at every number of splits: levels_in). */
static double field_size(const struct vl_region *r, double size, double x, double y)
{
    double h = size;
    for (int i = 0; i < r->n_refine; i++) {
        const struct vl_refine *f = &r->refine[i];
        double d = f->segment >= 0 ? vl_outline_distance(r, f->segment, x, y)
                                   : hypot(x - f->point[0], y - f->point[1]);
        double g = fmin(1.0, fmax(0.0, (d - f->distance) / (GROW_CELLS * size)));
        h = fmin(h, f->size + (size - f->size) * g);
    }
    return h;
}

/* Cells of the finest level (quadrilaterals of the local size squared): the integral of
 * 1 / h^2 over the sheet, by the midpoint rule on a grid of at most FIELD_GRID^2 points
 * (spacing a quarter of the target size or more; the refinements' bands are GROW_CELLS target
 * sizes wide). */
#define FIELD_GRID 256
static double field_cells(const struct vl_region *r, double size)
{
    double lo[2], hi[2];
    vl_outline_bbox(r, lo, hi);
    int n[2];
    double d[2];
    for (int c = 0; c < 2; c++) {
        double e = hi[c] - lo[c];
        n[c] = (int)fmin(FIELD_GRID, fmax(16.0, ceil(4.0 * e / size)));
        d[c] = e / n[c];
    }
    double cells = 0.0;
    for (int j = 0; j < n[1]; j++) {
        for (int i = 0; i < n[0]; i++) {
            double x = lo[0] + (i + 0.5) * d[0], y = lo[1] + (j + 0.5) * d[1];
            if (vl_outline_inside(r, x, y)) {
                double h = field_size(r, size, x, y);
                cells += d[0] * d[1] / (h * h);
            }
        }
    }
    return cells;
}

/* The fewest finest edges on a piece of an arc (a quarter turn at most, as gmsh gets it): the
 * integral of ds / h along each piece, 64 midpoints. */
static double arc_edges(const struct vl_region *r, double size)
{
    double fewest = INFINITY;
    for (int k = 0; k < r->n_segments; k++) {
        const struct vl_segment *s = &r->seg[k];
        if (s->kind != VL_SEGMENT_ARC)
            continue;
        int pieces = (int)fmax(1.0, ceil(fabs(s->sweep) / (0.5 * M_PI) - 1e-9));
        for (int q = 0; q < pieces; q++) {
            double edges = 0.0;
            for (int m = 0; m < 64; m++) {
                double a = s->angle0 + s->sweep * (q + (m + 0.5) / 64.0) / pieces;
                double h = field_size(r, size, s->center[0] + s->radius * cos(a),
                                      s->center[1] + s->radius * sin(a));
                edges += s->radius * fabs(s->sweep) / pieces / 64.0 / h;
            }
            fewest = fmin(fewest, edges);
        }
    }
    return fewest;
}

/* Splits above gmsh's mesh: as many as keep the coarsest level at COARSE_CELLS cells or more
 * and two of its edges on every piece of an arc (2^(L + 1) finest ones). The cells and edges
 * are those the size field gives, refinements included, so a coarse sheet with a finely
 * refined hole gets the levels its fine cells can take, as far as gmsh's coarsest mesh can
 * grade (MAX_GRADE); without a refinement finer than the target they are the area over the size squared
 * and the arcs' lengths over the size. */
static int region_splits(const struct vl_region *r, double size)
{
    int finer = 0; /* a refinement no finer than the target changes no size */
    for (int i = 0; i < r->n_refine; i++)
        finer |= r->refine[i].size < size;
    if (!finer)
        return uniform_splits(r, size);
    double cells = field_cells(r, size), edges = arc_edges(r, size);
    /* gmsh's coarsest mesh grows a refinement's size by S (size - f) over GROW_CELLS size: at
     * most MAX_GRADE times as fast as the distance (steeper, it leaves poor cells there) */
    double steep = 0.0;
    for (int i = 0; i < r->n_refine; i++)
        steep = fmax(steep, (size - r->refine[i].size) / (GROW_CELLS * size));
    int L = 0;
    while (L < MAX_SPLITS && cells / pow(4.0, L + 1) >= COARSE_CELLS && edges >= pow(2.0, L + 2) &&
           steep * pow(2.0, L + 2) <= MAX_GRADE)
        L++;
    return L;
}

/* Removes the gmsh files and the folder (what could not be removed stays: a temporary folder). */
static void remove_dir(const char *dir)
{
    static const char *const files[] = {"region.geo", "region.msh", "gmsh.log"};
    char path[4200];
    for (int k = 0; k < 3; k++) {
        if (snprintf(path, sizeof path, "%s/%s", dir, files[k]) < (int)sizeof path)
            unlink(path);
    }
    rmdir(dir);
}

/* gmsh's mesh of r for L splits into base: every size scaled by 2^(L + 1) (its subdivision
 * halves them), the refinements' growth kept at GROW_CELLS finest sizes. */
static int gmsh_base(const struct vl_region *r, double size, int L, double timeout,
                     const char *dir, struct vl_region *scaled, struct vl_mesh *base,
                     struct vl_error *err)
{
    double scale = pow(2.0, L + 1);
    *scaled = *r;
    for (int i = 0; i < scaled->n_refine; i++)
        scaled->refine[i].size *= scale;
    struct vl_gmsh_opts o = {.dir = dir, .size = size * scale, .quads = 1, .subdivide = 1,
                             .timeout = timeout, .max_nodes = MESH_MAX_NODES,
                             .grow = GROW_CELLS * size};
    return vl_gmsh_mesh_region(scaled, &o, base, err);
}

/* The gmsh run into dir and the levels from its mesh. A refined region's coarsest mesh grades
 * steeply (its sizes grow over the finest level's distances): when gmsh leaves a cell that is
 * not convex there, one split fewer is tried, down to the splits of the target size alone. */
static int levels_in(const struct vl_region *r, double size, double timeout, const char *dir,
                     struct vl_mem_levels *lv, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_mesh base;
    memset(&base, 0, sizeof base);
    struct vl_region *scaled = vl_malloc_array(1, sizeof *scaled);
    if (scaled == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    int L = region_splits(r, size), least = uniform_splits(r, size);
    double t0 = vl_wall_seconds();
    rc = gmsh_base(r, size, L, timeout, dir, scaled, &base, err);
    while (rc == VL_ESPEC && L > least && vl_wall_seconds() - t0 < timeout) {
        *err = (struct vl_error){0};
        L--;
        rc = gmsh_base(r, size, L, timeout - (vl_wall_seconds() - t0), dir, scaled, &base, err);
    }
    double secs = vl_wall_seconds() - t0;
    if (rc != VL_OK)
        goto cleanup;
    size_t bytes = 0;
    char msh[4200];
    struct stat st;
    if (snprintf(msh, sizeof msh, "%s/region.msh", dir) < (int)sizeof msh && stat(msh, &st) == 0)
        bytes = (size_t)st.st_size;
    VL_CHECK(vl_mem_levels_build(&base, r, L, lv, err));
    lv->gmsh_seconds = secs;
    lv->msh_bytes = bytes;
cleanup:
    free(scaled);
    vl_mesh_free(&base);
    return rc;
}

int vl_mem_levels_region(const struct vl_region *r, double size, double timeout,
                         const char *dir, struct vl_mem_levels *lv, struct vl_error *err)
{
    memset(lv, 0, sizeof *lv);
    if (dir != NULL)
        return levels_in(r, size, timeout, dir, lv, err);
    char tmp_dir[4096];
    const char *tmp = getenv("TMPDIR");
    if (tmp == NULL || tmp[0] == '\0')
        tmp = "/tmp";
    if (snprintf(tmp_dir, sizeof tmp_dir, "%s/velum-gmsh-XXXXXX", tmp) >= (int)sizeof tmp_dir)
        return VL_FAIL(err, VL_EIO, "TMPDIR too long");
    if (mkdtemp(tmp_dir) == NULL)
        return VL_FAIL(err, VL_EIO, "cannot make a folder for gmsh in %s: %s", tmp,
                       strerror(errno));
    int rc = levels_in(r, size, timeout, tmp_dir, lv, err);
    remove_dir(tmp_dir);
    return rc;
}
