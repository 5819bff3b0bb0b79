/* SPDX-License-Identifier: MIT */
/* peri/lattice.c: the plan of a peridynamic scene: lattice nodes over a rectangle, disk or
 * annulus, nodal areas and masses, bond families (O(N) cell lists, directed CSR in structure-of-
 * arrays form, partial-area factors), notches, edge node sets, loads, boundaries, and the
 * stable-step bound (physics.md 5.1, 5.5).
 *
 * Lattice: a square grid of spacing dx. Rectangles put nodes at cell centres ((i + 1/2) dx, the
 * rows centred in the width and height); disks and annuli put them at (i dx, j dx) about the
 * centre and keep those inside the shape. Every node has area dx^2. */

#include "bond_law.h"
#include "velum/common.h"
#include "velum/conditions.h"
#include "velum/peri.h"
#include "velum/peri_bending.h"
#include "lattice_region.h"
#include "velum/sheet.h"

#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

double vl_peri_beta(double len, double horizon, double spacing)
{
    double lo = horizon - 0.5 * spacing;
    double hi = horizon + 0.5 * spacing;
    if (len <= lo)
        return 1.0;
    if (len >= hi)
        return 0.0;
    return (hi - len) / spacing;
}

void vl_peri_lattice_sums(double m, long *bonds, double *sum_len, double *sum_inv)
{
    long R = (long)ceil(m + 0.5) + 1;
    long nb = 0;
    double sl = 0.0;
    double si = 0.0;
    for (long j = -R; j <= R; j++) {
        for (long i = -R; i <= R; i++) {
            if (i == 0 && j == 0)
                continue;
            double len = sqrt((double)(i * i + j * j));
            double b = vl_peri_beta(len, m, 1.0);
            if (b <= 0.0)
                continue;
            nb++;
            sl += b * len;
            si += b / len;
        }
    }
    if (bonds != NULL)
        *bonds = nb;
    if (sum_len != NULL)
        *sum_len = sl;
    if (sum_inv != NULL)
        *sum_inv = si;
}

/* Is X inside the reference shape? */
static int inside(enum vl_shape shape, const double size[2], double x, double y)
{
    switch (shape) {
    case VL_SHAPE_RECTANGLE:
        return x >= 0.0 && x <= size[0] && y >= 0.0 && y <= size[1];
    case VL_SHAPE_DISK:
        return x * x + y * y < size[0] * size[0];
    case VL_SHAPE_ANNULUS: {
        double r2 = x * x + y * y;
        return r2 >= size[0] * size[0] && r2 < size[1] * size[1];
    }
    case VL_SHAPE_REGION: /* vl_sheet_inside (vl_peri_lattice_node) */
    case VL_SHAPE_MESH:
        return 0;
    }
    return 0;
}

/* Distance of X to an edge of the shape (HUGE_VAL when the shape has no such edge). */
static double edge_distance(const struct vl_peri_plan *p, enum vl_edge e, double x, double y)
{
    double r = sqrt(x * x + y * y);
    switch (p->shape) {
    case VL_SHAPE_RECTANGLE:
        switch (e) {
        case VL_EDGE_LEFT:
            return x;
        case VL_EDGE_RIGHT:
            return p->size[0] - x;
        case VL_EDGE_BOTTOM:
            return y;
        case VL_EDGE_TOP:
            return p->size[1] - y;
        case VL_EDGE_ALL:
            return fmin(fmin(x, p->size[0] - x), fmin(y, p->size[1] - y));
        default:
            return HUGE_VAL;
        }
    case VL_SHAPE_DISK:
        if (e == VL_EDGE_OUTER || e == VL_EDGE_ALL)
            return p->size[0] - r;
        return HUGE_VAL;
    case VL_SHAPE_ANNULUS:
        if (e == VL_EDGE_OUTER)
            return p->size[1] - r;
        if (e == VL_EDGE_INNER)
            return r - p->size[0];
        if (e == VL_EDGE_ALL)
            return fmin(p->size[1] - r, r - p->size[0]);
        return HUGE_VAL;
    case VL_SHAPE_REGION: /* segments, not edges: vl_peri_region_mask */
    case VL_SHAPE_MESH:
        return HUGE_VAL;
    }
    return HUGE_VAL;
}

void vl_peri_plan_bbox(const struct vl_peri_plan *p, double lo[2], double hi[2])
{
    lo[0] = lo[1] = HUGE_VAL;
    hi[0] = hi[1] = -HUGE_VAL;
    for (size_t i = 0; i < p->n; i++) {
        for (int c = 0; c < 2; c++) {
            lo[c] = fmin(lo[c], p->X[2 * i + c]);
            hi[c] = fmax(hi[c], p->X[2 * i + c]);
        }
    }
}

size_t vl_peri_edge_mask(const struct vl_peri_plan *p, enum vl_edge edge, double depth,
                         uint8_t *mask)
{
    double thr = fmax(depth, p->spacing);
    size_t count = 0;
    for (size_t i = 0; i < p->n; i++) {
        double d = edge_distance(p, edge, p->X[2 * i], p->X[2 * i + 1]);
        if (d < thr) {
            mask[i] = 1;
            count++;
        }
    }
    return count;
}

/* Length of an edge of the reference shape. */
static double edge_length(const struct vl_peri_plan *p, enum vl_edge e)
{
    switch (p->shape) {
    case VL_SHAPE_RECTANGLE:
        if (e == VL_EDGE_LEFT || e == VL_EDGE_RIGHT)
            return p->size[1];
        if (e == VL_EDGE_BOTTOM || e == VL_EDGE_TOP)
            return p->size[0];
        return 2.0 * (p->size[0] + p->size[1]);
    case VL_SHAPE_DISK:
        return 2.0 * PI * p->size[0];
    case VL_SHAPE_ANNULUS:
        if (e == VL_EDGE_INNER)
            return 2.0 * PI * p->size[0];
        if (e == VL_EDGE_OUTER)
            return 2.0 * PI * p->size[1];
        return 2.0 * PI * (p->size[0] + p->size[1]);
    case VL_SHAPE_REGION:
    case VL_SHAPE_MESH:
        return vl_peri_region_length(p, 0);
    }
    return 0.0;
}

