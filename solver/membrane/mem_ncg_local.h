/* SPDX-License-Identifier: MIT */
/* membrane/mem_ncg_local.h: the nonlinear CG's tangent assembled cell by cell and updated where
 * sub-triangles switch state (mem_ncg.c). */
#ifndef VELUM_MEM_NCG_LOCAL_H
#define VELUM_MEM_NCG_LOCAL_H

#include "mem_internal.h"

/* The tangent's parts: each cell's 8 x 8 in-plane block and its sub-triangles' states where the
 * block was taken. */
struct ncg_local {
    uint8_t *state; /* n_cells x VL_MEM_QP */
    double *K;      /* n_cells x 64 */
    int32_t *pos;   /* N: grid node -> the stencil's node index */
    struct vl_mat_taut taut; /* the closed-form taut kernel (fast) */
    int fast;       /* isothermal single-layer neo-Hookean, entropic or SVK (forces.c's test) */
    long updates, cells; /* updates that changed the tangent, cells taken again */
};

/* The stencil A (36 per node on the na x nb grid, b periodic where per: mem_lmg.h's layout) of
 * K = -dr/dx at x: the sum of every cell's block, each by one-sided differences eps of its own
 * corner forces (the Green's-theorem gradient and the relaxed energy of its sub-triangles, as
 * forces.c evaluates them), symmetrised; rows and columns held[] (2 per node) left zero. id maps
 * the stencil's nodes to the grid's. x is perturbed and restored. VL_OK or VL_ENOMEM. */
int ncg_local_assemble(struct ncg_local *L, const struct mem *M, double *x, const int32_t *id,
                       int na, int nb, int per, const uint8_t *held, double eps, double *A);

/* The blocks of the cells where a sub-triangle's state at x differs from its block's, taken
 * again at x and swapped into A. Returns the number of cells taken again (0: A unchanged). */
long ncg_local_update(struct ncg_local *L, const struct mem *M, double *x, int na, int nb,
                      int per, const uint8_t *held, double eps, double *A);

void ncg_local_free(struct ncg_local *L);

#endif
