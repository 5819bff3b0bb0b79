/* SPDX-License-Identifier: MIT */
/* velum/peri_bending.h: bending of the peridynamic sheet by bond pairs (docs/bending.md).
 *
 * For every node i and every pair of opposite bonds i->j, i->k (xi_k = -xi_j on the lattice)
 * the pair stores the energy
 *     U_ijk = k_p (1 - cos psi) = k_p |a/|a| - b/|b||^2 / 2,   a = y_j - y_i,  b = y_i - y_k,
 * psi the bending angle between the two deformed bonds (0 when i, j, k are in line), with
 *     k_p = C A_i (A_j + A_k)/2 beta / |xi|,   C = 2 D / (dx^3 M4(m)),
 * M4(m) = sum over the lattice family of beta i^4 / r^3 (lattice units). C is the lattice
 * calibration: a cylindrical bend of radius R stores D / (2 R^2) per area at an interior node
 * (continuum limit C -> 8 D / (pi delta^3)); the model is Kirchhoff's plate at nu = 1/3, the
 * bond-based membrane's own Poisson ratio. In the manner of O'Grady and Foster's bond-pair
 * (non-ordinary state-based) beams and plates (Int. J. Solids Struct. 2014).
 *
 * Nothing here is allocated unless the material asks for bending: the plan holds a NULL
 * pointer and the force, energy and stiffness hooks return at once. */
#ifndef VELUM_PERI_BENDING_H
#define VELUM_PERI_BENDING_H

#include <stddef.h>
#include <stdint.h>

#include "velum/common.h"
#include "velum/peri.h"
#include "velum/scene.h"

/* The bending data of a plan (owned by the plan, freed by vl_peri_bend_free). Every array but
 * win has one entry per directed bond of the plan (same order as p->nbr). */
struct vl_peri_bend {
    double D;          /* bending modulus, N m */
    double C;          /* pair modulus 2 D / (dx^3 M4), N / m^2 */
    size_t pairs;      /* bond pairs (each counted once, at its centre node) */
    int32_t *partner;  /* bond index of i->k, the bond opposite to this bond i->j (X_k =
                        * 2 X_i - X_j), or -1; the pair is stored at its first bond (the one
                        * with partner[k] > k) */
    int32_t *far;      /* end role of bond n->m: the bond index of m->n when m also has the
                        * bond m->q opposite to it (the pair centred at m that n ends), else -1 */
    struct vl_peri_bend_clamp *clamp; /* clamped edges (vl_peri_bend_clamp_new); NULL without */
    size_t reach;      /* largest |m - n| over the bonds n->m */
    size_t window;     /* slots of one force window: the most bonds of the nodes within reach
                        * of one node (bonds of nodes n - reach .. n + reach) */
    double *win;       /* threads x window slots of 6 doubles (bending.c: each pair's forces,
                        * computed once a step, until every node that gathers them has) */
};

/* Clamped edges (boundary type "clamped", docs/bending.md "Boundaries"). The clamp line lies
 * `depth` inside the edge; the nodes between are held in place (as a fixed edge) and those
 * within reach of a weighted pair are ghosts: in the pairs their out-of-plane position is the
 * even image of the plate, w_g = sum_k c_gk w_k (the plate at the mirror point across the line,
 * a fixed linear map built at plan time), and the z force a pair puts on a ghost goes back to
 * the plate nodes through the transpose of that map, so the bending forces stay the gradient
 * of the bending energy. The nodes within half a spacing of the line are held at w = 0 (the
 * support). The pairs centred at a node count with the weight of the node's cell inside the
 * plate (1 inside, 1/2 on the line, 0 beyond), so the plate holds half the energy of the plate
 * and its mirror image together. */
struct vl_peri_bend_clamp {
    size_t ng;         /* ghost nodes */
    int32_t *ghost_of; /* per node: its ghost index, or -1 */
    int32_t *node;     /* per ghost: its node */
    size_t *moff;      /* ng + 1: ghost g's map entries are moff[g] .. moff[g + 1] - 1 */
    int32_t *msrc;     /* map entry: plate node k */
    double *mc;        /* map entry: coefficient c_gk */
    double *weight;    /* per node: weight of the pairs centred at it */
    double *kstab;     /* per node: stable-step stiffness with the weights and the map */
    double *gy;        /* ng x 3 scratch: the ghosts' positions in the pairs */
    double *gf;        /* ng scratch: the z force of the pairs on each ghost */
};

/* Bending modulus of a peridynamic material: bending_modulus when given, else
 * E h^3 / (12 (1 - nu^2)) at nu = 1/3, that is 3 E h^3 / 32. */
