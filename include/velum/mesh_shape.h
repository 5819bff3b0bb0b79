/* SPDX-License-Identifier: MIT */
/* velum/mesh_shape.h: an imported mesh (velum/mesh_msh.h) as a sheet's shape (docs/job-spec.md,
 * "Imported meshes"): the sheet is the union of its cells, its boundary the cell edges that
 * belong to one cell only, and each physical curve group a named part of that boundary. The
 * queries are those a region's outline answers (velum/mesh.h) for clipping lattices and placing
 * conditions: inside, crossing, distance, normal, length, box. A uniform grid of buckets over
 * the boundary edges keeps each query local. */
#ifndef VELUM_MESH_SHAPE_H
#define VELUM_MESH_SHAPE_H

#include <stddef.h>
#include <stdint.h>

#include "velum/common.h"
#include "velum/mesh_msh.h"

struct vl_mesh_shape {
    struct vl_mesh m;      /* owned */
    size_t n_bnd;
    int32_t *bnd;          /* 2 node indices per boundary edge, in its cell's (counter-clockwise)
                              order, so the sheet lies to the left; owned */
    double *group_length;  /* m->n_groups lengths, m; owned */
    double *line_s;        /* per group line: the length of its group's chain before it, m (NAN
                              when its group is not one chain); owned */
    uint8_t *group_chain;  /* per group: 1 when its lines, as they run, are one open chain (no
                              branch, no second piece, not closed); owned */
    double length;         /* the whole boundary, m */
    double area;           /* sum of the cells' areas, m^2 */
    double lo[2], hi[2];   /* box of the nodes */
    double tol;            /* 1e-9 of the box's diagonal */
    struct vl_mesh_buckets {
        int gx, gy;      /* buckets along x and y */
        double cell;     /* bucket side, m */
        uint32_t *first; /* gx * gy + 1 offsets into item; owned */
        uint32_t *item;  /* edge indices; owned */
    } bb, gb;              /* buckets of the boundary edges (bnd) and of the group lines (m.edges) */
};

/* Builds the shape of mesh m, which must have passed vl_mesh_check. Takes m's arrays (m is
 * zeroed) and turns every group line to run as its cell's edge does; free the shape with
 * vl_mesh_shape_free (even on failure). */
int vl_mesh_shape_build(struct vl_mesh *m, struct vl_mesh_shape *s, struct vl_error *err);
void vl_mesh_shape_free(struct vl_mesh_shape *s); /* frees the arrays; s itself is the caller's */

/* Index of the group named name, or -1. */
int vl_mesh_shape_group(const struct vl_mesh_shape *s, const char *name);
/* Is (x, y) inside the sheet? The crossing rule over the boundary edges, half-open in y, so a
 * point on the boundary goes the same way for every edge that shares it. */
int vl_mesh_shape_inside(const struct vl_mesh_shape *s, double x, double y);
/* Does the segment a-b meet a boundary edge (touching included)? */
int vl_mesh_shape_crosses(const struct vl_mesh_shape *s, const double a[2], const double b[2]);
/* Distance from (x, y) to the nearest line of group g (-1: the nearest boundary edge), looking
 * no further than radius (HUGE_VAL when nothing is that near; radius HUGE_VAL looks everywhere).
 * *edge gets that line (an index into m.edges for a group, into bnd for -1; -1 when none). */
double vl_mesh_shape_distance(const struct vl_mesh_shape *s, int g, double x, double y,
                              double radius, long *edge);
/* The arc length along group g, one open chain (group_chain), from the chain's start (the
 * node where the boundary, run with the sheet on its left, enters the group) to the foot of
 * (x, y) on its nearest line, m; NAN when g is not one chain. */
double vl_mesh_shape_parameter(const struct vl_mesh_shape *s, int g, double x, double y);
/* Outward unit normal of line e of group g (-1: boundary edge e), as vl_mesh_shape_distance
 * names it. */
void vl_mesh_shape_normal(const struct vl_mesh_shape *s, int g, long e, double n[2]);

#endif
