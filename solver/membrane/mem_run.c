/* SPDX-License-Identifier: MIT */
/* membrane/mem_run.c: the membrane job: its load schedule (physics.md 3) (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"
#include "velum/checkpoint.h"
#include "velum/fields.h"
#include "velum/output_extra.h"
#include "velum/reactions.h"

#include "mem_internal.h"
#include "mem_ckpt.h"

#define MAX_RETRIES 3 /* retries with doubled masses after a divergence */

/* The schedule and what a load point needs besides the levels. */
struct sched {
    double *t; /* every load step's and frame's load factor, sorted, distinct */
    size_t n;
    double *xprev;  /* the state at the last converged load point (the dead loads' work) */
    double *xstart; /* this load point's start (a retry goes back to it) */
};

/* One membrane job. */
struct job {
    struct vl_run *r;
    struct mem M;
    struct frames fr;
    struct sched sc;
    struct mem_ckpt ck;
    double t0, t_setup, t_solve, t_out;
};

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The schedule: every load step and every frame's load factor. */
static int sched_build(struct sched *sc, const struct vl_scene *s, size_t N, struct vl_error *err)
{
    int rc = VL_OK;
    int L = s->solver.load_steps, F = s->output.frames;
    size_t ns = 0;
    sc->t = vl_calloc((size_t)L + (size_t)F + 1, sizeof *sc->t);
    sc->xprev = vl_calloc(3 * N, sizeof *sc->xprev);
    sc->xstart = vl_calloc(3 * N, sizeof *sc->xstart);
    if (sc->t == NULL || sc->xprev == NULL || sc->xstart == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    for (int k = 1; k <= L; k++)
        sc->t[ns++] = (double)k / L;
    for (int j = 1; F >= 2 && j < F; j++)
        sc->t[ns++] = (double)j / (F - 1);
    qsort(sc->t, ns, sizeof *sc->t, cmp_double);
    size_t u = 0;
    for (size_t k = 0; k < ns; k++) {
        if (u == 0 || sc->t[k] - sc->t[u - 1] > 1e-12)
            sc->t[u++] = sc->t[k];
    }
    sc->n = u;
cleanup:
    return rc;
}

/* Frame buffers, only for the fields that are written. */
static int frames_alloc(struct frames *fr, const struct mem *M, struct vl_error *err)
{
    int rc = VL_OK;
    fr->fields = M->s->output.fields;
    fr->F = (size_t)M->s->output.frames;
    fr->times = vl_calloc(fr->F, sizeof(double));
    int cellf = (fr->fields & (VL_FIELD_STATE | VL_FIELD_TENSION | VL_FIELD_STRETCH)) != 0;
    size_t scratch = vl_fields_scratch(fr->fields, M->N); /* displacement's */
    if (cellf) {
        fr->state = vl_calloc(M->g.n_cells, sizeof(int8_t));
        fr->tension = vl_calloc(2 * M->g.n_cells, sizeof(double));
        fr->stretch = vl_calloc(2 * M->g.n_cells, sizeof(double));
    }
    if (scratch > 0)
        fr->disp = vl_calloc(scratch, sizeof(double));
    if (!fr->times || (cellf && (!fr->state || !fr->tension || !fr->stretch)) || (scratch > 0 && !fr->disp))
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
cleanup:
    return rc;
}

static void frames_free(struct frames *fr)
{
    vl_h5_abort(fr->h5);
    free(fr->times);
    free(fr->state);
    free(fr->tension);
    free(fr->stretch);
    free(fr->disp);
}

static void log_grid(const struct mem *M)
{
    const struct vl_scene *s = M->s;
    if (M->ld.theta_node != NULL)
        vl_log_printf(M->run->log, "thermal: conduction field %.6g .. %.6g K, %d Newton iterations (%ld CG), relative residual %.3e",
                      M->ld.thermal.t_min, M->ld.thermal.t_max, M->ld.thermal.newton_iterations,
                      M->ld.thermal.cg_iterations, M->ld.thermal.residual);
    if (M->lv != NULL && s->geom.shape == VL_SHAPE_REGION)
        vl_log_printf(M->run->log, "mesh: gmsh meshed the region in %.3f s (%zu bytes of .msh, %zu cells); %d nested levels",
                      M->lv->gmsh_seconds, M->lv->msh_bytes, M->lv->mesh[0].n_cells, M->lv->n);
    else if (M->lv != NULL)
        vl_log_printf(M->run->log, "mesh: the imported mesh as %zu quadrilaterals, %d nested levels",
                      M->lv->mesh[0].n_cells, M->lv->n);
    vl_log_printf(M->run->log, "grid: %zu nodes, %zu cells (%s, %d x %d), law %s (%d layer%s), wrinkling %s",
                  M->N, M->g.n_cells, s->geom.shape == VL_SHAPE_RECTANGLE ? "rectangle" :
                  s->geom.shape == VL_SHAPE_DISK ? "disk" : s->geom.shape == VL_SHAPE_REGION ? "region" : s->geom.shape == VL_SHAPE_MESH ? "mesh" : "annulus", s->geom.cells[0], s->geom.cells[1],
                  vl_law_name(s->mat.law), s->mat.n_layers, s->mat.n_layers == 1 ? "" : "s",
                  s->mat.wrinkling ? "on" : "off");
}

/* Setup up to the first load point: the fine level, the schedule, the result file, the start's
 * reactions, the checkpoints (a resume) and the first frame. */
static int job_start(struct job *J, struct vl_error *err)
{
    int rc = VL_OK;
    struct mem *M = &J->M;
    rc = mem_setup(M, err);
    if (rc == VL_ENUMERIC) /* the conduction solve did not converge */
        vl_run_terminate(J->r, "not_converged", "%s", err->msg);
    VL_CHECK(rc);
    log_grid(M);
    VL_CHECK(sched_build(&J->sc, M->s, M->N, err));
    VL_CHECK(frames_alloc(&J->fr, M, err));
    VL_CHECK(mem_open_result(M, &J->fr, err));
    M->st.t = 0;
    mem_set_temperature(M, 0);
    mem_apply_bcs(M, 0);
    VL_CHECK(mem_react_setup(M, err));
    J->ck.xprev = J->sc.xprev;
    J->ck.xstart = J->sc.xstart;
    J->ck.n_points = J->sc.n;
    VL_CHECK(mem_ckpt_start(M, &J->fr, &J->ck, err));
    if (J->ck.on) { /* checkpoints inside the fine level's relaxations too */
        M->hook = mem_ckpt_step;
        M->hook_ctx = &J->ck;
    }
    if (J->fr.F >= 2 && !J->ck.resumed)
        VL_CHECK(mem_write_frame(M, &J->fr, err));
    J->t_setup = vl_wall_seconds() - J->t0;
cleanup:
    return rc;
}

/* The grid sequencing's start of load point k (M->st.x moves to it when a coarse chain relaxed
 * there). DR_CANCELED when a coarse level was stopped. */
static enum dr_status point_sequence(struct job *J, size_t k, struct vl_error *err)
{
    struct mem *M = &J->M;
    const struct vl_scene *s = M->s;
    if (!(s->solver.sequencing && (k == 0 || M->sq.child != NULL) &&
          (vl_mem_grid_can_coarsen(&s->geom) || M->level > 0)))
        return DR_CONVERGED;
    double ts = vl_wall_seconds();
    enum dr_status cst = mem_coarse_start(M, 0, k == 0, err);
    J->t_solve += vl_wall_seconds() - ts;
    if (cst == DR_CANCELED)
        return DR_CANCELED;
    if (cst == DR_CONVERGED)
        memcpy(J->sc.xstart, M->st.x, sizeof(double) * 3 * M->N);
    else if (k == 0)
        vl_log_printf(J->r->log, "grid sequencing did not converge on a coarse grid; starting from the flat sheet");
    else
        vl_log_printf(J->r->log, "grid sequencing did not converge on a coarse grid at load factor %g; "
                      "starting from the last converged state, without sequencing from here on", M->st.t);
    return DR_CONVERGED;
}

/* Relaxes the current load point from J->sc.xstart, retrying a divergence with doubled masses
 * from there; mid: first goes on with the relaxation a checkpoint restored. */
static enum dr_status point_relax(struct job *J, int mid)
{
    struct mem *M = &J->M;
    enum dr_status st;
    for (;;) {
        double ts = vl_wall_seconds();
        if (mid) {
            /* what the relaxation's start set and the checkpoint does not hold: the load
             * factor's temperatures and the curved edges' motion on every level */
            mem_set_temperature(M, M->st.t);
            mem_restore_motion(M);
            st = mem_dr_loop(M);
            mid = 0;
        } else {
            memcpy(M->st.x, J->sc.xstart, sizeof(double) * 3 * M->N);
            st = mem_dr_solve(M);
        }
        J->t_solve += vl_wall_seconds() - ts;
        if (st != DR_DIVERGED || M->st.retries >= MAX_RETRIES)
            return st;
        /* roll back to the last converged state and retry with doubled masses */
        M->st.retries++;
        M->ms.mass_safety *= 2;
        M->ms.mn_start = MN_COLD; /* and normal masses from m_t again */
        vl_log_printf(J->r->log, "diverged (%s); retry %ld with masses x%g", M->st.why, M->st.retries,
                      M->ms.mass_safety / MASS_SAFETY);
        for (size_t q = 0; M->st.wcache != NULL && q < M->Q; q++)
            M->st.wcache[q] = -1;
    }
}

/* After load point k converged: its work and reactions, its frame, a checkpoint. */
static int point_end(struct job *J, size_t k, struct vl_error *err)
{
    int rc = VL_OK;
    struct mem *M = &J->M;
    struct frames *fr = &J->fr;
    M->st.wext += mem_dead_work(M, J->sc.xprev);
    if (M->rx.react != NULL) {
        mem_react_now(M);
        VL_CHECK(vl_react_point(M->rx.react, err));
    }
    vl_log_printf(J->r->log, "load factor %g converged: step %ld, relative residual %.3e, taut/wrinkled/slack %ld/%ld/%ld",
                  M->st.t, M->st.steps, M->st.residual, M->st.stats.states[0], M->st.stats.states[1],
                  M->st.stats.states[2]);
    /* a frame at this load factor? frames sit at j/(F-1) */
    if (fr->F >= 2) {
        double want = (double)fr->next / (double)(fr->F - 1);
        if (fr->next < fr->F && fabs(M->st.t - want) < 1e-9) {
            double to = vl_wall_seconds();
            VL_CHECK(mem_write_frame(M, fr, err));
            J->t_out += vl_wall_seconds() - to;
        }
    }
    if (J->ck.on && k + 1 < J->sc.n)
        VL_CHECK(mem_ckpt_maybe(M, fr, k, &J->ck, err));
cleanup:
    return rc;
}

/* The load points from the first (or the resumed one) on, while they converge. */
static int job_points(struct job *J, enum dr_status *st, struct vl_error *err)
{
    int rc = VL_OK;
    struct mem *M = &J->M;
    *st = DR_CONVERGED;
    int mid = J->ck.resumed && J->ck.at.mid; /* resumed inside load point at.k's relaxation */
    size_t k0 = !J->ck.resumed ? 0 : mid ? (size_t)J->ck.at.k : (size_t)J->ck.at.k + 1;
    for (size_t k = k0; k < J->sc.n; k++, mid = 0) {
        J->ck.k = k;
        if (!mid) {
            M->st.t = J->sc.t[k];
            memcpy(J->sc.xprev, M->st.x, sizeof(double) * 3 * M->N);
            memcpy(J->sc.xstart, M->st.x, sizeof(double) * 3 * M->N);
            *st = point_sequence(J, k, err);
            if (*st == DR_CANCELED)
                break;
        }
        *st = point_relax(J, mid);
        if (*st == DR_FAILED) { /* a checkpoint inside the relaxation could not be written */
            *err = J->ck.err;
            rc = J->ck.rc;
            goto cleanup;
        }
        if (*st != DR_CONVERGED)
            break;
        VL_CHECK(point_end(J, k, err));
    }
cleanup:
    return rc;
}

/* report.termination from the last relaxation's status; the run's return code. */
static int job_terminate(struct job *J, enum dr_status st)
{
    struct vl_run *r = J->r;
    const struct mem *M = &J->M;
    switch (st) {
    case DR_CONVERGED:
        vl_run_terminate(r, "converged", "relative residual %.3e < %.3g at every load step (%ld steps, %ld kinetic resets)",
                         M->st.residual, M->s->solver.tolerance, M->st.steps, M->st.resets);
        return VL_OK;
    case DR_NOT_CONVERGED:
        vl_run_terminate(r, "not_converged", "%s", M->st.why);
        return VL_ENUMERIC;
    case DR_TIMEOUT:
        vl_run_terminate(r, "timeout", "%s", M->st.why);
        return VL_ENUMERIC;
    case DR_DIVERGED:
        vl_run_terminate(r, "diverged", "%s%s", M->st.why, M->st.retries ? " (after retries with doubled masses)" : "");
        return VL_ENUMERIC;
    case DR_CANCELED:
        vl_run_terminate(r, "canceled", "stopped by a signal at step %ld", M->st.steps);
        return VL_ECANCELED;
    case DR_FAILED:
        break;
    }
    return VL_EINTERNAL;
}

/* report.checkpoint; a finished run's checkpoint and frame journal are removed. */
static void job_checkpoint_report(struct job *J, enum dr_status st)
{
    struct vl_run *r = J->r;
    const struct mem_ckpt *ck = &J->ck;
    json_t *cj = json_pack("{s:f, s:I, s:f}", "interval", ck->interval, "written",
                           (json_int_t)ck->written, "seconds", ck->seconds);
    if (ck->resumed)
        vl_jb_set(&r->jb, cj, "resumed_from",
                            json_pack("{s:I, s:I, s:f, s:b}", "step", (json_int_t)ck->step,
                                      "load_step", (json_int_t)ck->at.k + 1, "load_factor",
                                      J->sc.t[ck->at.k], "within_load_step", (int)ck->at.mid));
    vl_jb_set(&r->jb, r->report, "checkpoint", cj);
    if (st != DR_CANCELED && st != DR_TIMEOUT) { /* finished: nothing to go on from */
        vl_ckpt_remove(r->out_dir);
        vl_h5_journal_remove(r->out_dir);
    }
}

/* The end of a run: the final sample, the termination, the result files of a converged run,
 * the report. */
static int job_finish(struct job *J, enum dr_status st, struct vl_error *err)
{
    int rc = VL_OK;
    struct mem *M = &J->M;
    mem_take_sample(M, 1);
    rc = job_terminate(J, st);
    if (rc == VL_OK) {
        double to = vl_wall_seconds();
        if (J->fr.F == 1)
            VL_CHECK(mem_write_frame(M, &J->fr, err));
        VL_CHECK(mem_finish_result(M, &J->fr, err));
        VL_CHECK(mem_write_preview(M, err));
        J->t_out += vl_wall_seconds() - to;
    }
    mem_fill_report(M, J->t_setup, J->t_solve, J->t_out);
    if (J->ck.on)
        job_checkpoint_report(J, st);
cleanup:
    return rc;
}

int vl_mem_run(struct vl_run *r, struct vl_error *err)
{
    int rc = VL_OK;
    struct job *J = vl_calloc(1, sizeof *J);
    if (J == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    J->r = r;
    J->M.s = r->scene;
    J->M.run = r;
    J->t0 = vl_wall_seconds();
    enum dr_status st;
    VL_CHECK(job_start(J, err));
    VL_CHECK(job_points(J, &st, err));
    rc = job_finish(J, st, err);
cleanup:
    if (J != NULL) {
        if (rc != VL_OK && json_object_get(r->report, "steps") == NULL && J->M.hi.samples != NULL)
            mem_fill_report(&J->M, J->t_setup, J->t_solve, J->t_out);
        frames_free(&J->fr);
        free(J->sc.t);
        free(J->sc.xprev);
        free(J->sc.xstart);
        mem_teardown(&J->M);
        free(J);
    }
    return rc;
}
