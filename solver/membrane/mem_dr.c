/* SPDX-License-Identifier: MIT */
/* membrane/mem_dr.c: one dynamic relaxation at a load factor (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"

#include "mem_internal.h"
#include "mem_hybrid.h"
#include "mem_ncg.h"

/* a = M^-1 r at node i (tangent part over m, normal part over m_n). */
static inline void accel(const struct mem *M, size_t i, const double *r, double a[3])
{
    double m = M->ms.m[i];
    if (M->ms.mn == NULL) {
        a[0] = r[0] / m;
        a[1] = r[1] / m;
        a[2] = r[2] / m;
        return;
    }
    const double *n = M->ms.nrm + 3 * i;
    double rn = r[0] * n[0] + r[1] * n[1] + r[2] * n[2];
    double c = rn / M->ms.mn[i] - rn / m;
    a[0] = r[0] / m + c * n[0];
    a[1] = r[1] / m + c * n[1];
    a[2] = r[2] / m + c * n[2];
}

/* v . M v at node i. */
static inline double vmv(const struct mem *M, size_t i, const double *v)
{
    double vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (M->ms.mn == NULL)
        return M->ms.m[i] * vv;
    const double *n = M->ms.nrm + 3 * i;
    double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    return M->ms.m[i] * (vv - vn * vn) + M->ms.mn[i] * vn * vn;
}


/* --- dynamic relaxation at load factor M->st.t --- */

#define MASS_UPDATE 50        /* steps between mass updates */
#define MASS_UPDATE_DIRECTIONAL 10 /* ... with directional masses from a cold start (the
                                      geometric stiffness they follow grows as the sheet takes
                                      up its load) */
#define MASS_UPDATE_WARM 20   /* ... with directional masses that start warm (enum mn_start): the
                                 sheet already carries its tension, which changes slowly */
#define RESIDUAL_BLOWUP 1e3   /* residual growth over its minimum that counts as divergence (when also > 1) */
#define STRETCH_LIMIT 50.0    /* a principal stretch beyond this has no physical equilibrium */
#define COLLAPSE_J 1e-8       /* a taut sub-triangle with J below this has collapsed */
#define KE_GROWTH 10.0        /* kinetic-energy peak growth per reset ... */
#define KE_GROWTH_COUNT 6     /* ... this many resets in a row counts as divergence */
#define STALL_FACTOR 0.9      /* the residual minimum must improve by this factor ... */
#define STALL_WINDOW 50000    /* ... within this many steps, or the run has stalled */

/* Multigrid (FAS) corrections during a relaxation on a grid that has a coarse level (grid
 * sequencing): every FAS_EVERY steps, when DR gained less than a decade over those steps; the
 * coarse level relaxes to FAS_REDUCTION (mem_seq.c) of its starting residual. Without the "did
 * it pay" rule a correction that does not help keeps stopping DR's momentum (the wrinkled
 * annulus then takes several times more steps). The schedule's measurements:
 * docs/dev/membrane-history.md, "FAS correction schedule". */
#define FAS_EVERY 30
/* ... every FAS_EVERY_TAUT steps while every sub-triangle is taut: with no relaxed-energy kink
 * for the coarse grid to misplace, more frequent corrections pay on taut problems (and cost a
 * wrinkled one more, so it keeps FAS_EVERY). */
#define FAS_EVERY_TAUT 15

#define DR_GO (-1) /* what a step's parts return when the relaxation goes on */

static int all_finite(const double *a, size_t n, size_t *where)
{
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(a[i])) {
            *where = i;
            return 0;
        }
    }
    return 1;
}

/* Starts a relaxation at M->st.t from M->st.x: at rest, at the prescribed positions and
 * temperatures, with fresh masses. */
void mem_dr_begin(struct mem *M)
{
    struct dr_loop *L = &M->dr;
    const size_t n3 = 3 * M->N;
    memset(L, 0, sizeof *L);
    L->mass_every = M->ms.mn == NULL              ? MASS_UPDATE
                    : M->ms.mn_start == MN_COLD ? MASS_UPDATE_DIRECTIONAL
                                                : MASS_UPDATE_WARM;
    memset(M->st.v, 0, sizeof(double) * n3);
    mem_apply_bcs(M, M->st.t);
    mem_set_temperature(M, M->st.t);
    mem_residual(M, 1);
    mem_update_masses(M, 1);
    M->st.min_residual = M->st.residual;
    L->peak_prev = INFINITY;
    L->restart = 1;
    L->fas_every = FAS_EVERY;
    L->win_start = L->pre_cycle = INFINITY;
    L->improved_min = M->st.residual;
    mem_krylov_clear(M);
    if (M->st.snap != NULL)
        memcpy(M->st.snap, M->st.x, sizeof(double) * n3);
}

