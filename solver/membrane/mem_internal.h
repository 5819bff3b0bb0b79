/* SPDX-License-Identifier: MIT */
/* membrane/mem_internal.h: the membrane job's state and the functions its modules share
 * (internal to solver/membrane/; the model's interface is velum/run.h's vl_mem_run).
 *
 * The job (physics.md 3) runs a load schedule of dynamic relaxations with kinetic (Barnes) or
 * viscous (Underwood) damping on Gerschgorin fictitious masses, with divergence detection, grid
 * sequencing and multigrid corrections, frames, result.h5, result.xdmf and the report:
 *   mem_state.c   setup and teardown, the residual, the masses
 *   mem_loads.c   boundary conditions, temperatures, dead loads
 *   mem_react.c   reactions and load totals
 *   mem_history.c error against the reference, history samples
 *   mem_dr.c      one dynamic relaxation at a load factor
 *   mem_seq.c     grid sequencing and FAS corrections (the coarse levels)
 *   mem_krylov.c  the secant subspace step of a relaxation on a wrinkled sheet
 *   mem_ncg.c     the nonlinear preconditioned CG relaxation (solver.method "nonlinear_cg"),
 *                 with mem_lmg.c's line multigrid as its preconditioner
 *   mem_hybrid.c  that method's relaxation: DR until the state counts settle, then the CG
 *   mem_output.c  result.h5 frames, result.xdmf, preview.svg
 *   mem_report.c  report.json
 *   mem_ckpt.c    checkpoints and resume
 *   mem_run.c     the load schedule (vl_mem_run)
 *
 * DR runs with dt = 1 and masses m_i = safety * (1/4) sum_j |K_ij| (Gerschgorin row sums of the
 * current tangent bound), so lambda_max(M^-1 K) <= 4/safety < 4 and the central difference is
 * stable. Masses are recomputed every MASS_UPDATE steps and only grow within a load point. */
#ifndef VELUM_MEM_INTERNAL_H
#define VELUM_MEM_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "velum/material.h"
#include "velum/membrane.h"
#include "velum/reference.h"
#include "velum/run.h"
#include "velum/thermal.h"

struct mem;
struct coarse;

#define MASS_SAFETY 2.0 /* m = MASS_SAFETY * rows / 4 */
#define MAX_SAMPLES 512 /* history samples kept (thinned by half when full) */

enum dr_status { DR_CONVERGED, DR_NOT_CONVERGED, DR_DIVERGED, DR_TIMEOUT, DR_CANCELED, DR_FAILED };

/* Where a relaxation's normal masses start (directional masses). A flat sheet carries no tension
 * yet: m_n = m_t, falling at most NORMAL_MASS_DECAY per update. A grid that converged before (a
 * multigrid correction, the next load point) keeps its own m_n; a grid started from a converged
 * coarser one takes that grid's m_n / m_t, interpolated, times its own m_t. Either way the
 * update rule then holds m_n >= its Gerschgorin bound and >= NORMAL_MASS_DECAY x the start. */
enum mn_start { MN_COLD, MN_WARM, MN_RATIO };

struct sample {
    double wall, step, t, residual, error, ke, strain, wext;
};

/* The relaxation's state: positions, velocities, residual, its norms and counters. */
struct mem_state {
    double *x, *v, *r;
    double *rprev, *snap; /* viscous damping: the previous residual, the load step's start */
    double *wcache;       /* natural-width cache (laws without a closed form) */
    double t;             /* current load factor */
    double residual, min_residual, strain_energy, kinetic, wext, fscale;
    struct vl_mem_stats stats;
    long steps, resets, retries;
    char why[512]; /* what ended the relaxation, when it did not converge */
};

/* The fictitious masses and the stiffness bounds they come from. */
struct mem_masses {
    double *m;
    double *mn, *nrm, *kg, *rows_n; /* directional masses: normal mass, node normals (3 per node),
                                       geometric stiffness per sub-triangle, normal rows; NULL
                                       with isotropic masses */
    double *kq, *rows;              /* stiffness bound per sub-triangle, Gerschgorin rows */
    double mass_safety;
    int mn_start; /* where the next relaxation's normal masses start (enum mn_start) */
    long mass_updates;
};

/* Loads, boundary conditions and temperatures. */
struct mem_loads {
    double *fdead; /* dead loads (tractions, gravity) at full load: n_dead groups x 3N, one group
                      per distinct ramp (usually one) */
    int n_dead;
    double dead_ramp[VL_MAX_LOADS];
    int16_t *bc_of;   /* index of the boundary condition prescribing each node, -1 free */
    int16_t *bc_c;    /* 3N: the condition prescribing each component, -1 free; only in a scene
                         with partial conditions or point loads (velum/conditions.h); NULL: a
                         node's bc_of holds all three */
    long point_node[VL_MAX_LOADS]; /* a point load's node (-1 for other loads) */
    double area_max;  /* largest nodal area (the scale of a nodal pressure force) */
    double theta_start;
    double *theta_target, *theta_q;
    double *theta_node;             /* conduction: the solved nodal temperatures (velum/thermal.h) */
    struct vl_thermal_info thermal; /* ... and what that solve did */
    double arc_t; /* the load factor the curved edges' F0 was last set for (NAN: never) */
    double load_full[VL_MAX_LOADS][3]; /* each load's total force at full load */
};

