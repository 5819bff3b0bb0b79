/* SPDX-License-Identifier: MIT */
/* membrane/mem_seq.c: grid sequencing and multigrid (FAS) corrections on coarser levels (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"
#include "velum/output.h"

#include "mem_internal.h"

/* Grid sequencing through every load point: a chain of nested coarse problems (half the cells
 * each, down to about COARSE_MIN_CELLS) lives as long as the fine one and follows the same load
 * factors. At each load point the coarsest level relaxes first from its own previous state; each
 * finer level then starts from its previous state plus the prolonged increment of the level
 * below (at the first load point: from the prolonged coarse displacement itself), so DR on the
 * fine grid is left with the high-frequency part of the change, which it removes fast, instead
 * of the smooth part, which it removes slowest. Coarse levels solve to a tolerance no tighter
 * than COARSE_TOL: their own discretisation error is far larger. */
#define COARSE_TOL 1e-7
#define COARSE_MIN_CELLS 64

/* A multigrid correction (mem_fas_cycle) relaxes the coarse level to FAS_REDUCTION of its
 * starting residual. On a smooth problem (every sub-triangle taut, dead loads only:
 * mem_smooth_taut) the total potential says whether a correction paid: the coarse level relaxes
 * to FAS_REDUCTION_CONSERVATIVE of its starting residual, down to the fine level's own tolerance
 * (not COARSE_TOL: with the defect force the coarse problem's solution is the restricted fine
 * one, so solving it tightly is not wasted), and a correction that raises the potential by more
 * than its rounding is undone and ends the cycles. The residual test (best residual halved a
 * window later) misjudges such corrections: the prolonged change raises the fine residual (high
 * frequencies, which DR removes in a few dozen steps) while it removes most of the smooth error,
 * and with COARSE_TOL as the floor the coarse level would do nothing below a small fine residual
 * but still stop DR's momentum. With wrinkled or slack cells (the relaxed energy's kinks) and
 * under follower pressure the residual rule and FAS_REDUCTION stay, where the potential rule
 * costs more work. */
#define FAS_REDUCTION 0.1
#define FAS_REDUCTION_CONSERVATIVE 1e-3
#define POTENTIAL_ROUNDING 1e-12

/* The prolongation with C's weights (4 coarse nodes per fine node) and its transpose, both adding
 * to their output: xf (nf fine nodes) += P xc, and tc += P^T rf. */
static void prolong_add(const struct coarse *C, size_t nf, const double *xc, double *xf)
{
    for (size_t i = 0; i < nf; i++) {
        for (int k = 0; k < 4; k++) {
            size_t j = (size_t)C->pidx[4 * i + (size_t)k];
            double w = C->pw[4 * i + (size_t)k];
            for (int d = 0; d < 3; d++)
                xf[3 * i + (size_t)d] += w * xc[3 * j + (size_t)d];
        }
    }
}

static void restrict_add(const struct coarse *C, size_t nf, const double *rf, double *tc)
{
    for (size_t i = 0; i < nf; i++) {
        for (int k = 0; k < 4; k++) {
            size_t j = (size_t)C->pidx[4 * i + (size_t)k];
            double w = C->pw[4 * i + (size_t)k];
            for (int d = 0; d < 3; d++)
                tc[3 * j + (size_t)d] += w * rf[3 * i + (size_t)d];
        }
    }
}

void mem_coarse_free(struct coarse *C)
{
    if (C == NULL)
        return;
    mem_teardown(&C->m);
    free(C->xprev);
    free(C->xstart);
    free(C->pidx);
    free(C->inj);
    free(C->pw);
    free(C->tau);
    free(C->xc0);
    free(C->xf0);
    free(C);
}

/* The level below M, built on first use; NULL when M cannot be coarsened further (or on
 * allocation failure: sequencing is an acceleration, never required). */
