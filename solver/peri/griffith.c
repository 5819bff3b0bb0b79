/* SPDX-License-Identifier: MIT */
/* peri/griffith.c: the griffith reference of a peridynamic run (physics.md P4).
 *
 * Scene: a rectangle with fracture (critical_stretch or fracture_energy) and elastic bonds, one
 * straight notch centred on the plate (a centre crack of length 2a; edge cracks are not
 * supported), loaded only by equal, ramped normal tractions t on the two opposite edges whose
 * normal is perpendicular to the notch; no boundary conditions, temperature or initial state.
 * Mass-proportional damping (solver.damping) is allowed, and is what keeps the loading
 * quasi-static.
 *
 * Measurement: the remote stress sigma = (t / h) min(time / ramp, 1) at the first step at which
 * a bond crossing the crack line more than one lattice spacing past a notch tip is broken (the
 * crack has grown; the bonds at the tip itself may break earlier in a nonlocal model). Only the
 * bonds that cross the line beyond the tips are watched, so the check costs a small fraction of
 * the bond loop, and it stops once the crack has grown. Reference: sigma_c of
 * solver/reference/peri_refs.c (Griffith with Feddersen's width factor). */
#include "griffith.h"

#include "velum/common.h"
#include "velum/jsonb.h"
#include "velum/peri_refs.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GRIFFITH_MAX_CRACK_WIDTH 0.7 /* 2a / W where the secant width factor holds (0.3%) */
#define GRIFFITH_MIN_A_HORIZONS 2.0  /* a / delta: the crack long against the horizon */

/* The load direction of the two tractions: 0 = x (left, right), 1 = y (bottom, top), or -1. */
static int load_axis(const struct vl_scene *s)
{
    if (s->n_loads != 2)
        return -1;
    const struct vl_load *a = &s->loads[0], *b = &s->loads[1];
    if (a->type != VL_LOAD_TRACTION || b->type != VL_LOAD_TRACTION || !a->has_normal ||
        !b->has_normal)
        return -1;
    int lr = (a->edge == VL_EDGE_LEFT && b->edge == VL_EDGE_RIGHT) ||
             (a->edge == VL_EDGE_RIGHT && b->edge == VL_EDGE_LEFT);
    int bt = (a->edge == VL_EDGE_BOTTOM && b->edge == VL_EDGE_TOP) ||
             (a->edge == VL_EDGE_TOP && b->edge == VL_EDGE_BOTTOM);
    return lr ? 0 : bt ? 1 : -1;
}

static void need(char *buf, size_t cap, const char *what)
{
    size_t len = strlen(buf);
    snprintf(buf + len, cap - len, "%s%s", len ? "; " : "", what);
}

