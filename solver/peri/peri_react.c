/* SPDX-License-Identifier: MIT */
/* peri/peri_react.c: reactions of a peridynamic run (peri_react.h; docs/results.md "Reactions").
 *
 * Node i moves by m_i a_i = f_i + R_i, f_i the bond, bending, load and contact forces the last
 * evaluation summed into st->f, R_i the support's force (0 on a free node). A held node's
 * acceleration is its prescribed one (zero but for a harmonic velocity edge), so
 * R_i = m_i a_i - f_i: the reaction includes the inertia of the held nodes. The rate of momentum
 * is sum m_i a_i: f_i - zeta m_i v_i on a free node (the integrator's damping, a force of no
 * boundary and no load, reported as the drag), the prescribed one on a held node. The loads' totals are computed from their own definitions, not from
 * st->f: a traction's nodal forces, gravity on the sheet's mass, the follower pressure from each
 * node's least-squares deformation gradient (as the force pass makes it), the impactor's contact
 * force from the sphere's. So the balance R + F + drag - dP/dt = F - sum f_i checks that the bond,
 * bending and contact forces are internal (sum to zero) and that the loads put on the nodes
 * what they total. Costs O(n) per row (the free nodes' sum on the run's threads); rows are made at
 * history samples and frames only. */

#include "peri_react.h"
#include "pressure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

static double ramp_at(double ramp, double t)
{
    if (!(ramp > 0.0) || t >= ramp)
        return 1.0;
    return t > 0.0 ? t / ramp : 0.0;
}