/* The tests at the top of every step: converged, or a reason to stop (M->st.why says which);
 * DR_GO otherwise. */
static int dr_stop(struct mem *M)
{
    const struct vl_solver *sv = &M->s->solver;
    struct mem_state *S = &M->st;
    if (!isfinite(S->residual)) {
        size_t w = 0;
        all_finite(S->r, 3 * M->N, &w);
        snprintf(S->why, sizeof S->why, "non-finite force at node %zu (step %ld, load factor %g)",
                 w / 3, S->steps, S->t);
        return DR_DIVERGED;
    }
    if (S->residual < sv->tolerance) {
        mem_maybe_sample(M);
        M->ms.mn_start = MN_WARM;
        return DR_CONVERGED;
    }
    if (S->steps >= sv->max_steps) {
        snprintf(S->why, sizeof S->why, "step limit %ld reached at load factor %g with relative residual %.3g",
                 sv->max_steps, S->t, S->residual);
        return DR_NOT_CONVERGED;
    }
    /* A cancel (a volatile read, every step) stops the fine level only: a coarse relaxation (the
     * grid sequencing's, or a multigrid correction's) runs to its end, so that the fine level's
     * next step, where the cancel is honoured and the checkpoint written, has exactly the state
     * an uninterrupted run has there. A correction cut short would be dropped and would turn
     * the corrections off for the rest of the relaxation: the resumed run would then differ. */
    if (*M->run->cancel && !M->sq.coarse)
        return DR_CANCELED;
    if ((S->steps & 15) == 0) {
        if (sv->timeout > 0 && vl_wall_seconds() - M->run->t_start > sv->timeout) {
            snprintf(S->why, sizeof S->why, "wall-time limit of %g s reached at step %ld (relative residual %.3g)",
                     sv->timeout, S->steps, S->residual);
            return DR_TIMEOUT;
        }
    }
    if (S->residual > RESIDUAL_BLOWUP * fmax(S->min_residual, sv->tolerance) && S->residual > 1) {
        snprintf(S->why, sizeof S->why, "residual blew up to %.3g (minimum %.3g) at step %ld, load factor %g",
                 S->residual, S->min_residual, S->steps, S->t);
        return DR_DIVERGED;
    }
    if (S->stats.max_stretch > STRETCH_LIMIT) {
        snprintf(S->why, sizeof S->why, "a principal stretch reached %.3g at step %ld, load factor %g: "
                 "no equilibrium (a load past a limit point?)", S->stats.max_stretch, S->steps, S->t);
        return DR_DIVERGED;
    }
    if (S->stats.min_taut_j < COLLAPSE_J) {
        snprintf(S->why, sizeof S->why, "a taut cell collapsed (J = %.3g) at step %ld", S->stats.min_taut_j,
                 S->steps);
        return DR_DIVERGED;
    }
    return DR_GO;
}

/* Underwood's damping coefficient c = 2 sqrt(u^T K u / u^T M u), K_ii from the change of the
 * residual over the last step, u the displacement since the relaxation began. */
static void dr_viscous_coefficient(struct mem *M)
{
    const struct mem_state *S = &M->st;
    const size_t n3 = 3 * M->N;
    double num = 0, den = 0;
    for (size_t k = 0; k < n3; k++) {
        if (S->v[k] == 0)
            continue;
        double kii = -(S->r[k] - S->rprev[k]) / S->v[k];
        double u = S->x[k] - S->snap[k];
        num += kii * u * u;
    }
    for (size_t i = 0; i < M->N; i++) {
        double u[3] = {S->x[3 * i] - S->snap[3 * i], S->x[3 * i + 1] - S->snap[3 * i + 1],
                       S->x[3 * i + 2] - S->snap[3 * i + 2]};
        den += vmv(M, i, u);
    }
    M->dr.c_visc = (den > 0 && num > 0) ? 2 * sqrt(num / den) : M->dr.c_visc;
    if (M->dr.c_visc > 1.9)
        M->dr.c_visc = 1.9;
}

