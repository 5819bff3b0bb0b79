/* SPDX-License-Identifier: MIT */
/* velum/membrane.h: the membrane solver (physics.md section 3): structured grids over rectangles,
 * disks and annuli, Green's-theorem forces on four crossed sub-triangles per cell, loads, and
 * dynamic relaxation.
 *
 * Each quadrilateral cell is split by its centroid into four triangles; on each triangle F is
 * exact by Green's theorem, F = (1/A) sum over edges of x (x) N ds, which for the triangle with
 * the centroid's position taken as the mean of the four corners gives F = sum_k x_k (x) g_k with
 * four "effective gradients" g_k per sub-triangle. The nodal force is the exact gradient of the
 * discrete energy, f_k = -sum_q A_q P_q g_kq, so dynamic relaxation minimises the discrete
 * relaxed energy, and the checkerboard (hourglass) mode that one-point quadrature misses is
 * resisted. */
#ifndef VELUM_MEMBRANE_H
#define VELUM_MEMBRANE_H

#include <stddef.h>
#include <stdint.h>

#include "velum/material.h"
#include "velum/mesh_msh.h"
#include "velum/scene.h"

#define VL_MEM_QP 4 /* sub-triangles (integration points) per cell */

/* Force evaluations run over cells in parallel (OpenMP) and then gather each node's sum from its
 * cells in a fixed order, so results are bitwise the same for any thread count. */

struct vl_mem_grid {
    size_t n_nodes, n_cells, n_segs;
    double *X;          /* n_nodes x 2 reference coordinates */
    int32_t *cells;     /* n_cells x 4 node indices, counterclockwise */
    double *cell_area;  /* n_cells reference areas */
    double *grad;       /* n_cells x VL_MEM_QP x 4 x 2 effective shape gradients */
    double *qp_area;    /* n_cells x VL_MEM_QP sub-triangle areas */
    double *qp_X;       /* n_cells x VL_MEM_QP x 2 sub-triangle centroids */
    double *node_area;  /* lumped (consistent) tributary area of each node */
    uint8_t *edge_mask; /* per node: bit (1 << vl_edge) for each edge the node lies on */
    int32_t *segs;      /* n_segs x 2 boundary segments, domain on the left (outward normal right) */
    uint8_t *seg_edge;  /* vl_edge of each segment */
    double h_min;       /* shortest cell edge */
    double size;        /* diameter of the sheet */
    /* node -> (cell, corner) incidence in CSR form: refs node_ref[node_ptr[i] .. node_ptr[i+1])
     * are 4 c + k for each cell c whose corner k is node i, in increasing order */
    int32_t *node_ptr, *node_ref;
    /* scratch for one force evaluation at a time: per-cell corner forces (n_cells x 4 x 3) and
     * energies; the gather through node_ref makes the sums independent of the thread count
     * (vl_mem_directional_rows keeps its sub-triangle normals in cell_force) */
    double *cell_force, *cell_energy;
    /* curved prescribed edges (vl_mem_grid_arcs; all NULL / 0 until it is called): a cell with
     * an edge on a circle with prescribed positions becomes a curved quadrilateral (its bilinear
     * map plus a blend onto the arc), and its four slots hold four quadrature points instead of
     * sub-triangles (grad, qp_area, qp_X): F = sum_k x_k (x) g_k + F0 with F0 = sum_e M_e G_e,
     * M_e the in-plane linear part of edge e's prescribed motion and G_e (2 x 2) the gradient of
     * the blend. cell_arc[c] is -1 or the slot of cell c in arc_F0 (n_cells); arc_F0 holds
     * VL_MEM_QP x 6 entries per slot (the columns f1, f2 of F0 at each point). Arc j lies on
     * segment arc_seg[j], edge arc_q[j] (corner q to q + 1) of cell arc_cell[j]; arc_w holds its
     * G at each point (VL_MEM_QP x 4, row-major), arc_M its current M (6, as
     * vl_mem_grid_arc_motion takes it), arc_next the next arc of the same cell (a ring). */
    size_t n_arcs, n_arc_slots;
    int32_t *cell_arc;
    double *arc_F0;
    int32_t *arc_seg, *arc_cell;
    uint8_t *arc_q;
    double *arc_w;
    double *arc_M;
    int32_t *arc_next;
    /* grids of meshes (vl_mem_grid_from_mesh; NULL on structured grids): the named segment of
     * each boundary segment, an index into the caller's names, -1 for none */
    int32_t *seg_name;
    /* 1 on grids of meshes (vl_mem_grid_bilinear): every cell is a bilinear quadrilateral whose
     * four slots hold the points of the curved cells' rule, not sub-triangles; 0 on the
     * structured grids (whose curved cells alone are bilinear, cell_arc) */
    int bilinear;
};

/* Builds the grid of the scene's geometry. Owns its arrays (vl_mem_grid_free). */
int vl_mem_grid_build(const struct vl_geometry *g, struct vl_mem_grid *grid,
                      struct vl_error *err);