/* Outward in-plane unit normal of the reference boundary nearest to node X on edge e. */
static void edge_normal(const struct vl_peri_plan *p, enum vl_edge e, double x, double y,
                        double n[2])
{
    n[0] = 0.0;
    n[1] = 0.0;
    if (p->shape == VL_SHAPE_RECTANGLE) {
        enum vl_edge which = e;
        if (e == VL_EDGE_ALL) {
            double best = HUGE_VAL;
            const enum vl_edge four[4] = {VL_EDGE_LEFT, VL_EDGE_RIGHT, VL_EDGE_BOTTOM, VL_EDGE_TOP};
            for (int k = 0; k < 4; k++) {
                double d = edge_distance(p, four[k], x, y);
                if (d < best) {
                    best = d;
                    which = four[k];
                }
            }
        }
        if (which == VL_EDGE_LEFT)
            n[0] = -1.0;
        else if (which == VL_EDGE_RIGHT)
            n[0] = 1.0;
        else if (which == VL_EDGE_BOTTOM)
            n[1] = -1.0;
        else
            n[1] = 1.0;
        return;
    }
    double r = sqrt(x * x + y * y);
    if (r <= 0.0)
        return;
    double sign = 1.0;
    if (p->shape == VL_SHAPE_ANNULUS) {
        if (e == VL_EDGE_INNER)
            sign = -1.0;
        else if (e == VL_EDGE_ALL && r - p->size[0] < p->size[1] - r)
            sign = -1.0;
    }
    n[0] = sign * x / r;
    n[1] = sign * y / r;
}

/* Orientation of c relative to the directed line a->b (twice the signed triangle area). */
static double orient(const double a[2], const double b[2], const double c[2])
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Does the bond a-b cross the notch n? The bond's ends must lie strictly on opposite sides of
 * the notch line, and the notch's ends on opposite sides of (or on) the bond line. */
static int crosses(const double a[2], const double b[2], const struct vl_notch *n)
{
    double o1 = orient(n->from, n->to, a);
    double o2 = orient(n->from, n->to, b);
    if (!((o1 < 0.0 && o2 > 0.0) || (o1 > 0.0 && o2 < 0.0)))
        return 0;
    double o3 = orient(a, b, n->from);
    double o4 = orient(a, b, n->to);
    return (o3 <= 0.0 && o4 >= 0.0) || (o3 >= 0.0 && o4 <= 0.0);
}

static int notched(const struct vl_scene *s, const double a[2], const double b[2])
{
    if ((s->geom.shape == VL_SHAPE_REGION || s->geom.shape == VL_SHAPE_MESH) &&
        vl_peri_region_blocks(&s->geom, a, b))
        return 1;
    for (int k = 0; k < s->geom.n_notches; k++) {
        const struct vl_notch *n = &s->geom.notches[k];
        if (fmax(a[0], b[0]) < fmin(n->from[0], n->to[0]) ||
            fmin(a[0], b[0]) > fmax(n->from[0], n->to[0]) ||
            fmax(a[1], b[1]) < fmin(n->from[1], n->to[1]) ||
            fmin(a[1], b[1]) > fmax(n->from[1], n->to[1]))
            continue;
        if (crosses(a, b, n))
            return 1;
    }
    return 0;
}

void vl_peri_lattice_frame(const struct vl_geometry *g, long box[4], double origin[2])
{
    const double dx = g->spacing;
    if (g->shape == VL_SHAPE_REGION || g->shape == VL_SHAPE_MESH) {
        vl_peri_region_frame(g, box, origin);
    } else if (g->shape == VL_SHAPE_RECTANGLE) {
        long nx = lround(g->width / dx);
        long ny = lround(g->height / dx);
        if (nx < 1)
            nx = 1;
        if (ny < 1)
            ny = 1;
        origin[0] = 0.5 * (g->width - (double)nx * dx) + 0.5 * dx;
        origin[1] = 0.5 * (g->height - (double)ny * dx) + 0.5 * dx;
        box[0] = 0;
        box[1] = nx - 1;
        box[2] = 0;
        box[3] = ny - 1;
    } else {
        double R = g->shape == VL_SHAPE_DISK ? g->radius : g->outer_radius;
        long k = (long)ceil(R / dx) + 1;
        box[0] = box[2] = -k;
        box[1] = box[3] = k;
        origin[0] = origin[1] = 0.0;
    }
}

int vl_peri_lattice_node(const struct vl_geometry *g, double x, double y)
{
    switch (g->shape) {
    case VL_SHAPE_RECTANGLE: /* every point of the frame's box */
        return 1;
    case VL_SHAPE_DISK: {
        const double size[2] = {g->radius, 0.0};
        return inside(g->shape, size, x, y);
    }
    case VL_SHAPE_ANNULUS: {
        const double size[2] = {g->inner_radius, g->outer_radius};
        return inside(g->shape, size, x, y);
    }
    case VL_SHAPE_REGION:
    case VL_SHAPE_MESH:
        return vl_sheet_inside(g, x, y);
    }
    return 0;
}

/* Places the lattice nodes of geometry g (two passes: count, then fill). */
static int make_nodes(struct vl_peri_plan *p, const struct vl_geometry *g, struct vl_error *err)
{
    double dx = p->spacing;
    long box[4];
    vl_peri_lattice_frame(g, box, p->origin);
    const long i0 = box[0], i1 = box[1], j0 = box[2], j1 = box[3];
    const double ox = p->origin[0], oy = p->origin[1];
    size_t n = 0;
    for (int pass = 0; pass < 2; pass++) {
        n = 0;
        for (long j = j0; j <= j1; j++) {
            for (long i = i0; i <= i1; i++) {
                double x = ox + (double)i * dx;
                double y = oy + (double)j * dx;
                if (!vl_peri_lattice_node(g, x, y))
                    continue;
                if (pass == 1) {
                    p->X[2 * n] = x;
                    p->X[2 * n + 1] = y;
                }
                n++;
            }
        }
        if (pass == 0) {
            if (n == 0 || n > (size_t)VL_MAX_NODES)
                return VL_FAIL(err, VL_ESPEC, "the lattice has %zu nodes (allowed 1 to %ld)", n,
                               (long)VL_MAX_NODES);
            p->n = n;
            p->X = vl_malloc_array(2 * n, sizeof *p->X);
            p->area = vl_malloc_array(n, sizeof *p->area);
            p->mass = vl_malloc_array(n, sizeof *p->mass);
            if (p->X == NULL || p->area == NULL || p->mass == NULL)
                return VL_FAIL(err, VL_ENOMEM, "out of memory for %zu nodes", n);
        }
    }
    for (size_t k = 0; k < n; k++) {
        p->area[k] = dx * dx;
        p->mass[k] = p->density * p->thickness * p->area[k];
    }
    p->mass_uniform = p->mass[0];
    for (size_t k = 1; k < n; k++) {
        if (p->mass[k] != p->mass[0])
            p->mass_uniform = 0.0;
    }
    return VL_OK;
}

