/* SPDX-License-Identifier: MIT */
/* membrane/mem_ncg.h: the nonlinear preconditioned conjugate gradient relaxation of a flat
 * structured sheet (solver.method "nonlinear_cg", docs/membrane.md). */
#ifndef VELUM_MEM_NCG_H
#define VELUM_MEM_NCG_H

#include "mem_internal.h"

/* Whether the method applies to M's relaxation at M->st.x: the scene asks for it, the grid is a
 * structured rectangle or annulus, the level carries no multigrid defect force, there is no
 * follower pressure, and the sheet and its residual lie in the plane. */
int mem_ncg_applies(const struct mem *M);

/* What a caller of mem_ncg_run may add (zeroed: nothing): after, called after every iteration
 * that did not converge (NULL: never), ends the relaxation there when it returns 1
 * (DR_NOT_CONVERGED, M->st.x at that iterate, its residual evaluated) and takes a new tangent
 * there and goes on when it returns MEM_NCG_RETANGENT (a new round, at most NCG_MAX_ROUNDS per
 * relaxation); why, the reason the hand-over's log line then gives. */
#define MEM_NCG_RETANGENT 2
struct mem_ncg_opts {
    int (*after)(struct mem *M, void *ctx);
    void *ctx;
    const char *why;
};

/* Relaxes M at M->st.t from M->st.x (the boundary conditions and temperature set, the residual
 * evaluated there) with the options o (NULL: none) until the relative residual is below the
 * tolerance: DR_CONVERGED; otherwise (a stall, a failed set-up, o->after, a cancel)
 * DR_NOT_CONVERGED with M->st.x at the last accepted iterate (never worse than the start) for
 * dynamic relaxation to finish, and one log line saying why. Every force evaluation counts as a
 * step (M->st.steps); what it did is added to M->nc. */
enum dr_status mem_ncg_run(struct mem *M, const struct mem_ncg_opts *o);

#endif
