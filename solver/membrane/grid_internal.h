/* SPDX-License-Identifier: MIT */
/* membrane/grid_internal.h: what the structured grids (grid.c) and the grids of meshes
 * (grid_mesh.c) share: allocation and the geometry every grid derives from its nodes and cells. */
#ifndef VELUM_GRID_INTERNAL_H
#define VELUM_GRID_INTERNAL_H

#include "velum/membrane.h"

/* Allocates (zeroed) the arrays of a grid of nn nodes, nc cells and ns boundary segments and
 * sets the counts; 0 when memory runs out (free with vl_mem_grid_free). */
int vl_mem_grid_alloc(struct vl_mem_grid *g, size_t nn, size_t nc, size_t ns);

/* With X, cells, segs, seg_edge and edge_mask set: the node-to-cell incidence, the
 * sub-triangles' gradients, areas and centroids, the nodal areas and h_min. Frees g and returns
 * VL_EINTERNAL on an inverted sub-triangle. */
int vl_mem_grid_finish(struct vl_mem_grid *g, struct vl_error *err);
/* The quadrature points (xi, eta) of a bilinear cell, point q nearest edge q (corner q to
 * q + 1): the degree-3 rule (1/2, 1/2 -+ r), (1/2 +- r, 1/2), r = 1/sqrt(6), weights 1/4. */
extern const double vl_mem_qpt[VL_MEM_QP][2];

/* Every cell of g as a bilinear quadrilateral (grid_arcs.c; a curved cell without curved
 * edges): gradients, areas and positions of the rule's four points in the cell's four slots,
 * the cell areas, and g->bilinear = 1; nodal areas and h_min stay the sub-triangles'. On an
 * inverted point (det J <= 0) VL_EINTERNAL. */
int vl_mem_grid_bilinear(struct vl_mem_grid *g, struct vl_error *err);

/* Bilinear weights w of the reference point X in cell `cell` of gc and the cell's nodes idx
 * (Newton on the cell's bilinear map; a point on a corner gets weight 1 there). */
void vl_mem_grid_point_weights(const struct vl_mem_grid *gc, size_t cell, const double X[2],
                               int32_t idx[4], double w[4]);

/* The positions a split gives its new nodes (grid_mesh.c): the middle of the edge a-b, and the
 * centre of a cell whose nv corners are at c[0], ..., c[nv - 1] in the cell's order. Validation
 * finds a mesh's nearest fine node with the same arithmetic (mem_validate.c), so its positions
 * are the levels' bitwise. */
static inline void vl_split_mid(const double a[2], const double b[2], double out[2])
{
    out[0] = 0.5 * (a[0] + b[0]);
    out[1] = 0.5 * (a[1] + b[1]);
}

static inline void vl_split_centre(const double *const c[4], int nv, double out[2])
{
    out[0] = out[1] = 0;
    for (int q = 0; q < nv; q++) {
        out[0] += c[q][0] / nv;
        out[1] += c[q][1] / nv;
    }
}

#endif
