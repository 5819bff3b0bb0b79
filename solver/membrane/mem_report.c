/* SPDX-License-Identifier: MIT */
/* membrane/mem_report.c: report.json (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"
#include "velum/reactions.h"

#include "mem_internal.h"

/* --- report --- */

static size_t grid_bytes(const struct vl_mem_grid *g)
{
    size_t nn = g->n_nodes, nc = g->n_cells;
    return nn * (2 * 8 + 8 + 1 + 4) + nc * (16 + 8 + VL_MEM_QP * (8 * 8 + 8 + 16) + 4 * 4 + 13 * 8) +
           g->n_segs * (8 + 1 + (g->seg_name != NULL ? 4 : 0));
}

static json_t *history_json(const struct mem *M)
{
    struct vl_jb jb = {0};
    json_t *a = json_array();
    for (size_t k = 0; k < M->hi.n_samples; k++) {
        const struct sample *sm = &M->hi.samples[k];
        json_t *o = json_pack("{s:f, s:I, s:f, s:f}", "wall_seconds", sm->wall, "step",
                              (json_int_t)sm->step, "load_factor", sm->t, "residual",
                              isfinite(sm->residual) ? sm->residual : -1.0);
        if (M->hi.has_ref && isfinite(sm->error))
            vl_jb_set(&jb, o, "error", json_real(sm->error));
        vl_jb_append(&jb, a, o);
    }
    return vl_jb_take(&jb, a);
}

/* report.error: the error against the reference and its headline quantity. */
static void report_error(const struct mem *M, json_t *R)
{
    double l2, linf, qv, qe;
    mem_reference_error(M, &l2, &linf, &qv, &qe);
    json_t *q = json_object();
    if (M->hi.ref.quantity != NULL && isfinite(qe)) {
        vl_jb_set(&M->run->jb, q, M->hi.ref.quantity, json_real(qe));
        char key[96];
        snprintf(key, sizeof key, "%s_value", M->hi.ref.quantity);
        vl_jb_set(&M->run->jb, q, key, json_real(qv));
        snprintf(key, sizeof key, "%s_reference", M->hi.ref.quantity);
        vl_jb_set(&M->run->jb, q, key, json_real(M->hi.ref.scalar));
    }
    if (M->hi.ref.kind == VL_REF_THERMAL_SLACK) {
        vl_jb_set(&M->run->jb, q, "onset_temperature_reference", json_real(M->hi.ref.p[1]));
        vl_jb_set(&M->run->jb, q, "effective_expansion", json_real(M->hi.ref.p[2]));
    }
    json_t *profile = vl_ref_profile_json(&M->hi.ref, 21);
    const int profiled = M->hi.ref.kind == VL_REF_HENCKY_SVK || M->hi.ref.kind == VL_REF_INFLATED_DISK;
    if (profile == NULL && profiled) /* these references have one: NULL is out of memory */
        vl_jb_fail(&M->run->jb, "reference_profile");
    if (profile != NULL) {
        /* the exact axisymmetric references also predict the tensions */
        double tl2, tlinf, wa;
        mem_tension_error(M, &tl2, &tlinf, &wa);
        vl_jb_set(&M->run->jb, q, "tension_l2", json_real(tl2));
        vl_jb_set(&M->run->jb, q, "tension_linf", json_real(tlinf));
    }
    json_t *e = json_object();
    vl_jb_set(&M->run->jb, e, "reference", json_string(vl_reference_name(M->hi.ref.kind)));
    if (profile != NULL)
        vl_jb_set(&M->run->jb, e, "reference_profile", profile);
    vl_jb_set(&M->run->jb, e, "l2", isfinite(l2) ? json_real(l2) : json_null());
    vl_jb_set(&M->run->jb, e, "quantities", q);
    vl_jb_set(&M->run->jb, e, "source", json_string(M->hi.ref.source));
    vl_jb_set(&M->run->jb, R, "error", e);
    vl_jb_set(&M->run->jb, e, "linf", isfinite(linf) ? json_real(linf) : json_null());
}

/* report.plan.mesh of a region: gmsh's time and .msh size, the cells of every level and the
 * bytes the levels' meshes hold (also in plan.arrays as "meshes"). */
