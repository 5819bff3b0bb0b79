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
           g->n_segs * (8 + 1);
}

static json_t *history_json(const struct mem *M)
{
    json_t *a = json_array();
    for (size_t k = 0; k < M->hi.n_samples; k++) {
        const struct sample *sm = &M->hi.samples[k];
        json_t *o = json_pack("{s:f, s:I, s:f, s:f}", "wall_seconds", sm->wall, "step",
                              (json_int_t)sm->step, "load_factor", sm->t, "residual",
                              isfinite(sm->residual) ? sm->residual : -1.0);
        if (M->hi.has_ref && isfinite(sm->error))
            json_object_set_new(o, "error", json_real(sm->error));
        json_array_append_new(a, o);
    }
    return a;
}

/* report.error: the error against the reference and its headline quantity. */
static void report_error(const struct mem *M, json_t *R)
{
    double l2, linf, qv, qe;
    mem_reference_error(M, &l2, &linf, &qv, &qe);
    json_t *q = json_object();
    if (M->hi.ref.quantity != NULL && isfinite(qe)) {
        json_object_set_new(q, M->hi.ref.quantity, json_real(qe));
        char key[96];
        snprintf(key, sizeof key, "%s_value", M->hi.ref.quantity);
        json_object_set_new(q, key, json_real(qv));
        snprintf(key, sizeof key, "%s_reference", M->hi.ref.quantity);
        json_object_set_new(q, key, json_real(M->hi.ref.scalar));
    }
    if (M->hi.ref.kind == VL_REF_THERMAL_SLACK) {
        json_object_set_new(q, "onset_temperature_reference", json_real(M->hi.ref.p[1]));
        json_object_set_new(q, "effective_expansion", json_real(M->hi.ref.p[2]));
    }
    json_t *profile = vl_ref_profile_json(&M->hi.ref, 21);
    if (profile != NULL) {
        /* the exact axisymmetric references also predict the tensions */
        double tl2, tlinf, wa;
        mem_tension_error(M, &tl2, &tlinf, &wa);
        json_object_set_new(q, "tension_l2", json_real(tl2));
        json_object_set_new(q, "tension_linf", json_real(tlinf));
    }
    json_t *e = json_object();
    json_object_set_new(e, "reference", json_string(vl_reference_name(M->hi.ref.kind)));
    if (profile != NULL)
        json_object_set_new(e, "reference_profile", profile);
    json_object_set_new(e, "l2", isfinite(l2) ? json_real(l2) : json_null());
    json_object_set_new(e, "quantities", q);
    json_object_set_new(e, "source", json_string(M->hi.ref.source));
    json_object_set_new(R, "error", e);
    json_object_set_new(e, "linf", isfinite(linf) ? json_real(linf) : json_null());
}

/* report.plan: which force terms and which arrays this scene needed. */
static void report_plan(const struct mem *M, json_t *R)
{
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
    if (M->ld.theta_q != NULL)
        json_array_append_new(terms, json_string("thermal_stretch"));
    if (M->ld.theta_node != NULL) {
        json_array_append_new(terms, json_string("conduction"));
        json_object_set_new(R, "thermal", vl_thermal_report(&M->ld.thermal));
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

void mem_fill_report(struct mem *M, double setup, double solve, double output)
{
    json_t *R = M->run->report;
    long free_dof = 0;
    for (size_t i = 0; i < M->N; i++)
        for (int d = 0; d < 3; d++)
            free_dof += !mem_held(M, i, d);
    json_object_set_new(R, "steps", json_integer(M->st.steps));
    json_object_set_new(R, "nodes", json_integer((json_int_t)M->N));
    json_object_set_new(R, "cells", json_integer((json_int_t)M->g.n_cells));
    json_object_set_new(R, "dof", json_integer(free_dof));
    json_object_set_new(R, "phases", json_pack("{s:f, s:f, s:f}", "setup", setup, "solve", solve,
                                               "output", output));
    json_object_set_new(R, "residual", isfinite(M->st.residual) ? json_real(M->st.residual) : json_null());
    json_object_set_new(R, "energy", json_pack("{s:f, s:f, s:f, s:n}", "kinetic", M->st.kinetic,
                                               "strain", isfinite(M->st.strain_energy) ? M->st.strain_energy : 0.0,
                                               "external_work", M->st.wext, "balance_error"));
    /* fictitious-mass DR: dt = 1; the Gerschgorin bound guarantees a stable step of at least
     * 2 / sqrt(4 / safety) */
    json_object_set_new(R, "stability", json_pack("{s:f, s:f, s:I, s:s, s:I, s:I}", "dt", 1.0,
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
    json_object_set_new(R, "states", json_pack("{s:f, s:f, s:f}", "taut", area[0] / total,
                                               "wrinkled", area[1] / total, "slack", area[2] / total));
    if (M->hi.has_ref)
        report_error(M, R);
    json_object_set_new(R, "history", history_json(M));
    if (M->rx.react != NULL && vl_react_samples(M->rx.react) > 0) {
        /* the force the relative residual is measured against (N): the free nodes' residuals,
         * which the balance equals, sum to at most sqrt(3) n_free residual force_scale */
        json_t *rj = vl_react_report(M->rx.react);
        json_object_set_new(rj, "force_scale", json_real(M->st.fscale));
        json_object_set_new(R, "reactions", rj);
    }
    json_object_set_new(R, "sequencing", json_pack("{s:b, s:i, s:I, s:I, s:f}", "used", M->sq.levels > 0,
                                                   "levels", M->sq.levels, "coarse_steps",
                                                   (json_int_t)M->sq.coarse_steps, "corrections",
                                                   (json_int_t)M->sq.corrections,
                                                   "coarse_work_fine_steps",
                                                   M->g.n_cells ? M->sq.coarse_work / (double)M->g.n_cells : 0.0));
    report_plan(M, R);
}