int vl_peri_react_init(struct vl_peri_react *pr, const struct vl_scene *s,
                       const struct vl_peri_plan *p, size_t frames, struct vl_error *err)
{
    int rc = VL_OK;
    memset(pr, 0, sizeof *pr);
    if (p->n_bcs == 0 && s->n_loads == 0)
        return VL_OK;
    VL_CHECK(vl_react_new(s, frames, &pr->r, err));
    for (size_t i = 0; p->n_bcs > 0 && i < p->n; i++) {
        if (p->bc_c != NULL) { /* every condition that holds a component of the node */
            const int8_t *c = p->bc_c + 3 * i;
            for (int d = 0; d < 3; d++) {
                if (c[d] >= 0 && (d == 0 || c[d] != c[0]) && (d < 2 || c[2] != c[1]))
                    VL_CHECK(vl_react_hold(pr->r, c[d], i, err));
            }
        } else if (p->bc_of[i] >= 0) {
            VL_CHECK(vl_react_hold(pr->r, p->bc_of[i], i, err));
        }
    }
    VL_CHECK(vl_react_ready(pr->r, err));
    pr->part = vl_calloc(6 * ((p->n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK) + 1, sizeof *pr->part);
    if (pr->part == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the reaction sums");
    double mass = 0.0;
    for (size_t i = 0; i < p->n; i++)
        mass += p->mass[i];
    for (int l = 0; l < p->n_loads; l++) {
        const struct vl_peri_load *ld = &p->loads[l];
        for (int c = 0; c < 3; c++) {
            double t = 0.0;
            if (ld->type == VL_LOAD_GRAVITY)
                t = mass * ld->g[c];
            for (size_t m = 0; ld->type == VL_LOAD_TRACTION && m < ld->n_nodes; m++)
                t += ld->force[3 * m + (size_t)c];
            pr->load_full[l][c] = t;
        }
    }
cleanup:
    return rc;
}

void vl_peri_react_free(struct vl_peri_react *pr)
{
    vl_react_free(pr->r);
    pr->r = NULL;
    free(pr->part);
    pr->part = NULL;
}

/* The resultant of the follower pressure pr on the sheet: sum over nodes of
 * pr A_i (F e1 x F e2), F the node's least-squares gradient over its intact bonds (with
 * fracture a node whose bonds no longer span the plane carries none). Where the bond kernel made
 * every node's F e1 x F e2 in the last force pass, the sum of the forces as that pass put them on
 * the nodes (O(n)); else the least squares here, a pass over every bond. */
static void pressure_resultant(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                               double pr, double out[3])
{
    if (vl_peri_pressure_total(p, st, pr, out))
        return;
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    out[0] = out[1] = out[2] = 0.0;
    for (size_t i = 0; i < p->n; i++) {
        double a[3][2] = {{0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}};
        double kxx = 0.0, kxy = 0.0, kyy = 0.0;
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            if (frac && !st->alive[k])
                continue;
            const size_t j = (size_t)p->nbr[k];
            const double w = vl_peri_bond_beta(p, k) * p->area[j];
            const double xx = p->X[2 * j] - p->X[2 * i], xy = p->X[2 * j + 1] - p->X[2 * i + 1];
            for (int c = 0; c < 3; c++) {
                const double e = st->y[3 * j + (size_t)c] - st->y[3 * i + (size_t)c];
                a[c][0] += w * e * xx;
                a[c][1] += w * e * xy;
            }
            kxx += w * xx * xx;
            kxy += w * xx * xy;
            kyy += w * xy * xy;
        }
        const double det = kxx * kyy - kxy * kxy;
        if (!(det > 1e-12 * kxx * kyy) || !(det > 0.0))
            continue;
        const double ixx = kyy / det, ixy = -kxy / det, iyy = kxx / det;
        double f1[3], f2[3];
        for (int c = 0; c < 3; c++) {
            f1[c] = a[c][0] * ixx + a[c][1] * ixy;
            f2[c] = a[c][0] * ixy + a[c][1] * iyy;
        }
        const double s = pr * p->area[i];
        out[0] += s * (f1[1] * f2[2] - f1[2] * f2[1]);
        out[1] += s * (f1[2] * f2[0] - f1[0] * f2[2]);
        out[2] += s * (f1[0] * f2[1] - f1[1] * f2[0]);
    }
}

/* The prescribed acceleration of a node held by bc at time t (a harmonic velocity edge only). */
static void bc_accel(const struct vl_peri_bc *bc, double t, double a[3])
{
    a[0] = a[1] = a[2] = 0.0;
    if (bc->type != VL_BC_VELOCITY || !(bc->period > 0.0))
        return;
    const double w = 2.0 * PI / bc->period;
    for (int c = 0; c < 3; c++)
        a[c] = -bc->value[c] * w * sin(w * t);
}

/* The gravity on the impactor at time t (its weight, which is no load on the sheet). */
static void impactor_weight(const struct vl_peri_plan *p, double t, double g[3])
{
    g[0] = g[1] = g[2] = 0.0;
    for (int k = 0; k < p->n_loads; k++) {
        if (p->loads[k].type != VL_LOAD_GRAVITY)
            continue;
        const double a = ramp_at(p->loads[k].ramp, t);
        for (int c = 0; c < 3; c++)
            g[c] += a * p->imp.mass * p->loads[k].g[c];
    }
}

/* The loads' totals at st->t into out (3 per scene load). The plan keeps the scene's loads but
 * the impactor, in order; the impactor's is the contact force on the sheet: minus the sphere's
 * (its total force less its weight). */
static void load_totals(const struct vl_peri_react *pr, const struct vl_scene *s,
                        const struct vl_peri_plan *p, const struct vl_peri_state *st,
                        double *out)
{
    int k = 0;
    for (int l = 0; l < s->n_loads; l++) {
        double *o = out + 3 * l;
        if (s->loads[l].type == VL_LOAD_IMPACTOR) {
            double g[3];
            impactor_weight(p, st->t, g);
            for (int c = 0; c < 3; c++)
                o[c] = -(st->imp_f[c] - g[c]);
            continue;
        }
        const struct vl_peri_load *ld = &p->loads[k];
        const double a = ramp_at(ld->ramp, st->t);
        for (int c = 0; c < 3; c++)
            o[c] = a * pr->load_full[k][c];
        if (ld->type == VL_LOAD_PRESSURE && ld->pressure != 0.0 && a > 0.0)
            pressure_resultant(p, st, a * ld->pressure, o);
        k++;
    }
}

/* The free nodes' m a over the chunk [lo, hi): the sums over them of f + body (the body force
 * the steps add to f) to o[0..2] and of the damping force -zeta m v to o[3..5], in node order, a
 * component a prescribed one skipped. Undamped, each drag term is 0 x v = +-0 (v is finite at a
 * row: the run's divergence check comes first), and the drag stays +0: then only the force sums
 * are made, one add chain per component. */
static void free_chunk(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                       const double body[3], size_t lo, size_t hi, double o[6])
{
    const double *f = st->f;
    o[0] = o[1] = o[2] = o[3] = o[4] = o[5] = 0.0;
    if (p->damping == 0.0 && p->bc_c == NULL) {
        double r0 = 0.0, r1 = 0.0, r2 = 0.0;
        for (size_t i = lo; i < hi; i++) {
            if (p->n_bcs > 0 && p->bc_of[i] >= 0)
                continue; /* a held node: vl_peri_react_eval */
            r0 += f[3 * i] + body[0];
            r1 += f[3 * i + 1] + body[1];
            r2 += f[3 * i + 2] + body[2];
        }
        o[0] = r0;
        o[1] = r1;
        o[2] = r2;
        return;
    }
    for (size_t i = lo; i < hi; i++) {
        const int held = p->n_bcs > 0 && p->bc_of[i] >= 0;
        if (held && p->bc_c == NULL)
            continue;
        for (int c = 0; c < 3; c++) {
            if (held && p->bc_c[3 * i + (size_t)c] >= 0)
                continue; /* a prescribed component of a partly held node: below */
            o[c] += f[3 * i + (size_t)c] + body[c];
            o[3 + c] -= p->damping * p->mass[i] * st->v[3 * i + (size_t)c];
        }
    }
}

/* The free nodes' m a (rate) and damping force (drag): per chunk of VL_PERI_CHUNK nodes, each
 * thread over the chunks the step gave it (their f is in its cache), then the chunks' sums in
 * chunk order: the same bits for any number of threads. */
static void free_rates(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                       const double body[3], double *part, double rate[3], double drag[3])
{
    const size_t n = p->n, nch = (n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
#pragma omp parallel num_threads(p->threads) /* each thread its chunks */
    for (size_t e, c = vl_peri_thread_chunks(p, &e); c < e; c++) {
        const size_t hi = (c + 1) * VL_PERI_CHUNK < n ? (c + 1) * VL_PERI_CHUNK : n;
        free_chunk(p, st, body, c * VL_PERI_CHUNK, hi, part + 6 * c);
    }
    for (size_t c = 0; c < nch; c++) {
        for (int d = 0; d < 3; d++) {
            rate[d] += part[6 * c + (size_t)d];
            drag[d] += part[6 * c + 3 + (size_t)d];
        }
    }
}

void vl_peri_react_eval(struct vl_peri_react *pr, const struct vl_scene *s,
                        const struct vl_peri_plan *p, const struct vl_peri_state *st, long step)
{
    if (pr->r == NULL)
        return;
    const int32_t *nodes;
    double *force;
    const size_t *first;
    (void)vl_react_held(pr->r, &nodes, &force, &first);
    double rate[3] = {0.0, 0.0, 0.0}, drag[3] = {0.0, 0.0, 0.0}, body[3];
    vl_peri_body_force(st, body); /* gravity fused as a body force is not in st->f */
    free_rates(p, st, body, pr->part, rate, drag);
    for (int b = 0; b < p->n_bcs; b++) {
        for (size_t k = first[b]; k < first[b + 1]; k++) {
            const size_t i = (size_t)nodes[k];
            double a[3];
            bc_accel(&p->bcs[b], st->t, a);
            for (int c = 0; c < 3; c++) {
                if (p->bc_c != NULL && p->bc_c[3 * i + (size_t)c] != b) {
                    force[3 * k + (size_t)c] = 0.0; /* a component this condition leaves free */
                    continue;
                }
                force[3 * k + (size_t)c] = p->mass[i] * a[c] - (st->f[3 * i + (size_t)c] + body[c]);
                rate[c] += p->mass[i] * a[c];
            }
        }
    }
    double loads[3 * VL_MAX_LOADS];
    memset(loads, 0, sizeof loads);
    load_totals(pr, s, p, st, loads);
    /* the damping force is neither a boundary's nor a load's: R + F + drag = dP/dt, and the
     * balance compares R + F with dP/dt - drag (which leaves out the drag's own sum) */
    for (int c = 0; c < 3; c++) {
        pr->rate[c] = rate[c] + drag[c];
        pr->drag[c] = drag[c];
    }
    vl_react_eval(pr->r, st->t, (double)step, st->y, p->X, loads, rate);
}