struct coarse *mem_coarse_level(struct mem *M, int depth, struct vl_error *err)
{
    if (M->sq.child != NULL)
        return M->sq.child;
    /* the fine grid always takes a coarse level when it can; coarse levels only while the
     * next one keeps about COARSE_MIN_CELLS cells */
    if (M->lv != NULL ? M->level == 0 /* a region's meshes: the levels gmsh's mesh allows */
                      : (!vl_mem_grid_can_coarsen(&M->s->geom) ||
                         (depth > 0 && (depth > 8 || (long)M->s->geom.cells[0] * M->s->geom.cells[1] / 4 < COARSE_MIN_CELLS))))
        return NULL;
    struct coarse *C = vl_calloc(1, sizeof *C);
    if (C == NULL)
        return NULL;
    C->s = *M->s;
    C->s.geom.cells[0] /= 2;
    C->s.geom.cells[1] /= 2;
    C->s.reference = VL_REF_NONE;
    for (int b = 0; b < C->s.n_bcs; b++) /* a point takes the coarse grid's nearest node */
        C->s.bcs[b].tolerance = HUGE_VAL;
    for (int l = 0; l < C->s.n_loads; l++)
        C->s.loads[l].tolerance = HUGE_VAL;
    C->s.solver.tolerance = fmax(M->s->solver.tolerance, COARSE_TOL);
    C->m.s = &C->s;
    C->m.run = M->run;
    C->m.sq.coarse = 1;
    C->first = 1;
    mem_coarse_grid(M, C);
    if (mem_setup(&C->m, err) != VL_OK) {
        mem_coarse_free(C);
        return NULL;
    }
    C->xprev = vl_malloc_array(3 * C->m.N, sizeof *C->xprev);
    C->xstart = vl_malloc_array(3 * C->m.N, sizeof *C->xstart);
    C->pidx = vl_malloc_array(4 * M->N, sizeof *C->pidx);
    C->pw = vl_malloc_array(4 * M->N, sizeof *C->pw);
    C->inj = vl_malloc_array(C->m.N, sizeof *C->inj);
    C->tau = vl_malloc_array(3 * C->m.N, sizeof *C->tau);
    C->xc0 = vl_malloc_array(3 * C->m.N, sizeof *C->xc0);
    C->xf0 = vl_malloc_array(3 * M->N, sizeof *C->xf0);
    if (C->xprev == NULL || C->xstart == NULL || !C->pidx || !C->pw || !C->inj || !C->tau || !C->xc0 ||
        !C->xf0) {
        mem_coarse_free(C);
        return NULL;
    }
    mem_prolong_weights(M, C);
    for (size_t j = 0; j < C->m.N; j++)
        C->inj[j] = -1;
    for (size_t i = 0; i < M->N; i++) {
        for (int k = 0; k < 4; k++) {
            if (C->pw[4 * i + (size_t)k] > 1 - 1e-9) /* a fine node on a coarse node */
                C->inj[C->pidx[4 * i + (size_t)k]] = (int32_t)i;
        }
    }
    for (size_t j = 0; j < C->m.N; j++) {
        if (C->inj[j] < 0) { /* not nested after all: no cycles, sequencing only */
            free(C->inj);
            C->inj = NULL;
            break;
        }
    }
    M->sq.child = C;
    return C;
}

/* Whether M's problem is smooth at its current state, so that the defect-corrected coarse
 * problem of a FAS cycle approximates it well and its potential can be evaluated: every
 * sub-triangle taut at the last residual (no kinks of the relaxed energy) and only dead loads
 * (and, on a coarse level, the constant defect force), no follower pressure. */
int mem_smooth_taut(const struct mem *M)
{
    for (int l = 0; l < M->s->n_loads; l++) {
        if (M->s->loads[l].type == VL_LOAD_PRESSURE)
            return 0;
    }
    return M->st.stats.states[1] == 0 && M->st.stats.states[2] == 0;
}

/* The change of M's total potential (strain energy minus the dead loads' and the defect
 * force's work) from the state x_from, whose strain energy was w_from, to M->st.x, whose strain
 * energy the last mem_residual() left in M->st.strain_energy. */
static double potential_change(const struct mem *M, const double *x_from, double w_from)
{
    double d = M->st.strain_energy - w_from - mem_dead_work(M, x_from);
    if (M->sq.ftau != NULL) {
        for (size_t k = 0; k < 3 * M->N; k++)
            d -= M->sq.ftau[k] * (M->st.x[k] - x_from[k]);
    }
    return d;
}

