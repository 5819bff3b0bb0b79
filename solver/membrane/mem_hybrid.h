/* SPDX-License-Identifier: MIT */
/* membrane/mem_hybrid.h: solver.method "nonlinear_cg" on a level the nonlinear CG applies to
 * (mem_ncg_applies): dynamic relaxation until the sub-triangles' state counts settle, then the
 * nonlinear CG from there (docs/membrane.md). */
#ifndef VELUM_MEM_HYBRID_H
#define VELUM_MEM_HYBRID_H

#include "mem_internal.h"

/* Relaxes M at M->st.t from the start mem_dr_solve set (at rest, the residual evaluated): DR
 * until the state counts settle, the nonlinear CG from there, DR again where the CG stops
 * gaining. Returns what dynamic relaxation would (DR_CONVERGED, or DR's reason to stop). */
enum dr_status mem_hybrid_solve(struct mem *M);

#endif
