/* SPDX-License-Identifier: MIT */
/* membrane/mem_ncg.c: the nonlinear preconditioned conjugate gradient relaxation (mem_ncg.h).
 *
 * Dynamic relaxation on a wrinkled sheet needs a number of steps that grows with the grid: in
 * the wrinkled zone the relaxed energy is stiff only along the tension, so modes that turn the
 * tension fibres rigidly (u_theta = r g(theta) on a wrinkled annulus) are nearly free, and no
 * diagonal mass and no coarse grid sees them (docs/dev/membrane-history.md). Lines along the
 * fibres do: a multigrid cycle with block-line Gauss-Seidel smoothing along the structured
 * grid's first index (the annulus' radius; on a rectangle along both indices) and Galerkin
 * coarse levels (mem_lmg.c) preconditions the tangent in a bounded number of iterations.
 *
 * The tangent K = -dr/dx of the in-plane components is assembled at a round's start cell by
 * cell, each cell's block by one-sided differences of its own forces (mem_ncg_local.c), and
 * kept up to date as the iteration goes: after every iteration whose taut, wrinkled or slack
 * counts moved, the blocks of the cells whose sub-triangles switched state are taken again
 * (update_tangent; the rest of K is smooth in x), prescribed components as identity rows. Each
 * iteration takes the model's step along the search
 * direction p, a0 = (p . r) / (p . K p), corrects it by the secant of the true residual there
 * (a = a0 (p . r) / (p . r - p . r(x + a0 p))), refines it by regula falsi while p . r there is
 * above NCG_LINE_TOL of the start's (refine), and takes the Polak-Ribiere direction from the
 * preconditioned residual. Where the secant's step is within a factor 2 of the model's (the
 * tangent right along p to that share, as in the iteration's tail) it is taken with the chord's
 * residual, r + (a / a0) (r(x + a0 p) - r), without a force evaluation (chord_step): one to six
 * force evaluations per iteration. A round that stalls (the
 * residual not halved in NCG_STALL_WINDOW iterations) after gaining a decade takes a new tangent
 * where it stands. On a sheet without in-plane supports the search directions carry no mean
 * translation (build_preconditioner). */
#include "mem_ncg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mem_lmg.h"
#include "mem_ncg_local.h"
#include "velum/output.h"