/* One full-approximation-scheme (FAS) coarse-grid correction of M's current state: inject the
 * positions to the coarse grid, give it the defect force tau = R r_h(x_h) - r_2h(x_2h) (R the
 * transpose of the prolongation), relax it there to a tenth of its starting residual (recursively
 * with its own cycles) and add the prolonged change to M. DR removes smooth errors slowest; the
 * coarse grid removes them at a quarter of the cost per step and half the steps. Returns 0 when
 * M->st.x was corrected (and its residual evaluated there), -1 when the coarse level could not
 * (M->st.x untouched), 1 when the correction raised the potential under conservative loads and
 * was undone (M->st.x and its residual as before). */
int mem_fas_cycle(struct mem *M)
{
    struct coarse *C = M->sq.child;
    if (C == NULL || C->inj == NULL)
        return -1;
    struct mem *c = &C->m;
    const size_t nc3 = 3 * c->N;
    const int cons = mem_smooth_taut(M);
    const double w0 = M->st.strain_energy; /* at M->st.x: the caller just evaluated its residual */
    if (cons)
        memcpy(C->xf0, M->st.x, sizeof(double) * 3 * M->N);
    for (size_t j = 0; j < c->N; j++) {
        for (int d = 0; d < 3; d++)
            c->st.x[3 * j + (size_t)d] = M->st.x[3 * (size_t)C->inj[j] + (size_t)d];
    }
    memcpy(C->xc0, c->st.x, sizeof(double) * nc3);
    c->st.t = M->st.t;
    mem_set_temperature(c, c->st.t);
    c->sq.ftau = NULL;
    mem_residual(c, 0);
    for (size_t k = 0; k < nc3; k++)
        C->tau[k] = -c->st.r[k];
    restrict_add(C, M->N, M->st.r, C->tau); /* + R^T r_h */
    for (size_t j = 0; j < c->N; j++) {
        for (int d = 0; d < 3; d++) {
            if (mem_held(c, j, d))
                C->tau[3 * j + (size_t)d] = 0;
        }
    }
    c->sq.ftau = C->tau;
    mem_residual(c, 0);
    double keep = C->s.solver.tolerance;
    if (cons)
        C->s.solver.tolerance = fmax(FAS_REDUCTION_CONSERVATIVE * c->st.residual, M->s->solver.tolerance);
    else
        C->s.solver.tolerance = fmax(FAS_REDUCTION * c->st.residual, keep);
    long steps0 = c->st.steps, csteps0 = c->sq.coarse_steps;
    double cwork0 = c->sq.coarse_work;
    enum dr_status st = mem_dr_solve(c);
    C->s.solver.tolerance = keep;
    c->sq.ftau = NULL;
    M->sq.coarse_steps += (c->st.steps - steps0) + (c->sq.coarse_steps - csteps0);
    M->sq.coarse_work += (double)(c->st.steps - steps0) * (double)c->g.n_cells + (c->sq.coarse_work - cwork0);
    if (st != DR_CONVERGED)
        return -1;
    for (size_t k = 0; k < nc3; k++)
        C->xc0[k] = c->st.x[k] - C->xc0[k];
    prolong_add(C, M->N, C->xc0, M->st.x);
    mem_apply_bcs(M, M->st.t);
    mem_residual(M, 1);
    /* undone when the potential rose by more than its rounding (the sum of the cell energies
     * carries about 1e-16 of |W| per cell; near convergence the change is below it and says
     * nothing, so the correction is kept) */
    if (cons && !(potential_change(M, C->xf0, w0) <= POTENTIAL_ROUNDING * fabs(w0))) {
        memcpy(M->st.x, C->xf0, sizeof(double) * 3 * M->N);
        mem_residual(M, 1);
        return 1;
    }
    return 0;
}

/* Relaxes M's coarse chain at M->st.t and moves M->st.x to its sequenced start. Returns DR_CONVERGED
 * when M->st.x was set, DR_NOT_CONVERGED when M has no coarse level (M->st.x untouched), another
 * status when a coarse level failed (M->st.x untouched, the chain dropped; DR_CANCELED must be
 * honoured). */
