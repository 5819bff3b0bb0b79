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

#include <math.h>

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

void vl_peri_region_box(const struct vl_peri_plan *p, long *i0, long *i1, long *j0, long *j1,
                        double *ox, double *oy)
{
    double lo[2], hi[2];
    shape_bbox(p, lo, hi);
    *ox = 0.5 * p->spacing;
    *oy = 0.5 * p->spacing;
    *i0 = (long)floor(lo[0] / p->spacing) - 1;
    *i1 = (long)ceil(hi[0] / p->spacing) + 1;
    *j0 = (long)floor(lo[1] / p->spacing) - 1;
    *j1 = (long)ceil(hi[1] / p->spacing) + 1;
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