#define NCG_EPS 1e-12       /* the difference step, in units of the sheet's diameter: small
                               enough that few sub-triangles switch state inside it (a column
                               that switches one is taken from the other side: mem_ncg_local.c),
                               large enough that rounding stays below 1e-3 of a column on a
                               512-cell side (the strain's increment eps / h against the
                               deformation gradient's rounding, sums of terms of order 1 / h) */
#define NCG_MAX_ITER 2000   /* iterations at most per relaxation */
#define NCG_STALL_WINDOW 40 /* a stall: the residual not halved over this many iterations */
#define NCG_MAX_ROUNDS 8    /* tangents at most per relaxation */
#define NCG_ROUND_GAIN 0.1  /* a round that stalls gets a new tangent if it gained this */
#define NCG_LINE_TOL 0.1    /* the line search ends at p . r below this of its start's */
#define NCG_LINE_MAX 4      /* refinements of the secant step at most */
#define NCG_STR_(x) #x
#define NCG_STR(x) NCG_STR_(x)
#define NCG_GAUGE_SHIFT 1e-4 /* a free sheet's preconditioner shift, of K's mean diagonal */
#define NCG_CHORD_BAND 0.5  /* a secant step within [a0 / 2, 2 a0] takes the chord's residual */
#define NCG_REBUILD 0.5     /* the whole hierarchy built again once more cells than this times
                               the square root of the number of sub-triangles were taken again
                               since its last build; until then its finest level only */

/* The structured grid's index map: node (a, b) of the multigrid's ordering (b na + a) is grid
 * node id[b na + a]. */
struct ncg {
    struct mem *M;
    int na, nb, per, free_sheet;
    size_t n;
    int32_t *id;
    uint8_t *held; /* 2 n: a prescribed in-plane component */
    double *A;                     /* 36 n: the tangent's stencil */
    double *r, *z, *p, *q, *t, *x0; /* 2 n each (x0: 3 N) */
    struct mem_lmg G;
    struct mem_ncg_opts o; /* the caller's (mem_ncg_run) */
    int ended;             /* o.after ended the relaxation */
    int retangent;         /* o.after asked for a new tangent where the round stands */
    long states[3]; /* the taut, wrinkled, slack counts before the last evaluation */
    int chord; /* M->st.x is an iterate whose residual (C->r) is the chord's, not evaluated */
    int chord_before; /* the iteration before took the chord's residual */
    const char *why; /* why the relaxation goes to DR (the log line of mem_ncg_run) */
    struct ncg_local L; /* the tangent's cell blocks and their states */
    long tan_counts[3]; /* the state counts where the tangent was last brought up to date */
    long retaken;       /* cells taken again since the hierarchy was last built */
};

int mem_ncg_applies(const struct mem *M)
{
    const struct vl_geometry *g = &M->s->geom;
    if (!M->s->solver.nonlinear_cg || M->sq.ftau != NULL || M->lv != NULL || M->g.cell_arc != NULL ||
        !(g->shape == VL_SHAPE_RECTANGLE || g->shape == VL_SHAPE_ANNULUS) || mem_pressure_now(M) != 0)
        return 0;
    if (g->shape == VL_SHAPE_ANNULUS && g->cells[1] < 8)
        return 0;
    for (size_t i = 0; i < M->N; i++)
        if (M->st.x[3 * i + 2] != 0 || M->st.r[3 * i + 2] != 0)
            return 0;
    return 1;
}

static void ncg_free(struct ncg *C)
{
    free(C->id);
    free(C->held);
    free(C->A);
    free(C->r);
    free(C->x0);
    mem_lmg_free(&C->G);
    ncg_local_free(&C->L);
}

/* The index map, the prescribed components and the work arrays. */
static int ncg_init(struct ncg *C, struct mem *M)
{
    const struct vl_geometry *g = &M->s->geom;
    memset(C, 0, sizeof *C);
    C->M = M;
    const int ann = g->shape == VL_SHAPE_ANNULUS;
    C->na = g->cells[0] + 1;
    C->nb = ann ? g->cells[1] : g->cells[1] + 1;
    C->per = ann;
    C->n = (size_t)C->na * (size_t)C->nb;
    C->why = "set-up failed: the grid is not the structured grid it names";
    if (C->n != M->N)
        return VL_EINTERNAL;
    C->why = "set-up failed: out of memory for its arrays";
    C->id = vl_malloc_array(C->n, sizeof *C->id);
    C->held = vl_calloc(2 * C->n, 1);
    C->A = vl_malloc_array(36 * C->n, sizeof *C->A);
    C->r = vl_malloc_array(10 * C->n, sizeof *C->r);
    C->x0 = vl_malloc_array(3 * C->n, sizeof *C->x0);
    if (C->id == NULL || C->held == NULL || C->A == NULL || C->r == NULL || C->x0 == NULL)
        return VL_ENOMEM;
    C->z = C->r + 2 * C->n;
    C->p = C->r + 4 * C->n;
    C->q = C->r + 6 * C->n;
    C->t = C->r + 8 * C->n;
    C->free_sheet = 1;
    for (int b = 0; b < C->nb; b++) {
        for (int a = 0; a < C->na; a++) {
            size_t k = (size_t)b * C->na + a;
            C->id[k] = ann ? (int32_t)(a * C->nb + b) : (int32_t)k; /* grid.c's numbering */
            for (int e = 0; e < 2; e++) {
                C->held[2 * k + e] = M->ld.bc_of[C->id[k]] >= 0 && mem_held(M, (size_t)C->id[k], e);
                if (C->held[2 * k + e])
                    C->free_sheet = 0;
            }
        }
    }
    C->why = NULL;
    return VL_OK;
}

/* The in-plane components of M->st.r into r (the multigrid's order). */
static void gather(const struct ncg *C, double *r)
{
    for (size_t k = 0; k < C->n; k++) {
        r[2 * k] = C->M->st.r[3 * (size_t)C->id[k]];
        r[2 * k + 1] = C->M->st.r[3 * (size_t)C->id[k] + 1];
    }
}

/* The residual at M->st.x (one step), gathered into r. */
static void evaluate(struct ncg *C, double *r)
{
    struct mem *M = C->M;
    double t0 = vl_cpu_seconds();
    memcpy(C->states, M->st.stats.states, sizeof C->states);
    mem_residual(M, 0);
    M->st.steps++;
    M->nc.evaluations++;
    gather(C, r);
    M->nc.eval_cpu += vl_cpu_seconds() - t0;
}

/* M->st.x = base + alpha p on the in-plane components. */
static void move(struct ncg *C, const double *base, double alpha, const double *p)
{
    double *x = C->M->st.x;
    memcpy(x, base, 3 * C->n * sizeof *x);
    for (size_t k = 0; k < C->n; k++) {
        x[3 * (size_t)C->id[k]] += alpha * p[2 * k];
        x[3 * (size_t)C->id[k] + 1] += alpha * p[2 * k + 1];
    }
}

/* Row e of node k of the stencil A an identity row (a prescribed component). */
static void identity_row(double *A, size_t k, int e)
{
    for (int s = 0; s < 9; s++)
        A[36 * k + 4 * (size_t)s + 2 * (size_t)e] = A[36 * k + 4 * (size_t)s + 2 * (size_t)e + 1] = 0;
    A[36 * k + 16 + 3 * (size_t)e] = 1;
}

/* K's stencil at M->st.x, cell by cell (mem_ncg_local.c), prescribed components as identity
 * rows. Its CPU time counts with the preconditioner's. VL_OK or VL_ENOMEM. */
static int take_tangent(struct ncg *C)
{
    struct mem *M = C->M;
    double t0 = vl_cpu_seconds();
    int rc = ncg_local_assemble(&C->L, M, M->st.x, C->id, C->na, C->nb, C->per, C->held,
                                NCG_EPS * M->g.size, C->A);
    for (size_t k = 0; rc == VL_OK && k < C->n; k++)
        for (int e = 0; e < 2; e++)
            if (C->held[2 * k + (size_t)e])
                identity_row(C->A, k, e);
    memcpy(C->tan_counts, M->st.stats.states, sizeof C->tan_counts);
    C->retaken = 0;
    M->nc.prec_cpu += vl_cpu_seconds() - t0;
    return rc;
}

/* y = K x over the stencil. */
static void matvec(const struct ncg *C, const double *x, double *y)
{
    mem_lmg_stencil_matvec(C->na, C->nb, C->per, C->A, x, y);
}

/* The preconditioner's hierarchy from K (fine: its finest level only, the coarse ones kept),
 * on a sheet without in-plane supports K + s I with s NCG_GAUGE_SHIFT of K's mean diagonal (a
 * copy: K itself stays the tangent for the step lengths). Such a sheet's tangent is singular
 * along the in-plane translations (the loads balance, so the residuals sum to zero); the shift
 * makes the coarsest level's LU regular, and precondition takes the mean translation out of
 * each cycle's result. (Holding one node instead, as before, leaves that node's residual equal
 * to minus the sum of all the others', which the iteration does not see: it held the tail of
 * the iteration at the finer grids.) */
static int build_preconditioner(struct ncg *C, int fine)
{
    double *P = vl_malloc_array(36 * C->n, sizeof *P);
    if (P == NULL)
        return VL_ENOMEM;
    memcpy(P, C->A, 36 * C->n * sizeof *P);
    if (C->free_sheet) {
        double d = 0;
        for (size_t k = 0; k < C->n; k++)
            d += fabs(C->A[36 * k + 16]) + fabs(C->A[36 * k + 19]);
        d *= NCG_GAUGE_SHIFT / (2.0 * (double)C->n);
        for (size_t k = 0; k < C->n; k++) {
            P[36 * k + 16] += d;
            P[36 * k + 19] += d;
        }
    }
    int rc;
    if (fine) {
        rc = mem_lmg_refresh_fine(&C->G, P);
    } else {
        mem_lmg_free(&C->G); /* the last round's */
        rc = mem_lmg_build(&C->G, C->na, C->nb, C->per, P);
    }
    free(P);
    return rc;
}

/* The tangent brought up to date at M->st.x where the last evaluation's state counts moved since
 * the last time: the blocks of the cells whose sub-triangles switched state taken again, and the
 * preconditioner's finest level from the new K, the whole hierarchy once NCG_REBUILD sqrt(Q)
 * cells were taken again since it was built (a coarse level that misses a few switched cells
 * only slows the cycle a little; refreshing every level on every change cost more than it
 * gained: docs/dev/membrane-history.md, eighth round). Its CPU time counts with the
 * preconditioner's. Returns 1 when K changed, 0 when not, -1 when the hierarchy failed. */
static int update_tangent(struct ncg *C)
{
    struct mem *M = C->M;
    if (memcmp(M->st.stats.states, C->tan_counts, sizeof C->tan_counts) == 0)
        return 0;
    double t0 = vl_cpu_seconds();
    memcpy(C->tan_counts, M->st.stats.states, sizeof C->tan_counts);
    long n = ncg_local_update(&C->L, M, M->st.x, C->na, C->nb, C->per, C->held, NCG_EPS * M->g.size, C->A);
    int rc = VL_OK;
    if (n > 0) {
        C->retaken += n;
        const int fine = (double)C->retaken < NCG_REBUILD * sqrt((double)M->Q);
        if (!fine)
            C->retaken = 0;
        rc = build_preconditioner(C, fine);
    }
    M->nc.prec_cpu += vl_cpu_seconds() - t0;
    if (rc != VL_OK) {
        C->why = rc == VL_ENOMEM ? "set-up failed: out of memory for the multigrid hierarchy"
                                 : "set-up failed: a zero pivot in the multigrid hierarchy's factorisations";
        return -1;
    }
    return n > 0;
}

static double dot(const double *a, const double *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

/* z = the preconditioned residual r: one V-cycle, prescribed components zero, on a sheet
 * without in-plane supports without mean translation. */
static void precondition(struct ncg *C, const double *r, double *z)
{
    double t0 = vl_cpu_seconds();
    mem_lmg_apply(&C->G, r, z);
    for (size_t i = 0; i < 2 * C->n; i++)
        if (C->held[i])
            z[i] = 0;
    if (C->free_sheet) { /* no translation: the tangent's null space */
        double m0 = 0, m1 = 0;
        for (size_t k = 0; k < C->n; k++)
            m0 += z[2 * k], m1 += z[2 * k + 1];
        m0 /= (double)C->n, m1 /= (double)C->n;
        for (size_t k = 0; k < C->n; k++)
            z[2 * k] -= m0, z[2 * k + 1] -= m1;
    }
    C->M->nc.cycles++;
    C->M->nc.prec_cpu += vl_cpu_seconds() - t0;
}

/* The step along p refined while the directional residual at the step, p . r(x0 + a p), is
 * above NCG_LINE_TOL of the start's (pr): regula falsi (Illinois) on the bracket [a, hi] where
 * p . r changes sign. The energy along p is convex and, where sub-triangles turn from wrinkled
 * to taut beyond the model's step, soft first and stiff later, so the chord's root a falls
 * short of the minimum and the secant alone takes too short a step. hi = a0, the model's step,
 * with prh = p . r(x0 + a0 p); where a0 falls short too (prh > 0) the secant extrapolates.
 * M->st.x and C->t end at the last step. Returns -1 when a residual is not finite. */
static int refine(struct ncg *C, double pr, double hi, double prh, double a)
{
    const size_t n2 = 2 * C->n;
    double lo = 0, prl = pr, pra = dot(C->p, C->t, n2);
    int side = 0;
    for (int k = 0; k < NCG_LINE_MAX && fabs(pra) > NCG_LINE_TOL * pr &&
                    C->M->st.residual >= C->M->s->solver.tolerance; k++) {
        if (pra > 0) { /* the minimum beyond a */
            lo = a, prl = pra;
            if (side == 1)
                prh *= 0.5;
            side = 1;
        } else {
            hi = a, prh = pra;
            if (side == -1)
                prl *= 0.5;
            side = -1;
        }
        if (!(prl > prh)) /* p . r not falling along p: no secant */
            break;
        a = lo + (hi - lo) * prl / (prl - prh);
        move(C, C->x0, a, C->p);
        evaluate(C, C->t);
        if (!isfinite(C->M->st.residual))
            return -1;
        pra = dot(C->p, C->t, n2);
    }
    return 0;
}

/* The secant step a = w a0 taken without a force evaluation: the residual there is the chord's,
 * r + w (r(x0 + a0 p) - r) (C->t; exact where r is linear along p), its norm M->st.residual
 * (mem_state.c's: the largest component over the force scale of the last evaluation). The chord
 * differs from r(x0 + a p) by what r bends between 0 and a0, which the next trial evaluation
 * (a true residual) feeds back; an answer is only taken on an evaluated residual: where the
 * chord's is below the tolerance, r is evaluated there. Returns as step does. */
static int chord_step(struct ncg *C, double a, double w)
{
    struct mem *M = C->M;
    double rmax = 0;
    for (size_t i = 0; i < 2 * C->n; i++) {
        C->t[i] = C->r[i] + w * (C->t[i] - C->r[i]);
        if (fabs(C->t[i]) > rmax)
            rmax = fabs(C->t[i]);
    }
    move(C, C->x0, a, C->p);
    M->st.residual = rmax / M->st.fscale;
    C->chord = 1;
    if (M->st.residual < M->s->solver.tolerance) {
        evaluate(C, C->t);
        C->chord = 0;
        if (!isfinite(M->st.residual))
            return -1;
        if (M->st.residual < M->s->solver.tolerance)
            return 1;
    }
    return 0;
}

/* The step along p from C->x0 where the trial point's residual r(x0 + a0 p) is in C->t and its
 * directional part p . r there is prh: the secant's root a, taken with the chord's residual
 * where a is within NCG_CHORD_BAND of a0 (the tangent right along p to that share) and the trial
 * point's taut, wrinkled and slack counts are those of the evaluation before it (the relaxed
 * energy is smooth within a state map, so r is near linear along p where no sub-triangle
 * switches: the iteration's tail on the annulus; where wrinkles still form, as on the corner
 * square, the counts move and the step is evaluated); otherwise evaluated there and refined.
 * M->st.x and C->t end at the step. Returns as step. */
static int line_step(struct ncg *C, double pr, double a0, double prh)
{
    struct mem *M = C->M;
    const double den = pr - prh;
    const double a = den > 0 ? a0 * pr / den : a0;
    if (den > 0 && a > NCG_CHORD_BAND * a0 && a < a0 / NCG_CHORD_BAND &&
        memcmp(M->st.stats.states, C->states, sizeof C->states) == 0)
        return chord_step(C, a, a / a0);
    C->chord = 0;
    move(C, C->x0, a, C->p);
    evaluate(C, C->t);
    if (!isfinite(M->st.residual))
        return -1;
    if (den > 0 && refine(C, pr, a0, prh, a) < 0)
        return -1;
    return M->st.residual < M->s->solver.tolerance;
}

/* One iteration from M->st.x = C->x0 (residual r, preconditioned z, direction p): the secant
 * step along p, then r, z, p the next ones. Returns 1 when the residual is below the tolerance
 * (at the trial point or the new iterate), 0 to go on, -1 when p is no descent direction even
 * after a restart or a residual is not finite. */
static int step(struct ncg *C, double *rz)
{
    struct mem *M = C->M;
    const size_t n2 = 2 * C->n;
    const double tol = M->s->solver.tolerance;
    double pr = dot(C->p, C->r, n2);
    matvec(C, C->p, C->q);
    double pkp = dot(C->p, C->q, n2);
    for (int restart = 0; !(pkp > 0 && isfinite(pr)); restart++) {
        /* (the line search goes either way along p: a0 < 0 where p . r < 0) without positive
         * curvature along p, restart along the preconditioned residual, then along the
         * Jacobi-scaled residual */
        if (restart == 2) {
            C->why = "no direction of positive curvature, even after two restarts";
            return -1;
        }
        for (size_t i = 0; i < n2; i++)
            C->p[i] = restart == 0 ? C->z[i] : C->r[i] / fabs(C->A[36 * (i / 2) + 16 + 3 * (i % 2)]);
        pr = dot(C->p, C->r, n2);
        matvec(C, C->p, C->q);
        pkp = dot(C->p, C->q, n2);
    }
    const double a0 = pr / pkp;
    memcpy(C->x0, M->st.x, 3 * C->n * sizeof *C->x0);
    move(C, C->x0, a0, C->p);
    evaluate(C, C->t);
    C->chord = 0;
    if (!isfinite(M->st.residual))
        return -1;
    if (M->st.residual < tol)
        return 1;
    int rc = line_step(C, pr, a0, dot(C->p, C->t, n2));
    if (rc < 0)
        return -1;
    M->nc.iterations++;
    if (rc == 1)
        return 1;
    if (update_tangent(C) < 0)
        return -1;
    precondition(C, C->t, C->q);
    double beta = (dot(C->q, C->t, n2) - dot(C->q, C->r, n2)) / *rz;
    /* the first chord step after evaluated ones: the state map has settled, and the directions
     * built while sub-triangles switched are conjugate for an operator that no longer holds,
     * so the iteration restarts along the preconditioned residual */
    if (!(beta > 0) || (C->chord && !C->chord_before))
        beta = 0;
    C->chord_before = C->chord;
    memcpy(C->r, C->t, n2 * sizeof *C->r);
    memcpy(C->z, C->q, n2 * sizeof *C->z);
    *rz = dot(C->r, C->z, n2);
    for (size_t i = 0; i < n2; i++)
        C->p[i] = C->z[i] + beta * C->p[i];
    return 0;
}

/* The iterations from M->st.x (residual in C->r) until the tolerance, a stall, a failure or a
 * cancel; M->st.x ends at the last iterate, or back at xs (the start) when that is worse. */
static enum dr_status iterate(struct ncg *C, const double *xs, double res_start)
{
    struct mem *M = C->M;
    double hist[NCG_STALL_WINDOW];
    precondition(C, C->r, C->z);
    memcpy(C->p, C->z, 2 * C->n * sizeof *C->p);
    double rz = dot(C->r, C->z, 2 * C->n);
    int rc = 0;
    C->chord_before = 0;
    C->why = "the iteration limit of " NCG_STR(NCG_MAX_ITER) " iterations";
    for (long it = 0; rc == 0 && it < NCG_MAX_ITER; it++) {
        if (*M->run->cancel) {
            C->why = "cancelled";
            break;
        }
        if (it >= NCG_STALL_WINDOW && !(M->st.residual < 0.5 * hist[it % NCG_STALL_WINDOW])) {
            C->why = "a stall: the residual not halved in " NCG_STR(NCG_STALL_WINDOW) " iterations";
            break;
        }
        hist[it % NCG_STALL_WINDOW] = M->st.residual;
        C->why = NULL;
        rc = step(C, &rz);
        if (rc == -1 && C->why == NULL)
            C->why = "a residual not finite";
        const int after = rc == 0 && C->o.after != NULL ? C->o.after(M, C->o.ctx) : 0;
        if (after == MEM_NCG_RETANGENT) {
            C->why = "slow progress after " NCG_STR(NCG_MAX_ROUNDS) " tangents";
            C->retangent = 1;
            break;
        }
        if (after) {
            C->why = C->o.why != NULL ? C->o.why : "the caller's progress test";
            C->ended = 1;
            break;
        }
    }
    if (rc == 1)
        return DR_CONVERGED;
    if (C->chord) { /* the last iterate's own residual, for the comparison and the caller */
        evaluate(C, C->r);
        C->chord = 0;
    }
    if (!(M->st.residual <= res_start)) {
        memcpy(M->st.x, xs, 3 * C->n * sizeof *xs);
        mem_residual(M, 0);
    }
    return DR_NOT_CONVERGED;
}

/* One round: the tangent at M->st.x (its residual in C->r), its hierarchy, the iterations. */
static enum dr_status round_(struct ncg *C, const double *xs, double res_start)
{
    struct mem *M = C->M;
    if (take_tangent(C) != VL_OK) {
        C->why = "set-up failed: out of memory for its arrays";
        return DR_FAILED;
    }
    double t0 = vl_cpu_seconds();
    int rc = build_preconditioner(C, 0);
    M->nc.prec_cpu += vl_cpu_seconds() - t0;
    M->nc.assemblies++;
    if (rc == VL_OK)
        return iterate(C, xs, res_start);
    C->why = rc == VL_ENOMEM     ? "set-up failed: out of memory for the multigrid hierarchy"
             : rc == VL_ENUMERIC ? "set-up failed: a zero pivot in the multigrid hierarchy's factorisations"
                                 : "set-up failed: the multigrid hierarchy";
    return DR_FAILED;
}

/* The log line of a relaxation left to dynamic relaxation: the grid, how far it came, and why. */
static void log_hand_over(const struct mem *M, long iterations, const char *why)
{
    vl_log_printf(M->run->log,
                  "nonlinear CG: %d x %d grid handed over to dynamic relaxation after %ld iterations at relative residual %.3e (%s)",
                  M->s->geom.cells[0], M->s->geom.cells[1], iterations, M->st.residual, why);
}

enum dr_status mem_ncg_run(struct mem *M, const struct mem_ncg_opts *o)
{
    struct ncg C;
    memset(&C, 0, sizeof C);
    enum dr_status st = DR_NOT_CONVERGED;
    const long it0 = M->nc.iterations;
    double *xs = vl_malloc_array(3 * M->N, sizeof *xs);
    if (xs == NULL)
        C.why = "set-up failed: out of memory for its arrays";
    if (xs != NULL && ncg_init(&C, M) == VL_OK) {
        if (o != NULL)
            C.o = *o;
        memcpy(xs, M->st.x, 3 * M->N * sizeof *xs);
        const double res_start = M->st.residual;
        gather(&C, C.r); /* the caller evaluated the residual at the start */
        if (M->st.residual < M->s->solver.tolerance)
            st = DR_CONVERGED;
        /* a new tangent where a round stalled but gained a decade (the state moved far enough
         * from where the last one was taken: a sheet whose wrinkles still form), or where the
         * caller's progress test asks for one */
        for (int k = 0; st == DR_NOT_CONVERGED && k < NCG_MAX_ROUNDS; k++) {
            double before = M->st.residual;
            C.retangent = 0;
            st = round_(&C, xs, res_start);
            if (*M->run->cancel || C.ended)
                break;
            if (!C.retangent && !(M->st.residual < NCG_ROUND_GAIN * before))
                break;
            gather(&C, C.r);
        }
    }
    if (st == DR_CONVERGED) {
        M->nc.finished++;
    } else { /* a set-up that failed counts as a relaxation handed over */
        M->nc.handed_over++;
        log_hand_over(M, M->nc.iterations - it0, C.why != NULL ? C.why : "no reason recorded");
    }
    ncg_free(&C);
    free(xs);
    return st == DR_CONVERGED ? DR_CONVERGED : DR_NOT_CONVERGED;
}
