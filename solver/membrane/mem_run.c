/* SPDX-License-Identifier: MIT */
/* membrane/mem_run.c: the membrane job (physics.md 3): plan, load schedule, dynamic relaxation
 * with kinetic (Barnes) or viscous (Underwood) damping on Gerschgorin fictitious masses,
 * divergence detection, frames, result.h5, result.xdmf and the report.
 *
 * DR runs with dt = 1 and masses m_i = safety * (1/4) sum_j |K_ij| (Gerschgorin row sums of the
 * current tangent bound), so lambda_max(M^-1 K) <= 4/safety < 4 and the central difference is
 * stable. Masses are recomputed every MASS_UPDATE steps and only grow within a load point. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum-internal/check.h"
#include "velum/checkpoint.h"
#include "velum/fields.h"
#include "velum/material.h"
#include "velum/membrane.h"
#include "velum/output.h"
#include "velum/output_extra.h"
#include "velum/preview.h"
#include "velum/reactions.h"
#include "velum/reference.h"
#include "velum/run.h"
#include "velum/thermal.h"

#define MASS_SAFETY 2.0       /* m = MASS_SAFETY * rows / 4 */
#define MASS_UPDATE 50        /* steps between mass updates */
#define MASS_UPDATE_DIRECTIONAL 10 /* ... with directional masses from a cold start (the
                                      geometric stiffness they follow grows as the sheet takes
                                      up its load) */
#define MASS_UPDATE_WARM 20   /* ... with directional masses that start warm (enum mn_start): the
                                 sheet already carries its tension, which changes slowly */
#define MAX_RETRIES 3         /* retries with doubled masses after a divergence */
#define EPS_REF 1e-3          /* reference strain of the residual floor (modulus_h h_min EPS_REF):
                                 a stress-free state is converged when its forces are below
                                 tolerance x those of a 1e-3 strain */
#define RESIDUAL_BLOWUP 1e3   /* residual growth over its minimum that counts as divergence (when also > 1) */
#define STRETCH_LIMIT 50.0    /* a principal stretch beyond this has no physical equilibrium */
#define COLLAPSE_J 1e-8       /* a taut sub-triangle with J below this has collapsed */
#define KE_GROWTH 10.0        /* kinetic-energy peak growth per reset ... */
#define KE_GROWTH_COUNT 6     /* ... this many resets in a row counts as divergence */
#define MAX_SAMPLES 512
#define STALL_FACTOR 0.9      /* the residual minimum must improve by this factor ... */
#define STALL_WINDOW 50000    /* ... within this many steps, or the run has stalled */

enum dr_status { DR_CONVERGED, DR_NOT_CONVERGED, DR_DIVERGED, DR_TIMEOUT, DR_CANCELED };

/* Where a relaxation's normal masses start (directional masses). A flat sheet carries no tension
 * yet: m_n = m_t, falling at most NORMAL_MASS_DECAY per update. A grid that converged before (a
 * multigrid correction, the next load point) keeps its own m_n; a grid started from a converged
 * coarser one takes that grid's m_n / m_t, interpolated, times its own m_t. Either way the
 * update rule then holds m_n >= its Gerschgorin bound and >= NORMAL_MASS_DECAY x the start. */
enum mn_start { MN_COLD, MN_WARM, MN_RATIO };

struct sample {
    double wall, step, t, residual, error, ke, strain, wext;
};

struct mem {
    const struct vl_scene *s;
    struct vl_run *run;
    struct vl_mat_plan plan;
    struct vl_mem_grid g;
    size_t N, Q;
    double *x, *v, *r, *m, *rprev, *x0, *snap;
    double *mn, *nrm, *kg, *rows_n; /* directional masses: normal mass, node normals (3 per node),
                                       geometric stiffness per sub-triangle, normal rows; NULL
                                       with isotropic masses */
    int mn_start; /* where the next relaxation's normal masses start (enum mn_start) */
    double *theta_target, *theta_q, *wcache, *kq, *rows;
    double *fdead; /* dead loads (tractions, gravity) at full load: n_dead groups x 3N, one group
                      per distinct ramp (usually one) */
    int n_dead;
    double dead_ramp[VL_MAX_LOADS];
    int16_t *bc_of; /* index of the boundary condition prescribing each node, -1 free */
    double area_max; /* largest nodal area (the scale of a nodal pressure force) */
    double theta_start;
    double *theta_node;             /* conduction: the solved nodal temperatures (velum/thermal.h) */
    struct vl_thermal_info thermal; /* ... and what that solve did */
    double t;        /* current load factor */
    double arc_t;    /* the load factor the curved edges' F0 was last set for (NAN: never) */
    double mass_safety;
    long steps, resets, mass_updates, retries;
    double residual, min_residual, strain_energy, kinetic, wext, fscale;
    struct vl_mem_stats stats;
    int has_ref;
    struct vl_ref ref;
    struct sample *samples;
    json_t *arrays; /* what setup allocated, name -> bytes (report.plan.arrays) */
    double error_seconds; /* time spent computing the true error for the history */
    long coarse_steps;  /* grid sequencing: steps on coarser grids */
    double coarse_work; /* ... and their cell-steps */
    int levels;         /* coarser levels used */
    int coarse;         /* 1 on a grid-sequencing level: no progress lines of its own */
    struct coarse *child; /* grid sequencing: the next coarser level, kept over the load points */
    double *ftau;         /* multigrid (FAS) coarse levels: the fine-to-coarse defect force, added
                             to the residual while non-NULL */
    long corrections;     /* multigrid (FAS) coarse-grid corrections applied to this level */
    size_t n_samples;
    long next_sample;
    char why[512];
    int react_oom; /* a reaction sample could not be stored: reported at the end */
    /* reactions (velum/reactions.h), on the fine level of a scene with boundaries or loads only:
     * the record, the force each support exerts on its nodes (minus their residual, 3 per
     * node, written by residual()), a scratch for the pressure resultant, the loads' totals */
    struct vl_react *react;
    double *support, *react_scratch;
    double load_full[VL_MAX_LOADS][3];
};

/* --- loads and boundary conditions --- */

static double load_mult(double t, double ramp)
{
    if (ramp > 0)
        return t >= ramp ? 1.0 : t / ramp;
    return t;
}

/* The follower pressure acting at the current load factor: the sum of the pressure loads, each
 * with its own ramp (they act on the same surface, so one force pass applies them all). */
static double pressure_now(const struct mem *M)
{
    double p = 0;
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        if (L->type == VL_LOAD_PRESSURE)
            p += L->value * load_mult(M->t, L->ramp);
    }
    return p;
}

static void bc_position(const struct vl_bc *b, const double X[2], double t, double x[3])
{
    x[0] = X[0];
    x[1] = X[1];
    x[2] = 0;
    switch (b->type) {
    case VL_BC_FIXED:
        break;
    case VL_BC_DISPLACE:
        x[0] += t * b->value[0];
        x[1] += t * b->value[1];
        x[2] += t * b->value[2];
        break;
    case VL_BC_ROTATE: {
        double a = t * b->angle, c = cos(a), s = sin(a);
        x[0] = c * X[0] - s * X[1];
        x[1] = s * X[0] + c * X[1];
        break;
    }
    case VL_BC_STRETCH:
        x[0] = (1 + t * (b->value[0] - 1)) * X[0];
        x[1] = (1 + t * (b->value[1] - 1)) * X[1];
        break;
    case VL_BC_VELOCITY:
        break;
    }
}

/* The curved prescribed edges' F0 (vl_mem_grid_arc_motion) follows the linear part M of each
 * edge's prescribed motion at load factor t: every bc_position is affine in X, so
 * M e_j = x(e_j) - x(0). */
static void arc_motion(struct mem *M, double t)
{
    for (size_t j = 0; j < M->g.n_arcs; j++) {
        const struct vl_bc *b = &M->s->bcs[M->bc_of[M->g.segs[2 * (size_t)M->g.arc_seg[j]]]];
        const double O[2] = {0, 0}, E1[2] = {1, 0}, E2[2] = {0, 1};
        double x0[3], x1[3], x2[3], L[6];
        bc_position(b, O, t, x0);
        bc_position(b, E1, t, x1);
        bc_position(b, E2, t, x2);
        for (int d = 0; d < 3; d++) {
            L[d] = x1[d] - x0[d];
            L[3 + d] = x2[d] - x0[d];
        }
        vl_mem_grid_arc_motion(&M->g, j, L);
    }
    M->arc_t = t;
}

static void apply_bcs(struct mem *M, double t)
{
    if (M->g.n_arcs > 0 && !(t == M->arc_t))
        arc_motion(M, t);
    for (size_t i = 0; i < M->N; i++) {
        if (M->bc_of[i] < 0)
            continue;
        bc_position(&M->s->bcs[M->bc_of[i]], M->g.X + 2 * i, t, M->x + 3 * i);
        M->v[3 * i] = M->v[3 * i + 1] = M->v[3 * i + 2] = 0;
    }
}

static void set_temperature(struct mem *M, double t)
{
    if (M->theta_q == NULL)
        return; /* isothermal: no thermal arrays */
    for (size_t q = 0; q < M->Q; q++)
        M->theta_q[q] = M->theta_start + t * (M->theta_target[q] - M->theta_start);
}

/* Dead nodal loads at full load: tractions per reference length on boundary segments (half to
 * each end) and gravity rho h g on the lumped nodal areas. */
/* The group of dead loads with this ramp (groups are made by dead_groups()). */
static double *dead_group(struct mem *M, double ramp)
{
    for (int k = 0; k < M->n_dead; k++) {
        if (M->dead_ramp[k] == ramp)
            return M->fdead + (size_t)k * 3 * M->N;
    }
    return NULL;
}

/* Counts the distinct ramps of the scene's tractions and gravity (each a group of dead loads). */
static int dead_groups(struct mem *M)
{
    M->n_dead = 0;
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        if (L->type != VL_LOAD_TRACTION && L->type != VL_LOAD_GRAVITY)
            continue;
        int seen = 0;
        for (int k = 0; k < M->n_dead; k++)
            seen |= M->dead_ramp[k] == L->ramp;
        if (!seen)
            M->dead_ramp[M->n_dead++] = L->ramp;
    }
    return M->n_dead;
}

static void build_dead_loads(struct mem *M)
{
    const struct vl_scene *s = M->s;
    const struct vl_mem_grid *g = &M->g;
    for (int l = 0; l < s->n_loads; l++) {
        const struct vl_load *L = &s->loads[l];
        double *fdead = (L->type == VL_LOAD_TRACTION || L->type == VL_LOAD_GRAVITY)
                            ? dead_group(M, L->ramp)
                            : NULL;
        if (L->type == VL_LOAD_TRACTION) {
            for (size_t k = 0; k < g->n_segs; k++) {
                if (L->edge != VL_EDGE_ALL && g->seg_edge[k] != L->edge)
                    continue;
                int32_t a = g->segs[2 * k], b = g->segs[2 * k + 1];
                double dx = g->X[2 * b] - g->X[2 * a], dy = g->X[2 * b + 1] - g->X[2 * a + 1];
                double len = hypot(dx, dy);
                double t[3];
                if (L->has_normal) {
                    /* outward normal of a segment with the domain on its left */
                    t[0] = L->normal * dy / len;
                    t[1] = -L->normal * dx / len;
                    t[2] = 0;
                } else {
                    memcpy(t, L->vec, sizeof t);
                }
                for (int d = 0; d < 3; d++) {
                    fdead[3 * (size_t)a + (size_t)d] += 0.5 * len * t[d];
                    fdead[3 * (size_t)b + (size_t)d] += 0.5 * len * t[d];
                }
            }
        } else if (L->type == VL_LOAD_GRAVITY) {
            for (size_t i = 0; i < M->N; i++) {
                for (int d = 0; d < 3; d++)
                    fdead[3 * i + (size_t)d] += M->plan.rho_h * g->node_area[i] * L->vec[d];
            }
        }
    }
}

/* Residual r = f_int + f_ext at x; zeroes prescribed rows; returns the residual norms. With
 * bound set it also refreshes the stiffness bounds kq (and kg) that update_masses reads; only
 * the evaluation just before a mass update needs them, so the other steps skip their cost. */