void vl_mem_grid_free(struct vl_mem_grid *grid);

/* Exact geometry of curved edges with prescribed positions (docs/membrane.md, "Curved
 * prescribed edges"). For every boundary segment s with prescribed[s] != 0 that is a chord of a
 * circular edge (a disk's outer edge; an annulus's inner and outer edges), the cell on it becomes
 * a curved quadrilateral bounded by a parabola that holds the circular segment's area: its
 * bilinear field on the curved cell, integrated by a 4-point degree-3 rule in the cell's four
 * slots, with F0 from the edge's motion (vl_mem_grid_arc_motion; M = identity until then).
 * Affine motions give F = M at every point, the areas sum to the true area, a homogeneous stress
 * leaves no force on free nodes, and the force stays the energy's exact gradient. Nodal areas
 * (loads, masses) stay the polygon's: the segment's material is held by the edge. Call once,
 * after vl_mem_grid_build; rectangles and free edges are left alone. */
/* The bilinear shape functions N[4] of a cell's corners at its quadrature point q, on a grid
 * with bilinear cells (vl_mem_grid_bilinear; the points of the curved cells' rule). */
void vl_mem_grid_qp_shape(int q, double N[4]);
int vl_mem_grid_arcs(const struct vl_geometry *geo, const uint8_t *prescribed,
                     struct vl_mem_grid *grid, struct vl_error *err);
/* Sets the linear part M (3 x 2, column-major: M[0..2] = M e1, M[3..5] = M e2) of the prescribed
 * motion x = M X + b of arc j's edge, and F0 of its cell from the motions of all its arcs. */
void vl_mem_grid_arc_motion(struct vl_mem_grid *grid, size_t j, const double M[6]);

/* Grids of unstructured meshes (docs/membrane.md, "Meshes"): every cell of m a quadrilateral
 * (counter-clockwise, convex), with the same four crossed sub-triangles as the structured
 * grids, so every law, load and kernel runs on it unchanged. The boundary segments are the
 * cell edges on no other cell, the domain on their left; each takes the named segment of the
 * mesh line on it: seg_name[k] is the index i of names[i] equal to the line's group name (-1
 * when the line is in no group or its name is not listed; names NULL: the mesh's group index
 * itself). Every boundary node is on VL_EDGE_ALL. VL_EINVAL when m has triangles (split them
 * first: vl_mem_levels_build), VL_EINTERNAL on an inverted cell. Owns its arrays. */
int vl_mem_grid_from_mesh(const struct vl_mesh *m, const char *const *names, int n_names,
                          struct vl_mem_grid *g, struct vl_error *err);

/* A nested hierarchy of quadrilateral meshes for grid sequencing and multigrid on meshes: level
 * 0 the coarsest, each finer level its parent with every quadrilateral split into four (edge
 * midpoints and the centre); new nodes on a region's arcs are put on the arc. */
struct vl_mem_levels {
    int n;                /* levels */
    struct vl_mesh *mesh; /* n meshes, all quadrilaterals; owned */
    int32_t **parent;     /* parent[l], l >= 1: per node of level l the cell of level l - 1 that
                             holds it (parent[0] NULL); owned */
    double gmsh_seconds;  /* wall time of the gmsh run (vl_mem_levels_region), s */
    size_t msh_bytes;     /* size of the .msh gmsh wrote, bytes */
};

/* Builds n_split + 1 levels from base (borrowed; any triangles and quadrilaterals): level 0 is
 * base itself when it has only quadrilaterals, else base split once (triangles into three
 * quadrilaterals through the centroid and the edge midpoints, quadrilaterals into four). r
 * (may be NULL) names the mesh groups' curves: a new node on a line of a group named like an
 * arc of r is moved onto the arc. Free with vl_mem_levels_free (also after a failure). */
int vl_mem_levels_build(const struct vl_mesh *base, const struct vl_region *r, int n_split,
                        struct vl_mem_levels *lv, struct vl_error *err);
/* Meshes region r with gmsh so that the finest of the levels has cells of about `size` (the
 * region's refinements scaled alike): the coarsest level is gmsh's all-quadrilateral mesh at
 * size 2^L size, with L such that it keeps about 64 cells or more and its cells within half a
 * quarter turn of every arc (at most 5 splits), and the finer ones split from it. timeout:
 * seconds gmsh may take. dir: the folder for region.geo, region.msh and gmsh.log, which stay
 * there (NULL: a temporary folder, removed). */
int vl_mem_levels_region(const struct vl_region *r, double size, double timeout,
                         const char *dir, struct vl_mem_levels *lv, struct vl_error *err);
void vl_mem_levels_free(struct vl_mem_levels *lv);

/* Prolongation weights from level l - 1 (grid gc) to level l (grid gf), as
 * vl_mem_grid_prolong_weights: each fine node is interpolated bilinearly in its parent cell
 * (affine displacements carry over exactly, also on nodes moved onto arcs). */
