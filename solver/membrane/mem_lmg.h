/* SPDX-License-Identifier: MIT */
/* membrane/mem_lmg.h: a line-smoothed geometric multigrid V-cycle for a 2 x 2-block nine-point
 * operator on a structured index grid (the preconditioner of mem_ncg.c).
 *
 * The grid has na x nb nodes, node (a, b) at index b na + a, two unknowns per node (2 k + e);
 * b may be periodic (an annulus' angle). The operator is a stencil: for node k and neighbour
 * s = 3 (db + 1) + (da + 1), the 2 x 2 block A[36 k + 4 s + 2 e + d] couples unknown e of node k
 * to unknown d of node (a + da, b + db); blocks to missing neighbours are ignored. Coarse levels
 * halve both indices where they can (full coarsening), with per-component bilinear prolongation
 * P and Galerkin operators P^T A P, down to at most LMG_COARSE_DOFS unknowns, which are solved
 * by a dense LU. The smoother is one zebra block-line Gauss-Seidel sweep along a (whole lines of
 * fixed b, solved exactly as block-tridiagonal systems), and along b as well where b is not
 * periodic (alternating lines), run backwards after the coarse correction (a symmetric V(1,1)).
 * Lines along a take out what a soft direction along a needs (the radial fibres of a wrinkled
 * annulus, stiff only along themselves), which no coarse grid holds. */
#ifndef VELUM_MEM_LMG_H
#define VELUM_MEM_LMG_H

#include <stddef.h>

#define LMG_MAX_LEVELS 16
#define LMG_COARSE_DOFS 400

struct lmg_level {
    int na, nb, per; /* nodes along a, along b; b periodic */
    size_t n;        /* na nb */
    double *A;       /* 36 n: the stencil */
    double *la, *lb; /* 4 n each: the inverted pivots of the line factorisations along a, b (lb
                        NULL where b is periodic) */
    double *x, *f, *g; /* 2 n each: the level's correction, right-hand side, scratch */
};

struct mem_lmg {
    int n_levels;
    struct lmg_level lv[LMG_MAX_LEVELS];
    double *lu; /* the coarsest level's dense LU (row-major), pivots in piv */
    int *piv;
    size_t nd; /* the coarsest level's unknowns */
};

/* Builds the hierarchy from the fine stencil A (36 na nb doubles, copied) into G, which holds
 * nothing (zeroed, or freed by mem_lmg_free). VL_OK, VL_ENOMEM, or VL_ENUMERIC when a line's
 * block-tridiagonal factorisation or the coarse LU meets a zero pivot; G is to be freed in
 * every case. */
int mem_lmg_build(struct mem_lmg *G, int na, int nb, int per, const double *A);
/* The fine level of a built G taken from the stencil A (its line factorisations, or the dense
 * LU of a one-level G), the coarse levels left as they are. Returns as mem_lmg_build. */
int mem_lmg_refresh_fine(struct mem_lmg *G, const double *A);
/* z = one V-cycle applied to r (2 n unknowns each, the fine level's). */
void mem_lmg_apply(struct mem_lmg *G, const double *r, double *z);
/* y = A x for a stencil A laid out as above on an na x nb grid (b periodic where per). */
void mem_lmg_stencil_matvec(int na, int nb, int per, const double *A, const double *x, double *y);
/* y = A x on the fine level. */
void mem_lmg_matvec(const struct mem_lmg *G, const double *x, double *y);
void mem_lmg_free(struct mem_lmg *G);

#endif