/* The velocity update (dt = 1), kinetic or viscous damping; returns the kinetic energy. */
static double dr_velocity(struct mem *M, int kinetic)
{
    struct mem_state *S = &M->st;
    const struct dr_loop *L = &M->dr;
    double ke = 0;
    if (kinetic) {
        for (size_t i = 0; i < M->N; i++) {
            double a[3];
            double *vi = S->v + 3 * i;
            accel(M, i, S->r + 3 * i, a);
            for (int d = 0; d < 3; d++)
                vi[d] = L->restart ? 0.5 * a[d] : vi[d] + a[d];
            ke += vmv(M, i, vi);
        }
    } else {
        if (!L->restart)
            dr_viscous_coefficient(M);
        const double c = L->c_visc;
        for (size_t i = 0; i < M->N; i++) {
            double a[3];
            double *vi = S->v + 3 * i;
            accel(M, i, S->r + 3 * i, a);
            for (int d = 0; d < 3; d++)
                vi[d] = L->restart ? 0.5 * a[d] : ((2 - c) * vi[d] + 2 * a[d]) / (2 + c);
            ke += vmv(M, i, vi);
        }
        memcpy(S->rprev, S->r, sizeof(double) * 3 * M->N);
    }
    ke *= 0.5;
    return ke;
}

/* Barnes: the kinetic-energy peak has passed; move back to it and restart at rest (where a
 * wrinkled sheet may take a subspace step first: mem_krylov.c). */
static int dr_reset(struct mem *M)
{
    struct mem_state *S = &M->st;
    struct dr_loop *L = &M->dr;
    for (size_t i = 0; i < M->N; i++) {
        double a[3];
        accel(M, i, S->r + 3 * i, a);
        for (int d = 0; d < 3; d++)
            S->x[3 * i + (size_t)d] += -0.5 * S->v[3 * i + (size_t)d] + 0.5 * a[d];
    }
    mem_apply_bcs(M, S->t);
    S->resets++;
    L->growth = L->ke_prev > KE_GROWTH * L->peak_prev ? L->growth + 1 : 0;
    L->peak_prev = L->ke_prev;
    if (L->growth >= KE_GROWTH_COUNT) {
        snprintf(S->why, sizeof S->why, "kinetic-energy peaks grew %d resets in a row (step %ld)",
                 L->growth, S->steps);
        return DR_DIVERGED;
    }
    L->ke_prev = 0;
    L->restart = 1;
    memset(S->v, 0, sizeof(double) * 3 * M->N);
    mem_residual(M, 0);
    S->steps++;
    M->run->steps_total++;
    L->local++;
    /* at rest: on a wrinkled sheet, the subspace step over the relaxation's rest states */
    if (mem_krylov_rest(M) && S->residual < S->min_residual)
        S->min_residual = S->residual;
    mem_maybe_sample(M);
    return DR_GO;
}

/* The position update and the residual there; the stall test; the mass update when due. */
static int dr_move(struct mem *M, double ke)
{
    struct mem_state *S = &M->st;
    struct dr_loop *L = &M->dr;
    const size_t n3 = 3 * M->N;
    L->restart = 0;
    L->ke_prev = ke;
    for (size_t k = 0; k < n3; k++)
        S->x[k] += S->v[k];
    mem_apply_bcs(M, S->t);
    mem_residual(M, (L->local + 1) % L->mass_every == 0);
    if (S->residual < S->min_residual)
        S->min_residual = S->residual;
    S->steps++;
    M->run->steps_total++;
    L->local++;
    if (S->min_residual < STALL_FACTOR * L->improved_min) {
        L->improved_min = S->min_residual;
        L->improved_at = L->local;
    } else if (L->local - L->improved_at > STALL_WINDOW) {
        snprintf(S->why, sizeof S->why, "stalled: the relative residual has not fallen below %.3g "
                 "(x%.1f of its best) in %d steps (load factor %g; state chatter between taut and "
                 "wrinkled?)", S->min_residual, STALL_FACTOR, STALL_WINDOW, S->t);
        return DR_NOT_CONVERGED;
    }
    if (L->local % L->mass_every == 0)
        mem_update_masses(M, 0); /* the residual just evaluated refreshed the bounds */
    return DR_GO;
}

