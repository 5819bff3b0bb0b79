/* SPDX-License-Identifier: MIT */
/* velum/thermal.h: the steady temperature of the sheet from in-plane heat conduction, a heat
 * source, absorbed sunlight and radiation from both faces (temperature.type "conduction";
 * physics.md 3.3; docs/thermal.md).
 *
 * One-way coupling: the field is solved once on the reference sheet, before the mechanics, and
 * then drives every law's thermal stretch and the entropic modulus. The balance per reference
 * area is
 *
 *     - Div (kappa Grad T) + sigma (eps_f + eps_b) (T^4 - T_amb^4) = source + absorptivity S,
 *
 * kappa = sum_i k_i h_i (W/K) over the layers, with fixed-temperature or fixed-flux (insulated by
 * default) edges. It is discretised with the membrane's own cells: each quadrilateral is split
 * by its centroid into four linear triangles (the centroid value being the mean of the four
 * corners, exactly as the mechanics does for positions), so the conduction matrix is
 * K_ij = sum_q A_q kappa g_iq . g_jq with the grid's effective gradients g (symmetric, positive
 * semi-definite); sources and radiation are lumped on the nodal areas. The radiative term makes
 * the problem nonlinear: it is the minimiser of a convex energy and is solved by Newton with a
 * line search on that energy; each Newton system (SPD: K plus the diagonal 4 sigma eps T^3 A) is
 * solved by conjugate gradients preconditioned with an incomplete Cholesky factor IC(0).
 *
 * The peridynamic lattice gets its field from the same solver on the membrane grid built over the
 * same shape at the lattice spacing, interpolated linearly (in the sub-triangle holding each
 * lattice node) to the nodes. */
#ifndef VELUM_THERMAL_H
#define VELUM_THERMAL_H

#include <jansson.h>
#include <stddef.h>

#include "velum/common.h"
#include "velum/membrane.h"
#include "velum/problems.h"
#include "velum/scene.h"

#define VL_THERMAL_SIGMA 5.670374419e-8  /* Stefan-Boltzmann constant, W m^-2 K^-4 (CODATA 2018, exact) */
#define VL_THERMAL_MAX_NEWTON 100        /* Newton iterations before the solve gives up */
#define VL_THERMAL_CHECK_NODES (1L << 18) /* validation solves on at most this many nodes */
#define VL_THERMAL_MAX_NODES (1L << 22)   /* the peridynamic thermal grid's node ceiling */

/* What one solve did (for report.json "thermal"). */
struct vl_thermal_info {
    int converged;          /* 1: relative residual <= tolerance */
    int newton_iterations;
    long cg_iterations;     /* summed over the Newton iterations */
    double residual;        /* final relative residual: max nodal heat imbalance / heat-flow scale */
    double tolerance;
    double t_min, t_max;    /* kelvin, over the grid's nodes */
    double conductance;     /* kappa = sum k_i h_i, W/K */
    double absorbed;        /* W: (source + absorptivity S) x area */
    double emitted;         /* W: net radiation sigma eps (T^4 - T_amb^4) over the sheet */
    double edge_flux;       /* W: prescribed edge fluxes into the sheet */
    double edge_reaction;   /* W: heat entering through fixed-temperature edges */
    double balance;         /* relative energy balance error |in - out| / max(in, out) */
    size_t nodes, cells;    /* of the grid the field was solved on */
    int grid_cells[2];
    double seconds;
    char why[256];          /* when not converged */
};

/* Conductance kappa = sum_i k_i h_i of the scene's sheet (membrane layers or peridynamic
 * material), W/K. */
double vl_thermal_conductance(const struct vl_scene *s);

/* Solves the scene's conduction problem on grid g (built from the scene's geometry or one of the
 * same shape): T (g->n_nodes, caller-owned) receives the nodal temperatures, info (may be NULL)
 * what the solve did. Returns VL_OK when it converged, VL_ENUMERIC when it did not (T then holds
 * the last iterate and info->why says why), VL_ENOMEM. */
int vl_thermal_solve_grid(const struct vl_scene *s, const struct vl_mem_grid *g, double *T,
                          struct vl_thermal_info *info, struct vl_error *err);

/* Sub-triangle temperatures of grid g from nodal ones (linear in each sub-triangle, the centroid
 * value being the mean of the cell's corners): theta_q has n_cells * VL_MEM_QP entries, the value
 * at each sub-triangle's centroid; on a grid of bilinear cells (g->bilinear) the bilinear
 * interpolation at each quadrature point. */
void vl_thermal_qp_values(const struct vl_mem_grid *g, const double *T, double *theta_q);

/* The grid cells of a membrane-like grid of the scene's shape at spacing h (about one cell per
 * h in each direction), coarsened so the grid has at most max_nodes nodes. */
void vl_thermal_grid_cells(const struct vl_geometry *geo, double h, long max_nodes, int cells[2]);

/* Peridynamic: solves on the grid of the scene's shape at the lattice spacing (at most
 * VL_THERMAL_MAX_NODES nodes) and interpolates to the n points X (n x 2): T (n, caller-owned).
 * Return codes as vl_thermal_solve_grid. */
int vl_thermal_solve_points(const struct vl_scene *s, const double *X, size_t n, double *T,
                            struct vl_thermal_info *info, struct vl_error *err);

/* Peridynamic, every shape: the built-in ones as vl_thermal_solve_points; a region on gmsh's
 * mesh of it with cells of about the lattice spacing (thermal edge conditions on its named
 * segments), an imported mesh on its own cells split until they are about the spacing (on its
 * groups); info->grid_cells is then [cells, 1]. Return codes as vl_thermal_solve_grid, and
 * gmsh's (velum/mesh_gmsh.h). Not in velumd's spec library (it runs gmsh). */
int vl_thermal_solve_sheet(const struct vl_scene *s, const double *X, size_t n, double *T,
                           struct vl_thermal_info *info, struct vl_error *err);

/* Interpolates nodal values Tg of grid g to the n points X (linear in the sub-triangle holding
 * each point; a point outside every sub-triangle, as lattice nodes between a polygonal grid edge
 * and a curved boundary can be, takes the value of the nearest sub-triangle at the clamped
 * barycentric coordinates). Returns VL_OK or VL_ENOMEM. */
int vl_thermal_interpolate(const struct vl_mem_grid *g, const double *Tg, const double *X,
                           size_t n, double *T, struct vl_error *err);

/* Validation of a conduction scene (called by vl_scene_parse when everything else is clean):
 * edges of the shape, one condition per edge, a well-posed problem (radiation, or conduction
 * with a fixed-temperature edge), and the solved field itself (on the scene's grid, or a coarser
 * one of at most VL_THERMAL_CHECK_NODES nodes): converged, above 0 K, and (membrane) every
 * layer's thermal stretch within 0.2..5. */
void vl_thermal_validate(const struct vl_scene *s, struct vl_problems *probs);

/* report.json "thermal" object of a solve (new reference). */
json_t *vl_thermal_report(const struct vl_thermal_info *info);

#endif
