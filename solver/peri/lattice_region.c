/* SPDX-License-Identifier: MIT */
/* peri/lattice_region.c: the peridynamic lattice clipped to a `region` (docs/job-spec.md,
 * "Regions"): nodes at cell centres ((i + 1/2) dx) inside the outline and outside the holes, every node of
 * area dx^2 with the partial-area factors of the bond families as on disks, bonds that leave the
 * sheet absent, and the node sets, lengths and normals of named segments for conditions and
 * tractions. The geometry is the mesh layer's (velum/mesh.h); lattice.c calls these hooks.
 * An imported mesh (velum/mesh_shape.h) answers the same questions with its boundary edges for
 * the outline and its physical curve groups for the segments. */

#include "lattice_region.h"

#include "velum/mesh.h"
#include "velum/mesh_shape.h"
#include "velum/sheet.h"

#include <math.h>

/* Lattice cells vl_peri_lattice_nearest looks at, at most: rings about a point until its
 * nearest node is certain (a few for a point in or near the sheet) */
#define REGION_NEAREST_TESTS (1L << 20)

int vl_peri_region_on(const struct vl_peri_plan *p)
{
    return p->region != NULL || p->mesh != NULL;
}

static void shape_bbox(const struct vl_peri_plan *p, double lo[2], double hi[2])
{
    if (p->mesh != NULL) {
        for (int c = 0; c < 2; c++) {
            lo[c] = p->mesh->lo[c];
            hi[c] = p->mesh->hi[c];
        }
        return;
    }
    vl_outline_bbox(p->region, lo, hi);
}

/* The index box of the lattice of spacing dx over the box lo..hi (vl_peri_region_box). */
static void index_box(const double lo[2], const double hi[2], double dx, long b[4])
{
    b[0] = (long)floor(lo[0] / dx) - 1;
    b[1] = (long)ceil(hi[0] / dx) + 1;
    b[2] = (long)floor(lo[1] / dx) - 1;
    b[3] = (long)ceil(hi[1] / dx) + 1;
}

/* The box of the sheet's nodes: the mesh's nodes' or the outline's. */
static void geometry_bbox(const struct vl_geometry *g, double lo[2], double hi[2])
{
    if (g->shape == VL_SHAPE_MESH) {
        for (int c = 0; c < 2; c++) {
            lo[c] = g->mesh->lo[c];
            hi[c] = g->mesh->hi[c];
        }
        return;
    }
    vl_outline_bbox(&g->region, lo, hi);
}

void vl_peri_region_frame(const struct vl_geometry *g, long box[4], double origin[2])
{
    double lo[2], hi[2];
    geometry_bbox(g, lo, hi);
    index_box(lo, hi, g->spacing, box);
    origin[0] = 0.5 * g->spacing;
    origin[1] = 0.5 * g->spacing;
}

/* ---------------------------------------------------------------- a point's nearest node */

/* The search of vl_peri_lattice_nearest: the geometry, its lattice's frame, the best node so
 * far. */
struct ring_search {
    const struct vl_geometry *g;
    double dx, o[2];
    long box[4]; /* i0, i1, j0, j1 */
    const double *P;
    double d, at[2];
    long tests;
};

/* Node (i, j) of the lattice, if it is one (the test make_nodes asks, lattice.c). */
static void ring_node(struct ring_search *R, long i, long j)
{
    const double x = R->o[0] + (double)i * R->dx, y = R->o[1] + (double)j * R->dx;
    R->tests++;
    const int in = vl_peri_lattice_node(R->g, x, y);
    const double d = hypot(x - R->P[0], y - R->P[1]);
    if (in && d < R->d) {
        R->d = d;
        R->at[0] = x;
        R->at[1] = y;
    }
}

/* The lattice cells k away from (ic, jc) in i or j, within the box. */
static void ring(struct ring_search *R, long ic, long jc, long k)
{
    const long ia = ic - k < R->box[0] ? R->box[0] : ic - k;
    const long ib = ic + k > R->box[1] ? R->box[1] : ic + k;
    for (long j = jc - k; j <= jc + k; j++) {
        if (j < R->box[2] || j > R->box[3])
            continue;
        if (j == jc - k || j == jc + k) {
            for (long i = ia; i <= ib; i++)
                ring_node(R, i, j);
            continue;
        }
        if (ic - k >= R->box[0])
            ring_node(R, ic - k, j);
        if (k > 0 && ic + k <= R->box[1])
            ring_node(R, ic + k, j);
    }
}

/* How near P a node outside the square of cells ic +- k, jc +- k can be. */
static double ring_bound(const struct ring_search *R, long ic, long jc, long k)
{
    const double xl = R->o[0] + (double)(ic - k - 1) * R->dx;
    const double xh = R->o[0] + (double)(ic + k + 1) * R->dx;
    const double yl = R->o[1] + (double)(jc - k - 1) * R->dx;
    const double yh = R->o[1] + (double)(jc + k + 1) * R->dx;
    return fmax(0.0, fmin(fmin(R->P[0] - xl, xh - R->P[0]), fmin(R->P[1] - yl, yh - R->P[1])));
}

static long clamp_index(double f, long lo, long hi)
{
    return f < (double)lo ? lo : f > (double)hi ? hi : lround(f);
}