static void residual(struct mem *M, int bound)
{
    memset(M->r, 0, sizeof(double) * 3 * M->N);
    double fapp = 0;
    const double p = pressure_now(M);
    M->strain_energy = vl_mem_forces(&M->g, &M->plan, M->theta_q, M->x, p, M->r, M->wcache,
                                     bound ? M->kq : NULL, bound ? M->kg : NULL, &M->stats);
    /* dead loads: each ramp group at its own multiplier */
    double mult[VL_MAX_LOADS];
    const size_t n3 = 3 * M->N;
    for (int k = 0; k < M->n_dead; k++)
        mult[k] = load_mult(M->t, M->dead_ramp[k]);
    double react = 0, rmax = 0, sum = 0;
    for (size_t i = 0; i < M->N; i++) {
        double *ri = M->r + 3 * i;
        for (int d = 0; d < 3; d++) {
            double fd = 0.0;
            for (int k = 0; k < M->n_dead; k++)
                fd += mult[k] * M->fdead[(size_t)k * n3 + 3 * i + (size_t)d];
            ri[d] += fd;
            if (fabs(fd) > fapp)
                fapp = fabs(fd);
            if (M->ftau != NULL)
                ri[d] += M->ftau[3 * i + (size_t)d];
        }
        if (M->bc_of[i] >= 0) {
            if (M->support != NULL) {
                for (int d = 0; d < 3; d++)
                    M->support[3 * i + (size_t)d] = -ri[d];
            }
            for (int d = 0; d < 3; d++) {
                if (fabs(ri[d]) > react)
                    react = fabs(ri[d]);
                ri[d] = 0;
            }
            continue;
        }
        for (int d = 0; d < 3; d++) {
            double a = fabs(ri[d]);
            sum += a;
            if (a > rmax)
                rmax = a;
        }
    }
    /* pressure per node is about p times the nodal area */
    fapp = fmax(fapp, fabs(p) * M->area_max);
    double floor = M->plan.modulus_h * M->g.h_min * EPS_REF;
    M->fscale = fmax(fmax(fapp, react), floor);
    M->residual = isfinite(sum) ? rmax / M->fscale : NAN;
}

/* Fictitious masses from Gerschgorin rows (docs/membrane.md, "Masses"): m = safety x rows / 4,
 * growing only within a load point. With directional masses the normal direction of each node
 * gets its own, usually far smaller, mass from the geometric stiffness, so the slow out-of-plane
 * modes of a taut sheet are not held back by its in-plane stiffness. */
#define NORMAL_MASS_FLOOR 1e-6 /* m_n >= this x m_t */
#define NORMAL_MASS_DECAY 0.5  /* the normal mass falls at most by this factor per update */

static void update_masses(struct mem *M, int fresh)
{
    if (M->mn != NULL) {
        vl_mem_directional_rows(&M->g, M->x, M->kq, M->kg, pressure_now(M), M->rows, M->rows_n,
                                M->nrm);
    } else {
        vl_mem_gerschgorin(&M->g, M->kq, M->rows);
    }
    double mmax = 0;
    for (size_t i = 0; i < M->N; i++) {
        double m = M->mass_safety * 0.25 * M->rows[i];
        if (!fresh && M->m[i] > m)
            m = M->m[i];
        M->m[i] = m;
        if (m > mmax)
            mmax = m;
    }
    for (size_t i = 0; i < M->N; i++) {
        if (!(M->m[i] > 1e-12 * mmax))
            M->m[i] = 1e-12 * mmax > 0 ? 1e-12 * mmax : 1.0;
        if (M->mn != NULL) {
            /* A sheet is stiffest across its plane once it carries its load, and a flat start
             * has no geometric stiffness yet: start isotropic and let the normal mass fall at
             * most NORMAL_MASS_DECAY per update towards its bound, so the normal direction is
             * never much lighter than the tension that the next steps build. */
            double mn = M->mass_safety * 0.25 * M->rows_n[i];
            double prev = M->mn[i];
            if (fresh && M->mn_start == MN_RATIO)
                prev = M->mn[i] * M->m[i]; /* mn holds the coarse grid's ratio */
            if (fresh && M->mn_start == MN_COLD)
                mn = M->m[i];
            else if (mn < NORMAL_MASS_DECAY * prev)
                mn = NORMAL_MASS_DECAY * prev;
            if (mn < NORMAL_MASS_FLOOR * M->m[i])
                mn = NORMAL_MASS_FLOOR * M->m[i];
            if (mn > M->m[i])
                mn = M->m[i];
            M->mn[i] = mn;
        }
    }
    if (fresh && M->mn_start == MN_RATIO)
        M->mn_start = MN_WARM;
    M->mass_updates++;
}

/* a = M^-1 r at node i (tangent part over m, normal part over m_n). */
static inline void accel(const struct mem *M, size_t i, const double *r, double a[3])
{
    double m = M->m[i];
    if (M->mn == NULL) {
        a[0] = r[0] / m;
        a[1] = r[1] / m;
        a[2] = r[2] / m;
        return;
    }
    const double *n = M->nrm + 3 * i;
    double rn = r[0] * n[0] + r[1] * n[1] + r[2] * n[2];
    double c = rn / M->mn[i] - rn / m;
    a[0] = r[0] / m + c * n[0];
    a[1] = r[1] / m + c * n[1];
    a[2] = r[2] / m + c * n[2];
}

/* v . M v at node i. */
static inline double vmv(const struct mem *M, size_t i, const double *v)
{
    double vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (M->mn == NULL)
        return M->m[i] * vv;
    const double *n = M->nrm + 3 * i;
    double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    return M->m[i] * (vv - vn * vn) + M->mn[i] * vn * vn;
}

static void *take(struct mem *M, const char *name, size_t n, size_t size);

/* --- reactions (velum/reactions.h; docs/results.md "Reactions") --- */

/* The loads' total forces at full load: a traction's sum of its segment forces, gravity's
 * rho h g times the sheet's area; pressure follows the sheet and is summed when asked. */
static void react_load_totals(struct mem *M)
{
    const struct vl_mem_grid *g = &M->g;
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        double *t = M->load_full[l];
        t[0] = t[1] = t[2] = 0;
        if (L->type == VL_LOAD_TRACTION) {
            for (size_t k = 0; k < g->n_segs; k++) {
                if (L->edge != VL_EDGE_ALL && g->seg_edge[k] != L->edge)
                    continue;
                int32_t a = g->segs[2 * k], b = g->segs[2 * k + 1];
                double dx = g->X[2 * b] - g->X[2 * a], dy = g->X[2 * b + 1] - g->X[2 * a + 1];
                double len = hypot(dx, dy);
                t[0] += L->has_normal ? L->normal * dy : len * L->vec[0];
                t[1] += L->has_normal ? -L->normal * dx : len * L->vec[1];
                t[2] += L->has_normal ? 0 : len * L->vec[2];
            }
        } else if (L->type == VL_LOAD_GRAVITY) {
            double area = 0;
            for (size_t i = 0; i < M->N; i++)
                area += g->node_area[i];
            for (int d = 0; d < 3; d++)
                t[d] = M->plan.rho_h * area * L->vec[d];
        }
    }
}

/* The current reaction row: the held nodes' support forces (the last residual's), each load's
 * total at the current load factor (a pressure's by one pass of vl_mem_pressure_forces). */
static void react_now(struct mem *M)
{
    const int32_t *nodes;
    double *force;
    size_t nh = vl_react_held(M->react, &nodes, &force, NULL);
    for (size_t k = 0; k < nh; k++)
        memcpy(force + 3 * k, M->support + 3 * (size_t)nodes[k], 3 * sizeof(double));
    double loads[3 * VL_MAX_LOADS];
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        double a = load_mult(M->t, L->ramp), *o = loads + 3 * l;
        for (int d = 0; d < 3; d++)
            o[d] = a * M->load_full[l][d];
        if (L->type == VL_LOAD_PRESSURE && a * L->value != 0) {
            memset(M->react_scratch, 0, sizeof(double) * 3 * M->N);
            vl_mem_pressure_forces(&M->g, a * L->value, M->x, M->react_scratch);
            for (size_t i = 0; i < M->N; i++) {
                for (int d = 0; d < 3; d++)
                    o[d] += M->react_scratch[3 * i + (size_t)d];
            }
        }
    }
    vl_react_eval(M->react, M->t, (double)M->steps, M->x, M->g.X, loads, NULL);
}

/* Sets up the reactions of a scene with boundaries or loads (none otherwise), and the support
 * forces of the start, before any residual: one force evaluation at M->x that leaves the run's
 * state (and its natural-width cache) alone. */
static int react_setup(struct mem *M, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = M->s;
    double *f = NULL;
    if (s->n_bcs == 0 && s->n_loads == 0)
        return VL_OK;
    CHECK(vl_react_new(s, (size_t)s->output.frames, &M->react, err));
    for (size_t i = 0; i < M->N; i++) {
        if (M->bc_of[i] >= 0)
            CHECK(vl_react_hold(M->react, M->bc_of[i], i, err));
    }
    CHECK(vl_react_ready(M->react, err));
    react_load_totals(M);
    int pressure = 0;
    for (int l = 0; l < s->n_loads; l++)
        pressure |= s->loads[l].type == VL_LOAD_PRESSURE;
    if (pressure)
        M->react_scratch = take(M, "pressure_resultant_scratch", 3 * M->N, sizeof(double));
    if (pressure && M->react_scratch == NULL)
        FAIL(err, VL_ENOMEM, "out of memory for the reactions of %zu nodes", M->N);
    if (s->n_bcs > 0) { /* loads alone hold no node: no support forces to keep */
        M->support = take(M, "support_force", 3 * M->N, sizeof(double));
        f = vl_calloc(3 * M->N, sizeof *f);
        if (M->support == NULL || f == NULL)
            FAIL(err, VL_ENOMEM, "out of memory for the reactions of %zu nodes", M->N);
        vl_mem_forces(&M->g, &M->plan, M->theta_q, M->x, pressure_now(M), f, NULL, NULL, NULL, NULL);
    }
    for (size_t i = 0; i < M->N; i++) {
        for (int d = 0; M->bc_of[i] >= 0 && d < 3; d++) {
            double fd = 0;
            for (int k = 0; k < M->n_dead; k++)
                fd += load_mult(M->t, M->dead_ramp[k]) * M->fdead[(size_t)k * 3 * M->N + 3 * i + (size_t)d];
            M->support[3 * i + (size_t)d] = -(f[3 * i + (size_t)d] + fd);
        }
    }
    react_now(M);
    CHECK(vl_react_point(M->react, err)); /* the start of the load-displacement curve */
cleanup:
    free(f);
    return rc;
}

/* --- error against the reference --- */

static void cell_eval(const struct mem *M, size_t c, const double *x, struct vl_mat_eval *e)
{
    double f1[3], f2[3], th = 0, w = -1;
    vl_mem_cell_F(&M->g, c, x, f1, f2);
    for (int q = 0; q < VL_MEM_QP; q++)
        th += 0.25 * (M->theta_q ? M->theta_q[c * VL_MEM_QP + (size_t)q] : M->theta_start);
    vl_mat_eval(&M->plan, f1, f2, th, &w, e);
}

static void cell_centroid(const struct mem *M, size_t c, double X[2])
{
    const int32_t *n = M->g.cells + 4 * c;
    X[0] = X[1] = 0;
    for (int k = 0; k < 4; k++) {
        X[0] += 0.25 * M->g.X[2 * n[k]];
        X[1] += 0.25 * M->g.X[2 * n[k] + 1];
    }
}

/* Relative, area-weighted l2 and max errors of the cells' principal tensions against the
 * reference's at their centroids; the wrinkled area in *wrinkled_area. */