static void set_class(struct vl_peri_plan *p, size_t k, size_t c)
{
    if (p->bond_class != NULL)
        p->bond_class[k] = (uint8_t)c;
    else
        p->bond_class16[k] = (uint16_t)c;
}

/* Insertion sort of one family by neighbour index (families are short); the classes follow. */
static void sort_family(struct vl_peri_plan *p, size_t start, size_t m)
{
    int32_t *nbr = p->nbr + start;
    for (size_t a = 1; a < m; a++) {
        int32_t j = nbr[a];
        size_t c = vl_peri_bond_class(p, start + a);
        size_t k = a;
        while (k > 0 && nbr[k - 1] > j) {
            nbr[k] = nbr[k - 1];
            set_class(p, start + k, vl_peri_bond_class(p, start + k - 1));
            k--;
        }
        nbr[k] = j;
        set_class(p, start + k, c);
    }
}

/* The bond stencil: every lattice offset (di, dj) whose bond has a partial-area factor above 0,
 * in (dj, di) order, and the length classes (one per distinct di^2 + dj^2, in increasing order).
 * The length is spacing sqrt(di^2 + dj^2) from the integer offset, so it is the same number for
 * every node (rounding included), which lets the kernels share one family among interior nodes. */
struct stencil {
    size_t m;          /* offsets */
    long R;            /* largest |di|, |dj| considered */
    int32_t *d;        /* m x 2: di, dj */
    int32_t *cls;      /* m: length class */
    int32_t *cls_of;   /* 2 R^2 + 1: class of di^2 + dj^2, or -1 */
};

static void stencil_free(struct stencil *st)
{
    free(st->d);
    free(st->cls);
    free(st->cls_of);
}

