/* SPDX-License-Identifier: MIT */
/* membrane/mem_react.c: the reactions of the supports and the loads' totals (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"
#include "velum/reactions.h"

#include "mem_internal.h"

/* --- reactions (velum/reactions.h; docs/results.md "Reactions") --- */

/* The loads' total forces at full load: a traction's sum of its segment forces, gravity's
 * rho h g times the sheet's area; pressure follows the sheet and is summed when asked. */
static void react_load_totals(struct mem *M)
{
    const struct vl_mem_grid *g = &M->g;
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        double *t = M->ld.load_full[l];
        t[0] = t[1] = t[2] = 0;
        if (L->type == VL_LOAD_TRACTION) {
            for (size_t k = 0; k < g->n_segs; k++) {
                int32_t a, b;
                double dd[2], len;
                if (!mem_traction_segment(g, L, k, &a, &b, dd, &len))
                    continue;
                const double dx = dd[0], dy = dd[1];
                /* w / len is exactly 1 off the arcs of regions (mem_traction_length) */
                const double w = mem_traction_length(M, k, len), s = w / len;
                t[0] += L->has_normal ? L->normal * dy * s : w * L->vec[0];
                t[1] += L->has_normal ? -L->normal * dx * s : w * L->vec[1];
                t[2] += L->has_normal ? 0 : w * L->vec[2];
            }
        } else if (L->type == VL_LOAD_POINT) {
            for (int d = 0; d < 3; d++)
                t[d] = L->vec[d];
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
void mem_react_now(struct mem *M)
{
    const int32_t *nodes;
    double *force;
    const size_t *first;
    size_t nh = vl_react_held(M->rx.react, &nodes, &force, &first);
    for (size_t k = 0; k < nh; k++)
        memcpy(force + 3 * k, M->rx.support + 3 * (size_t)nodes[k], 3 * sizeof(double));
    for (int b = 0; M->ld.bc_c != NULL && b < M->s->n_bcs; b++) {
        /* a node two conditions share in different components: each its own components */
        for (size_t k = first[b]; k < first[b + 1]; k++) {
            for (int d = 0; d < 3; d++) {
                if (M->ld.bc_c[3 * (size_t)nodes[k] + (size_t)d] != b)
                    force[3 * k + (size_t)d] = 0.0;
            }
        }
    }
    double loads[3 * VL_MAX_LOADS];
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        double a = mem_load_mult(M->st.t, L->ramp), *o = loads + 3 * l;
        for (int d = 0; d < 3; d++)
            o[d] = a * M->ld.load_full[l][d];
        if (L->type == VL_LOAD_PRESSURE && a * L->value != 0) {
            memset(M->rx.react_scratch, 0, sizeof(double) * 3 * M->N);
            vl_mem_pressure_forces(&M->g, a * L->value, M->st.x, M->rx.react_scratch);
            for (size_t i = 0; i < M->N; i++) {
                for (int d = 0; d < 3; d++)
                    o[d] += M->rx.react_scratch[3 * i + (size_t)d];
            }
        }
    }
    vl_react_eval(M->rx.react, M->st.t, (double)M->st.steps, M->st.x, M->g.X, loads, NULL);
}

/* Sets up the reactions of a scene with boundaries or loads (none otherwise), and the support
 * forces of the start, before any residual: one force evaluation at M->st.x that leaves the run's
 * state (and its natural-width cache) alone. */
int mem_react_setup(struct mem *M, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = M->s;
    double *f = NULL;
    if (s->n_bcs == 0 && s->n_loads == 0)
        return VL_OK;
    VL_CHECK(vl_react_new(s, (size_t)s->output.frames, &M->rx.react, err));
    for (size_t i = 0; i < M->N; i++) {
        if (M->ld.bc_c != NULL) { /* every condition that holds a component of the node */
            const int16_t *c = M->ld.bc_c + 3 * i;
            for (int d = 0; d < 3; d++) {
                if (c[d] >= 0 && (d == 0 || c[d] != c[0]) && (d < 2 || c[2] != c[1]))
                    VL_CHECK(vl_react_hold(M->rx.react, c[d], i, err));
            }
        } else if (M->ld.bc_of[i] >= 0) {
            VL_CHECK(vl_react_hold(M->rx.react, M->ld.bc_of[i], i, err));
        }
    }
    VL_CHECK(vl_react_ready(M->rx.react, err));
    react_load_totals(M);
    int pressure = 0;
    for (int l = 0; l < s->n_loads; l++)
        pressure |= s->loads[l].type == VL_LOAD_PRESSURE;
    if (pressure)
        M->rx.react_scratch = mem_take(M, "pressure_resultant_scratch", 3 * M->N, sizeof(double));
    if (pressure && M->rx.react_scratch == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the reactions of %zu nodes", M->N);
    if (s->n_bcs > 0) { /* loads alone hold no node: no support forces to keep */
        M->rx.support = mem_take(M, "support_force", 3 * M->N, sizeof(double));
        f = vl_calloc(3 * M->N, sizeof *f);
        if (M->rx.support == NULL || f == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the reactions of %zu nodes", M->N);
        vl_mem_forces(&M->g, &M->plan, M->ld.theta_q, M->st.x, mem_pressure_now(M), f, NULL, NULL, NULL, NULL);
    }
    for (size_t i = 0; i < M->N; i++) {
        for (int d = 0; M->ld.bc_of[i] >= 0 && d < 3; d++) {
            if (!mem_held(M, i, d)) {
                M->rx.support[3 * i + (size_t)d] = 0.0;
                continue;
            }
            double fd = 0;
            for (int k = 0; k < M->ld.n_dead; k++)
                fd += mem_load_mult(M->st.t, M->ld.dead_ramp[k]) * M->ld.fdead[(size_t)k * 3 * M->N + 3 * i + (size_t)d];
            M->rx.support[3 * i + (size_t)d] = -(f[3 * i + (size_t)d] + fd);
        }
    }
    mem_react_now(M);
    VL_CHECK(vl_react_point(M->rx.react, err)); /* the start of the load-displacement curve */
cleanup:
    free(f);
    return rc;
}