void vl_mem_levels_prolong_weights(const struct vl_mem_levels *lv, int l,
                                   const struct vl_mem_grid *gf, const struct vl_mem_grid *gc,
                                   int32_t *idx, double *w);

/* Grid sequencing: 1 when the geometry's cells can be halved into a nested coarse grid (every
 * coarse node is a fine node). vl_mem_grid_prolong interpolates nodal displacements uc of the
 * coarse grid gc (cells / 2) to the fine grid gf: bilinearly in the coarse cell holding each fine
 * node, so affine displacements carry over exactly, on arcs too. */
int vl_mem_grid_can_coarsen(const struct vl_geometry *g);
void vl_mem_grid_prolong(const struct vl_geometry *fine, const struct vl_mem_grid *gf,
                         const struct vl_mem_grid *gc, const double *uc, double *uf);

/* The same prolongation as weights: fine node i takes sum_k w[4i+k] uc[idx[4i+k]]. Its transpose
 * restricts nodal forces to the coarse grid (multigrid cycles). */
void vl_mem_grid_prolong_weights(const struct vl_geometry *fine, const struct vl_mem_grid *gf,
                                 const struct vl_mem_grid *gc, int32_t *idx, double *w);

/* Deformation gradient columns of sub-triangle q of cell c at positions x (n_nodes x 3). */
void vl_mem_qp_F(const struct vl_mem_grid *g, size_t c, int q, const double *x, double f1[3],
                 double f2[3]);
/* One-point (cell-average) F of cell c: the area-weighted mean of its sub-triangles' F. */
void vl_mem_cell_F(const struct vl_mem_grid *g, size_t c, const double *x, double f1[3],
                   double f2[3]);

/* What one internal-force pass saw (for divergence detection and reports). */
struct vl_mem_stats {
    long states[3];     /* taut, wrinkled, slack sub-triangles */
    double max_stretch; /* largest principal stretch */
    double min_taut_j;  /* smallest areal stretch of a taut sub-triangle (collapse detection) */
};

/* Internal forces: subtracts dPi/dx from f (n_nodes x 3, accumulated) and returns the discrete
 * relaxed energy Pi_h = sum_q A_q W_r(F_q). theta_q is the temperature at each sub-triangle
 * (NULL: isothermal at the first layer's reference temperature).
 * wcache (n_cells*VL_MEM_QP) warm-starts natural-width solves; kq (same size, may be NULL)
 * receives the stiffness bound of each sub-triangle and kg (may be NULL) its geometric part (the
 * largest |eigenvalue| of S); stats (may be NULL) is filled. */
double vl_mem_internal_forces(const struct vl_mem_grid *g, const struct vl_mat_plan *plan,
                              const double *theta_q, const double *x, double *f, double *wcache,
                              double *kq, double *kg, struct vl_mem_stats *stats);

/* Internal forces and the follower pressure p (0: none) in one pass over the cells, the same as
 * vl_mem_internal_forces followed by vl_mem_pressure_forces (equal to rounding: one gather of
 * the summed corner forces). kq and kg both NULL skips the stiffness bounds (vl_mat_eval_force
 * with bound 0): DR asks for them only on steps that update its masses. */
double vl_mem_forces(const struct vl_mem_grid *g, const struct vl_mat_plan *plan,
                     const double *theta_q, const double *x, double pressure, double *f,
                     double *wcache, double *kq, double *kg, struct vl_mem_stats *stats);

/* Follower pressure p per current area: adds p * (area vector) shared over each sub-triangle's
 * vertices (the gradient of p times the enclosed volume). Returns nothing; f accumulated. */
void vl_mem_pressure_forces(const struct vl_mem_grid *g, double p, const double *x, double *f);

/* Gerschgorin row sums of the stiffness: rows[i] = sum_q k_q A_q |g_iq| sum_k |g_kq| sqrt(3). */
void vl_mem_gerschgorin(const struct vl_mem_grid *g, const double *kq, double *rows);

/* Directional Gerschgorin rows (docs/membrane.md, "Masses"). In each node's frame (the unit
 * normal n_i of the sheet there, and its tangent plane) the material tangent of a sub-triangle
 * acts only in that sub-triangle's tangent plane, and the geometric stiffness, S_q, in every
 * direction. So the rows of the normal direction are bounded by
 *   rows_n[i] = sum_q A_q |g_iq| sum_k |g_kq| sqrt(3) (kg_q + kq_q sin^2 theta_iq) + pressure,
 * theta_iq the angle between n_i and the sub-triangle's normal, while the tangent rows keep the
 * full bound (rows_t, as vl_mem_gerschgorin, plus pressure). The pressure load stiffness adds
 * |p| times the sub-triangles' current perimeters. normals (n_nodes x 3) receives n_i; a node
 * whose area vectors cancel (a fold) gets n = 0 and rows_n = rows_t. */
void vl_mem_directional_rows(const struct vl_mem_grid *g, const double *x, const double *kq,
                             const double *kg, double pressure, double *rows_t, double *rows_n,
                             double *normals);

#endif