static void tension_error(const struct mem *M, double *l2, double *linf, double *wrinkled_area)
{
    double num = 0, den = 0, dmax = 0, rmax = 0;
    *wrinkled_area = 0;
    for (size_t c = 0; c < M->g.n_cells; c++) {
        struct vl_mat_eval e;
        double X[2], t[2];
        cell_eval(M, c, M->x, &e);
        cell_centroid(M, c, X);
        vl_ref_tension(&M->ref, X, t);
        double A = M->g.cell_area[c];
        double d0 = e.tension[0] - t[0], d1 = e.tension[1] - t[1];
        num += A * (d0 * d0 + d1 * d1);
        den += A * (t[0] * t[0] + t[1] * t[1]);
        dmax = fmax(dmax, fmax(fabs(d0), fabs(d1)));
        rmax = fmax(rmax, fmax(fabs(t[0]), fabs(t[1])));
        if (e.state == VL_WRINKLED)
            *wrinkled_area += A;
    }
    *l2 = den > 0 ? sqrt(num / den) : sqrt(num);
    *linf = rmax > 0 ? dmax / rmax : dmax;
}

/* Relative, area-weighted l2 and max errors of the field the reference predicts; the headline
 * quantity's relative error in *qerr. */
static void reference_error(const struct mem *M, double *l2, double *linf, double *qval,
                            double *qerr)
{
    double num = 0, den = 0, dmax = 0, rmax = 0;
    const struct vl_ref *R = &M->ref;
    double wrinkled_area = 0;
    if (R->field == VL_REF_FIELD_TENSION) {
        tension_error(M, l2, linf, &wrinkled_area);
    } else {
        for (size_t i = 0; i < M->N; i++) {
            double u[3];
            vl_ref_displacement(R, M->g.X + 2 * i, u);
            double A = M->g.node_area[i], d2 = 0, u2 = 0;
            for (int d = 0; d < 3; d++) {
                double uh = M->x[3 * i + (size_t)d] - (d < 2 ? M->g.X[2 * i + (size_t)d] : 0);
                double dd = uh - u[d];
                d2 += dd * dd;
                u2 += u[d] * u[d];
                dmax = fmax(dmax, fabs(dd));
                rmax = fmax(rmax, fabs(u[d]));
            }
            num += A * d2;
            den += A * u2;
        }
        *l2 = den > 0 ? sqrt(num / den) : sqrt(num);
        *linf = rmax > 0 ? dmax / rmax : dmax;
    }
    *qval = NAN;
    *qerr = NAN;
    if (R->kind == VL_REF_LAME_ANNULUS) {
        /* L from the ring-mean hoop tension: in the taut zone sigma_tt = A (1 - L^2/r^2) is zero
         * at L; extrapolate linearly in 1/r^2 from the first two rings that are taut. Falls back
         * to the wrinkled area pi (L^2 - a^2) when fewer than two taut rings exist. */
        double a = R->p[0];
        *qval = sqrt(a * a + wrinkled_area / M_PI);
        int n1 = M->s->geom.cells[0], n2 = M->s->geom.cells[1], found = 0;
        double r_prev = 0, t_prev = 0;
        for (int k = 0; k < n1 && found < 2; k++) {
            double tsum = 0, rsum = 0;
            int taut = 1;
            for (int p = 0; p < n2; p++) {
                size_t c = (size_t)k * (size_t)n2 + (size_t)p;
                struct vl_mat_eval e;
                double X[2];
                cell_eval(M, c, M->x, &e);
                cell_centroid(M, c, X);
                tsum += e.tension[1];
                rsum += hypot(X[0], X[1]);
                taut = taut && e.state == VL_TAUT;
            }
            if (!taut) {
                found = 0;
                continue;
            }
            double r = rsum / n2, t = tsum / n2;
            if (found == 1 && t > t_prev) {
                /* t = A - B / r^2: linear in u = 1/r^2; zero at u0 = A/B = 1/L^2 */
                double u1 = 1 / (r_prev * r_prev), u2 = 1 / (r * r);
                double u0 = u1 + t_prev * (u2 - u1) / (t_prev - t);
                if (u0 > 0)
                    *qval = 1 / sqrt(u0);
            }
            r_prev = r;
            t_prev = t;
            found++;
        }
        *qerr = fabs(*qval - R->scalar) / R->scalar;
    } else if (R->kind == VL_REF_HENCKY || R->kind == VL_REF_HENCKY_SVK ||
               R->kind == VL_REF_INFLATED_DISK) {
        /* centre deflection: the node nearest the centre */
        size_t best = 0;
        double bd = INFINITY;
        for (size_t i = 0; i < M->N; i++) {
            double d = hypot(M->g.X[2 * i], M->g.X[2 * i + 1]);
            if (d < bd) {
                bd = d;
                best = i;
            }
        }
        *qval = M->x[3 * best + 2];
        *qerr = fabs(*qval - R->scalar) / fabs(R->scalar);
    } else if (R->kind == VL_REF_UNIAXIAL) {
        /* mean stretch along the load, from the positions of the right and left edges */
        double xl = 0, xr = 0;
        long nl = 0, nr = 0;
        for (size_t i = 0; i < M->N; i++) {
            if (M->g.edge_mask[i] & (1u << VL_EDGE_LEFT)) {
                xl += M->x[3 * i];
                nl++;
            }
            if (M->g.edge_mask[i] & (1u << VL_EDGE_RIGHT)) {
                xr += M->x[3 * i];
                nr++;
            }
        }
        *qval = (xr / (double)nr - xl / (double)nl) / M->s->geom.width;
        *qerr = fabs(*qval - R->scalar) / R->scalar;
    }
}

/* One history sample. The true error (with a reference) costs about a quarter of a step, so it
 * is computed only while the time spent on it stays under ERROR_BUDGET of the run so far (and
 * always for the final sample); residual samples are free. */
#define ERROR_BUDGET 0.01

static void take_sample(struct mem *M, int final)
{
    if (M->n_samples == MAX_SAMPLES) {
        /* keep every other sample (the first and the latest stay) */
        size_t k = 0;
        for (size_t i = 0; i < M->n_samples; i += 2)
            M->samples[k++] = M->samples[i];
        M->n_samples = k;
        if (M->react != NULL)
            vl_react_thin(M->react);
    }
    struct sample *sm = &M->samples[M->n_samples++];
    sm->wall = vl_wall_seconds() - M->run->t_start;
    sm->step = (double)M->steps;
    sm->t = M->t;
    sm->residual = M->residual;
    sm->ke = M->kinetic;
    sm->strain = M->strain_energy;
    sm->wext = M->wext;
    sm->error = NAN;
    if (M->has_ref) {
        double now = vl_wall_seconds();
        if (final || M->error_seconds <= ERROR_BUDGET * (now - M->run->t_start)) {
            double l2, linf, qv, qe;
            reference_error(M, &l2, &linf, &qv, &qe);
            sm->error = l2;
            M->error_seconds += vl_wall_seconds() - now;
        }
    }
    if (M->react != NULL) {
        react_now(M);
        if (vl_react_sample(M->react, NULL) != VL_OK)
            M->react_oom = 1;
    }
}

static void maybe_sample(struct mem *M)
{
    if (M->steps < M->next_sample)
        return;
    take_sample(M, 0);
    M->next_sample = (long)(M->next_sample * 1.06) + 1;
}

/* --- dynamic relaxation at load factor M->t --- */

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

/* Multigrid (FAS) corrections during a relaxation on a grid that has a coarse level (grid
 * sequencing): every FAS_EVERY steps, when DR gained less than a decade over those steps; the
 * coarse level relaxes to FAS_REDUCTION of its starting residual. Without the "did it pay" rule
 * a correction that does not help keeps stopping DR's momentum (the wrinkled annulus then takes
 * several times more steps). The schedule's measurements: docs/dev/membrane-history.md, "FAS
 * correction schedule". */
#define FAS_EVERY 30
/* ... every FAS_EVERY_TAUT steps while every sub-triangle is taut: with no relaxed-energy kink
 * for the coarse grid to misplace, more frequent corrections pay on taut problems (and cost a
 * wrinkled one more, so it keeps FAS_EVERY). */
#define FAS_EVERY_TAUT 15
#define FAS_REDUCTION 0.1
/* On a smooth problem (every sub-triangle taut, dead loads only: smooth_taut) the total
 * potential says whether a correction paid: the coarse level relaxes to
 * FAS_REDUCTION_CONSERVATIVE of its starting residual, down to the fine level's own tolerance
 * (not COARSE_TOL: with the defect force the coarse problem's solution is the restricted fine
 * one, so solving it tightly is not wasted), and a correction that raises the potential by more
 * than its rounding is undone and ends the cycles. The residual test (best residual halved a
 * window later) misjudges such corrections: the prolonged change raises the fine residual (high
 * frequencies, which DR removes in a few dozen steps) while it removes most of the smooth error,
 * and with COARSE_TOL as the floor the coarse level would do nothing below a small fine residual
 * but still stop DR's momentum. With wrinkled or slack cells (the relaxed energy's kinks) and
 * under follower pressure the residual rule and FAS_REDUCTION stay, where the potential rule
 * costs more work. */
#define FAS_REDUCTION_CONSERVATIVE 1e-3
#define POTENTIAL_ROUNDING 1e-12
static int fas_cycle(struct mem *M);
static int smooth_taut(const struct mem *M);