/* Reactions (velum/reactions.h), on the fine level of a scene with boundaries or loads only:
 * the record, the force each support exerts on its nodes (minus their residual, 3 per node,
 * written by mem_residual()), a scratch for the pressure resultant. */
struct mem_react {
    struct vl_react *react;
    double *support, *react_scratch;
    int react_oom; /* a reaction sample could not be stored: reported at the end */
};

/* The history samples and the reference they measure the error against. */
struct mem_history {
    struct sample *samples;
    size_t n_samples;
    long next_sample;
    int has_ref;
    struct vl_ref ref;
    double error_seconds; /* time spent computing the true error for the history */
};

/* Grid sequencing and multigrid: this level's place in the chain and its accounts. */
struct mem_seq {
    int coarse;           /* 1 on a grid-sequencing level: no progress lines of its own */
    int levels;           /* coarser levels used */
    struct coarse *child; /* the next coarser level, kept over the load points */
    double *ftau;         /* multigrid (FAS) coarse levels: the fine-to-coarse defect force, added
                             to the residual while non-NULL */
    long coarse_steps;    /* steps on coarser grids */
    double coarse_work;   /* ... and their cell-steps */
    long corrections;     /* multigrid (FAS) coarse-grid corrections applied to this level */
};

/* What one relaxation carries from step to step besides struct mem_state (mem_dr.c). */
struct dr_loop {
    long mass_every; /* steps between mass updates */
    long local;      /* steps of this relaxation */
    long improved_at, last_cycle;
    long fas_every; /* 0: no more corrections at this load point */
    double ke_prev, peak_prev, c_visc;
    double win_start, pre_cycle; /* best residual at the window's start, and before the last
                                    correction */
    double improved_min;
    int restart, growth, cycled;
};

/* The secant subspace step of a relaxation on a wrinkled sheet (mem_krylov.c): the last
 * KR_PAIRS secant pairs between the relaxation's rest states, and the last rest state. */
#define KR_PAIRS 6
struct mem_krylov_at {
    int32_t n, head, have0; /* pairs stored, the next slot, whether x0, r0 hold a rest state */
    int32_t pad;
    int64_t at; /* the relaxation's step (struct dr_loop local) at that rest state */
};
struct mem_krylov {
    double *buf; /* (2 KR_PAIRS + 2) x 3N: dx[KR_PAIRS], dr[KR_PAIRS], x0, r0; NULL until used */
    struct mem_krylov_at c;
};

/* What the nonlinear preconditioned CG relaxations of a level did (mem_ncg.c), summed over its
 * relaxations: iterations, force evaluations (the tangent's cell-wise differences are none),
 * assemblies, V-cycles, relaxations it finished and those it left to dynamic relaxation, the
 * switches from dynamic relaxation to it (mem_hybrid.c), and the CPU seconds of its force
 * evaluations and of its preconditioner (the tangent's set-up and updates, factorisations and
 * V-cycles). */
struct mem_ncg_stats {
    long iterations, evaluations, assemblies, cycles, finished, handed_over, switches;
    double eval_cpu, prec_cpu;
};

/* Called at the top of every step of the fine level's relaxation (mem_dr_loop) while set: a
 * nonzero return stops the relaxation with DR_FAILED (the error is the hook's to keep). */
typedef int (*mem_step_hook)(struct mem *M, void *ctx);

struct mem {
    const struct vl_scene *s;
    struct vl_run *run;
    struct vl_mat_plan plan;
    struct vl_mem_grid g; /* the grid and its sizes: N nodes, Q = cells x VL_MEM_QP */
    size_t N, Q;
    struct mem_state st;
    struct mem_masses ms;
    struct mem_loads ld;
    struct mem_react rx;
    struct mem_history hi;
    struct mem_seq sq;
    struct dr_loop dr;
    struct mem_krylov kr;
    struct mem_ncg_stats nc;
    json_t *arrays; /* what setup allocated, name -> bytes (report.plan.arrays) */
    /* a region's meshes (grid_mesh.c): the nested levels, shared by the chain's levels and
       owned by the fine one (lv_owned), and this level's place in them */
    struct vl_mem_levels *lv;
    int lv_owned, level;
    mem_step_hook hook;
    void *hook_ctx;
    /* called after every completed step of this level's relaxation (mem_dr_loop) while set: a
     * nonzero return ends the relaxation there with DR_NOT_CONVERGED, the residual evaluated at
     * M->st.x (the switch from DR to the nonlinear CG, mem_hybrid.c) */
    mem_step_hook settle;
    void *settle_ctx;
};

/* One level of the grid sequencing below a finer one (mem_seq.c). */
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

/* The result file being written (mem_output.c). */
struct frames {
    struct vl_h5 *h5;
    unsigned fields;
    size_t F, next;
    double *times;
    int8_t *state;
    double *tension, *stretch, *disp;
};