/* Every window steps: a coarse-grid correction when DR gained less than a decade over the
 * window (smooth error dominates); none from here on when the last one did not halve the best
 * residual a window later (unless the problem is smooth_taut: then mem_fas_cycle judges by the
 * potential). Returns 1 when M->st.x was corrected (the step ends there). */
static int dr_fas(struct mem *M)
{
    struct mem_state *S = &M->st;
    struct dr_loop *L = &M->dr;
    const long window = S->stats.states[1] == 0 && S->stats.states[2] == 0 ? FAS_EVERY_TAUT
                                                                           : FAS_EVERY;
    if (!(L->fas_every > 0 && M->sq.child != NULL && L->local - L->last_cycle >= window &&
          S->residual >= M->s->solver.tolerance))
        return 0;
    int paid = !L->cycled || mem_smooth_taut(M) || S->min_residual < 0.5 * L->pre_cycle;
    int slow = S->min_residual > 0.1 * L->win_start;
    L->last_cycle = L->local;
    L->win_start = S->min_residual;
    L->cycled = 0;
    if (!paid) {
        L->fas_every = 0;
        return 0;
    }
    if (!slow)
        return 0;
    L->pre_cycle = S->min_residual;
    if (mem_fas_cycle(M) != 0) {
        L->fas_every = 0; /* a coarse level failed, or (1) the correction did not lower the
                             potential and was undone: plain DR from here */
        return 0;
    }
    M->sq.corrections++;
    L->cycled = 1;
    L->restart = 1;
    L->ke_prev = 0;
    memset(S->v, 0, sizeof(double) * 3 * M->N);
    /* mem_fas_cycle evaluated the residual at the corrected state */
    mem_update_masses(M, 0);
    if (S->residual < S->min_residual)
        S->min_residual = S->residual;
    mem_maybe_sample(M);
    return 1;
}

/* A progress line: one step counter over every level (monotone); coarse levels of the grid
 * sequencing fill the first tenth of the bar. */
static void dr_progress(struct mem *M)
{
    const struct vl_scene *s = M->s;
    char msg[128];
    double done = log(fmax(M->st.residual, s->solver.tolerance)) / log(s->solver.tolerance);
    double fraction;
    if (M->sq.coarse && M->lv != NULL) {
        snprintf(msg, sizeof msg, "grid sequencing on %zu cells, relative residual %.2e",
                 M->g.n_cells, M->st.residual);
        fraction = 0.1 * fmin(1, fmax(0, done));
    } else if (M->sq.coarse) {
        snprintf(msg, sizeof msg, "grid sequencing %d x %d, relative residual %.2e",
                 s->geom.cells[0], s->geom.cells[1], M->st.residual);
        fraction = 0.1 * fmin(1, fmax(0, done));
    } else {
        snprintf(msg, sizeof msg, "load factor %.3g, relative residual %.2e", M->st.t, M->st.residual);
        fraction = M->st.t - 1.0 / s->solver.load_steps + done / s->solver.load_steps;
    }
    vl_run_progress(M->run, fmin(0.99, fmax(0, fraction)), M->run->steps_total, msg, 0);
}

enum dr_status mem_dr_loop(struct mem *M)
{
    const int kinetic = M->s->solver.damping == VL_DAMP_KINETIC;
    for (;;) {
        if (M->hook != NULL && M->hook(M, M->hook_ctx) != 0)
            return DR_FAILED;
        int st = dr_stop(M);
        if (st != DR_GO)
            return (enum dr_status)st;
        double ke = dr_velocity(M, kinetic);
        M->st.kinetic = ke;
        if (kinetic && !M->dr.restart && ke < M->dr.ke_prev) {
            st = dr_reset(M);
            if (st != DR_GO)
                return (enum dr_status)st;
            continue;
        }
        st = dr_move(M, ke);
        if (st != DR_GO)
            return (enum dr_status)st;
        if (dr_fas(M))
            continue;
        if (M->settle != NULL && M->settle(M, M->settle_ctx))
            return DR_NOT_CONVERGED;
        mem_maybe_sample(M);
        if ((M->st.steps & 255) == 0)
            dr_progress(M);
    }
}

enum dr_status mem_dr_solve(struct mem *M)
{
    mem_dr_begin(M);
    if (mem_ncg_applies(M)) /* solver.method "nonlinear_cg": DR, then the nonlinear CG */
        return mem_hybrid_solve(M);
    return mem_dr_loop(M);
}