void vl_peri_griffith_validate(const struct vl_scene *s, struct vl_problems *probs)
{
    if (s->model != VL_MODEL_PERIDYNAMIC || s->reference != VL_REF_GRIFFITH)
        return;
    const struct vl_peri_material *m = &s->pmat;
    const struct vl_geometry *g = &s->geom;
    char miss[1024] = "";
    if (g->shape != VL_SHAPE_RECTANGLE)
        need(miss, sizeof miss, "a rectangle");
    if (!m->has_critical_stretch && !m->has_fracture_energy)
        need(miss, sizeof miss, "fracture (critical_stretch or fracture_energy)");
    if (m->has_viscoelastic || m->has_plastic || m->bending)
        need(miss, sizeof miss, "elastic bonds (no viscoelastic, plastic or bending)");
    if (s->temp.type != VL_TEMP_NONE)
        need(miss, sizeof miss, "no temperature");
    if (s->n_bcs != 0)
        need(miss, sizeof miss, "no boundary conditions");
    if (s->initial.stretch[0] != 1.0 || s->initial.stretch[1] != 1.0 ||
        s->initial.perturbation != 0.0 || s->initial.velocity[0] != 0.0 ||
        s->initial.velocity[1] != 0.0 || s->initial.velocity[2] != 0.0 ||
        s->initial.curvature != 0.0)
        need(miss, sizeof miss, "no initial stretch, perturbation, velocity or curvature");
    int axis = load_axis(s);
    if (axis < 0) {
        need(miss, sizeof miss, "exactly two loads, normal tractions on two opposite edges "
                                "(left and right, or bottom and top)");
    } else {
        const struct vl_load *a = &s->loads[0], *b = &s->loads[1];
        if (!(a->normal > 0.0) || a->normal != b->normal)
            need(miss, sizeof miss, "equal positive (tensile) normal tractions");
        if (!(a->ramp > 0.0) || a->ramp != b->ramp)
            need(miss, sizeof miss, "the same ramp (seconds, > 0) on both tractions");
    }
    if (g->n_notches != 1)
        need(miss, sizeof miss, "exactly one notch (the crack)");
    if (miss[0] == '\0' && g->shape == VL_SHAPE_RECTANGLE) {
        const struct vl_notch *n = &g->notches[0];
        /* the crack runs along x when the load is along y, and the other way round */
        int along = 1 - axis;
        double len = hypot(n->to[0] - n->from[0], n->to[1] - n->from[1]);
        double across_d = fabs(n->to[axis] - n->from[axis]);
        double width = along == 0 ? g->width : g->height;   /* across the load */
        double length = along == 0 ? g->height : g->width;  /* along the load */
        double ca = 0.5 * (n->from[along] + n->to[along]);
        double cb = 0.5 * (n->from[axis] + n->to[axis]);
        double a = 0.5 * len, dx = g->spacing, delta = m->horizon;
        char msg[256];
        if (!(len > 0.0) || across_d > 1e-6 * len) {
            snprintf(msg, sizeof msg, "a straight notch along %s, perpendicular to the tractions "
                     "on %s", along == 0 ? "x" : "y",
                     axis == 1 ? "bottom and top" : "left and right");
            need(miss, sizeof miss, msg);
        } else {
            if (fabs(ca - 0.5 * width) > dx || fabs(cb - 0.5 * length) > dx) {
                snprintf(msg, sizeof msg, "a centre crack: the notch centred on the plate within "
                         "one spacing (its centre is at [%g, %g] m; edge cracks are not "
                         "supported)", along == 0 ? ca : cb, along == 0 ? cb : ca);
                need(miss, sizeof miss, msg);
            }
            if (2.0 * a > GRIFFITH_MAX_CRACK_WIDTH * width) {
                snprintf(msg, sizeof msg, "a crack 2a = %g m at most %g of the plate width %g m "
                         "(the finite-width factor's range)", 2.0 * a, GRIFFITH_MAX_CRACK_WIDTH,
                         width);
                need(miss, sizeof miss, msg);
            }
            if (a < GRIFFITH_MIN_A_HORIZONS * delta) {
                snprintf(msg, sizeof msg, "a half crack length a = %g m at least %g horizons "
                         "(%g m), so that Griffith's continuum criterion applies", a,
                         GRIFFITH_MIN_A_HORIZONS, GRIFFITH_MIN_A_HORIZONS * delta);
                need(miss, sizeof miss, msg);
            }
            if (length < width) {
                snprintf(msg, sizeof msg, "a plate at least as long along the load (%g m) as it "
                         "is wide across it (%g m)", length, width);
                need(miss, sizeof miss, msg);
            }
        }
    }
    if (miss[0] != '\0')
        vl_problems_add(probs, "/reference/solution",
                        "griffith needs a peridynamic rectangle with fracture, elastic bonds, one "
                        "centre notch and ramped normal tractions on the two opposite edges "
                        "perpendicular to it as its only loads; missing: %s", miss);
}

int vl_peri_griffith_init(struct vl_peri_griffith *g, const struct vl_scene *s,
                          const struct vl_peri_plan *p, struct vl_error *err)
{
    int rc = VL_OK;
    memset(g, 0, sizeof *g);
    if (s->model != VL_MODEL_PERIDYNAMIC || s->reference != VL_REF_GRIFFITH)
        return VL_OK;
    if (!(p->features & VL_PERI_FRACTURE) || s->geom.n_notches != 1)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "griffith: the scene has no fracture or not one notch");
    g->on = 1;
    const struct vl_peri_material *m = &s->pmat;
    const struct vl_notch *n = &s->geom.notches[0];
    int axis = load_axis(s);
    g->width = axis == 1 ? s->geom.width : s->geom.height;
    g->a = 0.5 * hypot(n->to[0] - n->from[0], n->to[1] - n->from[1]);
    g->g0 = m->has_fracture_energy ? m->fracture_energy
                                   : vl_ref_griffith_g0(m->young, m->critical_stretch, m->horizon);
    g->sigma_inf = vl_ref_griffith_stress_infinite(m->young, g->g0, g->a);
    g->width_factor = vl_ref_griffith_width_factor(g->a, g->width);
    g->sigma_ref = vl_ref_griffith_stress(m->young, g->g0, g->a, g->width);
    g->sigma_full = s->loads[0].normal / m->thickness;
    g->ramp = s->loads[0].ramp;
    g->t_grown = g->sigma_grown = g->ext_grown = NAN;
    g->step_grown = -1;

    /* the crack line: centre c, direction e, normal q */
    double c[2] = {0.5 * (n->from[0] + n->to[0]), 0.5 * (n->from[1] + n->to[1])};
    double e[2] = {(n->to[0] - n->from[0]) / (2.0 * g->a), (n->to[1] - n->from[1]) / (2.0 * g->a)};
    double q[2] = {-e[1], e[0]};
    for (int pass = 0; pass < 2; pass++) {
        size_t k_out = 0;
        for (size_t i = 0; i < p->n; i++) {
            const double *Xi = p->X + 2 * i;
            double di = (Xi[0] - c[0]) * q[0] + (Xi[1] - c[1]) * q[1];
            for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
                size_t j = (size_t)p->nbr[k];
                if (j <= i)
                    continue;
                const double *Xj = p->X + 2 * j;
                double dj = (Xj[0] - c[0]) * q[0] + (Xj[1] - c[1]) * q[1];
                if (!((di <= 0.0 && dj > 0.0) || (dj <= 0.0 && di > 0.0)))
                    continue;
                double t = di / (di - dj);
                double ui = (Xi[0] - c[0]) * e[0] + (Xi[1] - c[1]) * e[1];
                double uj = (Xj[0] - c[0]) * e[0] + (Xj[1] - c[1]) * e[1];
                double ext = fabs(ui + t * (uj - ui)) - g->a;
                if (!(ext > p->spacing))
                    continue;
                if (pass == 1) {
                    g->watch[k_out] = k;
                    g->ext[k_out] = ext;
                }
                k_out++;
            }
        }
        if (pass == 0) {
            g->n_watch = k_out;
            g->watch = vl_malloc_array(k_out > 0 ? k_out : 1, sizeof *g->watch);
            g->ext = vl_malloc_array(k_out > 0 ? k_out : 1, sizeof *g->ext);
            if (g->watch == NULL || g->ext == NULL)
                VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the griffith bonds");
        }
    }