enum dr_status mem_coarse_start(struct mem *M, int depth, int first, struct vl_error *err)
{
    struct coarse *C = mem_coarse_level(M, depth, err);
    if (C == NULL)
        return DR_NOT_CONVERGED;
    struct mem *c = &C->m;
    const size_t nc3 = 3 * c->N;
    c->st.t = M->st.t;
    memcpy(C->xprev, c->st.x, sizeof(double) * nc3);
    long steps0 = c->st.steps, csteps0 = c->sq.coarse_steps;
    double cwork0 = c->sq.coarse_work;
    enum dr_status st = mem_coarse_start(c, depth + 1, first, err);
    if (st == DR_CANCELED)
        return st;
    int extrapolate = st == DR_CONVERGED;
    if (extrapolate)
        memcpy(C->xstart, c->st.x, sizeof(double) * nc3);
    st = mem_dr_solve(c);
    M->sq.coarse_steps += (c->st.steps - steps0) + (c->sq.coarse_steps - csteps0);
    M->sq.coarse_work += (double)(c->st.steps - steps0) * (double)c->g.n_cells + (c->sq.coarse_work - cwork0);
    if (depth + 1 > M->sq.levels)
        M->sq.levels = depth + 1;
    if (c->sq.levels > M->sq.levels)
        M->sq.levels = c->sq.levels;
    if (st != DR_CONVERGED) {
        mem_coarse_free(C);
        M->sq.child = NULL;
        return st;
    }
    double *du = vl_malloc_array(nc3, sizeof *du), *uf = vl_malloc_array(3 * M->N, sizeof *uf);
    if (du == NULL || uf == NULL) {
        free(du);
        free(uf);
        return DR_NOT_CONVERGED;
    }
    /* the displacement to prolong: at the first load point the coarse displacement, later its
     * increment over the load step */
    for (size_t i = 0; i < c->N; i++) {
        for (int d = 0; d < 3; d++) {
            size_t k = 3 * i + (size_t)d;
            du[k] = c->st.x[k] - (first ? (d < 2 ? c->g.X[2 * i + (size_t)d] : 0) : C->xprev[k]);
            /* nested iteration with extrapolation: on nested grids u_h - u_2h ~ (u_2h - u_4h) / 4
             * (second order); this level started from u_4h prolonged, so adding a quarter of what
             * its solve changed removes most of the smooth discretisation difference that DR is
             * slowest to remove (the fine solve still converges to its own solution) */
            if (extrapolate)
                du[k] += 0.25 * (c->st.x[k] - C->xstart[k]);
        }
    }
    mem_prolong(M, C, du, uf);
    for (size_t i = 0; i < M->N; i++) {
        for (int d = 0; d < 3; d++) {
            size_t k = 3 * i + (size_t)d;
            M->st.x[k] = first ? (d < 2 ? M->g.X[2 * i + (size_t)d] : 0) + uf[k] : M->st.x[k] + uf[k];
        }
    }
    if (M->ms.mn != NULL && c->ms.mn != NULL && M->ms.mn_start == MN_COLD) {
        /* the coarse grid's converged m_n / m_t, interpolated (non-negative weights) */
        for (size_t j = 0; j < c->N; j++) {
            du[3 * j] = c->ms.mn[j] / c->ms.m[j];
            du[3 * j + 1] = du[3 * j + 2] = 0;
        }
        mem_prolong(M, C, du, uf);
        for (size_t i = 0; i < M->N; i++)
            M->ms.mn[i] = uf[3 * i];
        M->ms.mn_start = MN_RATIO;
    }
    free(du);
    free(uf);
    if (M->lv != NULL)
        vl_log_printf(M->run->log, "grid sequencing: mesh level %d (%zu cells) relaxed at load factor %g in %ld steps",
                      c->level, c->g.n_cells, c->st.t, c->st.steps - steps0);
    else if (first)
        vl_log_printf(M->run->log, "grid sequencing: %d x %d relaxed in %ld steps", C->s.geom.cells[0],
                      C->s.geom.cells[1], c->st.steps);
    else
        vl_log_printf(M->run->log, "grid sequencing: %d x %d relaxed at load factor %g in %ld steps",
                      C->s.geom.cells[0], C->s.geom.cells[1], c->st.t, c->st.steps - steps0);
    C->first = 0;
    return DR_CONVERGED;
}