double vl_peri_bend_modulus(const struct vl_peri_material *m);

/* Lattice moments of an interior node at horizon factor m (partial areas included, lattice
 * units): *m4 = sum beta i^4 / r^3, *inv3 = sum beta / r^3. */
void vl_peri_bend_lattice_sums(double m, double *m4, double *inv3);

/* Builds the bond pairs of a plan whose bonds exist (after the families are made). On success
 * p->bend owns the new data and p->features has VL_PERI_BENDING. Fails with VL_ENOMEM, or
 * VL_ESPEC when there are too many bonds for 32-bit bond indices. */
int vl_peri_bend_new(struct vl_peri_plan *p, const struct vl_peri_material *m,
                     struct vl_error *err);
void vl_peri_bend_free(struct vl_peri_bend *b); /* NULL allowed */

/* Builds the clamped edges of a plan whose boundary conditions are set (p->bc_of): the scene's
 * boundary entries with `clamped` (held like fixed edges). Also holds the nodes that lie on a
 * clamp line. Returns VL_OK at once without bending or without clamped edges. Fails with
 * VL_ENOMEM, or VL_ESPEC when the plate is too small for the mirror images. The scratch arrays
 * make the force and energy calls of one plan non-reentrant (one run uses one plan). */
int vl_peri_bend_clamp_new(struct vl_peri_plan *p, const struct vl_scene *s,
                           struct vl_error *err);

/* Smallest depth a clamped edge needs (m): every pair with weight reaches ghosts only,
 * horizon + (1/2 + 1/sqrt 2) spacing. */
double vl_peri_bend_clamp_min_depth(double horizon, double spacing);

/* Default depth of clamped edge bc of scene s: the smallest distance >= the minimum at which
 * the lattice has a node row parallel to the edge (rectangles centre their rows, so the row
 * distances are o + k dx; disks and annuli: k dx), so the clamp line falls on a node row of a
 * straight edge. */
double vl_peri_bend_clamp_default_depth(const struct vl_scene *s, const struct vl_bc *bc);

/* The clamps of a region or mesh that need its geometry (the peridynamic validation adds the
 * problems, with the pointer of the condition): a mesh group that is neither one straight line
 * nor one circular arc, a clamp circle without radius, a region's clamped segment meeting a
 * neighbour at an interior angle outside 90 to 180 degrees. The mirror images themselves are
 * checked where the lattice is built (vl_peri_bend_clamp_new: an image outside the plate). */
void vl_peri_bend_clamp_check(const struct vl_scene *s, struct vl_problems *probs);

/* Adds the bending forces to st->f (accumulates; call after the bond kernel set f). A node's
 * force is gathered from the pairs it belongs to (as centre or as an end), so the node loop
 * runs in parallel without atomics. No-op when p->bend is NULL. */
void vl_peri_bend_forces(const struct vl_peri_plan *p, struct vl_peri_state *st);
/* vl_peri_bend_forces; energy not NULL: also the bending energy at these positions to *energy,
 * summed from the pairs as the forces evaluate them (bitwise vl_peri_bend_energy's value). Uses
 * st->work's chunk sums as scratch: call it after the bond kernel. */
void vl_peri_bend_forces_energy(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                double *energy);

/* Bending energy of the current state, joules (0 when p->bend is NULL). */
double vl_peri_bend_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st);

/* Gerschgorin stiffness of node i's bending pairs for the stable step (N/m), to be added to the
 * bond stiffness K_i in sqrt(2 m_i / K_i): sum over its centre pairs of 4 k_p/|xi|^2 and over
 * its end roles of 2 k_p/|xi|^2 (the small-angle Hessian k_p/|xi|^2 [1 -2 1]^T[1 -2 1]). 0 when
 * p->bend is NULL. */
double vl_peri_bend_node_stiffness(const struct vl_peri_plan *p, size_t i);

/* The same for an interior node, from the scene alone (validation): 4 C A^2 sum beta/|xi|^3.
 * 0 when the material has no bending. */
double vl_peri_bend_stiffness_estimate(const struct vl_scene *s);

/* Rolls the current positions onto a cylinder of curvature kappa (1/m) about an axis parallel
 * to y through the middle of the sheet (initial.curvature): a point at x - x_c = s goes to
 * x_c + sin(kappa s)/kappa, z = (1 - cos(kappa s))/kappa plus its old z along the rolled
 * normal. Arc lengths along x are kept. Prescribed nodes are left alone. */
void vl_peri_bend_roll(const struct vl_peri_plan *p, double kappa, double *y);

#endif