cleanup:
    return rc;
}

void vl_peri_griffith_free(struct vl_peri_griffith *g)
{
    free(g->watch);
    free(g->ext);
    free(g->err);
    memset(g, 0, sizeof *g);
}

void vl_peri_griffith_step(struct vl_peri_griffith *g, const struct vl_peri_state *st, long step)
{
    if (!g->on || g->grown)
        return;
    const uint8_t *alive = st->alive;
    double far = -1.0;
    for (size_t w = 0; w < g->n_watch; w++) {
        if (!alive[g->watch[w]] && g->ext[w] > far)
            far = g->ext[w];
    }
    if (far < 0.0)
        return;
    g->grown = 1;
    g->step_grown = step;
    g->t_grown = st->t;
    double f = g->ramp > 0.0 && st->t < g->ramp ? st->t / g->ramp : 1.0;
    g->sigma_grown = g->sigma_full * f;
    g->ext_grown = far;
}

int vl_peri_griffith_sample(struct vl_peri_griffith *g)
{
    if (!g->on)
        return VL_OK;
    if (g->n_err == g->cap_err) {
        size_t cap = g->cap_err ? 2 * g->cap_err : 256;
        double *e = realloc(g->err, cap * sizeof *e);
        if (e == NULL)
            return VL_ENOMEM;
        g->err = e;
        g->cap_err = cap;
    }
    g->err[g->n_err++] = g->grown ? fabs(g->sigma_grown / g->sigma_ref - 1.0) : NAN;
    return VL_OK;
}

json_t *vl_peri_griffith_error_json(const struct vl_peri_griffith *g, double end_time)
{
    struct vl_jb jb = {0};
    json_t *q = json_pack("{s:f, s:f, s:f, s:f, s:f, s:f, s:I}", "critical_stress_reference",
                          g->sigma_ref, "critical_stress_infinite_plate", g->sigma_inf,
                          "width_factor", g->width_factor, "fracture_energy", g->g0,
                          "half_crack_length", g->a, "remote_stress_at_end",
                          g->sigma_full * (g->ramp > 0.0 && end_time < g->ramp
                                               ? end_time / g->ramp : 1.0),
                          "watched_bonds", (json_int_t)g->n_watch);
    if (q == NULL)
        return NULL;
    if (!g->grown) {
        char detail[256];
        snprintf(detail, sizeof detail, "the crack did not grow before end_time %g s (remote "
                 "stress reached %g Pa, reference %g Pa): no critical stress measured", end_time,
                 json_real_value(json_object_get(q, "remote_stress_at_end")), g->sigma_ref);
        return json_pack("{s:s, s:n, s:n, s:o, s:s, s:s}", "reference", "griffith", "l2", "linf",
                         "quantities", q, "detail", detail, "source", vl_ref_griffith_source);
    }
    double e = fabs(g->sigma_grown / g->sigma_ref - 1.0);
    vl_jb_set(&jb, q, "critical_stress", json_real(e));
    vl_jb_set(&jb, q, "critical_stress_value", json_real(g->sigma_grown));
    vl_jb_set(&jb, q, "growth_time", json_real(g->t_grown));
    vl_jb_set(&jb, q, "growth_step", json_integer((json_int_t)g->step_grown));
    vl_jb_set(&jb, q, "growth_past_tip", json_real(g->ext_grown));
    char detail[256];
    snprintf(detail, sizeof detail, "the crack grew at t = %g s (a bond %g m past a tip broke): "
             "remote stress %g Pa against sigma_c = %g Pa", g->t_grown, g->ext_grown,
             g->sigma_grown, g->sigma_ref);
    return vl_jb_take(&jb, json_pack("{s:s, s:f, s:f, s:o, s:s, s:s}", "reference", "griffith",
                                     "l2", e, "linf", e, "quantities", q, "detail", detail,
                                     "source", vl_ref_griffith_source));
}