static json_t *plan_mesh(const struct vl_mem_levels *lv, int imported, json_int_t *bytes)
{
    json_t *cells = json_array();
    *bytes = 0;
    for (int l = 0; l < lv->n; l++) {
        const struct vl_mesh *m = &lv->mesh[l];
        if (json_array_append_new(cells, json_integer((json_int_t)m->n_cells)) != 0) {
            json_decref(cells);
            return NULL; /* the caller's vl_jb_set records the missing key */
        }
        *bytes += (json_int_t)(m->n_nodes * (2 * sizeof(double) + (l > 0 ? sizeof(int32_t) : 0)) +
                               m->n_cells * 4 * sizeof(int32_t) + m->n_edges * 3 * sizeof(int32_t));
    }
    return json_pack("{s:s, s:f, s:I, s:i, s:o, s:I}", "mesher", imported ? "imported" : "gmsh", "gmsh_seconds",
                     lv->gmsh_seconds, "msh_bytes", (json_int_t)lv->msh_bytes, "levels", lv->n,
                     "cells", cells, "bytes", *bytes);
}

/* report.plan: which force terms and which arrays this scene needed. */
static void report_plan(const struct mem *M, json_t *R)
{
    json_t *terms = json_array();
    vl_jb_append(&M->run->jb, terms, json_string(M->s->mat.wrinkling ? "internal_relaxed" : "internal"));
    const char *names[] = {"pressure", "traction", "gravity"};
    const enum vl_load_type types[] = {VL_LOAD_PRESSURE, VL_LOAD_TRACTION, VL_LOAD_GRAVITY};
    for (int k = 0; k < 3; k++) {
        for (int l = 0; l < M->s->n_loads; l++) {
            if (M->s->loads[l].type == types[k]) {
                vl_jb_append(&M->run->jb, terms, json_string(names[k]));
                break;
            }
        }
    }
    if (M->ld.theta_q != NULL)
        vl_jb_append(&M->run->jb, terms, json_string("thermal_stretch"));
    if (M->ld.theta_node != NULL) {
        vl_jb_append(&M->run->jb, terms, json_string("conduction"));
        vl_jb_set(&M->run->jb, R, "thermal", vl_thermal_report(&M->ld.thermal));
    }
    json_t *arrays = json_deep_copy(M->arrays);
    vl_jb_set(&M->run->jb, arrays, "grid", json_integer((json_int_t)grid_bytes(&M->g)));
    json_t *mesh = NULL;
    if (M->lv != NULL) {
        json_int_t mb;
        mesh = plan_mesh(M->lv, M->s->geom.shape == VL_SHAPE_MESH, &mb);
        vl_jb_set(&M->run->jb, arrays, "meshes", json_integer(mb));
    }
    json_int_t bytes = 0;
    const char *key;
    json_t *v;
    json_object_foreach(arrays, key, v)
        bytes += json_integer_value(v);
    vl_jb_set(&M->run->jb, R, "plan", json_pack("{s:o, s:s, s:i, s:s, s:o, s:I}", "terms", terms, "law",
                                             vl_law_name(M->s->mat.law), "layers", M->s->mat.n_layers,
                                             "damping", M->s->solver.damping == VL_DAMP_KINETIC ? "kinetic" : "viscous",
                                             "arrays", arrays, "bytes", bytes));
    if (M->lv != NULL)
        vl_jb_set(&M->run->jb, json_object_get(R, "plan"), "mesh", mesh);
}