/* The box every node of g lies in: a built-in shape's own, a region's outline's, a mesh's. */
static void sheet_box(const struct vl_geometry *g, double lo[2], double hi[2])
{
    switch (g->shape) {
    case VL_SHAPE_RECTANGLE:
        lo[0] = lo[1] = 0.0;
        hi[0] = g->width;
        hi[1] = g->height;
        return;
    case VL_SHAPE_DISK:
    case VL_SHAPE_ANNULUS: {
        const double R = g->shape == VL_SHAPE_DISK ? g->radius : g->outer_radius;
        lo[0] = lo[1] = -R;
        hi[0] = hi[1] = R;
        return;
    }
    case VL_SHAPE_REGION:
    case VL_SHAPE_MESH:
        geometry_bbox(g, lo, hi);
        return;
    }
}

double vl_peri_lattice_nearest(void *ctx, const double P[2], double tol, double at[2])
{
    const struct vl_geometry *g = ctx;
    struct ring_search R = {.g = g, .dx = g->spacing, .P = P, .d = HUGE_VAL};
    double lo[2], hi[2];
    sheet_box(g, lo, hi);
    /* every node lies in the sheet's box: a point farther than its tolerance from it misses */
    const double out = vl_box_distance(lo, hi, P);
    if (out > tol)
        return -out;
    vl_peri_lattice_frame(g, R.box, R.o);
    const long ic = clamp_index((P[0] - R.o[0]) / R.dx, R.box[0], R.box[1]);
    const long jc = clamp_index((P[1] - R.o[1]) / R.dx, R.box[2], R.box[3]);
    for (long k = 0;; k++) {
        ring(&R, ic, jc, k);
        const double bound = ring_bound(&R, ic, jc, k);
        const int all = ic - k <= R.box[0] && ic + k >= R.box[1] && jc - k <= R.box[2] &&
                        jc + k >= R.box[3];
        if (R.d <= bound || all || (R.tests > REGION_NEAREST_TESTS && R.d <= tol))
            break;
        if (R.tests > REGION_NEAREST_TESTS)
            return bound > tol ? -bound : 0.0; /* 0: undecided here, the run resolves it */
    }
    at[0] = R.at[0];
    at[1] = R.at[1];
    return R.d;
}

int vl_peri_region_inside(const struct vl_peri_plan *p, double x, double y)
{
    if (p->mesh != NULL)
        return vl_mesh_shape_inside(p->mesh, x, y);
    return vl_outline_inside(p->region, x, y);
}

int vl_peri_region_blocks(const struct vl_geometry *g, const double a[2], const double b[2])
{
    if (g->shape == VL_SHAPE_MESH)
        return vl_mesh_shape_crosses(g->mesh, a, b);
    return vl_outline_crosses_any(&g->region, a, b);
}

/* Distance to a segment (1 + index) or, for 0, to the nearest one; sets *which. */
static double segment_distance(const struct vl_region *r, int segment, double x, double y,
                               int *which)
{
    if (segment > 0) {
        *which = segment - 1;
        return vl_outline_distance(r, segment - 1, x, y);
    }
    double best = HUGE_VAL;
    *which = 0;
    for (int k = 0; k < r->n_segments; k++) {
        double d = vl_outline_distance(r, k, x, y);
        if (d < best) {
            best = d;
            *which = k;
        }
    }
    return best;
}

size_t vl_peri_region_mask(const struct vl_peri_plan *p, int segment, double depth,
                           uint8_t *mask)
{
    double thr = fmax(depth, p->spacing);
    size_t count = 0;
    for (size_t i = 0; i < p->n && p->mesh != NULL; i++) {
        long e;
        if (vl_mesh_shape_distance(p->mesh, segment - 1, p->X[2 * i], p->X[2 * i + 1], thr, &e) <
            thr) {
            mask[i] = 1;
            count++;
        }
    }
    for (size_t i = 0; i < p->n && p->mesh == NULL; i++) {
        int k;
        if (segment_distance(p->region, segment, p->X[2 * i], p->X[2 * i + 1], &k) < thr) {
            mask[i] = 1;
            count++;
        }
    }
    return count;
}

double vl_peri_region_length(const struct vl_peri_plan *p, int segment)
{
    if (p->mesh != NULL)
        return segment > 0 ? p->mesh->group_length[segment - 1] : p->mesh->length;
    const struct vl_region *r = p->region;
    if (segment > 0)
        return vl_segment_length(&r->seg[segment - 1]);
    double L = 0.0;
    for (int k = 0; k < r->n_segments; k++)
        L += vl_segment_length(&r->seg[k]);
    return L;
}

void vl_peri_region_normal(const struct vl_peri_plan *p, int segment, double x, double y,
                           double n[2])
{
    if (p->mesh != NULL) {
        long e;
        vl_mesh_shape_distance(p->mesh, segment - 1, x, y, HUGE_VAL, &e);
        vl_mesh_shape_normal(p->mesh, segment - 1, e, n);
        return;
    }
    int k;
    segment_distance(p->region, segment, x, y, &k);
    vl_outline_normal(p->region, k, x, y, n);
}

double vl_peri_region_bump(const struct vl_peri_plan *p, double x, double y)
{
    double lo[2], hi[2];
    shape_bbox(p, lo, hi);
    double scale = 0.25 * fmin(hi[0] - lo[0], hi[1] - lo[1]);
    int k;
    long e;
    double d = p->mesh != NULL ? vl_mesh_shape_distance(p->mesh, -1, x, y, scale, &e)
                               : segment_distance(p->region, 0, x, y, &k);
    double q = fmin(1.0, d / scale);
    return q * q * (3.0 - 2.0 * q); /* smoothstep: zero slope where it reaches 1 */
}
