/* SPDX-License-Identifier: MIT */
/* peri/lattice_region.h: the peridynamic lattice on a `region` shape or an imported `mesh`
 * (lattice.c's hooks). On a mesh, a segment is a physical curve group (1 + its index; 0 = the
 * whole boundary) and the outline is the mesh's boundary (velum/mesh_shape.h). */
#ifndef VELUM_PERI_LATTICE_REGION_H
#define VELUM_PERI_LATTICE_REGION_H

#include <stddef.h>
#include <stdint.h>

#include "velum/peri.h"

/* Is the plan's shape a region or a mesh (the shapes these hooks serve)? */
int vl_peri_region_on(const struct vl_peri_plan *p);
/* The lattice of geometry g (any shape; lattice.c): node (i, j) of index box box = {i0, i1, j0,
 * j1} lies at (origin[0] + i dx, origin[1] + j dx) when vl_peri_lattice_node says it is one. A
 * rectangle's nx x ny cell centres, nx = round(width / dx), centred on it; a disk's or
 * annulus's square about the origin; a region's or mesh's cell centres ((i + 1/2) dx) over its
 * box (vl_peri_region_frame), so an outline along multiples of dx, the common case, has no node
 * on it and a sheet symmetric about an axis through the origin has a symmetric lattice. */
void vl_peri_lattice_frame(const struct vl_geometry *g, long box[4], double origin[2]);
/* Is the frame's point (x, y) a node of g's lattice (a rectangle: all; a disk or annulus: in
 * it, its outer circle excluded and its inner one included; a region or mesh: vl_sheet_inside)? */
int vl_peri_lattice_node(const struct vl_geometry *g, double x, double y);
/* The frame of a region's or mesh's lattice (vl_peri_lattice_frame). */
void vl_peri_region_frame(const struct vl_geometry *g, long box[4], double origin[2]);
/* Is (x, y) a node of the sheet (inside the outline, outside the holes)? */
int vl_peri_region_inside(const struct vl_peri_plan *p, double x, double y);
/* Does the bond a-b leave the sheet (cross the outline or a hole)? Such bonds are absent, as
 * across a notch: a hole narrower than the horizon, or a re-entrant corner, is not bridged. */
int vl_peri_region_blocks(const struct vl_geometry *g, const double a[2], const double b[2]);
/* Nodes of a segment (1 + index; 0 = every segment): distance below max(depth, spacing). Sets
 * mask[i] = 1 for those, returns how many it set. */
size_t vl_peri_region_mask(const struct vl_peri_plan *p, int segment, double depth,
                           uint8_t *mask);
/* Length of a segment (0: the whole boundary), m. */
double vl_peri_region_length(const struct vl_peri_plan *p, int segment);
/* Outward unit normal at the point of the segment (0: the nearest one) nearest to (x, y). */
void vl_peri_region_normal(const struct vl_peri_plan *p, int segment, double x, double y,
                           double n[2]);
/* The node of the lattice of geometry g (any shape, borrowed as ctx) nearest P, as
 * velum/conditions.h's vl_cond_nearest_fn, without building the lattice: rings of lattice cells
 * about P until no node outside them can be nearer, its nodes placed and tested as make_nodes
 * (lattice.c) does. A point farther than tol from the sheet's box (a rectangle's, a disk's or
 * annulus's square, a region's outline's, a mesh's nodes') answers -(that distance);
 * after 2^20 cells without a certain answer, -(the distance searched) when that exceeds tol,
 * else 0 (undecided: left to the run). */
double vl_peri_lattice_nearest(void *ctx, const double P[2], double tol, double at[2]);
/* Smooth out-of-plane shape of an initial perturbation: 1 far inside, 0 on the boundary. */
double vl_peri_region_bump(const struct vl_peri_plan *p, double x, double y);

/* Condition b's node mask for vl_cond_resolve (velum/conditions.h), built when b changes (asked
 * b by b): the run's edge or segment band of depth bc->depth. ctx is a struct vl_peri_edge_masks
 * whose mask holds p->n bytes and whose b starts at -1. */
struct vl_peri_edge_masks {
    const struct vl_peri_plan *p;
    uint8_t *mask;
    int b; /* the condition mask holds, -1 none */
};
int vl_peri_cond_on_edge(void *ctx, const struct vl_scene *s, int b, size_t i);

#endif