/* mem_state.c */
int mem_setup(struct mem *M, struct vl_error *err);
void mem_teardown(struct mem *M);
void *mem_take(struct mem *M, const char *name, size_t n, size_t size);
void mem_residual(struct mem *M, int bound);
void mem_update_masses(struct mem *M, int fresh);

/* mem_loads.c */
double mem_load_mult(double t, double ramp);
double mem_pressure_now(const struct mem *M);
void mem_apply_bcs(struct mem *M, double t);
/* Whether component d of node i is prescribed. */
/* On a mesh's grid: whether boundary segment k lies on the named segment `segment` of a
 * condition or load (1 + its index; 0 = all). */
static inline int mem_seg_on(const struct vl_mem_grid *g, size_t k, int segment)
{
    return segment == 0 || g->seg_name[k] == segment - 1;
}

static inline int mem_held(const struct mem *M, size_t i, int d)
{
    return M->ld.bc_c != NULL ? M->ld.bc_c[3 * i + (size_t)d] >= 0 : M->ld.bc_of[i] >= 0;
}
void mem_restore_motion(struct mem *M);
void mem_set_temperature(struct mem *M, double t);
int mem_dead_groups(struct mem *M);
void mem_build_dead_loads(struct mem *M);
/* Boundary segment k under traction load L: 0 when L does not act on it, else its end nodes
 * (a, b) and its vector d = X_b - X_a with length len. */
int mem_traction_segment(const struct vl_mem_grid *g, const struct vl_load *L, size_t k,
                         int32_t *a, int32_t *b, double d[2], double *len);
/* The length a traction acts over on boundary segment k of chord length len: on an arc of a
 * region the arc's own, so that the arc's loads total the traction times its true length (the
 * chords alone fall short by (pi/n)^2/6 on a circle of n of them); else len. */
double mem_traction_length(const struct mem *M, size_t k, double len);
double mem_dead_work(const struct mem *M, const double *x_from);

/* mem_react.c */
void mem_react_now(struct mem *M);
int mem_react_setup(struct mem *M, struct vl_error *err);

/* mem_history.c */
void mem_cell_eval(const struct mem *M, size_t c, const double *x, struct vl_mat_eval *e);
void mem_tension_error(const struct mem *M, double *l2, double *linf, double *wrinkled_area);
void mem_reference_error(const struct mem *M, double *l2, double *linf, double *qval,
                         double *qerr);
void mem_take_sample(struct mem *M, int final);
void mem_maybe_sample(struct mem *M);

/* mem_dr.c: mem_dr_solve relaxes at M->st.t from M->st.x; mem_dr_loop goes on with a
 * relaxation whose state (struct mem_state, struct dr_loop, the masses) is already set. */
enum dr_status mem_dr_solve(struct mem *M);
enum dr_status mem_dr_loop(struct mem *M);
void mem_dr_begin(struct mem *M); /* a relaxation's start at rest, as mem_dr_solve's */

/* mem_krylov.c: mem_krylov_rest is called where the relaxation is at rest (velocity zero, the
 * residual evaluated at M->st.x); it records the state and, when the step applies, moves
 * M->st.x (returns 1; the residual evaluated there, one step counted per force evaluation).
 * mem_krylov_clear forgets the history (a new relaxation); mem_krylov_alloc makes the buffer
 * (a resumed checkpoint that has one), VL_OK or VL_ENOMEM. */
int mem_krylov_rest(struct mem *M);
void mem_krylov_clear(struct mem *M);
int mem_krylov_alloc(struct mem *M);
void mem_krylov_free(struct mem *M);

/* mem_levels.c: the grid of a level (a structured grid, or a level of the region's meshes,
 * meshed with gmsh on the fine level's first setup), the level below's place, and the
 * prolongation of nodal values from the level below (C = M->sq.child) */
int mem_grid_setup(struct mem *M, struct vl_error *err);
void mem_coarse_grid(const struct mem *M, struct coarse *C);
void mem_prolong_weights(const struct mem *M, struct coarse *C);
void mem_prolong(const struct mem *M, const struct coarse *C, const double *uc, double *uf);
void mem_levels_teardown(struct mem *M);

/* mem_seq.c */
void mem_coarse_free(struct coarse *C);
struct coarse *mem_coarse_level(struct mem *M, int depth, struct vl_error *err);
int mem_smooth_taut(const struct mem *M);
int mem_fas_cycle(struct mem *M);
enum dr_status mem_coarse_start(struct mem *M, int depth, int first, struct vl_error *err);

/* mem_output.c */
int mem_write_frame(struct mem *M, struct frames *fr, struct vl_error *err);
int mem_open_result(struct mem *M, struct frames *fr, struct vl_error *err);
int mem_finish_result(struct mem *M, struct frames *fr, struct vl_error *err);
int mem_write_preview(const struct mem *M, struct vl_error *err);

/* mem_report.c */
void mem_fill_report(struct mem *M, double setup, double solve, double output);

#endif