static enum dr_status dr_solve(struct mem *M)
{
    const struct vl_scene *s = M->s;
    const int kinetic = s->solver.damping == VL_DAMP_KINETIC;
    const size_t n3 = 3 * M->N;
    const long mass_every = M->mn == NULL           ? MASS_UPDATE
                            : M->mn_start == MN_COLD ? MASS_UPDATE_DIRECTIONAL
                                                     : MASS_UPDATE_WARM;
    memset(M->v, 0, sizeof(double) * n3);
    apply_bcs(M, M->t);
    set_temperature(M, M->t);
    residual(M, 1);
    update_masses(M, 1);
    M->min_residual = M->residual;
    double ke_prev = 0, peak_prev = INFINITY, c_visc = 0;
    int restart = 1, growth = 0;
    long local = 0, improved_at = 0, last_cycle = 0;
    long fas_every = FAS_EVERY; /* 0: no more corrections at this load point */
    double win_start = INFINITY, pre_cycle = INFINITY; /* best residual at the window's start,
                                                          and before the last correction */
    int cycled = 0;
    double improved_min = M->residual;
    if (M->snap != NULL)
        memcpy(M->snap, M->x, sizeof(double) * n3);
    for (;;) {
        if (!isfinite(M->residual)) {
            size_t w = 0;
            all_finite(M->r, n3, &w);
            snprintf(M->why, sizeof M->why, "non-finite force at node %zu (step %ld, load factor %g)",
                     w / 3, M->steps, M->t);
            return DR_DIVERGED;
        }
        if (M->residual < s->solver.tolerance) {
            maybe_sample(M);
            M->mn_start = MN_WARM;
            return DR_CONVERGED;
        }
        if (M->steps >= s->solver.max_steps) {
            snprintf(M->why, sizeof M->why, "step limit %ld reached at load factor %g with relative residual %.3g",
                     s->solver.max_steps, M->t, M->residual);
            return DR_NOT_CONVERGED;
        }
        if (*M->run->cancel)
            return DR_CANCELED; /* a volatile read: checked every step, a cancel is never late */
        if ((M->steps & 15) == 0) {
            if (s->solver.timeout > 0 && vl_wall_seconds() - M->run->t_start > s->solver.timeout) {
                snprintf(M->why, sizeof M->why, "wall-time limit of %g s reached at step %ld (relative residual %.3g)",
                         s->solver.timeout, M->steps, M->residual);
                return DR_TIMEOUT;
            }
        }
        if (M->residual > RESIDUAL_BLOWUP * fmax(M->min_residual, s->solver.tolerance) &&
            M->residual > 1) {
            snprintf(M->why, sizeof M->why, "residual blew up to %.3g (minimum %.3g) at step %ld, load factor %g",
                     M->residual, M->min_residual, M->steps, M->t);
            return DR_DIVERGED;
        }
        if (M->stats.max_stretch > STRETCH_LIMIT) {
            snprintf(M->why, sizeof M->why, "a principal stretch reached %.3g at step %ld, load factor %g: "
                     "no equilibrium (a load past a limit point?)", M->stats.max_stretch, M->steps, M->t);
            return DR_DIVERGED;
        }
        if (M->stats.min_taut_j < COLLAPSE_J) {
            snprintf(M->why, sizeof M->why, "a taut cell collapsed (J = %.3g) at step %ld", M->stats.min_taut_j,
                     M->steps);
            return DR_DIVERGED;
        }
        /* velocity update (dt = 1) */
        double ke = 0;
        if (kinetic) {
            for (size_t i = 0; i < M->N; i++) {
                double a[3];
                double *vi = M->v + 3 * i;
                accel(M, i, M->r + 3 * i, a);
                for (int d = 0; d < 3; d++)
                    vi[d] = restart ? 0.5 * a[d] : vi[d] + a[d];
                ke += vmv(M, i, vi);
            }
        } else {
            /* Underwood: c = 2 sqrt(u^T K u / u^T M u), K_ii from the change of the residual */
            double num = 0, den = 0;
            if (!restart) {
                for (size_t k = 0; k < n3; k++) {
                    if (M->v[k] == 0)
                        continue;
                    double kii = -(M->r[k] - M->rprev[k]) / M->v[k];
                    double u = M->x[k] - M->snap[k];
                    num += kii * u * u;
                }
                for (size_t i = 0; i < M->N; i++) {
                    double u[3] = {M->x[3 * i] - M->snap[3 * i], M->x[3 * i + 1] - M->snap[3 * i + 1],
                                   M->x[3 * i + 2] - M->snap[3 * i + 2]};
                    den += vmv(M, i, u);
                }
                c_visc = (den > 0 && num > 0) ? 2 * sqrt(num / den) : c_visc;
                if (c_visc > 1.9)
                    c_visc = 1.9;
            }
            for (size_t i = 0; i < M->N; i++) {
                double a[3];
                double *vi = M->v + 3 * i;
                accel(M, i, M->r + 3 * i, a);
                for (int d = 0; d < 3; d++)
                    vi[d] = restart ? 0.5 * a[d] : ((2 - c_visc) * vi[d] + 2 * a[d]) / (2 + c_visc);
                ke += vmv(M, i, vi);
            }
            memcpy(M->rprev, M->r, sizeof(double) * n3);
        }
        ke *= 0.5;
        M->kinetic = ke;
        if (kinetic && !restart && ke < ke_prev) {
            /* Barnes: the kinetic-energy peak has passed; move back to it and restart at rest */
            for (size_t i = 0; i < M->N; i++) {
                double a[3];
                accel(M, i, M->r + 3 * i, a);
                for (int d = 0; d < 3; d++)
                    M->x[3 * i + (size_t)d] += -0.5 * M->v[3 * i + (size_t)d] + 0.5 * a[d];
            }
            apply_bcs(M, M->t);
            M->resets++;
            growth = ke_prev > KE_GROWTH * peak_prev ? growth + 1 : 0;
            peak_prev = ke_prev;
            if (growth >= KE_GROWTH_COUNT) {
                snprintf(M->why, sizeof M->why, "kinetic-energy peaks grew %d resets in a row (step %ld)",
                         growth, M->steps);
                return DR_DIVERGED;
            }
            ke_prev = 0;
            restart = 1;
            memset(M->v, 0, sizeof(double) * n3);
            residual(M, 0);
            M->steps++;
            M->run->steps_total++;
            local++;
            maybe_sample(M);
            continue;
        }
        restart = 0;
        ke_prev = ke;
        for (size_t k = 0; k < n3; k++)
            M->x[k] += M->v[k];
        apply_bcs(M, M->t);
        residual(M, (local + 1) % mass_every == 0);
        if (M->residual < M->min_residual)
            M->min_residual = M->residual;
        M->steps++;
        M->run->steps_total++;
        local++;
        if (M->min_residual < STALL_FACTOR * improved_min) {
            improved_min = M->min_residual;
            improved_at = local;
        } else if (local - improved_at > STALL_WINDOW) {
            snprintf(M->why, sizeof M->why, "stalled: the relative residual has not fallen below %.3g "
                     "(x%.1f of its best) in %d steps (load factor %g; state chatter between taut and "
                     "wrinkled?)", M->min_residual, STALL_FACTOR, STALL_WINDOW, M->t);
            return DR_NOT_CONVERGED;
        }
        if (local % mass_every == 0)
            update_masses(M, 0); /* the residual just evaluated refreshed the bounds */
        const long window = M->stats.states[1] == 0 && M->stats.states[2] == 0 ? FAS_EVERY_TAUT
                                                                               : FAS_EVERY;
        if (fas_every > 0 && M->child != NULL && local - last_cycle >= window &&
            M->residual >= s->solver.tolerance) {
            /* every window steps: a coarse-grid correction when DR gained less than a decade
             * over the window (smooth error dominates); none from here on when the last one did
             * not halve the best residual a window later (unless the problem is smooth_taut:
             * then fas_cycle judges by the potential) */
            int paid = !cycled || smooth_taut(M) || M->min_residual < 0.5 * pre_cycle;
            int slow = M->min_residual > 0.1 * win_start;
            last_cycle = local;
            win_start = M->min_residual;
            cycled = 0;
            if (!paid) {
                fas_every = 0;
            } else if (slow) {
                pre_cycle = M->min_residual;
                int fc = fas_cycle(M);
                if (fc == 0) {
                    M->corrections++;
                    cycled = 1;
                    restart = 1;
                    ke_prev = 0;
                    memset(M->v, 0, sizeof(double) * n3);
                    /* fas_cycle evaluated the residual at the corrected state */
                    update_masses(M, 0);
                    if (M->residual < M->min_residual)
                        M->min_residual = M->residual;
                    maybe_sample(M);
                    continue;
                }
                fas_every = 0; /* a coarse level failed, or (fc == 1) the correction did not
                                  lower the potential and was undone: plain DR from here */
            }
        }
        maybe_sample(M);
        if ((M->steps & 255) == 0) {
            /* one step counter over every level (monotone); coarse levels of the grid
             * sequencing fill the first tenth of the bar */
            char msg[128];
            double done = log(fmax(M->residual, s->solver.tolerance)) / log(s->solver.tolerance);
            double fraction;
            if (M->coarse) {
                snprintf(msg, sizeof msg, "grid sequencing %d x %d, relative residual %.2e",
                         s->geom.cells[0], s->geom.cells[1], M->residual);
                fraction = 0.1 * fmin(1, fmax(0, done));
            } else {
                snprintf(msg, sizeof msg, "load factor %.3g, relative residual %.2e", M->t, M->residual);
                fraction = M->t - 1.0 / s->solver.load_steps + done / s->solver.load_steps;
            }
            vl_run_progress(M->run, fmin(0.99, fmax(0, fraction)), M->run->steps_total, msg, 0);
        }
    }
}

/* --- output --- */

struct frames {
    struct vl_h5 *h5;
    unsigned fields;
    size_t F, next;
    double *times;
    int8_t *state;
    double *tension, *stretch, *disp;
};

static int write_frame(struct mem *M, struct frames *fr, struct vl_error *err)
{
    int rc = VL_OK;
    size_t f = fr->next++;
    fr->times[f] = M->t;
    if (M->react != NULL) {
        react_now(M);
        vl_react_frame(M->react, f);
    }
    const struct vl_field_state fs = {M->N, M->x, M->g.X, NULL};
    CHECK(vl_fields_frame_write_state(fr->h5, fr->fields, f, &fs, fr->disp, err));
    if (fr->fields & (VL_FIELD_STATE | VL_FIELD_TENSION | VL_FIELD_STRETCH)) {
        for (size_t c = 0; c < M->g.n_cells; c++) {
            struct vl_mat_eval e;
            cell_eval(M, c, M->x, &e);
            fr->state[c] = (int8_t)e.state;
            fr->tension[2 * c] = e.tension[0];
            fr->tension[2 * c + 1] = e.tension[1];
            fr->stretch[2 * c] = e.lam[0];
            fr->stretch[2 * c + 1] = e.lam[1];
        }
        if (fr->fields & VL_FIELD_STATE)
            CHECK(vl_field_frame_write(fr->h5, VL_FIELD_STATE, f, fr->state, err));
        if (fr->fields & VL_FIELD_TENSION)
            CHECK(vl_field_frame_write(fr->h5, VL_FIELD_TENSION, f, fr->tension, err));
        if (fr->fields & VL_FIELD_STRETCH)
            CHECK(vl_field_frame_write(fr->h5, VL_FIELD_STRETCH, f, fr->stretch, err));
    }
cleanup:
    return rc;
}