static int make_stencil(struct vl_peri_plan *p, struct stencil *sc, struct vl_error *err)
{
    const long R = (long)ceil((p->horizon + 0.5 * p->spacing) / p->spacing) + 1;
    const size_t side = (size_t)(2 * R + 1);
    const size_t n2max = (size_t)(2 * R * R);
    memset(sc, 0, sizeof *sc);
    sc->R = R;
    sc->d = vl_malloc_array(2 * side * side, sizeof *sc->d);
    sc->cls = vl_malloc_array(side * side, sizeof *sc->cls);
    sc->cls_of = vl_malloc_array(n2max + 1, sizeof *sc->cls_of);
    if (sc->d == NULL || sc->cls == NULL || sc->cls_of == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the bond stencil");
    for (size_t q = 0; q <= n2max; q++)
        sc->cls_of[q] = -1;
    for (long dj = -R; dj <= R; dj++) {
        for (long di = -R; di <= R; di++) {
            if (di == 0 && dj == 0)
                continue;
            double fi = (double)di, fj = (double)dj;
            double len = p->spacing * sqrt(fi * fi + fj * fj);
            if (vl_peri_beta(len, p->horizon, p->spacing) <= 0.0)
                continue;
            sc->d[2 * sc->m] = (int32_t)di;
            sc->d[2 * sc->m + 1] = (int32_t)dj;
            sc->cls_of[di * di + dj * dj] = -2; /* used */
            sc->m++;
        }
    }
    size_t nc = 0;
    for (size_t q = 0; q <= n2max; q++) {
        if (sc->cls_of[q] == -2)
            sc->cls_of[q] = (int32_t)nc++;
    }
    if (nc > 65536)
        return VL_FAIL(err, VL_ESPEC, "%zu bond length classes (at most 65536)", nc);
    p->n_class = nc;
    p->class_inv_len = vl_malloc_array(nc > 0 ? nc : 1, sizeof *p->class_inv_len);
    p->class_beta = vl_malloc_array(nc > 0 ? nc : 1, sizeof *p->class_beta);
    if (p->class_inv_len == NULL || p->class_beta == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the bond classes");
    for (size_t q = 0; q < sc->m; q++) {
        double fi = (double)sc->d[2 * q], fj = (double)sc->d[2 * q + 1];
        double len = p->spacing * sqrt(fi * fi + fj * fj);
        size_t c = (size_t)sc->cls_of[sc->d[2 * q] * sc->d[2 * q] + sc->d[2 * q + 1] * sc->d[2 * q + 1]];
        sc->cls[q] = (int32_t)c;
        p->class_inv_len[c] = 1.0 / len;
        p->class_beta[c] = (float)vl_peri_beta(len, p->horizon, p->spacing);
    }
    return VL_OK;
}

static int alloc_bonds(struct vl_peri_plan *p, size_t total, struct vl_error *err)
{
    p->nb = total;
    p->nbr = vl_malloc_array(total > 0 ? total : 1, sizeof *p->nbr);
    if (p->n_class <= 256)
        p->bond_class = vl_malloc_array(total > 0 ? total : 1, sizeof *p->bond_class);
    else
        p->bond_class16 = vl_malloc_array(total > 0 ? total : 1, sizeof *p->bond_class16);
    if (p->nbr == NULL || (p->bond_class == NULL && p->bond_class16 == NULL))
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %zu bonds", total);
    return VL_OK;
}

/* Integer lattice coordinates of the nodes (from the lattice's lower left corner). */
static void lattice_index(const struct vl_peri_plan *p, long *gi, long *gj, long *gw, long *gh)
{
    double lo[2], hi[2];
    vl_peri_plan_bbox(p, lo, hi);
    long w = 0, h = 0;
    for (size_t i = 0; i < p->n; i++) {
        gi[i] = lround((p->X[2 * i] - lo[0]) / p->spacing);
        gj[i] = lround((p->X[2 * i + 1] - lo[1]) / p->spacing);
        w = gi[i] + 1 > w ? gi[i] + 1 : w;
        h = gj[i] + 1 > h ? gj[i] + 1 : h;
    }
    *gw = w;
    *gh = h;
}

/* Bond families from the stencil and a map of the lattice (node index at each lattice point):
 * O(N K) with no distance computed. Nodes are numbered row by row (make_nodes), so the stencil's
 * (dj, di) order gives each family sorted by neighbour index. Two passes: count, then fill. */
static int bonds_from_map(struct vl_peri_plan *p, const struct vl_scene *s,
                          const struct stencil *sc, const long *gi, const long *gj, long gw,
                          long gh, size_t *removed, struct vl_error *err)
{
    int rc = VL_OK;
    int32_t *at = vl_malloc_array((size_t)gw * (size_t)gh, sizeof *at);
    if (at == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the lattice map");
    for (size_t q = 0; q < (size_t)gw * (size_t)gh; q++)
        at[q] = -1;
    for (size_t i = 0; i < p->n; i++)
        at[(size_t)gj[i] * (size_t)gw + (size_t)gi[i]] = (int32_t)i;
    const int notches = s->geom.n_notches > 0 || s->geom.shape == VL_SHAPE_REGION ||
                        s->geom.shape == VL_SHAPE_MESH;
    size_t cut = 0;
    for (int pass = 0; pass < 2; pass++) {
        size_t total = 0;
        cut = 0;
        for (size_t i = 0; i < p->n; i++) {
            const long a = gi[i], b = gj[i];
            for (size_t q = 0; q < sc->m; q++) {
                const long x = a + sc->d[2 * q], y = b + sc->d[2 * q + 1];
                if (x < 0 || x >= gw || y < 0 || y >= gh)
                    continue;
                const int32_t j = at[(size_t)y * (size_t)gw + (size_t)x];
                if (j < 0)
                    continue;
                if (notches && notched(s, &p->X[2 * i], &p->X[2 * (size_t)j])) {
                    cut++;
                    continue;
                }
                if (pass == 1) {
                    p->nbr[total] = j;
                    set_class(p, total, (size_t)sc->cls[q]);
                }
                total++;
            }
            p->off[i + 1] = total;
        }
        if (pass == 0)
            VL_CHECK(alloc_bonds(p, total, err));
    }
    *removed = cut;
cleanup:
    free(at);
    return rc;
}

/* Bond families from a cell list of cell size = cutoff, for lattices whose bounding box is much
 * larger than the sheet (a thin annulus), where a lattice map would be mostly empty. */
static int bonds_from_cells(struct vl_peri_plan *p, const struct vl_scene *s,
                            const struct stencil *sc, const long *gi, const long *gj,
                            size_t *removed, struct vl_error *err)
{
    int rc = VL_OK;
    double cut = p->horizon + 0.5 * p->spacing;
    double lo[2], hi[2];
    vl_peri_plan_bbox(p, lo, hi);
    const double xmin = lo[0], ymin = lo[1], xmax = hi[0], ymax = hi[1];
    size_t cx = (size_t)floor((xmax - xmin) / cut) + 1;
    size_t cy = (size_t)floor((ymax - ymin) / cut) + 1;
    int64_t *head = NULL;
    int64_t *next = NULL;
    if (cx > ((size_t)1 << 40) / cy)
        VL_FAIL_GOTO(err, VL_ENOMEM, "cell list too large");
    head = vl_malloc_array(cx * cy, sizeof *head);
    next = vl_malloc_array(p->n, sizeof *next);
    if (head == NULL || next == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the cell list");
    for (size_t c = 0; c < cx * cy; c++)
        head[c] = -1;
    for (size_t i = p->n; i-- > 0;) {
        size_t a = (size_t)floor((p->X[2 * i] - xmin) / cut);
        size_t b = (size_t)floor((p->X[2 * i + 1] - ymin) / cut);
        if (a >= cx)
            a = cx - 1;
        if (b >= cy)
            b = cy - 1;
        next[i] = head[b * cx + a];
        head[b * cx + a] = (int64_t)i;
    }
    const long R = sc->R;
    size_t nrem = 0;
    for (int pass = 0; pass < 2; pass++) {
        size_t total = 0;
        nrem = 0;
        for (size_t i = 0; i < p->n; i++) {
            const double *xi = &p->X[2 * i];
            size_t a = (size_t)floor((xi[0] - xmin) / cut);
            size_t b = (size_t)floor((xi[1] - ymin) / cut);
            if (a >= cx)
                a = cx - 1;
            if (b >= cy)
                b = cy - 1;
            size_t start = total;
            for (size_t bb = (b > 0 ? b - 1 : 0); bb <= b + 1 && bb < cy; bb++) {
                for (size_t aa = (a > 0 ? a - 1 : 0); aa <= a + 1 && aa < cx; aa++) {
                    for (int64_t j = head[bb * cx + aa]; j >= 0; j = next[j]) {
                        if ((size_t)j == i)
                            continue;
                        long di = gi[j] - gi[i], dj = gj[j] - gj[i];
                        if (di < -R || di > R || dj < -R || dj > R)
                            continue;
                        int32_t c = sc->cls_of[di * di + dj * dj];
                        if (c < 0)
                            continue;
                        if ((s->geom.n_notches > 0 || vl_peri_region_on(p)) && notched(s, xi, &p->X[2 * j])) {
                            nrem++;
                            continue;
                        }
                        if (pass == 1) {
                            p->nbr[total] = (int32_t)j;
                            set_class(p, total, (size_t)c);
                        }
                        total++;
                    }
                }
            }
            p->off[i + 1] = total;
            if (pass == 1)
                sort_family(p, start, total - start);
        }
        if (pass == 0)
            VL_CHECK(alloc_bonds(p, total, err));
    }
    *removed = nrem;
cleanup:
    free(head);
    free(next);
    return rc;
}

/* Bond families (directed CSR, each sorted by neighbour index) and their length classes. */
static int make_bonds(struct vl_peri_plan *p, const struct vl_scene *s, struct vl_error *err)
{
    int rc = VL_OK;
    struct stencil sc;
    long *gi = vl_malloc_array(p->n, sizeof *gi);
    long *gj = vl_malloc_array(p->n, sizeof *gj);
    p->off = vl_calloc(p->n + 1, sizeof *p->off);
    VL_CHECK(make_stencil(p, &sc, err));
    if (gi == NULL || gj == NULL || p->off == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the bond families");
    long gw, gh;
    lattice_index(p, gi, gj, &gw, &gh);
    size_t removed = 0;
    /* the map costs 4 bytes per lattice point of the bounding box: used unless the box is
     * much larger than the sheet */
    if ((double)gw * (double)gh <= 4.0 * (double)p->n + 65536.0)
        VL_CHECK(bonds_from_map(p, s, &sc, gi, gj, gw, gh, &removed, err));
    else
        VL_CHECK(bonds_from_cells(p, s, &sc, gi, gj, &removed, err));
    p->removed_by_notches = removed;
cleanup:
    stencil_free(&sc);
    free(gi);
    free(gj);
    return rc;
}

/* Node bond stiffness K_i = h^2 A_i c sum_j A_j beta_ij / |xi_ij| (N/m). */
static double node_stiffness(const struct vl_peri_plan *p, size_t i)
{
    double sum = 0.0;
    for (size_t k = p->off[i]; k < p->off[i + 1]; k++)
        sum += p->area[p->nbr[k]] * vl_peri_bond_beta(p, k) * vl_peri_bond_inv_len(p, k);
    return p->thickness * p->thickness * p->area[i] * p->c * sum;
}

static double max_node_stiffness(const struct vl_peri_plan *p)
{
    double kmax = 0.0;
    for (size_t i = 0; i < p->n; i++)
        kmax = fmax(kmax, node_stiffness(p, i));
    return kmax;
}

/* Upper bound on the nodes a sphere of radius R touches at once on a lattice of spacing dx. */
static double contact_nodes_bound(double R, double dx)
{
    double r = R + dx;
    return PI * r * r / (dx * dx);
}

double vl_peri_dt_stable(const struct vl_peri_plan *p)
{
    double dt = HUGE_VAL;
    for (size_t i = 0; i < p->n; i++) {
        double K = node_stiffness(p, i) + p->imp.k_contact + vl_peri_bend_node_stiffness(p, i);
        if (K > 0.0)
            dt = fmin(dt, sqrt(2.0 * p->mass[i] / K));
    }
    if ((p->features & VL_PERI_IMPACTOR) && p->imp.k_contact > 0.0) {
        double kt = contact_nodes_bound(p->imp.radius, p->spacing) * p->imp.k_contact;
        dt = fmin(dt, sqrt(2.0 * p->imp.mass / kt));
    }
    return dt;
}

/* Fraction of the interior node stiffness used as the contact penalty. */
#define CONTACT_FRACTION 0.5
/* Largest penetration, as a fraction of the impactor radius, of a node met at the impact speed:
 * stopping a node of mass m moving at v within eps R needs k >= m (v / (eps R))^2. Without it a
 * fast impactor (10 km/s) passes through the nodes instead of carrying them. */
#define CONTACT_PENETRATION 0.1

/* Penalty stiffness of the impactor contact (N/m): CONTACT_FRACTION of the stiffest node's bond
 * stiffness, raised where the impact speed needs it (CONTACT_PENETRATION). The stable step
 * below includes it, so a fast impactor also gets a step that resolves the contact. */
static double contact_stiffness(double k_max, double node_mass, double radius, double speed)
{
    double k = CONTACT_FRACTION * k_max;
    double v = speed / (CONTACT_PENETRATION * radius);
    return fmax(k, node_mass * v * v);
}

/* Closing speed of the impactor and the sheet at the start (impactor speed plus the sheet's
 * initial speed). */
static double impact_speed(const struct vl_scene *s, const struct vl_load *ld)
{
    const double *a = ld->velocity, *b = s->initial.velocity;
    return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) +
           sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
}

double vl_peri_dt_stable_estimate(const struct vl_scene *s)
{
    const struct vl_peri_material *m = &s->pmat;
    double dx = s->geom.spacing;
    if (!(dx > 0.0) || !(m->horizon > 0.0) || !(m->young > 0.0) || !(m->density > 0.0) ||
        !(m->thickness > 0.0))
        return HUGE_VAL;
    double sum_inv = 0.0;
    vl_peri_lattice_sums(m->horizon / dx, NULL, NULL, &sum_inv);
    double h = m->thickness;
    double c = 9.0 * m->young / (PI * h * m->horizon * m->horizon * m->horizon);
    double A = dx * dx;
    double K = h * h * A * c * A * sum_inv / dx;
    double mass = m->density * h * A;
    if (!(K > 0.0))
        return HUGE_VAL;
    double kc = 0.0;
    double dt_imp = HUGE_VAL;
    for (int k = 0; k < s->n_loads; k++) {
        if (s->loads[k].type != VL_LOAD_IMPACTOR)
            continue;
        kc = contact_stiffness(K, mass, s->loads[k].radius, impact_speed(s, &s->loads[k]));
        double kt = contact_nodes_bound(s->loads[k].radius, dx) * kc;
        if (s->loads[k].mass > 0.0)
            dt_imp = fmin(dt_imp, sqrt(2.0 * s->loads[k].mass / kt));
    }
    double kb = vl_peri_bend_stiffness_estimate(s); /* 0 without bending */
    return fmin(sqrt(2.0 * mass / (K + kc + kb)), dt_imp);
}

/* Traction load: the edge nodes and their forces (per reference length times the edge length
 * shared equally among the edge nodes). */
static int make_traction(struct vl_peri_plan *p, const struct vl_load *ld, struct vl_peri_load *pl,
                         struct vl_error *err)
{
    uint8_t *mask = vl_calloc(p->n, 1);
    if (mask == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    size_t m = vl_peri_region_on(p) ? vl_peri_region_mask(p, ld->segment, 0.0, mask)
                                 : vl_peri_edge_mask(p, ld->edge, 0.0, mask);
    pl->n_nodes = m;
    pl->nodes = vl_malloc_array(m, sizeof *pl->nodes);
    pl->force = vl_malloc_array(3 * m, sizeof *pl->force);
    if (pl->nodes == NULL || pl->force == NULL) {
        free(mask);
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    }
    double L = m == 0           ? 0.0
               : vl_peri_region_on(p) ? vl_peri_region_length(p, ld->segment) / (double)m
                                   : edge_length(p, ld->edge) / (double)m;
    size_t k = 0;
    for (size_t i = 0; i < p->n; i++) {
        if (!mask[i])
            continue;
        pl->nodes[k] = (int32_t)i;
        if (ld->has_normal) {
            double nrm[2];
            if (vl_peri_region_on(p))
                vl_peri_region_normal(p, ld->segment, p->X[2 * i], p->X[2 * i + 1], nrm);
            else
                edge_normal(p, ld->edge, p->X[2 * i], p->X[2 * i + 1], nrm);
            pl->force[3 * k] = ld->normal * nrm[0] * L;
            pl->force[3 * k + 1] = ld->normal * nrm[1] * L;
            pl->force[3 * k + 2] = 0.0;
        } else {
            for (int c = 0; c < 3; c++)
                pl->force[3 * k + c] = ld->vec[c] * L;
        }
        k++;
    }
    free(mask);
    return VL_OK;
}

/* Point load k of s: a traction of one node (the dynamics and reactions treat it as one). */
static int make_point(struct vl_peri_plan *p, const struct vl_scene *s, int k,
                      struct vl_peri_load *pl, struct vl_error *err)
{
    struct vl_problems probs;
    vl_problems_init(&probs);
    long node[VL_MAX_LOADS];
    vl_cond_point_loads(s, p->X, p->n, node, &probs);
    int rc = vl_cond_result(&probs, err);
    if (rc != VL_OK)
        return rc;
    pl->type = VL_LOAD_TRACTION;
    pl->n_nodes = 1;
    pl->nodes = vl_malloc_array(1, sizeof *pl->nodes);
    pl->force = vl_malloc_array(3, sizeof *pl->force);
    if (pl->nodes == NULL || pl->force == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    pl->nodes[0] = (int32_t)node[k];
    for (int c = 0; c < 3; c++)
        pl->force[c] = s->loads[k].vec[c];
    return VL_OK;
}

/* Inverse reference shape tensor per node: [sum_j beta A_j xi (x) xi]^-1 (pressure). */
static int make_shape(struct vl_peri_plan *p, struct vl_error *err)
{
    p->Kinv = vl_malloc_array(3 * p->n, sizeof *p->Kinv);
    if (p->Kinv == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    for (size_t i = 0; i < p->n; i++) {
        double kxx = 0.0, kxy = 0.0, kyy = 0.0;
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            size_t j = (size_t)p->nbr[k];
            double ex = p->X[2 * j] - p->X[2 * i];
            double ey = p->X[2 * j + 1] - p->X[2 * i + 1];
            double w = vl_peri_bond_beta(p, k) * p->area[j];
            kxx += w * ex * ex;
            kxy += w * ex * ey;
            kyy += w * ey * ey;
        }
        double det = kxx * kyy - kxy * kxy;
        double scale = kxx * kyy;
        if (det > 1e-12 * scale && det > 0.0) {
            p->Kinv[3 * i] = kyy / det;
            p->Kinv[3 * i + 1] = -kxy / det;
            p->Kinv[3 * i + 2] = kxx / det;
        } else {
            p->Kinv[3 * i] = 0.0;
            p->Kinv[3 * i + 1] = 0.0;
            p->Kinv[3 * i + 2] = 0.0;
        }
    }
    return VL_OK;
}

/* The plan's sizes, material constants and reference shape from the scene. */
static int plan_geometry(struct vl_peri_plan *p, const struct vl_scene *s, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_peri_material *m = &s->pmat;
    p->spacing = s->geom.spacing;
    p->horizon = m->horizon;
    p->thickness = m->thickness;
    p->density = m->density;
    p->young = m->young;
    p->shape = s->geom.shape;
    if (!(p->spacing > 0.0) || !(p->horizon > 0.5 * p->spacing) || !(p->thickness > 0.0) ||
        !(p->density > 0.0) || !(p->young > 0.0))
        VL_FAIL_GOTO(err, VL_ESPEC, "peridynamic scene needs spacing > 0, horizon > spacing/2 and "
                                    "positive young, density, thickness");
    switch (p->shape) {
    case VL_SHAPE_RECTANGLE:
        p->size[0] = s->geom.width;
        p->size[1] = s->geom.height;
        break;
    case VL_SHAPE_DISK:
        p->size[0] = s->geom.radius;
        p->size[1] = 0.0;
        break;
    case VL_SHAPE_ANNULUS:
        p->size[0] = s->geom.inner_radius;
        p->size[1] = s->geom.outer_radius;
        break;
    case VL_SHAPE_REGION:
        p->region = &s->geom.region;
        break;
    case VL_SHAPE_MESH:
        p->mesh = s->geom.mesh;
        break;
    }
cleanup:
    return rc;
}

/* The bond law (physics.md 5.1-5.4): micromodulus, fracture, the law's coefficients (its entry
 * in bond_law.c), the thermal stretch's node temperatures. */
static int plan_law(struct vl_peri_plan *p, const struct vl_scene *s, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_peri_material *m = &s->pmat;
    double h = p->thickness;
    double d = p->horizon;
    p->c = 9.0 * p->young / (PI * h * d * d * d);
    if (m->has_critical_stretch || m->has_fracture_energy) {
        p->features |= VL_PERI_FRACTURE;
        p->s0 = m->critical_stretch;
    }
    VL_CHECK(vl_peri_bond_law_select(s, &p->law, err)); /* its entry (bond_law.h) */
    p->features |= p->law->feature;
    VL_CHECK(p->law->setup(p, s, p->law->member != NULL
                                     ? json_object_get(json_object_get(s->spec, "material"),
                                                       p->law->member)
                                     : NULL, err));
    if (s->temp.type != VL_TEMP_NONE) {
        p->theta = vl_malloc_array(p->n, sizeof *p->theta);
        if (p->theta == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
        for (size_t i = 0; i < p->n; i++)
            p->theta[i] = vl_scene_temperature_at(s, &p->X[2 * i], m->reference_temperature);
        p->alpha = m->expansion;
        p->theta0 = m->reference_temperature;
        if (p->alpha != 0.0)
            p->features |= VL_PERI_THERMAL;
    }
cleanup:
    return rc;
}

/* The loads (pressure, gravity, tractions) and the impactor with its contact stiffness. */
static int plan_loads(struct vl_peri_plan *p, const struct vl_scene *s, struct vl_error *err)
{
    int rc = VL_OK;
    for (int k = 0; k < s->n_loads; k++) {
        const struct vl_load *ld = &s->loads[k];
        if (ld->type == VL_LOAD_IMPACTOR) {
            p->features |= VL_PERI_IMPACTOR;
            p->imp.radius = ld->radius;
            p->imp.mass = ld->mass;
            continue;
        }
        struct vl_peri_load *pl = &p->loads[p->n_loads++];
        pl->type = ld->type;
        pl->ramp = ld->ramp;
        if (ld->type == VL_LOAD_PRESSURE) {
            p->features |= VL_PERI_PRESSURE;
            pl->pressure = ld->value;
        } else if (ld->type == VL_LOAD_GRAVITY) {
            for (int c = 0; c < 3; c++)
                pl->g[c] = ld->vec[c];
        } else if (ld->type == VL_LOAD_POINT) {
            VL_CHECK(make_point(p, s, k, pl, err));
        } else {
            VL_CHECK(make_traction(p, ld, pl, err));
        }
    }
    if (p->features & VL_PERI_PRESSURE)
        VL_CHECK(make_shape(p, err));
    if (p->features & VL_PERI_IMPACTOR) {
        double mmax = 0.0;
        for (size_t i = 0; i < p->n; i++)
            mmax = fmax(mmax, p->mass[i]);
        for (int k = 0; k < s->n_loads; k++) {
            if (s->loads[k].type == VL_LOAD_IMPACTOR)
                p->imp.k_contact = contact_stiffness(max_node_stiffness(p), mmax, p->imp.radius,
                                                     impact_speed(s, &s->loads[k]));
        }
    }
cleanup:
    return rc;
}

/* The node mask of condition b, for vl_cond_resolve's questions (asked b by b, i in order). */
int vl_peri_cond_on_edge(void *ctx, const struct vl_scene *s, int b, size_t i)
{
    struct vl_peri_edge_masks *c = ctx;
    if (c->b != b) {
        const struct vl_bc *bc = &s->bcs[b];
        memset(c->mask, 0, c->p->n);
        if (vl_peri_region_on(c->p))
            vl_peri_region_mask(c->p, bc->segment, bc->depth, c->mask);
        else
            vl_peri_edge_mask(c->p, bc->edge, bc->depth, c->mask);
        c->b = b;
    }
    return c->mask[i];
}

/* Conditions with components, from/to or points (velum/conditions.h): each node component's
 * condition; bc_of[i] the last one holding any component of node i. */
static int plan_partial(struct vl_peri_plan *p, const struct vl_scene *s, uint8_t *mask,
                        struct vl_error *err)
{
    p->bc_c = vl_malloc_array(3 * p->n, sizeof *p->bc_c);
    int16_t *comp = vl_malloc_array(3 * p->n, sizeof *comp);
    if (p->bc_c == NULL || comp == NULL) {
        free(comp);
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %zu nodes' conditions", p->n);
    }
    struct vl_problems probs;
    vl_problems_init(&probs);
    struct vl_peri_edge_masks c = {p, mask, -1};
    vl_cond_resolve(s, p->X, p->n, vl_peri_cond_on_edge, &c, comp, &probs);
    for (size_t i = 0; i < p->n; i++) {
        int8_t last = -1;
        for (int k = 0; k < 3; k++) {
            p->bc_c[3 * i + (size_t)k] = (int8_t)comp[3 * i + (size_t)k];
            if (comp[3 * i + (size_t)k] > last)
                last = (int8_t)comp[3 * i + (size_t)k];
        }
        p->bc_of[i] = last;
    }
    free(comp);
    return vl_cond_result(&probs, err);
}

/* The prescribed edges: later conditions override earlier ones on shared nodes (partial ones:
 * velum/conditions.h); then the clamped edges' ghosts (bending.c; no-op without). */
static int plan_boundaries(struct vl_peri_plan *p, const struct vl_scene *s, struct vl_error *err)
{
    int rc = VL_OK;
    p->bc_of = vl_malloc_array(p->n, sizeof *p->bc_of);
    uint8_t *mask = vl_malloc_array(p->n, 1);
    if (p->bc_of == NULL || mask == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    memset(p->bc_of, -1, p->n);
    const int partial = vl_cond_scene_partial(s);
    for (int k = 0; k < s->n_bcs && k < VL_MAX_BCS; k++) {
        const struct vl_bc *bc = &s->bcs[k];
        struct vl_peri_bc *pb = &p->bcs[p->n_bcs];
        pb->type = bc->type;
        for (int c = 0; c < 3; c++)
            pb->value[c] = bc->value[c];
        pb->angle = bc->angle;
        pb->period = bc->period;
        p->n_bcs++;
        if (partial)
            continue;
        memset(mask, 0, p->n);
        if (vl_peri_region_on(p))
            vl_peri_region_mask(p, bc->segment, bc->depth, mask);
        else
            vl_peri_edge_mask(p, bc->edge, bc->depth, mask);
        for (size_t i = 0; i < p->n; i++) {
            if (mask[i])
                p->bc_of[i] = (int8_t)(p->n_bcs - 1);
        }
    }
    if (partial)
        VL_CHECK(plan_partial(p, s, mask, err));
    free(mask);
    mask = NULL;
    VL_CHECK(vl_peri_bend_clamp_new(p, s, err));
    for (size_t i = 0; p->bc_c != NULL && i < p->n; i++) {
        int8_t *c = p->bc_c + 3 * i; /* the nodes a clamp's band added: held in every component */
        if (p->bc_of[i] >= 0 && c[0] < 0 && c[1] < 0 && c[2] < 0)
            c[0] = c[1] = c[2] = p->bc_of[i];
    }
cleanup:
    free(mask);
    return rc;
}

static void plan_initial(struct vl_peri_plan *p, const struct vl_scene *s)
{
    p->init_stretch[0] = s->initial.stretch[0] > 0.0 ? s->initial.stretch[0] : 1.0;
    p->init_stretch[1] = s->initial.stretch[1] > 0.0 ? s->initial.stretch[1] : 1.0;
    for (int c = 0; c < 3; c++)
        p->init_velocity[c] = s->initial.velocity[c];
    p->perturbation = s->initial.perturbation;
    const json_t *so = json_object_get(s->spec, "solver");
    const json_t *dz = so != NULL ? json_object_get(so, "damping") : NULL;
    p->damping = json_is_number(dz) ? json_number_value(dz) : 0.0;
}

int vl_peri_plan_new(const struct vl_scene *s, int threads, struct vl_peri_plan **out,
                     struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_peri_plan *p = vl_calloc(1, sizeof *p);
    if (p == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    p->threads = threads > 0 ? threads : 1;
    VL_CHECK(plan_geometry(p, s, err));
    VL_CHECK(make_nodes(p, &s->geom, err));
    VL_CHECK(make_bonds(p, s, err));
    VL_CHECK(plan_law(p, s, err));
    if (s->pmat.bending) {
        VL_CHECK(vl_peri_bend_new(p, &s->pmat, err)); /* pairs of bond indices, after make_bonds */
    }
    VL_CHECK(plan_loads(p, s, err));
    VL_CHECK(plan_boundaries(p, s, err));
    plan_initial(p, s);
    p->kernel = vl_peri_law_kernel(p->law, p->features, &p->kernel_name);
    if (p->kernel == NULL) { /* a law of the generic kernel (bond_law.h) */
        p->kernel = vl_peri_generic_kernel;
        p->kernel_name = p->law->name;
    }
    if (vl_peri_fast_new(p, &p->fast) != VL_OK)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the regular bond blocks");
    *out = p;
    p = NULL;
cleanup:
    vl_peri_plan_free(p);
    return rc;
}

/* The first chunk of thread t of nt: the chunk boundary whose bonds before it come nearest
 * t / nt of all (ties to the lower), by bisection over the monotone offsets. */
static size_t split_at(const struct vl_peri_plan *p, size_t t, size_t nt)
{
    const size_t n = p->n, nch = (n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
    if (t == 0 || nch == 0)
        return 0;
    if (t >= nt)
        return nch;
    const double target = (double)p->off[n] * (double)t / (double)nt;
    size_t lo = 0, hi = nch; /* off at chunk lo < target <= off at chunk hi */
    while (hi - lo > 1) {
        const size_t mid = lo + (hi - lo) / 2;
        if ((double)p->off[mid * VL_PERI_CHUNK] < target)
            lo = mid;
        else
            hi = mid;
    }
    const size_t at_hi = hi < nch ? p->off[hi * VL_PERI_CHUNK] : p->off[n];
    const double below = target - (double)p->off[lo * VL_PERI_CHUNK];
    const double above = (double)at_hi - target;
    return above < below ? hi : lo;
}

/* The chunks [first, *end) of run t of nt (first returned). */
static size_t run_of(const struct vl_peri_plan *p, size_t t, size_t nt, size_t *end)
{
    if (p->off[p->n] == 0) { /* no bonds: whole chunks in equal numbers */
        const size_t nch = (p->n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
        *end = nch * (t + 1) / nt;
        return nch * t / nt;
    }
    *end = split_at(p, t + 1, nt);
    return split_at(p, t, nt);
}

size_t vl_peri_thread_chunks(const struct vl_peri_plan *p, size_t *end)
{
    size_t t = 0, nt = 1;
#ifdef _OPENMP
    t = (size_t)omp_get_thread_num();
    nt = (size_t)omp_get_num_threads();
#endif
    return run_of(p, t, nt, end);
}

void vl_peri_claims_init(const struct vl_peri_plan *p, struct vl_peri_claims *cl)
{
    const size_t nt = p->threads > 0 ? (size_t)p->threads : 1;
    cl->nr = nt < VL_PERI_CLAIM_RUNS ? nt : VL_PERI_CLAIM_RUNS;
    for (size_t r = 0; r < cl->nr; r++)
        cl->run[r].next = run_of(p, r, cl->nr, &cl->run[r].end);
}

size_t vl_peri_claim(struct vl_peri_claims *cl, size_t *k)
{
    size_t t = 0;
#ifdef _OPENMP
    t = (size_t)omp_get_thread_num();
#endif
    for (; *k < cl->nr; ++*k) { /* its own run first, then the next ones */
        const size_t r = (t + *k) % cl->nr;
        size_t c;
#pragma omp atomic capture
        c = cl->run[r].next++;
        if (c < cl->run[r].end)
            return c;
    }
    return VL_PERI_NO_CHUNK;
}

size_t vl_peri_thread_nodes(const struct vl_peri_plan *p, size_t *end)
{
    size_t c1, c0 = vl_peri_thread_chunks(p, &c1);
    *end = c1 * VL_PERI_CHUNK < p->n ? c1 * VL_PERI_CHUNK : p->n;
    return c0 * VL_PERI_CHUNK < p->n ? c0 * VL_PERI_CHUNK : p->n;
}

void vl_peri_plan_free(struct vl_peri_plan *p)
{
    if (p == NULL)
        return;
    for (int k = 0; k < p->n_loads; k++) {
        free(p->loads[k].nodes);
        free(p->loads[k].force);
    }
    vl_peri_fast_free(p->fast);
    free(p->bc_of);
    free(p->bc_c);
    free(p->Kinv);
    free(p->theta);
    free(p->bond_class);
    free(p->bond_class16);
    free(p->class_inv_len);
    free(p->class_beta);
    free(p->nbr);
    free(p->off);
    free(p->mass);
    free(p->area);
    free(p->X);
    vl_peri_bend_free(p->bend);
    free(p);
}