void mem_fill_report(struct mem *M, double setup, double solve, double output)
{
    json_t *R = M->run->report;
    long free_dof = 0;
    for (size_t i = 0; i < M->N; i++)
        for (int d = 0; d < 3; d++)
            free_dof += !mem_held(M, i, d);
    vl_jb_set(&M->run->jb, R, "steps", json_integer(M->st.steps));
    vl_jb_set(&M->run->jb, R, "nodes", json_integer((json_int_t)M->N));
    vl_jb_set(&M->run->jb, R, "cells", json_integer((json_int_t)M->g.n_cells));
    vl_jb_set(&M->run->jb, R, "dof", json_integer(free_dof));
    vl_jb_set(&M->run->jb, R, "phases", json_pack("{s:f, s:f, s:f}", "setup", setup, "solve", solve,
                                               "output", output));
    vl_jb_set(&M->run->jb, R, "residual", isfinite(M->st.residual) ? json_real(M->st.residual) : json_null());
    vl_jb_set(&M->run->jb, R, "energy", json_pack("{s:f, s:f, s:f, s:n}", "kinetic", M->st.kinetic,
                                               "strain", isfinite(M->st.strain_energy) ? M->st.strain_energy : 0.0,
                                               "external_work", M->st.wext, "balance_error"));
    /* fictitious-mass DR: dt = 1; the Gerschgorin bound guarantees a stable step of at least
     * 2 / sqrt(4 / safety) */
    vl_jb_set(&M->run->jb, R, "stability", json_pack("{s:f, s:f, s:I, s:s, s:I, s:I}", "dt", 1.0,
                                                  "dt_stable", 2.0 / sqrt(4.0 / M->ms.mass_safety),
                                                  "retries", (json_int_t)M->st.retries,
                                                  "mass_rule", M->ms.mn ? "gerschgorin, directional (normal and tangent)" : "gerschgorin",
                                                  "mass_updates", (json_int_t)M->ms.mass_updates,
                                                  "kinetic_resets", (json_int_t)M->st.resets));
    double area[3] = {0, 0, 0}, total = 0;
    for (size_t c = 0; c < M->g.n_cells; c++) {
        struct vl_mat_eval e;
        mem_cell_eval(M, c, M->st.x, &e);
        if (e.state >= 0 && e.state < 3)
            area[e.state] += M->g.cell_area[c];
        total += M->g.cell_area[c];
    }
    vl_jb_set(&M->run->jb, R, "states", json_pack("{s:f, s:f, s:f}", "taut", area[0] / total,
                                               "wrinkled", area[1] / total, "slack", area[2] / total));
    if (M->hi.has_ref)
        report_error(M, R);
    vl_jb_set(&M->run->jb, R, "history", history_json(M));
    if (M->rx.react != NULL && vl_react_samples(M->rx.react) > 0) {
        /* the force the relative residual is measured against (N): the free nodes' residuals,
         * which the balance equals, sum to at most sqrt(3) n_free residual force_scale */
        json_t *rj = vl_react_report(M->rx.react);
        vl_jb_set(&M->run->jb, rj, "force_scale", json_real(M->st.fscale));
        vl_jb_set(&M->run->jb, R, "reactions", rj);
    }
    vl_jb_set(&M->run->jb, R, "sequencing", json_pack("{s:b, s:i, s:I, s:I, s:f}", "used", M->sq.levels > 0,
                                                   "levels", M->sq.levels, "coarse_steps",
                                                   (json_int_t)M->sq.coarse_steps, "corrections",
                                                   (json_int_t)M->sq.corrections,
                                                   "coarse_work_fine_steps",
                                                   M->g.n_cells ? M->sq.coarse_work / (double)M->g.n_cells : 0.0));
    if (M->s->solver.nonlinear_cg) {
        /* the fine level's nonlinear CG (its coarse levels' are in the coarse work); the
         * preconditioner's CPU time in units of the mean force evaluation's */
        const struct mem_ncg_stats *nc = &M->nc;
        double per_eval = nc->evaluations > 0 ? nc->eval_cpu / (double)nc->evaluations : 0.0;
        vl_jb_set(&M->run->jb, R, "nonlinear_cg",
                  json_pack("{s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:f}", "iterations", (json_int_t)nc->iterations,
                            "force_evaluations", (json_int_t)nc->evaluations, "tangents",
                            (json_int_t)nc->assemblies, "v_cycles", (json_int_t)nc->cycles, "finished",
                            (json_int_t)nc->finished, "handed_over", (json_int_t)nc->handed_over,
                            "switches", (json_int_t)nc->switches,
                            "preconditioner_fine_steps", per_eval > 0 ? nc->prec_cpu / per_eval : 0.0));
    }
    report_plan(M, R);
}