static int open_result(struct mem *M, struct frames *fr, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = M->s;
    char *spec = NULL;
    CHECK(vl_h5_open(M->run->out_dir, &fr->h5, err));
    spec = json_dumps(s->spec, JSON_COMPACT | JSON_SORT_KEYS | JSON_REAL_PRECISION(17));
    if (spec == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    CHECK(vl_h5_attr_string(fr->h5, "format", "velum-result", err));
    CHECK(vl_h5_attr_int(fr->h5, "format_version", 1, err));
    CHECK(vl_h5_attr_string(fr->h5, "model", "membrane", err));
    CHECK(vl_h5_attr_string(fr->h5, "job_id", M->run->job_id, err));
    CHECK(vl_h5_attr_string(fr->h5, "spec", spec, err));
    CHECK(vl_h5_attr_string(fr->h5, "velum_version", VL_VERSION, err));
    size_t d2[2] = {M->N, 2}, dc[2] = {M->g.n_cells, 4};
    CHECK(vl_h5_write(fr->h5, "/mesh/reference", VL_F64, 2, d2, M->g.X, err));
    CHECK(vl_h5_write(fr->h5, "/mesh/cells", VL_I32, 2, dc, M->g.cells, err));
    CHECK(vl_fields_frames_create(fr->h5, fr->fields, fr->F, M->N, M->g.n_cells, err));
cleanup:
    free(spec);
    return rc;
}

static int finish_result(struct mem *M, struct frames *fr, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_history_row *rows = NULL;
    double *temp = NULL;
    size_t dF[1] = {fr->F};
    CHECK(vl_h5_write(fr->h5, "/time", VL_F64, 1, dF, fr->times, err));
    if (fr->fields & VL_FIELD_TEMPERATURE) {
        temp = vl_malloc_array(M->N, sizeof *temp);
        if (temp == NULL)
            FAIL(err, VL_ENOMEM, "out of memory");
        for (size_t i = 0; i < M->N; i++)
            temp[i] = M->theta_node != NULL ? M->theta_node[i]
                                            : vl_scene_temperature_at(M->s, M->g.X + 2 * i, M->theta_start);
        CHECK(vl_field_write(fr->h5, VL_FIELD_TEMPERATURE, M->N, M->g.n_cells, temp, err));
    }
    rows = vl_calloc(M->n_samples, sizeof *rows);
    if (rows == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    for (size_t k = 0; k < M->n_samples; k++) {
        const struct sample *sm = &M->samples[k];
        rows[k] = (struct vl_history_row){sm->step, sm->t, sm->wall, sm->residual, sm->ke,
                                          sm->strain, sm->wext, 1.0};
    }
    if (M->react_oom)
        FAIL(err, VL_ENOMEM, "out of memory for the reaction history");
    if (M->react != NULL) {
        CHECK(vl_react_write_history(M->react, fr->h5, rows, M->n_samples, err));
        CHECK(vl_react_write_frames(M->react, fr->h5, err));
    } else {
        CHECK(vl_h5_history(fr->h5, rows, M->n_samples, err));
    }
    /* result.xdmf: its per-frame views go into result.h5 before publishing */
    struct vl_xdmf_field xf[VL_FIELDS_MAX];
    struct vl_xdmf xd = vl_fields_xdmf(fr->fields, VL_XDMF_QUAD, M->N, M->g.n_cells, fr->F,
                                       fr->times, xf);
    CHECK(vl_xdmf_views(fr->h5, &xd, err));
    struct vl_h5 *h = fr->h5;
    fr->h5 = NULL;
    CHECK(vl_h5_publish(h, err));
    CHECK(vl_history_csv_write(M->run->out_dir, rows, M->n_samples, M->react, err));
    CHECK(vl_xdmf_write(M->run->out_dir, &xd, err));
cleanup:
    free(rows);
    free(temp);
    return rc;
}

/* --- preview --- */

/* preview.svg: the state map on the deformed sheet with the major tension direction per cell. */
static int write_preview(const struct mem *M, struct vl_error *err)
{
    int rc = VL_OK;
    size_t nc = M->g.n_cells;
    struct vl_preview_curve curve;
    double *cbuf = NULL;
    char text[3][VL_REACT_TEXT];
    memset(&curve, 0, sizeof curve);
    int8_t *state = vl_malloc_array(nc, sizeof *state);
    double *dir = vl_malloc_array(2 * nc, sizeof *dir), *ten = vl_malloc_array(nc, sizeof *ten);
    if (M->react != NULL)
        CHECK(vl_react_curve(M->react, 0, &curve, &cbuf, text, err));
    if (state == NULL || dir == NULL || ten == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    for (size_t c = 0; c < nc; c++) {
        struct vl_mat_eval e;
        double f1[3], f2[3];
        cell_eval(M, c, M->x, &e);
        vl_mem_cell_F(&M->g, c, M->x, f1, f2);
        /* major principal direction v1 of C = F^T F, then u1 = F v1 (tangent to the sheet) */
        double c11 = f1[0] * f1[0] + f1[1] * f1[1] + f1[2] * f1[2];
        double c22 = f2[0] * f2[0] + f2[1] * f2[1] + f2[2] * f2[2];
        double c12 = f1[0] * f2[0] + f1[1] * f2[1] + f1[2] * f2[2];
        double th = 0.5 * atan2(2 * c12, c11 - c22);
        double v1 = cos(th), v2 = sin(th);
        double ux = f1[0] * v1 + f2[0] * v2, uy = f1[1] * v1 + f2[1] * v2;
        double n = hypot(ux, uy);
        state[c] = (int8_t)e.state;
        dir[2 * c] = n > 0 ? ux / n : 1;
        dir[2 * c + 1] = n > 0 ? uy / n : 0;
        ten[c] = e.tension[0];
    }
    struct vl_preview_membrane p = {
        .title = M->s->name[0] ? M->s->name : "membrane state: taut, wrinkled, slack",
        .n_nodes = M->N, .n_cells = nc, .x = M->x, .cells = M->g.cells, .state = state,
        .dir = dir, .tension = ten, .curve = curve.n > 0 ? &curve : NULL,
    };
    CHECK(vl_preview_membrane_write(M->run->out_dir, &p, err));
cleanup:
    free(cbuf);
    free(state);
    free(dir);
    free(ten);
    return rc;
}

/* --- report --- */

static size_t grid_bytes(const struct vl_mem_grid *g)
{
    size_t nn = g->n_nodes, nc = g->n_cells;
    return nn * (2 * 8 + 8 + 1 + 4) + nc * (16 + 8 + VL_MEM_QP * (8 * 8 + 8 + 16) + 4 * 4 + 13 * 8) +
           g->n_segs * (8 + 1);
}

static json_t *history_json(const struct mem *M)
{
    json_t *a = json_array();
    for (size_t k = 0; k < M->n_samples; k++) {
        const struct sample *sm = &M->samples[k];
        json_t *o = json_pack("{s:f, s:I, s:f, s:f}", "wall_seconds", sm->wall, "step",
                              (json_int_t)sm->step, "load_factor", sm->t, "residual",
                              isfinite(sm->residual) ? sm->residual : -1.0);
        if (M->has_ref && isfinite(sm->error))
            json_object_set_new(o, "error", json_real(sm->error));
        json_array_append_new(a, o);
    }
    return a;
}

static void fill_report(struct mem *M, double setup, double solve, double output)
{
    json_t *R = M->run->report;
    long free_dof = 0;
    for (size_t i = 0; i < M->N; i++)
        free_dof += M->bc_of[i] < 0 ? 3 : 0;
    json_object_set_new(R, "steps", json_integer(M->steps));
    json_object_set_new(R, "nodes", json_integer((json_int_t)M->N));
    json_object_set_new(R, "cells", json_integer((json_int_t)M->g.n_cells));
    json_object_set_new(R, "dof", json_integer(free_dof));
    json_object_set_new(R, "phases", json_pack("{s:f, s:f, s:f}", "setup", setup, "solve", solve,
                                               "output", output));
    json_object_set_new(R, "residual", isfinite(M->residual) ? json_real(M->residual) : json_null());
    json_object_set_new(R, "energy", json_pack("{s:f, s:f, s:f, s:n}", "kinetic", M->kinetic,
                                               "strain", isfinite(M->strain_energy) ? M->strain_energy : 0.0,
                                               "external_work", M->wext, "balance_error"));
    /* fictitious-mass DR: dt = 1; the Gerschgorin bound guarantees a stable step of at least
     * 2 / sqrt(4 / safety) */
    json_object_set_new(R, "stability", json_pack("{s:f, s:f, s:I, s:s, s:I, s:I}", "dt", 1.0,
                                                  "dt_stable", 2.0 / sqrt(4.0 / M->mass_safety),
                                                  "retries", (json_int_t)M->retries,
                                                  "mass_rule", M->mn ? "gerschgorin, directional (normal and tangent)" : "gerschgorin",
                                                  "mass_updates", (json_int_t)M->mass_updates,
                                                  "kinetic_resets", (json_int_t)M->resets));
    double area[3] = {0, 0, 0}, total = 0;
    for (size_t c = 0; c < M->g.n_cells; c++) {
        struct vl_mat_eval e;
        cell_eval(M, c, M->x, &e);
        if (e.state >= 0 && e.state < 3)
            area[e.state] += M->g.cell_area[c];
        total += M->g.cell_area[c];
    }
    json_object_set_new(R, "states", json_pack("{s:f, s:f, s:f}", "taut", area[0] / total,
                                               "wrinkled", area[1] / total, "slack", area[2] / total));
    if (M->has_ref) {
        double l2, linf, qv, qe;
        reference_error(M, &l2, &linf, &qv, &qe);
        json_t *q = json_object();
        if (M->ref.quantity != NULL && isfinite(qe)) {
            json_object_set_new(q, M->ref.quantity, json_real(qe));
            char key[96];
            snprintf(key, sizeof key, "%s_value", M->ref.quantity);
            json_object_set_new(q, key, json_real(qv));
            snprintf(key, sizeof key, "%s_reference", M->ref.quantity);
            json_object_set_new(q, key, json_real(M->ref.scalar));
        }
        if (M->ref.kind == VL_REF_THERMAL_SLACK) {
            json_object_set_new(q, "onset_temperature_reference", json_real(M->ref.p[1]));
            json_object_set_new(q, "effective_expansion", json_real(M->ref.p[2]));
        }
        json_t *profile = vl_ref_profile_json(&M->ref, 21);
        if (profile != NULL) {
            /* the exact axisymmetric references also predict the tensions */
            double tl2, tlinf, wa;
            tension_error(M, &tl2, &tlinf, &wa);
            json_object_set_new(q, "tension_l2", json_real(tl2));
            json_object_set_new(q, "tension_linf", json_real(tlinf));
        }
        json_t *e = json_object();
        json_object_set_new(e, "reference", json_string(vl_reference_name(M->ref.kind)));
        if (profile != NULL)
            json_object_set_new(e, "reference_profile", profile);
        json_object_set_new(e, "l2", isfinite(l2) ? json_real(l2) : json_null());
        json_object_set_new(e, "quantities", q);
        json_object_set_new(e, "source", json_string(M->ref.source));
        json_object_set_new(R, "error", e);
        json_object_set_new(e, "linf", isfinite(linf) ? json_real(linf) : json_null());
    }
    json_object_set_new(R, "history", history_json(M));
    if (M->react != NULL && vl_react_samples(M->react) > 0) {
        /* the force the relative residual is measured against (N): the free nodes' residuals,
         * which the balance equals, sum to at most sqrt(3) n_free residual force_scale */
        json_t *rj = vl_react_report(M->react);
        json_object_set_new(rj, "force_scale", json_real(M->fscale));
        json_object_set_new(R, "reactions", rj);
    }
    json_object_set_new(R, "sequencing", json_pack("{s:b, s:i, s:I, s:I, s:f}", "used", M->levels > 0,
                                                   "levels", M->levels, "coarse_steps",
                                                   (json_int_t)M->coarse_steps, "corrections",
                                                   (json_int_t)M->corrections,
                                                   "coarse_work_fine_steps",
                                                   M->g.n_cells ? M->coarse_work / (double)M->g.n_cells : 0.0));
    /* the plan: which force terms and which arrays this scene needed */
    json_t *terms = json_array();
    json_array_append_new(terms, json_string(M->s->mat.wrinkling ? "internal_relaxed" : "internal"));
    const char *names[] = {"pressure", "traction", "gravity"};
    const enum vl_load_type types[] = {VL_LOAD_PRESSURE, VL_LOAD_TRACTION, VL_LOAD_GRAVITY};
    for (int k = 0; k < 3; k++) {
        for (int l = 0; l < M->s->n_loads; l++) {
            if (M->s->loads[l].type == types[k]) {
                json_array_append_new(terms, json_string(names[k]));
                break;
            }
        }
    }
    if (M->theta_q != NULL)
        json_array_append_new(terms, json_string("thermal_stretch"));
    if (M->theta_node != NULL) {
        json_array_append_new(terms, json_string("conduction"));
        json_object_set_new(R, "thermal", vl_thermal_report(&M->thermal));
    }
    json_t *arrays = json_deep_copy(M->arrays);
    json_object_set_new(arrays, "grid", json_integer((json_int_t)grid_bytes(&M->g)));
    json_int_t bytes = 0;
    const char *key;
    json_t *v;
    json_object_foreach(arrays, key, v)
        bytes += json_integer_value(v);
    json_object_set_new(R, "plan", json_pack("{s:o, s:s, s:i, s:s, s:o, s:I}", "terms", terms, "law",
                                             vl_law_name(M->s->mat.law), "layers", M->s->mat.n_layers,
                                             "damping", M->s->solver.damping == VL_DAMP_KINETIC ? "kinetic" : "viscous",
                                             "arrays", arrays, "bytes", bytes));
}

/* --- setup --- */

/* Allocates n zeroed elements and records the array in the plan ledger. */
static void *take(struct mem *M, const char *name, size_t n, size_t size)
{
    void *p = vl_calloc(n, size);
    if (p != NULL)
        json_object_set_new(M->arrays, name, json_integer((json_int_t)(n * size)));
    return p;
}


static int setup(struct mem *M, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = M->s;
    CHECK(vl_mat_plan_init(&M->plan, &s->mat, err));
    CHECK(vl_mem_grid_build(&s->geom, &M->g, err));
    M->N = M->g.n_nodes;
    M->Q = M->g.n_cells * VL_MEM_QP;
    size_t n3 = 3 * M->N;
    int dead = 0;
    for (int l = 0; l < s->n_loads; l++)
        dead |= s->loads[l].type == VL_LOAD_TRACTION || s->loads[l].type == VL_LOAD_GRAVITY;
    const int viscous = s->solver.damping == VL_DAMP_VISCOUS;
    const int thermal = s->temp.type != VL_TEMP_NONE;
    M->arrays = json_object();
    M->x = take(M, "position", n3, sizeof(double));
    M->v = take(M, "velocity", n3, sizeof(double));
    M->r = take(M, "residual", n3, sizeof(double));
    M->m = take(M, "mass", M->N, sizeof(double));
    M->rows = take(M, "gerschgorin_rows", M->N, sizeof(double));
    M->bc_of = take(M, "boundary_index", M->N, sizeof(int16_t));
    M->kq = take(M, "stiffness_bound", M->Q, sizeof(double));
    M->samples = take(M, "history", MAX_SAMPLES, sizeof(struct sample));
    const int directional = s->solver.directional_masses;
    if (directional) {
        M->mn = take(M, "normal_mass", M->N, sizeof(double));
        M->nrm = take(M, "node_normal", n3, sizeof(double));
        M->kg = take(M, "geometric_stiffness", M->Q, sizeof(double));
        M->rows_n = take(M, "gerschgorin_rows_normal", M->N, sizeof(double));
    }
    if (viscous) {
        M->rprev = take(M, "previous_residual", n3, sizeof(double));
        M->snap = take(M, "load_step_start", n3, sizeof(double));
    }
    if (dead)
        M->fdead = take(M, "dead_loads", (size_t)dead_groups(M) * n3, sizeof(double));
    if (thermal) {
        M->theta_target = take(M, "temperature_target", M->Q, sizeof(double));
        M->theta_q = take(M, "temperature", M->Q, sizeof(double));
    }
    if (!M->plan.closed_form_width)
        M->wcache = take(M, "natural_width_cache", M->Q, sizeof(double));
    if (!M->x || !M->v || !M->r || !M->m || !M->rows || !M->bc_of || !M->kq || !M->samples ||
        (viscous && (!M->rprev || !M->snap)) || (dead && !M->fdead) ||
        (thermal && (!M->theta_target || !M->theta_q)) ||
        (!M->plan.closed_form_width && !M->wcache) ||
        (directional && (!M->mn || !M->nrm || !M->kg || !M->rows_n)))
        FAIL(err, VL_ENOMEM, "out of memory for %zu nodes", M->N);
    M->theta_start = s->mat.layers[0].reference_temperature;
    for (size_t q = 0; thermal && q < M->Q; q++)
        M->theta_target[q] = vl_scene_temperature_at(s, M->g.qp_X + 2 * q, M->theta_start);
    if (s->temp.type == VL_TEMP_CONDUCTION) {
        /* the steady conduction field, solved once on this grid, drives every sub-triangle */
        M->theta_node = take(M, "temperature_nodes", M->N, sizeof(double));
        if (M->theta_node == NULL)
            FAIL(err, VL_ENOMEM, "out of memory for %zu nodes", M->N);
        CHECK(vl_thermal_solve_grid(s, &M->g, M->theta_node, &M->thermal, err));
        vl_thermal_qp_values(&M->g, M->theta_node, M->theta_target);
    }
    for (size_t q = 0; M->wcache != NULL && q < M->Q; q++)
        M->wcache[q] = -1;
    for (size_t i = 0; i < M->N; i++) {
        M->bc_of[i] = -1;
        for (int b = 0; b < s->n_bcs; b++) {
            if (M->g.edge_mask[i] & (1u << s->bcs[b].edge))
                M->bc_of[i] = (int16_t)b; /* a later condition wins at shared corners */
        }
    }
    /* curved edges held by one condition along the whole segment take their true geometry
     * (vl_mem_grid_arcs); after the conduction solve, which keeps the polygon */
    uint8_t *held = vl_calloc(M->g.n_segs, 1);
    if (held == NULL)
        FAIL(err, VL_ENOMEM, "out of memory for %zu boundary segments", M->g.n_segs);
    for (size_t k = 0; k < M->g.n_segs; k++) {
        int16_t ba = M->bc_of[M->g.segs[2 * k]], bb = M->bc_of[M->g.segs[2 * k + 1]];
        held[k] = ba >= 0 && ba == bb;
    }
    rc = vl_mem_grid_arcs(&s->geom, held, &M->g, err);
    free(held);
    if (rc != VL_OK)
        goto cleanup;
    M->arc_t = NAN;
    /* initial state: affine prestretch and a small deterministic out-of-plane perturbation */
    for (size_t i = 0; i < M->N; i++) {
        M->x[3 * i] = s->initial.stretch[0] * M->g.X[2 * i];
        M->x[3 * i + 1] = s->initial.stretch[1] * M->g.X[2 * i + 1];
        unsigned long h = (unsigned long)i * 2654435761ul;
        h ^= h >> 13;
        h *= 0x5bd1e995ul;
        h ^= h >> 15;
        double u = (double)(h % 1000003ul) / 1000003.0 * 2 - 1;
        M->x[3 * i + 2] = s->initial.perturbation * u;
    }
    build_dead_loads(M);
    for (size_t i = 0; i < M->N; i++)
        M->area_max = fmax(M->area_max, M->g.node_area[i]);
    M->mass_safety = MASS_SAFETY;
    M->next_sample = 0;
    if (s->reference != VL_REF_NONE) {
        CHECK(vl_ref_init(&M->ref, s, err));
        M->has_ref = 1;
    }
cleanup:
    return rc;
}

static void coarse_free(struct coarse *C);

static void teardown(struct mem *M)
{
    coarse_free(M->child);
    M->child = NULL;
    vl_mem_grid_free(&M->g);
    free(M->x);
    free(M->v);
    free(M->r);
    free(M->rprev);
    free(M->snap);
    free(M->fdead);
    free(M->m);
    free(M->rows);
    free(M->mn);
    free(M->nrm);
    free(M->kg);
    free(M->rows_n);
    free(M->bc_of);
    free(M->theta_target);
    free(M->theta_node);
    free(M->theta_q);
    free(M->wcache);
    free(M->kq);
    free(M->samples);
    vl_react_free(M->react);
    free(M->support);
    free(M->react_scratch);
    json_decref(M->arrays);
    if (M->has_ref)
        vl_ref_free(&M->ref);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Work done by the dead loads over a load point: during relaxation they act at their new level. */
static double dead_work(const struct mem *M, const double *x_from)
{
    double w = 0;
    const size_t n3 = 3 * M->N;
    for (int g = 0; g < M->n_dead; g++) {
        double m = load_mult(M->t, M->dead_ramp[g]);
        for (size_t k = 0; k < n3; k++)
            w += m * M->fdead[(size_t)g * n3 + k] * (M->x[k] - x_from[k]);
    }
    return w;
}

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

struct coarse {
    struct vl_scene s; /* the fine scene with half the cells, no reference */
    struct mem m;
    double *xprev;  /* its state at the previous load point */
    double *xstart; /* its start at this load point (from the level below), for the extrapolation */
    int first;      /* no load point relaxed yet */
    /* multigrid cycles: prolongation weights (4 coarse nodes per fine node), the fine node at
     * each coarse node (injection), the defect force and a scratch copy of the coarse state */
    int32_t *pidx, *inj;
    double *pw, *tau, *xc0;
    double *xf0; /* the fine state before a correction (undone when it does not pay) */
};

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

static void coarse_free(struct coarse *C)
{
    if (C == NULL)
        return;
    teardown(&C->m);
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
static struct coarse *coarse_level(struct mem *M, int depth, struct vl_error *err)
{
    if (M->child != NULL)
        return M->child;
    /* the fine grid always takes a coarse level when it can; coarse levels only while the
     * next one keeps about COARSE_MIN_CELLS cells */
    if (!vl_mem_grid_can_coarsen(&M->s->geom) ||
        (depth > 0 && (depth > 8 || (long)M->s->geom.cells[0] * M->s->geom.cells[1] / 4 < COARSE_MIN_CELLS)))
        return NULL;
    struct coarse *C = vl_calloc(1, sizeof *C);
    if (C == NULL)
        return NULL;
    C->s = *M->s;
    C->s.geom.cells[0] /= 2;
    C->s.geom.cells[1] /= 2;
    C->s.reference = VL_REF_NONE;
    C->s.solver.tolerance = fmax(M->s->solver.tolerance, COARSE_TOL);
    C->m.s = &C->s;
    C->m.run = M->run;
    C->m.coarse = 1;
    C->first = 1;
    if (setup(&C->m, err) != VL_OK) {
        coarse_free(C);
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
        coarse_free(C);
        return NULL;
    }
    vl_mem_grid_prolong_weights(&M->s->geom, &M->g, &C->m.g, C->pidx, C->pw);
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
    M->child = C;
    return C;
}

/* Whether M's problem is smooth at its current state, so that the defect-corrected coarse
 * problem of a FAS cycle approximates it well and its potential can be evaluated: every
 * sub-triangle taut at the last residual (no kinks of the relaxed energy) and only dead loads
 * (and, on a coarse level, the constant defect force), no follower pressure. */
static int smooth_taut(const struct mem *M)
{
    for (int l = 0; l < M->s->n_loads; l++) {
        if (M->s->loads[l].type == VL_LOAD_PRESSURE)
            return 0;
    }
    return M->stats.states[1] == 0 && M->stats.states[2] == 0;
}

/* The change of M's total potential (strain energy minus the dead loads' and the defect
 * force's work) from the state x_from, whose strain energy was w_from, to M->x, whose strain
 * energy the last residual() left in M->strain_energy. */
static double potential_change(const struct mem *M, const double *x_from, double w_from)
{
    double d = M->strain_energy - w_from - dead_work(M, x_from);
    if (M->ftau != NULL) {
        for (size_t k = 0; k < 3 * M->N; k++)
            d -= M->ftau[k] * (M->x[k] - x_from[k]);
    }
    return d;
}

/* One full-approximation-scheme (FAS) coarse-grid correction of M's current state: inject the
 * positions to the coarse grid, give it the defect force tau = R r_h(x_h) - r_2h(x_2h) (R the
 * transpose of the prolongation), relax it there to a tenth of its starting residual (recursively
 * with its own cycles) and add the prolonged change to M. DR removes smooth errors slowest; the
 * coarse grid removes them at a quarter of the cost per step and half the steps. Returns 0 when
 * M->x was corrected (and its residual evaluated there), -1 when the coarse level could not
 * (M->x untouched), 1 when the correction raised the potential under conservative loads and
 * was undone (M->x and its residual as before). */
static int fas_cycle(struct mem *M)
{
    struct coarse *C = M->child;
    if (C == NULL || C->inj == NULL)
        return -1;
    struct mem *c = &C->m;
    const size_t nc3 = 3 * c->N;
    const int cons = smooth_taut(M);
    const double w0 = M->strain_energy; /* at M->x: the caller just evaluated its residual */
    if (cons)
        memcpy(C->xf0, M->x, sizeof(double) * 3 * M->N);
    for (size_t j = 0; j < c->N; j++) {
        for (int d = 0; d < 3; d++)
            c->x[3 * j + (size_t)d] = M->x[3 * (size_t)C->inj[j] + (size_t)d];
    }
    memcpy(C->xc0, c->x, sizeof(double) * nc3);
    c->t = M->t;
    set_temperature(c, c->t);
    c->ftau = NULL;
    residual(c, 0);
    for (size_t k = 0; k < nc3; k++)
        C->tau[k] = -c->r[k];
    restrict_add(C, M->N, M->r, C->tau); /* + R^T r_h */
    for (size_t j = 0; j < c->N; j++) {
        if (c->bc_of[j] >= 0)
            C->tau[3 * j] = C->tau[3 * j + 1] = C->tau[3 * j + 2] = 0;
    }
    c->ftau = C->tau;
    residual(c, 0);
    double keep = C->s.solver.tolerance;
    if (cons)
        C->s.solver.tolerance = fmax(FAS_REDUCTION_CONSERVATIVE * c->residual, M->s->solver.tolerance);
    else
        C->s.solver.tolerance = fmax(FAS_REDUCTION * c->residual, keep);
    long steps0 = c->steps, csteps0 = c->coarse_steps;
    double cwork0 = c->coarse_work;
    enum dr_status st = dr_solve(c);
    C->s.solver.tolerance = keep;
    c->ftau = NULL;
    M->coarse_steps += (c->steps - steps0) + (c->coarse_steps - csteps0);
    M->coarse_work += (double)(c->steps - steps0) * (double)c->g.n_cells + (c->coarse_work - cwork0);
    if (st != DR_CONVERGED)
        return -1;
    for (size_t k = 0; k < nc3; k++)
        C->xc0[k] = c->x[k] - C->xc0[k];
    prolong_add(C, M->N, C->xc0, M->x);
    apply_bcs(M, M->t);
    residual(M, 1);
    /* undone when the potential rose by more than its rounding (the sum of the cell energies
     * carries about 1e-16 of |W| per cell; near convergence the change is below it and says
     * nothing, so the correction is kept) */
    if (cons && !(potential_change(M, C->xf0, w0) <= POTENTIAL_ROUNDING * fabs(w0))) {
        memcpy(M->x, C->xf0, sizeof(double) * 3 * M->N);
        residual(M, 1);
        return 1;
    }
    return 0;
}

/* Relaxes M's coarse chain at M->t and moves M->x to its sequenced start. Returns DR_CONVERGED
 * when M->x was set, DR_NOT_CONVERGED when M has no coarse level (M->x untouched), another
 * status when a coarse level failed (M->x untouched, the chain dropped; DR_CANCELED must be
 * honoured). */
static enum dr_status coarse_start(struct mem *M, int depth, int first, struct vl_error *err)
{
    struct coarse *C = coarse_level(M, depth, err);
    if (C == NULL)
        return DR_NOT_CONVERGED;
    struct mem *c = &C->m;
    const size_t nc3 = 3 * c->N;
    c->t = M->t;
    memcpy(C->xprev, c->x, sizeof(double) * nc3);
    long steps0 = c->steps, csteps0 = c->coarse_steps;
    double cwork0 = c->coarse_work;
    enum dr_status st = coarse_start(c, depth + 1, first, err);
    if (st == DR_CANCELED)
        return st;
    int extrapolate = st == DR_CONVERGED;
    if (extrapolate)
        memcpy(C->xstart, c->x, sizeof(double) * nc3);
    st = dr_solve(c);
    M->coarse_steps += (c->steps - steps0) + (c->coarse_steps - csteps0);
    M->coarse_work += (double)(c->steps - steps0) * (double)c->g.n_cells + (c->coarse_work - cwork0);
    if (depth + 1 > M->levels)
        M->levels = depth + 1;
    if (c->levels > M->levels)
        M->levels = c->levels;
    if (st != DR_CONVERGED) {
        coarse_free(C);
        M->child = NULL;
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
            du[k] = c->x[k] - (first ? (d < 2 ? c->g.X[2 * i + (size_t)d] : 0) : C->xprev[k]);
            /* nested iteration with extrapolation: on nested grids u_h - u_2h ~ (u_2h - u_4h) / 4
             * (second order); this level started from u_4h prolonged, so adding a quarter of what
             * its solve changed removes most of the smooth discretisation difference that DR is
             * slowest to remove (the fine solve still converges to its own solution) */
            if (extrapolate)
                du[k] += 0.25 * (c->x[k] - C->xstart[k]);
        }
    }
    vl_mem_grid_prolong(&M->s->geom, &M->g, &c->g, du, uf);
    for (size_t i = 0; i < M->N; i++) {
        for (int d = 0; d < 3; d++) {
            size_t k = 3 * i + (size_t)d;
            M->x[k] = first ? (d < 2 ? M->g.X[2 * i + (size_t)d] : 0) + uf[k] : M->x[k] + uf[k];
        }
    }
    if (M->mn != NULL && c->mn != NULL && M->mn_start == MN_COLD) {
        /* the coarse grid's converged m_n / m_t, interpolated (non-negative weights) */
        for (size_t j = 0; j < c->N; j++) {
            du[3 * j] = c->mn[j] / c->m[j];
            du[3 * j + 1] = du[3 * j + 2] = 0;
        }
        vl_mem_grid_prolong(&M->s->geom, &M->g, &c->g, du, uf);
        for (size_t i = 0; i < M->N; i++)
            M->mn[i] = uf[3 * i];
        M->mn_start = MN_RATIO;
    }
    free(du);
    free(uf);
    if (first)
        vl_log_printf(M->run->log, "grid sequencing: %d x %d relaxed in %ld steps", C->s.geom.cells[0],
                      C->s.geom.cells[1], c->steps);
    else
        vl_log_printf(M->run->log, "grid sequencing: %d x %d relaxed at load factor %g in %ld steps",
                      C->s.geom.cells[0], C->s.geom.cells[1], c->t, c->steps - steps0);
    C->first = 0;
    return DR_CONVERGED;
}

/* --- checkpoints (velum/checkpoint.h; docs/results.md "Checkpoints") ---
 *
 * A membrane run checkpoints between load points: after load point k has converged (and its
 * frame is written), when solver.checkpoint_interval has passed. Every level of the grid
 * sequencing (the fine grid and each coarse grid, sections "L0.", "L1.", ...) saves what the
 * next load point starts from: positions, masses, normal masses, the natural-width cache, its
 * counters and accounts, its samples; a coarse level also its state at the previous load point.
 * The run saves the load point, the frames written (their times; the data is in the frame
 * journal), the reaction rows and the journal's length. */

struct level_state {
    double t, mass_safety, residual, min_residual, strain_energy, kinetic, wext, fscale;
    double error_seconds, coarse_work;
    long steps, resets, mass_updates, retries, next_sample, coarse_steps, corrections;
    int mn_start, levels, first, has_child;
    struct vl_mem_stats stats;
    uint64_t n_samples;
};

struct run_state {
    uint64_t k;       /* the load point done */
    uint64_t frames;  /* frames written */
    uint64_t journal; /* fsynced length of the frame journal */
};

/* One array of a level: its section name's suffix, where it is, its bytes. */
struct level_arr {
    const char *name;
    void *p;
    size_t bytes;
};

static int level_arrays(struct mem *M, struct coarse *C, struct level_arr a[6])
{
    int k = 0;
    a[k++] = (struct level_arr){"x", M->x, 3 * M->N * sizeof(double)};
    a[k++] = (struct level_arr){"m", M->m, M->N * sizeof(double)};
    a[k++] = (struct level_arr){"samples", M->samples, M->n_samples * sizeof(struct sample)};
    if (M->mn != NULL)
        a[k++] = (struct level_arr){"mn", M->mn, M->N * sizeof(double)};
    if (M->wcache != NULL)
        a[k++] = (struct level_arr){"wcache", M->wcache, M->Q * sizeof(double)};
    if (C != NULL)
        a[k++] = (struct level_arr){"xprev", C->xprev, 3 * C->m.N * sizeof(double)};
    return k;
}

static void level_get(const struct mem *M, const struct coarse *C, struct level_state *ls)
{
    memset(ls, 0, sizeof *ls);
    *ls = (struct level_state){M->t, M->mass_safety, M->residual, M->min_residual,
                               M->strain_energy, M->kinetic, M->wext, M->fscale,
                               M->error_seconds, M->coarse_work, M->steps, M->resets,
                               M->mass_updates, M->retries, M->next_sample, M->coarse_steps,
                               M->corrections, M->mn_start, M->levels, C != NULL ? C->first : 0,
                               M->child != NULL, M->stats, M->n_samples};
}

static void level_set(struct mem *M, struct coarse *C, const struct level_state *ls)
{
    M->t = ls->t;
    M->mass_safety = ls->mass_safety;
    M->residual = ls->residual;
    M->min_residual = ls->min_residual;
    M->strain_energy = ls->strain_energy;
    M->kinetic = ls->kinetic;
    M->wext = ls->wext;
    M->fscale = ls->fscale;
    M->error_seconds = ls->error_seconds;
    M->coarse_work = ls->coarse_work;
    M->steps = ls->steps;
    M->resets = ls->resets;
    M->mass_updates = ls->mass_updates;
    M->retries = ls->retries;
    M->next_sample = ls->next_sample;
    M->coarse_steps = ls->coarse_steps;
    M->corrections = ls->corrections;
    M->mn_start = ls->mn_start;
    M->levels = ls->levels;
    M->stats = ls->stats;
    M->n_samples = (size_t)ls->n_samples;
    if (C != NULL)
        C->first = ls->first;
}

static int level_save(struct mem *M, struct coarse *C, int depth, struct vl_ckpt *c,
                      struct vl_error *err)
{
    int rc = VL_OK;
    char name[VL_CKPT_NAME_MAX];
    struct level_state ls;
    level_get(M, C, &ls);
    snprintf(name, sizeof name, "L%d.state", depth);
    CHECK(vl_ckpt_put(c, name, &ls, sizeof ls, err));
    struct level_arr a[6];
    int na = level_arrays(M, C, a);
    for (int k = 0; k < na; k++) {
        snprintf(name, sizeof name, "L%d.%s", depth, a[k].name);
        CHECK(vl_ckpt_put(c, name, a[k].p, a[k].bytes, err));
    }
    if (M->child != NULL)
        CHECK(level_save(&M->child->m, M->child, depth + 1, c, err));
cleanup:
    return rc;
}

/* Restores a level and those below it from c; apply = 0 only checks that every section is
 * there with the size this run needs (building the coarse levels it will fill). */
static int level_load(struct mem *M, struct coarse *C, int depth, const struct vl_ckpt *c,
                      int apply, struct vl_error *err)
{
    int rc = VL_OK;
    char name[VL_CKPT_NAME_MAX];
    struct level_state ls;
    snprintf(name, sizeof name, "L%d.state", depth);
    CHECK(vl_ckpt_get(c, name, &ls, sizeof ls, err));
    if (ls.n_samples > MAX_SAMPLES)
        FAIL(err, VL_ESPEC, "the checkpoint's level %d has %llu samples", depth,
             (unsigned long long)ls.n_samples);
    struct level_state keep;
    level_get(M, C, &keep);
    M->n_samples = (size_t)ls.n_samples; /* the samples' size */
    struct level_arr a[6];
    int na = level_arrays(M, C, a);
    M->n_samples = (size_t)keep.n_samples;
    for (int k = 0; k < na; k++) {
        snprintf(name, sizeof name, "L%d.%s", depth, a[k].name);
        if (vl_ckpt_size(c, name) != a[k].bytes && !(a[k].bytes == 0))
            FAIL(err, VL_ESPEC, "the checkpoint's section %s does not fit this run", name);
        if (apply && a[k].bytes > 0)
            CHECK(vl_ckpt_get(c, name, a[k].p, a[k].bytes, err));
    }
    if (apply)
        level_set(M, C, &ls);
    if (ls.has_child) {
        struct coarse *D = coarse_level(M, depth, err);
        if (D == NULL)
            FAIL(err, VL_ESPEC, "the checkpoint has a coarse level %d this run cannot build",
                 depth + 1);
        CHECK(level_load(&D->m, D, depth + 1, c, apply, err));
    } else if (apply && M->child != NULL) {
        coarse_free(M->child); /* the run had dropped its sequencing */
        M->child = NULL;
    }
cleanup:
    return rc;
}

struct mem_ckpt {
    int on, resumed;
    uint64_t hash;
    double interval, last;
    long written;
    double seconds; /* wall time spent writing them */
    struct run_state at; /* what a resumed run goes on from */
    long step;           /* ... and its step count */
};

/* Writes a checkpoint after load point k when the interval has passed. */
static int mem_ckpt_maybe(struct mem *M, struct frames *fr, size_t k, struct mem_ckpt *ck,
                          struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_ckpt *c = NULL;
    const double t0 = vl_wall_seconds();
    if (t0 - ck->last < ck->interval)
        return VL_OK;
    struct run_state rs = {k, fr->next, 0};
    CHECK(vl_h5_journal_sync(fr->h5, &rs.journal, err));
    c = vl_ckpt_new(ck->hash);
    if (c == NULL)
        FAIL(err, VL_ENOMEM, "out of memory for a checkpoint");
    CHECK(vl_ckpt_put(c, "run", &rs, sizeof rs, err));
    CHECK(vl_ckpt_put(c, "times", fr->times, fr->F * sizeof *fr->times, err));
    if (M->react != NULL)
        CHECK(vl_react_save(M->react, c, err));
    CHECK(level_save(M, NULL, 0, c, err));
    CHECK(vl_ckpt_write(c, M->run->out_dir, err));
    ck->written++;
    ck->seconds += vl_wall_seconds() - t0;
    ck->last = vl_wall_seconds();
cleanup:
    vl_ckpt_free(c);
    return rc;
}

/* Tries the folder's checkpoint: checks all of it, replays the frame journal, restores. */
static int mem_try_resume(struct mem *M, struct frames *fr, struct mem_ckpt *ck,
                          struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_ckpt *c = NULL;
    CHECK(vl_ckpt_read(M->run->out_dir, ck->hash, &c, err));
    CHECK(vl_ckpt_get(c, "run", &ck->at, sizeof ck->at, err));
    if (ck->at.frames > fr->F)
        FAIL(err, VL_ESPEC, "the checkpoint has more frames than this run");
    CHECK(level_load(M, NULL, 0, c, 0, err));
    CHECK(vl_h5_journal_open(fr->h5, ck->at.journal, err));
    CHECK(vl_ckpt_get(c, "times", fr->times, fr->F * sizeof *fr->times, err));
    if (M->react != NULL)
        CHECK(vl_react_load(M->react, c, err));
    CHECK(level_load(M, NULL, 0, c, 1, err));
    fr->next = (size_t)ck->at.frames;
cleanup:
    vl_ckpt_free(c);
    return rc;
}

/* Starts a run's checkpoints: resumes when asked and the checkpoint fits (ck->resumed), else
 * (a refused one is logged) starts over on a fresh result file; then the frame journal. A
 * refusal found after the restore began is VL_EINTERNAL (the state is not the start's). */
static int mem_ckpt_start(struct mem *M, struct frames *fr, struct mem_ckpt *ck,
                          struct vl_error *err)
{
    int rc = VL_OK;
    ck->on = M->s->solver.checkpoint_interval > 0;
    if (!ck->on)
        return VL_OK;
    ck->hash = vl_ckpt_spec_hash(M->s);
    ck->interval = M->s->solver.checkpoint_interval;
    ck->last = vl_wall_seconds();
    if (M->run->resume) {
        struct vl_error why = {0};
        int tr = mem_try_resume(M, fr, ck, &why);
        if (tr == VL_OK) {
            ck->resumed = 1;
            ck->step = M->steps;
            vl_log_printf(M->run->log, "resumed from the checkpoint at step %ld (load factor %g)",
                          M->steps, M->t);
            return VL_OK;
        }
        if (tr != VL_ESPEC)
            FAIL(err, tr, "%s", why.msg);
        vl_log_printf(M->run->log, "checkpoint not used (%s): starting over", why.msg);
        /* what the attempt may have restored before it was refused: the frames the journal
         * replayed, the frame times, the reaction rows (the levels are restored last, after
         * every check) */
        vl_h5_abort(fr->h5);
        fr->h5 = NULL;
        CHECK(open_result(M, fr, err));
        memset(fr->times, 0, fr->F * sizeof *fr->times);
        if (M->react != NULL) {
            vl_react_free(M->react);
            M->react = NULL;
            free(M->support);
            free(M->react_scratch);
            M->support = M->react_scratch = NULL;
            CHECK(react_setup(M, err));
        }
    }
    CHECK(vl_h5_journal_open(fr->h5, 0, err));
cleanup:
    return rc;
}

int vl_mem_run(struct vl_run *r, struct vl_error *err)
{
    int rc = VL_OK;
    struct mem M;
    memset(&M, 0, sizeof M);
    M.s = r->scene;
    M.run = r;
    struct frames fr;
    memset(&fr, 0, sizeof fr);
    double *sched = NULL, *xprev = NULL, *xstart = NULL;
    double t0 = vl_wall_seconds(), t_setup = 0, t_solve = 0, t_out = 0;
    const struct vl_scene *s = r->scene;

    rc = setup(&M, err);
    if (rc == VL_ENUMERIC) /* the conduction solve did not converge */
        vl_run_terminate(r, "not_converged", "%s", err->msg);
    CHECK(rc);
    if (M.theta_node != NULL)
        vl_log_printf(r->log, "thermal: conduction field %.6g .. %.6g K, %d Newton iterations (%ld CG), relative residual %.3e",
                      M.thermal.t_min, M.thermal.t_max, M.thermal.newton_iterations,
                      M.thermal.cg_iterations, M.thermal.residual);
    vl_log_printf(r->log, "grid: %zu nodes, %zu cells (%s, %d x %d), law %s (%d layer%s), wrinkling %s",
                  M.N, M.g.n_cells, s->geom.shape == VL_SHAPE_RECTANGLE ? "rectangle" :
                  s->geom.shape == VL_SHAPE_DISK ? "disk" : "annulus", s->geom.cells[0], s->geom.cells[1],
                  vl_law_name(s->mat.law), s->mat.n_layers, s->mat.n_layers == 1 ? "" : "s",
                  s->mat.wrinkling ? "on" : "off");

    /* the schedule: every load step and every frame's load factor */
    int L = s->solver.load_steps, F = s->output.frames;
    size_t ns = 0;
    sched = vl_calloc((size_t)L + (size_t)F + 1, sizeof *sched);
    xprev = vl_calloc(3 * M.N, sizeof *xprev);
    xstart = vl_calloc(3 * M.N, sizeof *xstart);
    if (sched == NULL || xprev == NULL || xstart == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    for (int k = 1; k <= L; k++)
        sched[ns++] = (double)k / L;
    for (int j = 1; F >= 2 && j < F; j++)
        sched[ns++] = (double)j / (F - 1);
    qsort(sched, ns, sizeof *sched, cmp_double);
    size_t u = 0;
    for (size_t k = 0; k < ns; k++) {
        if (u == 0 || sched[k] - sched[u - 1] > 1e-12)
            sched[u++] = sched[k];
    }
    ns = u;

    fr.fields = s->output.fields;
    fr.F = (size_t)F;
    fr.times = vl_calloc(fr.F, sizeof(double));
    /* frame buffers only for the fields that are written */
    int cellf = (fr.fields & (VL_FIELD_STATE | VL_FIELD_TENSION | VL_FIELD_STRETCH)) != 0;
    size_t scratch = vl_fields_scratch(fr.fields, M.N); /* displacement's */
    if (cellf) {
        fr.state = vl_calloc(M.g.n_cells, sizeof(int8_t));
        fr.tension = vl_calloc(2 * M.g.n_cells, sizeof(double));
        fr.stretch = vl_calloc(2 * M.g.n_cells, sizeof(double));
    }
    if (scratch > 0)
        fr.disp = vl_calloc(scratch, sizeof(double));
    if (!fr.times || (cellf && (!fr.state || !fr.tension || !fr.stretch)) || (scratch > 0 && !fr.disp))
        FAIL(err, VL_ENOMEM, "out of memory");
    CHECK(open_result(&M, &fr, err));
    M.t = 0;
    set_temperature(&M, 0);
    apply_bcs(&M, 0);
    CHECK(react_setup(&M, err));
    struct mem_ckpt ck;
    memset(&ck, 0, sizeof ck);
    CHECK(mem_ckpt_start(&M, &fr, &ck, err));
    if (F >= 2 && !ck.resumed)
        CHECK(write_frame(&M, &fr, err));
    t_setup = vl_wall_seconds() - t0;

    enum dr_status st = DR_CONVERGED;
    for (size_t k = ck.resumed ? (size_t)ck.at.k + 1 : 0; k < ns && st == DR_CONVERGED; k++) {
        M.t = sched[k];
        memcpy(xprev, M.x, sizeof(double) * 3 * M.N);
        memcpy(xstart, M.x, sizeof(double) * 3 * M.N);
        if (s->solver.sequencing && (k == 0 || M.child != NULL) && vl_mem_grid_can_coarsen(&s->geom)) {
            double ts = vl_wall_seconds();
            enum dr_status cst = coarse_start(&M, 0, k == 0, err);
            t_solve += vl_wall_seconds() - ts;
            if (cst == DR_CANCELED) {
                st = DR_CANCELED;
                break;
            }
            if (cst == DR_CONVERGED)
                memcpy(xstart, M.x, sizeof(double) * 3 * M.N);
            else if (k == 0)
                vl_log_printf(r->log, "grid sequencing did not converge on a coarse grid; starting from the flat sheet");
            else
                vl_log_printf(r->log, "grid sequencing did not converge on a coarse grid at load factor %g; "
                              "starting from the last converged state, without sequencing from here on", M.t);
        }
        for (;;) {
            memcpy(M.x, xstart, sizeof(double) * 3 * M.N);
            double ts = vl_wall_seconds();
            st = dr_solve(&M);
            t_solve += vl_wall_seconds() - ts;
            if (st != DR_DIVERGED || M.retries >= MAX_RETRIES)
                break;
            /* roll back to the last converged state and retry with doubled masses */
            M.retries++;
            M.mass_safety *= 2;
            M.mn_start = MN_COLD; /* and normal masses from m_t again */
            vl_log_printf(r->log, "diverged (%s); retry %ld with masses x%g", M.why, M.retries,
                          M.mass_safety / MASS_SAFETY);
            for (size_t q = 0; M.wcache != NULL && q < M.Q; q++)
                M.wcache[q] = -1;
        }
        if (st != DR_CONVERGED)
            break;
        M.wext += dead_work(&M, xprev);
        if (M.react != NULL) {
            react_now(&M);
            CHECK(vl_react_point(M.react, err));
        }
        vl_log_printf(r->log, "load factor %g converged: step %ld, relative residual %.3e, taut/wrinkled/slack %ld/%ld/%ld",
                      M.t, M.steps, M.residual, M.stats.states[0], M.stats.states[1], M.stats.states[2]);
        /* a frame at this load factor? frames sit at j/(F-1) */
        if (F >= 2) {
            double want = (double)fr.next / (F - 1);
            if (fr.next < fr.F && fabs(M.t - want) < 1e-9) {
                double to = vl_wall_seconds();
                CHECK(write_frame(&M, &fr, err));
                t_out += vl_wall_seconds() - to;
            }
        }
        if (ck.on && k + 1 < ns)
            CHECK(mem_ckpt_maybe(&M, &fr, k, &ck, err));
    }
    take_sample(&M, 1);
    switch (st) {
    case DR_CONVERGED:
        vl_run_terminate(r, "converged", "relative residual %.3e < %.3g at every load step (%ld steps, %ld kinetic resets)",
                         M.residual, s->solver.tolerance, M.steps, M.resets);
        break;
    case DR_NOT_CONVERGED:
        vl_run_terminate(r, "not_converged", "%s", M.why);
        rc = VL_ENUMERIC;
        break;
    case DR_TIMEOUT:
        vl_run_terminate(r, "timeout", "%s", M.why);
        rc = VL_ENUMERIC;
        break;
    case DR_DIVERGED:
        vl_run_terminate(r, "diverged", "%s%s", M.why, M.retries ? " (after retries with doubled masses)" : "");
        rc = VL_ENUMERIC;
        break;
    case DR_CANCELED:
        vl_run_terminate(r, "canceled", "stopped by a signal at step %ld", M.steps);
        rc = VL_ECANCELED;
        break;
    }
    if (rc == VL_OK) {
        double to = vl_wall_seconds();
        if (F == 1)
            CHECK(write_frame(&M, &fr, err));
        CHECK(finish_result(&M, &fr, err));
        CHECK(write_preview(&M, err));
        t_out += vl_wall_seconds() - to;
    }
    fill_report(&M, t_setup, t_solve, t_out);
    if (ck.on) {
        json_t *cj = json_pack("{s:f, s:I, s:f}", "interval", ck.interval, "written",
                               (json_int_t)ck.written, "seconds", ck.seconds);
        if (ck.resumed)
            json_object_set_new(cj, "resumed_from",
                                json_pack("{s:I, s:I, s:f}", "step", (json_int_t)ck.step,
                                          "load_step", (json_int_t)ck.at.k + 1, "load_factor",
                                          sched[ck.at.k]));
        json_object_set_new(r->report, "checkpoint", cj);
        if (st != DR_CANCELED && st != DR_TIMEOUT) { /* finished: nothing to go on from */
            vl_ckpt_remove(r->out_dir);
            vl_h5_journal_remove(r->out_dir);
        }
    }
cleanup:
    if (rc != VL_OK && json_object_get(r->report, "steps") == NULL && M.samples != NULL)
        fill_report(&M, t_setup, t_solve, t_out);
    vl_h5_abort(fr.h5);
    free(fr.times);
    free(fr.state);
    free(fr.tension);
    free(fr.stretch);
    free(fr.disp);
    free(sched);
    free(xprev);
    free(xstart);
    teardown(&M);
    return rc;
}
