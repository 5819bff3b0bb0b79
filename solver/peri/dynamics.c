/* SPDX-License-Identifier: MIT */
/* peri/dynamics.c: the state of a peridynamic run and its time stepping: initial condition,
 * loads (follower pressure through a per-node least-squares F, traction, gravity, ramps),
 * prescribed edges, the impactor's penalty contact, velocity Verlet (physics.md 5.5) and the
 * energy account (kinetic, stored, external work, dissipation).
 *
 * External work is integrated by the trapezoidal rule over each step's displacement,
 * W += 1/2 (F_ext^n + F_ext^{n+1}) . (y^{n+1} - y^n), where F_ext is the applied load on a free
 * node and the reaction -(bond + contact force) on a prescribed one (prescribed accelerations
 * are zero: edges are fixed, displaced or move at a constant velocity). */

#include "bond_law.h"
#include "fused.h"
#include "peri_record.h"
#include "lattice_region.h"
#include "pressure.h"
#include "velum/common.h"
#include "velum/peri.h"
#include "velum/peri_bending.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

/* The few nodes where something prescribed or external acts (the "sparse set", sorted): the
 * nodes of prescribed edges and, unless a load acts on every node (gravity, pressure), the nodes
 * of tractions. The steps treat every node as free in their vector passes and then set these
 * nodes alone (their prescribed motion, their displacement, their external force): a boundary
 * on a few nodes costs a pass over those nodes, not a branch per node or a pass over all. */
enum { SP_FE = 0, SP_DY = 3, SP_Y = 6, SP_V = 9, SP_SAVE = 12, SP_KSAVE = 15, SP_STRIDE = 18 };
/* kfe's drift and its sync's end sum, never during a kick: the held components' external force
 * taken out of the lanes (held_out) */
enum { SP_FW = SP_KSAVE };

struct vl_peri_state_ext {
    struct vl_peri_state st;
    double *fe; /* dense mode: n x 3 external force of the last evaluation (see above), then
                   n x 3 displacement of the last step; NULL in sparse mode */
    double pending_dt; /* > 0: the last step's second half kick (of this dt) is not applied yet
                          (vl_peri_step_deferred); 0: v is the velocity at st->t */
    size_t ns;         /* entries of the sparse set */
    int32_t *s_node;   /* ns node indices, ascending */
    size_t *s_chunk;   /* chunks + 1: the entries of chunk c are s_chunk[c] .. s_chunk[c + 1) */
    double *s_buf;     /* ns x SP_STRIDE: external force and step displacement (sparse mode: the
                          only copy), prescribed position and velocity, saved f and v */
    int32_t *s_of_load[VL_MAX_LOADS]; /* sparse mode, tractions: entry of each loaded node */
    struct vl_peri_pressure *pres;    /* follower pressure's data (pressure.h), or NULL */
    /* body force mode (body_fused): gravity's force per node, the same on every node, is not
     * added into f by the force evaluation; the steps add it where they read f, and sum its
     * work in their own pass */
    int body_on;
    double body[3]; /* the force a m g of the last evaluation (its time's ramp) */
    double *wfree;  /* 2 x chunks: each chunk's sum of body . dy of its free nodes at the step's
                       start, then at its end; wlanes: each chunk's fe . dy at the start, then
                       (kfe) its fe . dt v at the last step's end */
    /* dense mode without a sparse set (or kfe's prescribed nodes), undamped, one mass (every
     * node drifts by dt v in the lanes): the drift sums the old fe . dy in its pass, the new one
     * takes dy as dt v, and the dense dy is not kept (the same products in the same lanes: the
     * same bits). kfe's prescribed components are left out of the lanes and their fe . dy, with
     * the prescribed displacement, added after them (held_out, held_dot: an order of its own) */
    int wlanes;
    /* the pressure alone, on a kernel that makes F e1 x F e2, wlanes, no bending pass between the
     * kernel and the loads, no impactor: the kernel puts the pressure force into f and into
     * st->press_n (press_k, pressure.h), and press_n is the dense external force (fe points to
     * it, no dy: wlanes); a prescribed node's entry becomes its reaction, as fe's did, and the
     * pressure force it replaces is kept in the sparse set's SP_FE (the reaction rows' total) */
    int kfe;
    /* the same where the drift cannot sum the work (damping, masses per node): press_n is the
     * external force as in kfe, the step's displacement is kept per node in dyk and the work
     * summed as in dense mode: the same bits, without the pressure's own pass */
    int kfh;
    double *dyk;
    /* a step's external work w is added to st->external_work at the next step's drift or at
     * vl_peri_sync (so that after a deferred step it is the work at the state st->kinetic is
     * at): w_state 0 none; 1 w_step is w; 2 (kfe) w_step is its start half, and its end half,
     * sum F_ext . dt v at the step's end, is summed in the next drift (wfree + chunks: F_ext is
     * press_n and v is still the step's dt v there, so no pass of its own) or by the sync */
    double w_step;
    int w_state;
    /* the drift and the kernel in one region (fused.h), where nothing runs between them that
     * reads the nodes' forces or the drift's sums before the kernel: no bending, no impactor,
     * and the step's start work summed by the drift (wlanes) or on the sparse set alone; its
     * drift's chunk sums in dpart (2 x chunks), the kernel's being in st->work */
    struct vl_peri_fused *fz;
    double *dpart;
};
/* Chunks of VL_PERI_CHUNK nodes and their sums (st->work after the 3 n position copy): sums
 * over nodes are made per fixed chunk and added in chunk order, so they do not depend on the
 * number of threads. */
static size_t n_chunks(size_t n)
{
    return (n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
}

static double sum_chunks(const double *part, size_t nch)
{
    double s = 0.0;
    for (size_t c = 0; c < nch; c++)
        s += part[c];
    return s;
}

/* Does anything external act on the sheet (loads, prescribed edges)? Without, the external
 * force is zero and its work is not integrated. */
static int has_external(const struct vl_peri_plan *p)
{
    return p->n_loads > 0 || p->n_bcs > 0;
}

/* Is gravity the scene's only load, on nodes of one mass, undamped and without an impactor?
 * Then it is a body force that the steps add as they read f: f + a m g in the order the force
 * evaluation added it (after bonds and bending, nothing after it), so the same motion bits. Its
 * work, sum (a m g) . dy over the free nodes, is summed in the drift's pass (eight lanes: not the
 * order of the per-node sum, so the external work may differ from it in the last bits). */
static int body_fused(const struct vl_peri_plan *p)
{
    return p->n_loads == 1 && p->loads[0].type == VL_LOAD_GRAVITY && p->mass_uniform > 0.0 &&
           p->damping == 0.0 && !(p->features & VL_PERI_IMPACTOR);
}

/* Does a load act on every node (gravity not fused, pressure)? Then the external force and the
 * step's displacement are kept per node ("dense mode"); else only on the sparse set. */
static int dense_loads(const struct vl_peri_plan *p)
{
    for (int l = 0; l < p->n_loads; l++) {
        if ((p->loads[l].type == VL_LOAD_GRAVITY && !body_fused(p)) ||
            p->loads[l].type == VL_LOAD_PRESSURE)
            return 1;
    }
    return 0;
}

static double ramp_factor(double ramp, double t);

/* The body force at time t: add_gravity's a m g on a node of the common mass. */
static void body_at(const struct vl_peri_plan *p, double t, double out[3])
{
    const struct vl_peri_load *ld = &p->loads[0];
    const double a = ramp_factor(ld->ramp, t);
    for (int c = 0; c < 3; c++)
        out[c] = a * p->mass_uniform * ld->g[c];
}

static struct vl_peri_state_ext *ext_of(struct vl_peri_state *st)
{
    return (struct vl_peri_state_ext *)st;
}

void vl_peri_body_force(const struct vl_peri_state *st, double out[3])
{
    const struct vl_peri_state_ext *x = (const struct vl_peri_state_ext *)st;
    for (int c = 0; c < 3; c++)
        out[c] = x->body_on ? x->body[c] : 0.0;
}

/* The sparse set's entries in the chunk that starts at node lo. */
static void chunk_entries(const struct vl_peri_state_ext *x, size_t lo, size_t *m0, size_t *m1)
{
    const size_t c = lo / VL_PERI_CHUNK;
    *m0 = x->ns > 0 ? x->s_chunk[c] : 0;
    *m1 = x->ns > 0 ? x->s_chunk[c + 1] : 0;
}

/* The external force of node i's first component: dense, or entry m of the sparse set. */
static double *fe_at(struct vl_peri_state_ext *x, size_t i, size_t m)
{
    return x->fe != NULL ? &x->fe[3 * i] : &x->s_buf[SP_STRIDE * m + SP_FE];
}

static double ramp_factor(double ramp, double t)
{
    if (!(ramp > 0.0) || t >= ramp)
        return 1.0;
    return t > 0.0 ? t / ramp : 0.0;
}

/* Prescribed position and velocity of node i under condition bc at time t. */
static void bc_motion(const struct vl_peri_plan *p, const struct vl_peri_bc *bc, size_t i, double t,
                      double y[3], double v[3])
{
    double X = p->X[2 * i];
    double Y = p->X[2 * i + 1];
    y[0] = X;
    y[1] = Y;
    y[2] = 0.0;
    v[0] = 0.0;
    v[1] = 0.0;
    v[2] = 0.0;
    switch (bc->type) {
    case VL_BC_FIXED:
        break;
    case VL_BC_DISPLACE:
        for (int c = 0; c < 3; c++)
            y[c] += bc->value[c];
        break;
    case VL_BC_ROTATE: {
        double ca = cos(bc->angle);
        double sa = sin(bc->angle);
        y[0] = ca * X - sa * Y;
        y[1] = sa * X + ca * Y;
        break;
    }
    case VL_BC_STRETCH:
        y[0] = bc->value[0] * X;
        y[1] = bc->value[1] * Y;
        break;
    case VL_BC_VELOCITY:
        if (bc->period > 0) {
            /* harmonic: u = v (T / 2 pi) sin(2 pi t / T), velocity v cos(2 pi t / T) */
            double w = 2.0 * PI / bc->period;
            for (int c = 0; c < 3; c++) {
                y[c] += bc->value[c] * sin(w * t) / w;
                v[c] = bc->value[c] * cos(w * t);
            }
        } else {
            for (int c = 0; c < 3; c++) {
                y[c] += bc->value[c] * t;
                v[c] = bc->value[c];
            }
        }
        break;
    }
}

/* Whether component c of a held node i is prescribed (every one without bc_c). */
static inline int held_c(const struct vl_peri_plan *p, size_t i, int c)
{
    return p->bc_c == NULL || p->bc_c[3 * i + (size_t)c] >= 0;
}

/* Held node i's motion at t into y, v: each prescribed component from its own condition (all
 * three from bc_of[i] without bc_c); a free component keeps what y, v hold. */
static void held_motion(const struct vl_peri_plan *p, size_t i, double t, double y[3],
                        double v[3])
{
    if (p->bc_c == NULL) {
        bc_motion(p, &p->bcs[p->bc_of[i]], i, t, y, v);
        return;
    }
    for (int c = 0; c < 3; c++) {
        const int b = p->bc_c[3 * i + (size_t)c];
        if (b < 0)
            continue;
        double yb[3], vb[3];
        bc_motion(p, &p->bcs[b], i, t, yb, vb);
        y[c] = yb[c];
        v[c] = vb[c];
    }
}

/* Smooth out-of-plane shape of the initial perturbation: 1 at the middle, 0 at the rim (with
 * zero slope there on disks). */
static double bump(const struct vl_peri_plan *p, size_t i)
{
    double x = p->X[2 * i];
    double y = p->X[2 * i + 1];
    switch (p->shape) {
    case VL_SHAPE_RECTANGLE:
        return sin(PI * x / p->size[0]) * sin(PI * y / p->size[1]);
    case VL_SHAPE_DISK: {
        double q = (x * x + y * y) / (p->size[0] * p->size[0]);
        return q < 1.0 ? (1.0 - q) * (1.0 - q) : 0.0;
    }
    case VL_SHAPE_ANNULUS: {
        double r = sqrt(x * x + y * y);
        return sin(PI * (r - p->size[0]) / (p->size[1] - p->size[0]));
    }
    case VL_SHAPE_REGION:
    case VL_SHAPE_MESH:
        return vl_peri_region_bump(p, x, y);
    }
    return 0.0;
}

/* Node i's penalty contact with the sphere of centre c: 1 and the factor g = k (R - r) / r of its
 * force g (y_i - c) and the separation d = y_i - c, where 0 < r = |d| < R; else 0. */
static inline int contact_at(const double *y, size_t i, const double c[3], double R, double k,
                             double d[3], double *g, double *pen)
{
    d[0] = y[3 * i] - c[0];
    d[1] = y[3 * i + 1] - c[1];
    d[2] = y[3 * i + 2] - c[2];
    const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (r2 >= R * R || r2 <= 0.0)
        return 0;
    const double r = sqrt(r2);
    *pen = R - r;
    *g = k * *pen / r;
    return 1;
}

/* Penalty contact of the rigid sphere: node i inside the sphere is pushed out along the radius
 * with k (R - |y_i - x_c|); the sphere gets the opposite force. The search and the nodes' forces
 * run over the chunks on every thread (the chunks the kernel gave the same thread, whose y and f
 * are in its cache), each chunk counting its nodes in contact (into the chunk sums' scratch,
 * free after the kernel); then the sphere's force and the penalty energy are summed on one
 * thread in node order over the chunks that have any (the same terms in the same order for any
 * thread count: the same bits). */
static void add_contact(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    const double R = p->imp.radius;
    const double k = p->imp.k_contact;
    const double *c = st->imp_x;
    const double *restrict y = st->y;
    double *restrict f = st->f;
    const size_t n = p->n;
    const size_t nch = n_chunks(n);
    double *hits = st->work + 3 * n;
#pragma omp parallel num_threads(p->threads) /* each thread its chunks */
    for (size_t e, ch = vl_peri_thread_chunks(p, &e); ch < e; ch++) {
        const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
        size_t m = 0;
        for (size_t i = ch * VL_PERI_CHUNK; i < hi; i++) {
            double d[3], g, pen;
            if (!contact_at(y, i, c, R, k, d, &g, &pen))
                continue;
            f[3 * i] += g * d[0];
            f[3 * i + 1] += g * d[1];
            f[3 * i + 2] += g * d[2];
            m++;
        }
        hits[ch] = (double)m;
    }
    double fx = 0.0, fy = 0.0, fz = 0.0, en = 0.0;
    for (size_t ch = 0; ch < nch; ch++) {
        const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
        const size_t mc = (size_t)hits[ch];
        for (size_t i = ch * VL_PERI_CHUNK, m = 0; m < mc && i < hi; i++) {
            double d[3], g, pen;
            if (!contact_at(y, i, c, R, k, d, &g, &pen))
                continue;
            fx -= g * d[0];
            fy -= g * d[1];
            fz -= g * d[2];
            en += 0.5 * k * pen * pen;
            m++;
        }
    }
    st->imp_f[0] += fx;
    st->imp_f[1] += fy;
    st->imp_f[2] += fz;
    st->contact_energy = en;
}

size_t vl_peri_state_scratch_bytes(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    const struct vl_peri_state_ext *x = (const struct vl_peri_state_ext *)st;
    size_t b = x->kfe ? 0 : (x->kfh ? 3 : x->fe != NULL ? 6 : 0) * p->n * sizeof(double);
    b += x->ns * (sizeof *x->s_node + SP_STRIDE * sizeof *x->s_buf);
    b += vl_peri_pressure_bytes(x->pres);
    if (x->s_chunk != NULL)
        b += (n_chunks(p->n) + 1) * sizeof *x->s_chunk;
    for (int l = 0; l < p->n_loads; l++) {
        if (x->s_of_load[l] != NULL)
            b += p->loads[l].n_nodes * sizeof *x->s_of_load[l];
    }
    return b;
}

/* Gravity on every node: f += a m g, and the same into fe (dense mode: its only load on free
 * nodes that set fe from zero). */
static void add_gravity(const struct vl_peri_plan *p, struct vl_peri_state *st, double *fe,
                        double a, const double gv[3])
{
    double *f = st->f;
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t i = 0; i < p->n; i++) {
        for (int c = 0; c < 3; c++) {
            double g = a * p->mass[i] * gv[c];
            f[3 * i + c] += g;
            fe[3 * i + c] += g;
        }
    }
}

/* Traction l on its nodes (sparse mode: their external force lives in the sparse set). */
static void add_traction(const struct vl_peri_plan *p, struct vl_peri_state *st, int l, double a)
{
    struct vl_peri_state_ext *x = ext_of(st);
    const struct vl_peri_load *ld = &p->loads[l];
    for (size_t m = 0; m < ld->n_nodes; m++) {
        size_t i = (size_t)ld->nodes[m];
        double *fe = fe_at(x, i, x->fe != NULL ? 0 : (size_t)x->s_of_load[l][m]);
        for (int c = 0; c < 3; c++) {
            double g = a * ld->force[3 * m + c];
            st->f[3 * i + c] += g;
            fe[c] += g;
        }
    }
}

/* The external force cleared for a new evaluation: every node (dense mode) or the sparse set
 * (elsewhere it stays zero). */
static void clear_external(const struct vl_peri_plan *p, struct vl_peri_state_ext *x)
{
    if (x->fe != NULL) {
        memset(x->fe, 0, 3 * p->n * sizeof *x->fe);
        return;
    }
    for (size_t m = 0; m < x->ns; m++) {
        for (int c = 0; c < 3; c++)
            x->s_buf[SP_STRIDE * m + SP_FE + c] = 0.0;
    }
}

/* Does the first load's pressure set the dense external force at time t (vl_peri_pressure_set),
 * so that it needs no clearing before? A pressure the kernel makes F e1 x F e2 for, acting. */
static int pressure_sets(const struct vl_peri_plan *p, const struct vl_peri_state_ext *x,
                         double t)
{
    if (x->fe == NULL || p->n_loads == 0 || p->loads[0].type != VL_LOAD_PRESSURE ||
        vl_peri_pressure_cross(x->pres) == NULL)
        return 0;
    return p->loads[0].pressure != 0.0 && ramp_factor(p->loads[0].ramp, t) > 0.0;
}

/* vl_peri_forces; stored not NULL: also the stored energy after it (bonds and contact, bitwise
 * vl_peri_strain_energy) to *stored, and the bending energy to st->bend_energy. */
static void forces_after(const struct vl_peri_plan *p, struct vl_peri_state *st,
                         double *stored);

/* What the kernel needs of the loads before it runs at st->t. */
static void forces_before(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    struct vl_peri_state_ext *x = ext_of(st);
    if (x->kfe || x->kfh) { /* the pressure's force made by the kernel (vl_peri_pressure_apply) */
        const struct vl_peri_load *l0 = &p->loads[0];
        const double a = ramp_factor(l0->ramp, st->t);
        st->press_p = a * l0->pressure;
        st->press_k = l0->pressure != 0.0 && a > 0.0 ? 2 : 1;
    }
}

static double forces(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                     double *stored)
{
    forces_before(p, st);
    double diss = p->kernel(p, st, dt, stored);
    forces_after(p, st, stored);
    return diss;
}

/* Everything after the bond kernel: bending, the loads, the contact, the reactions. */
static void forces_after(const struct vl_peri_plan *p, struct vl_peri_state *st,
                         double *stored)
{
    struct vl_peri_state_ext *x = ext_of(st);
    if (p->bend != NULL) /* bond-pair bending (bending.c), with its energy where stored is asked */
        vl_peri_bend_forces_energy(p, st, stored != NULL ? &st->bend_energy : NULL);
    /* the clear in the pressure's pass, or (kfe) in the kernel */
    const int pset = x->kfe || x->kfh || pressure_sets(p, x, st->t);
    if (has_external(p) && !pset)
        clear_external(p, x);
    st->imp_f[0] = 0.0;
    st->imp_f[1] = 0.0;
    st->imp_f[2] = 0.0;
    st->contact_energy = 0.0;
    for (int l = 0; l < p->n_loads; l++) {
        const struct vl_peri_load *ld = &p->loads[l];
        double a = ramp_factor(ld->ramp, st->t);
        if (ld->type == VL_LOAD_PRESSURE) {
            if (x->kfe || x->kfh)
                continue; /* the kernel added it */
            if (l == 0 && pset)
                vl_peri_pressure_set(p, x->pres, st, a * ld->pressure, x->fe);
            else if (ld->pressure != 0.0 && a > 0.0)
                vl_peri_pressure_add(p, x->pres, st, a * ld->pressure, x->fe);
        } else if (ld->type == VL_LOAD_GRAVITY && x->body_on) {
            body_at(p, st->t, x->body); /* the steps add it (body_fused) */
        } else if (ld->type == VL_LOAD_GRAVITY) {
            add_gravity(p, st, x->fe, a, ld->g);
            if (p->features & VL_PERI_IMPACTOR) {
                for (int c = 0; c < 3; c++)
                    st->imp_f[c] += a * p->imp.mass * ld->g[c];
            }
        } else if (ld->type == VL_LOAD_TRACTION) {
            add_traction(p, st, l, a);
        }
    }
    if (p->features & VL_PERI_IMPACTOR)
        add_contact(p, st);
    /* prescribed nodes: the external force is the reaction that cancels everything else */
    for (size_t m = 0; m < x->ns; m++) {
        size_t i = (size_t)x->s_node[m];
        if (p->bc_of[i] < 0)
            continue;
        double *fe = fe_at(x, i, m);
        if (x->kfe || x->kfh) /* its pressure force, which the reaction replaces in press_n */
            memcpy(&x->s_buf[SP_STRIDE * m + SP_FE], fe, 3 * sizeof *fe);
        for (int c = 0; c < 3; c++) {
            if (!held_c(p, i, c))
                continue; /* a free component of a partly held node keeps its loads */
            if (x->body_on) /* add_gravity's fe and f: 0 + g, and f + g */
                fe[c] = (0.0 + x->body[c]) - (st->f[3 * i + c] + x->body[c]);
            else
                fe[c] = fe[c] - st->f[3 * i + c];
        }
    }
    if (stored != NULL)
        *stored += st->contact_energy; /* vl_peri_strain_energy's order: bonds + contact */
}

double vl_peri_forces(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt)
{
    return forces(p, st, dt, NULL);
}

static double dot_lanes(const double *a, const double *b, double s, size_t lo, size_t hi);
static void held_out(const struct vl_peri_plan *p, struct vl_peri_state_ext *x, size_t lo,
                     int out);
static double held_dot(const struct vl_peri_plan *p, const struct vl_peri_state_ext *x,
                       size_t lo);

/* Each chunk's sum of F_ext . dy to part[c]. Dense mode: its components in eight lanes
 * (dot_lanes), dy kept per node or (wlanes) dt v. Sparse mode: F_ext is zero off the sparse set,
 * and a zero term leaves a sum that starts at +0 unchanged, so the sum over the set alone in
 * node order is bitwise the node-order sum over every node. */
static void ext_parts(const struct vl_peri_plan *p, struct vl_peri_state_ext *x, double dt,
                      double *part)
{
    const size_t n = p->n;
    const double *fe = x->fe;
    /* wlanes: dy = dt v (the drift's d = dt vc, and v = vc); else the kept dy, scaled by 1 */
    const double *dy = x->wlanes  ? x->st.v
                       : x->kfh   ? x->dyk
                       : x->fe != NULL ? x->fe + 3 * n
                                       : NULL;
    const double s = x->wlanes ? dt : 1.0;
#pragma omp parallel num_threads(p->threads) /* each thread its chunks */
    for (size_t e, c = vl_peri_thread_chunks(p, &e); c < e; c++) {
        double sc = 0.0;
        if (fe != NULL) {
            size_t hi = (c + 1) * VL_PERI_CHUNK < n ? (c + 1) * VL_PERI_CHUNK : n;
            const int hs = x->wlanes && x->ns > 0; /* kfe's held nodes: added apart */
            if (hs)
                held_out(p, x, c * VL_PERI_CHUNK, 1);
            sc = dot_lanes(fe, dy, s, 3 * c * VL_PERI_CHUNK, 3 * hi);
            if (hs) {
                sc += held_dot(p, x, c * VL_PERI_CHUNK);
                held_out(p, x, c * VL_PERI_CHUNK, 0);
            }
        } else {
            size_t m0, m1;
            chunk_entries(x, c * VL_PERI_CHUNK, &m0, &m1);
            for (size_t m = m0; m < m1; m++) {
                const double *b = &x->s_buf[SP_STRIDE * m];
                for (int q = 0; q < 3; q++)
                    sc += b[SP_FE + q] * b[SP_DY + q];
            }
        }
        part[c] = sc;
    }
}

/* Sum of F_ext . (y_new - y_old) over the nodes (and the impactor's weight): the chunks' sums
 * (ext_parts; at the step's start with wlanes the drift's) in chunk order. */
static double ext_dot(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                      const double dimp[3], const double fimp_ext[3], int end)
{
    struct vl_peri_state_ext *x = ext_of(st);
    double w = 0.0;
    if (has_external(p)) {
        const size_t nch = n_chunks(p->n);
        double *part = st->work + 3 * p->n;
        if (x->wlanes && !end)
            part = x->wfree; /* the drift summed them */
        else
            ext_parts(p, x, dt, part);
        w = sum_chunks(part, nch);
        if (x->body_on) /* the free nodes' share, summed by the drift (body_fused) */
            w += sum_chunks(x->wfree + (end ? nch : 0), nch);
    }
    for (int c = 0; c < 3; c++)
        w += fimp_ext[c] * dimp[c];
    return w;
}

/* The impactor's external (gravity) force at time t. */
static void imp_ext(const struct vl_peri_plan *p, double t, double out[3])
{
    out[0] = 0.0;
    out[1] = 0.0;
    out[2] = 0.0;
    if (!(p->features & VL_PERI_IMPACTOR))
        return;
    for (int l = 0; l < p->n_loads; l++) {
        if (p->loads[l].type != VL_LOAD_GRAVITY)
            continue;
        double a = ramp_factor(p->loads[l].ramp, t);
        for (int c = 0; c < 3; c++)
            out[c] += a * p->imp.mass * p->loads[l].g[c];
    }
}

/* Vectors of 8 doubles (GCC vector extension: whatever the instruction set, the same
 * element-wise arithmetic, so the same bits as the scalar loops). */
typedef double v8d __attribute__((vector_size(8 * sizeof(double))));
#define V8_LOAD(a)                                                                              \
    __extension__({                                                                             \
        v8d v_;                                                                                 \
        memcpy(&v_, (a), sizeof v_);                                                            \
        v_;                                                                                     \
    })
#define V8_STORE(a, x)                                                                          \
    do {                                                                                        \
        const v8d s_ = (x);                                                                     \
        memcpy((a), &s_, sizeof s_);                                                            \
    } while (0)

/* Kinetic energy of nodes [lo, hi), sum 0.5 m_i |v_i|^2. With one mass for every node
 * (lattices) it is 0.5 m times the sum of the squared components, eight at a time in a fixed
 * order: the same bits wherever it is computed (vl_peri_kinetic_energy, the kicks). */
static double ke_range(const struct vl_peri_plan *p, const double *v, size_t lo, size_t hi)
{
    if (p->mass_uniform > 0.0) {
        size_t q = 3 * lo;
        const size_t e = 3 * hi;
        v8d acc = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (; q + 8 <= e; q += 8) {
            const v8d x = V8_LOAD(v + q);
            acc += x * x;
        }
        double sum = 0.0;
        for (; q < e; q++)
            sum += v[q] * v[q];
        for (int l = 0; l < 8; l++)
            sum += acc[l];
        return 0.5 * p->mass_uniform * sum;
    }
    double ec = 0.0;
    for (size_t i = lo; i < hi; i++) {
        const double *vi = &v[3 * i];
        ec += 0.5 * p->mass[i] * (vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2]);
    }
    return ec;
}

/* sum a[q] (s b[q]) over q in [lo, hi): eight lanes of consecutive components, then the rest one
 * at a time, then the lanes in order (one chain of adds, a component at a time, waits on each
 * add's latency; eight read the two streams at memory speed). Independent of the threads. s = 1
 * leaves b[q] as it is (x 1 is exact). */
typedef double v2d __attribute__((vector_size(2 * sizeof(double))));

static inline v2d v2_load(const double *a)
{
    v2d v;
    memcpy(&v, a, sizeof v);
    return v;
}

static double dot_lanes(const double *a, const double *b, double s, size_t lo, size_t hi)
{
    /* the eight lanes as four named pairs: a v8d (or an array) accumulator goes through the
     * stack in each iteration where the target has no eight-wide vectors (this file is built
     * for the baseline) */
    v2d s0 = {0.0, 0.0}, s1 = s0, s2 = s0, s3 = s0;
    const v2d ss = {s, s};
    size_t q = lo;
    for (; q + 8 <= hi; q += 8) {
        s0 += v2_load(a + q) * (ss * v2_load(b + q));
        s1 += v2_load(a + q + 2) * (ss * v2_load(b + q + 2));
        s2 += v2_load(a + q + 4) * (ss * v2_load(b + q + 4));
        s3 += v2_load(a + q + 6) * (ss * v2_load(b + q + 6));
    }
    double sum = 0.0;
    for (; q < hi; q++)
        sum += a[q] * (s * b[q]);
    const double lane[8] = {s0[0], s0[1], s1[0], s1[1], s2[0], s2[1], s3[0], s3[1]};
    for (int l = 0; l < 8; l++)
        sum += lane[l];
    return sum;
}

/* The body force by flat component index from 3 lo (a multiple of 24: chunks are 1024 nodes) in
 * vectors of eight: the t-th vector's components are P[t % 3]. */
static void body_lanes(const double b[3], v8d P[3])
{
    for (int ph = 0; ph < 3; ph++) {
        for (int l = 0; l < 8; l++)
            P[ph][l] = b[(8 * ph + l) % 3];
    }
}

/* The second half kick of nodes [lo, hi) (v += (dt/2m) f, damped; prescribed nodes left alone);
 * returns their kinetic energy after it (ke_range). `h0` is dt/2m when every node has the same
 * mass (0: per node). */
static double kick(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt, double h0,
                   size_t lo, size_t hi)
{
    struct vl_peri_state_ext *x = ext_of(st);
    double *restrict v = st->v;
    const double *restrict f = st->f;
    const double zeta = p->damping;
    if (zeta == 0.0 && h0 > 0.0) {
        /* every component alike: v + h f, as below; the prescribed nodes' velocities put back */
        size_t m0, m1;
        chunk_entries(x, lo, &m0, &m1);
        for (size_t m = m0; m < m1; m++)
            memcpy(&x->s_buf[SP_STRIDE * m + SP_KSAVE], &v[3 * (size_t)x->s_node[m]],
                   3 * sizeof *v);
        size_t q = 3 * lo;
        const size_t e = 3 * hi;
        if (x->body_on) { /* f + the body force (body_fused) */
            v8d P[3];
            body_lanes(x->body, P);
            for (int ph = 0; q + 8 <= e; q += 8, ph = ph == 2 ? 0 : ph + 1)
                V8_STORE(v + q, V8_LOAD(v + q) + h0 * (V8_LOAD(f + q) + P[ph]));
            for (; q < e; q++)
                v[q] = v[q] + h0 * (f[q] + x->body[q % 3]);
        }
        for (; q + 8 <= e; q += 8)
            V8_STORE(v + q, V8_LOAD(v + q) + h0 * V8_LOAD(f + q));
        for (; q < e; q++)
            v[q] = v[q] + h0 * f[q];
        for (size_t m = m0; m < m1; m++) {
            const size_t i = (size_t)x->s_node[m];
            for (int c = 0; p->bc_of[i] >= 0 && c < 3; c++) {
                if (held_c(p, i, c))
                    v[3 * i + c] = x->s_buf[SP_STRIDE * m + SP_KSAVE + c];
            }
        }
        return ke_range(p, v, lo, hi);
    }
    for (size_t i = lo; i < hi; i++) {
        const int held = p->n_bcs > 0 && p->bc_of[i] >= 0;
        if (!held || p->bc_c != NULL) {
            const double h = h0 > 0.0 ? h0 : 0.5 * dt / p->mass[i];
            for (int c = 0; c < 3; c++) {
                if (held && held_c(p, i, c))
                    continue;
                double vc = v[3 * i + c] + h * f[3 * i + c];
                v[3 * i + c] = zeta > 0.0 ? vc / (1.0 + 0.5 * zeta * dt) : vc;
            }
        }
    }
    return ke_range(p, v, lo, hi);
}

/* Before a drift of the chunk at lo: each prescribed node's motion at t_new and its step
 * displacement (from the old position) into the sparse set; `zero_f`: its force saved and set to
 * zero, so that the fused pending kick leaves its velocity (and kinetic energy) as kick() does. */
static void held_before(const struct vl_peri_plan *p, struct vl_peri_state_ext *x, double t_new,
                        int zero_f, size_t lo)
{
    struct vl_peri_state *st = &x->st;
    size_t m0, m1;
    chunk_entries(x, lo, &m0, &m1);
    for (size_t m = m0; m < m1; m++) {
        const size_t i = (size_t)x->s_node[m];
        if (p->bc_of[i] < 0)
            continue;
        double *b = &x->s_buf[SP_STRIDE * m];
        held_motion(p, i, t_new, b + SP_Y, b + SP_V);
        for (int c = 0; c < 3; c++) {
            if (!held_c(p, i, c))
                continue; /* a free component drifts (held_after) */
            b[SP_DY + c] = b[SP_Y + c] - st->y[3 * i + c];
            if (zero_f) { /* with a body force g: -g, and -g + g = +0 */
                b[SP_SAVE + c] = st->f[3 * i + c];
                st->f[3 * i + c] = x->body_on ? -x->body[c] : 0.0;
            }
        }
    }
}

/* After it: the prescribed nodes take their motion (and their force back), their displacement
 * goes to the dense record (dy not NULL); a free node of the set (a traction's) keeps dt v, the
 * d of its drift (v holds the drift's vc and d = dt vc). */
static void held_after(const struct vl_peri_plan *p, struct vl_peri_state_ext *x, double dt,
                       int zero_f, size_t lo, double *dy, const double bn[3], double w[2])
{
    struct vl_peri_state *st = &x->st;
    size_t m0, m1;
    chunk_entries(x, lo, &m0, &m1);
    for (size_t m = m0; m < m1; m++) {
        const size_t i = (size_t)x->s_node[m];
        double *b = &x->s_buf[SP_STRIDE * m];
        if (p->bc_of[i] < 0) {
            for (int c = 0; c < 3; c++)
                b[SP_DY + c] = dt * st->v[3 * i + c];
            continue;
        }
        for (int c = 0; c < 3; c++) {
            if (!held_c(p, i, c)) { /* a free component of a partly held node: its drift */
                b[SP_DY + c] = dt * st->v[3 * i + c];
                continue;
            }
            if (x->body_on) { /* the lanes counted the body's work on this node: take it out */
                const double d = dt * st->v[3 * i + c];
                w[0] -= x->body[c] * d;
                w[1] -= bn[c] * d;
            }
            if (zero_f)
                st->f[3 * i + c] = b[SP_SAVE + c];
            st->y[3 * i + c] = b[SP_Y + c];
            st->v[3 * i + c] = b[SP_V + c];
            if (dy != NULL)
                dy[3 * i + c] = b[SP_DY + c];
        }
    }
}

static inline void v2_store(double *a, v2d x)
{
    memcpy(a, &x, sizeof x);
}

/* One component q of a drift's scalar tail (body_pass, drift_lanes), fq its force: the pending
 * kick (pd: v += hk fq, its v^2 added to *sum), then v += h0 fq and y += dt v; returns the
 * displacement dt v. The vector bodies' expressions, one lane. */
static inline __attribute__((always_inline)) double
drift_tail(double *restrict y, double *restrict v, size_t q, double fq, double hk, double h0,
           double dt, const int pd, double *sum)
{
    double vk = v[q];
    if (pd) {
        vk = vk + hk * fq;
        *sum += vk * vk;
    }
    const double vc = vk + h0 * fq;
    const double d = dt * vc;
    v[q] = vc;
    y[q] += d;
    return d;
}

/* One pair of lanes of the body drift (body_pass) at r: B the body force on these two
 * components at the step's start, Bn at its end (`two`: they differ). */
static inline __attribute__((always_inline)) void
body_pair(double *restrict y, double *restrict v, const double *restrict f, size_t r, v2d B,
          v2d Bn, double hk, double h0, double dt, const int pend, const int two, v2d *acc,
          v2d *wo, v2d *wn)
{
    const v2d fq = v2_load(f + r) + B;
    v2d vk = v2_load(v + r);
    if (pend) {
        vk = vk + hk * fq;
        *acc += vk * vk;
    }
    const v2d vc = vk + h0 * fq;
    const v2d d = dt * vc;
    v2_store(v + r, vc);
    v2_store(y + r, v2_load(y + r) + d);
    *wo += B * d;
    if (two)
        *wn += Bn * d;
}

/* One vector of eight components at q (3 lo + 8 t) with phase ph = t % 3, as four pairs: pair j
 * holds lanes 2j, 2j+1, whose body force is the pattern B[(2 ph + 2 j) % 3] = (b[k],
 * b[(k + 1) % 3]). */
static inline __attribute__((always_inline)) void
body_v8(double *restrict y, double *restrict v, const double *restrict f, size_t q, int ph,
        const v2d Bo[3], const v2d Bn[3], double hk, double h0, double dt, const int pend,
        const int two, v2d acc[4], v2d wo[4], v2d wn[4])
{
#define BODY_PAIR(j)                                                                            \
    body_pair(y, v, f, q + 2 * (j), Bo[(2 * ph + 2 * (j)) % 3], Bn[(2 * ph + 2 * (j)) % 3], hk, \
              h0, dt, pend, two, &acc[j], &wo[j], &wn[j])
    BODY_PAIR(0);
    BODY_PAIR(1);
    BODY_PAIR(2);
    BODY_PAIR(3);
#undef BODY_PAIR
}

/* drift_lanes' pass with a body force (body_fused; no dy kept, no fe): f + bo where f is read
 * (the order the force evaluation added it: the same motion bits), and w[0], w[1] get the work
 * sums bo . dy and bn . dy over [lo, hi) in eight lanes of consecutive components, then the rest
 * one at a time, then the lanes in order (dot_lanes' order). Eight-wide vectors go through the
 * stack on the baseline target this file is built for, so the lanes are four pairs, three
 * vectors of eight (eight nodes) at a time: each pair's body pattern is then a constant. With
 * one body force at both ends (no ramp) the end sum is the start's, bit for bit. */
static inline __attribute__((always_inline)) void
body_pass(struct vl_peri_state *st, double dt, double h0, double mu, double pend, size_t lo,
          size_t hi, double *ke, const double bo[3], const double bn[3], double w[2],
          const int pd, const int two)
{
    double *restrict y = st->y;
    double *restrict v = st->v;
    const double *restrict f = st->f;
    const double hk = pd ? 0.5 * pend / mu : 0.0;
    v2d Bo[3], Bn[3];
    for (int k = 0; k < 3; k++) {
        Bo[k] = (v2d){bo[k], bo[(k + 1) % 3]};
        Bn[k] = (v2d){bn[k], bn[(k + 1) % 3]};
    }
    v2d acc[4], wo[4], wn[4];
    for (int j = 0; j < 4; j++)
        acc[j] = wo[j] = wn[j] = (v2d){0.0, 0.0};
    size_t q = 3 * lo;
    const size_t e = 3 * hi;
    for (; q + 24 <= e; q += 24) {
        body_v8(y, v, f, q, 0, Bo, Bn, hk, h0, dt, pd, two, acc, wo, wn);
        body_v8(y, v, f, q + 8, 1, Bo, Bn, hk, h0, dt, pd, two, acc, wo, wn);
        body_v8(y, v, f, q + 16, 2, Bo, Bn, hk, h0, dt, pd, two, acc, wo, wn);
    }
    for (int ph = 0; q + 8 <= e; q += 8, ph++)
        body_v8(y, v, f, q, ph, Bo, Bn, hk, h0, dt, pd, two, acc, wo, wn);
    double sum = 0.0, so = 0.0, sn = 0.0;
    for (; q < e; q++) { /* the rest, one component at a time */
        const double d = drift_tail(y, v, q, f[q] + bo[q % 3], hk, h0, dt, pd, &sum);
        so += bo[q % 3] * d;
        if (two)
            sn += bn[q % 3] * d;
    }
    for (int l = 0; l < 8; l++) {
        sum += acc[l / 2][l % 2];
        so += wo[l / 2][l % 2];
        if (two)
            sn += wn[l / 2][l % 2];
    }
    *ke = pd ? 0.5 * mu * sum : 0.0;
    w[0] = so;
    w[1] = two ? sn : so;
}

/* body_pass for the pending kick's and the ramp's cases. */
static void drift_body(struct vl_peri_state *st, double dt, double h0, double mu, double pend,
                       size_t lo, size_t hi, double *ke, const double bo[3], const double bn[3],
                       double w[2])
{
    const int two = memcmp(bo, bn, 3 * sizeof *bo) != 0;
    if (pend > 0.0 && two)
        body_pass(st, dt, h0, mu, pend, lo, hi, ke, bo, bn, w, 1, 1);
    else if (pend > 0.0)
        body_pass(st, dt, h0, mu, pend, lo, hi, ke, bo, bn, w, 1, 0);
    else if (two)
        body_pass(st, dt, h0, mu, pend, lo, hi, ke, bo, bn, w, 0, 1);
    else
        body_pass(st, dt, h0, mu, pend, lo, hi, ke, bo, bn, w, 0, 0);
}

/* The drift's pass over [lo, hi) when every node has one mass and nothing is damped: first the
 * pending kick (pend > 0: its kinetic energy to *ke), then v += h0 f, dy = dt v, y += dy; every
 * node alike (the prescribed ones are set after it). The expressions of the per-node loop of
 * drift() and of kick() / ke_range() in their order (eight components at a time from 3 lo, then
 * one at a time), so the same bits. fw not NULL: w[0] gets the sum of fw . dy (and wend: w[1]
 * the last step's end sum); a body force takes drift_body. */
static inline __attribute__((always_inline)) void
drift_lanes(struct vl_peri_state *st, double dt, double h0, double mu, double pend, size_t lo,
            size_t hi, double *restrict dy, double *ke, double w[2], const double *restrict fw,
            const int wend)
{
    double *restrict y = st->y;
    double *restrict v = st->v;
    const double *restrict f = st->f;
    size_t q = 3 * lo;
    const size_t e = 3 * hi;
    const v8d z8 = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    v8d wf = z8, we = z8;
    double sf = 0.0, se = 0.0;
    const v8d pd = {pend, pend, pend, pend, pend, pend, pend, pend};
    const double hk = pend > 0.0 ? 0.5 * pend / mu : 0.0;
    v8d acc = z8;
    for (; q + 8 <= e; q += 8) {
        const v8d fq = V8_LOAD(f + q);
        v8d vk = V8_LOAD(v + q);
        if (wend) /* the last step's end: dot_lanes(fw, v, pend)'s terms */
            we += V8_LOAD(fw + q) * (pd * vk);
        if (pend > 0.0) {
            vk = vk + hk * fq;
            acc += vk * vk;
        }
        const v8d vc = vk + h0 * fq;
        const v8d d = dt * vc;
        V8_STORE(v + q, vc);
        V8_STORE(y + q, V8_LOAD(y + q) + d);
        if (dy != NULL)
            V8_STORE(dy + q, d);
        if (fw != NULL)
            wf += V8_LOAD(fw + q) * d;
    }
    double sum = 0.0;
    for (; q < e; q++) {
        if (wend)
            se += fw[q] * (pend * v[q]);
        const double d = drift_tail(y, v, q, f[q], hk, h0, dt, pend > 0.0, &sum);
        if (dy != NULL)
            dy[q] = d;
        if (fw != NULL)
            sf += fw[q] * d;
    }
    for (int l = 0; l < 8; l++)
        sum += acc[l];
    *ke = pend > 0.0 ? 0.5 * mu * sum : 0.0;
    if (fw != NULL) { /* dot_lanes' order: the rest, then the lanes */
        for (int l = 0; l < 8; l++) {
            sf += wf[l];
            se += we[l];
        }
        w[0] = sf;
        w[1] = se;
    }
}

/* drift_lanes' wlanes pass (fe . dy summed, no dy kept; wend: and the last step's end sum),
 * built for the machine's vector width: the baseline's eight-lane sums are four SSE2 registers
 * each and spill. The same element-wise operations in the same order (ISO C contracts no
 * multiply-add), so the same bits whichever version runs. */
__attribute__((target_clones("avx512f", "avx2", "default"))) static void
drift_wlanes(struct vl_peri_state *st, double dt, double h0, double mu, double pend, size_t lo,
             size_t hi, double *ke, double w[2], const double *restrict fw, int wend)
{
    if (wend)
        drift_lanes(st, dt, h0, mu, pend, lo, hi, NULL, ke, w, fw, 1);
    else
        drift_lanes(st, dt, h0, mu, pend, lo, hi, NULL, ke, w, fw, 0);
}

/* wlanes with prescribed nodes (kfe): out = 1 takes the held components' external force out
 * of fe (saved, 0 in its place) for a lanes' work sum of the chunk at lo, so that they add
 * nothing there (0 x a finite d is +-0); out = 0 puts it back. */
static void held_out(const struct vl_peri_plan *p, struct vl_peri_state_ext *x, size_t lo,
                     int out)
{
    size_t m0, m1;
    chunk_entries(x, lo, &m0, &m1);
    for (size_t m = m0; m < m1; m++) {
        const size_t i = (size_t)x->s_node[m];
        double *b = &x->s_buf[SP_STRIDE * m];
        for (int c = 0; c < 3; c++) {
            if (!held_c(p, i, c))
                continue;
            if (out) {
                b[SP_FW + c] = x->fe[3 * i + (size_t)c];
                x->fe[3 * i + (size_t)c] = 0.0;
            } else {
                x->fe[3 * i + (size_t)c] = b[SP_FW + c];
            }
        }
    }
}

/* ... and their share of that work, sum fe . dy over the chunk's held components in node order
 * (dy the prescribed displacement of the step the sparse set holds). */
static double held_dot(const struct vl_peri_plan *p, const struct vl_peri_state_ext *x,
                       size_t lo)
{
    size_t m0, m1;
    chunk_entries(x, lo, &m0, &m1);
    double w = 0.0;
    for (size_t m = m0; m < m1; m++) {
        const size_t i = (size_t)x->s_node[m];
        const double *b = &x->s_buf[SP_STRIDE * m];
        for (int c = 0; c < 3; c++) {
            if (held_c(p, i, c))
                w += b[SP_FW + c] * b[SP_DY + c];
        }
    }
    return w;
}

/* The drift of nodes [lo, hi): first the previous step's pending second half kick when pend > 0
 * (its kinetic energy to *ke, else 0), then v += (dt/2m) f (damping: v *= keep first),
 * dy = dt v, y += dy; prescribed nodes take their motion. Writes the kernels' structure-of-
 * arrays copy of the new positions (soa) and dy (NULL: not kept per node) on the way; returns
 * the damping work. `h0` is dt/2m when every node has the same mass (0: per node). */
static double drift(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                    double t_new, double h0, double pend, size_t lo, size_t hi,
                    double *restrict dy, double *restrict soa, double *ke)
{
    struct vl_peri_state_ext *x = ext_of(st);
    double *restrict y = st->y;
    double *restrict v = st->v;
    const double *restrict f = st->f;
    const double zeta = p->damping;
    const double keep = 1.0 - 0.5 * zeta * dt; /* damping -zeta m v: explicit in the first half */
    const size_t n = p->n;
    const double mu = p->mass_uniform;
    double damp_work = 0.0;
    const int plain = zeta == 0.0 && h0 > 0.0;
    double bn[3] = {0.0, 0.0, 0.0}, w[2] = {0.0, 0.0};
    /* kfe's held nodes: out of the lanes' work sums, their share added apart (the last step's
     * end sum before their displacement is the new step's) */
    const int hs = x->wlanes && x->ns > 0;
    double we = 0.0;
    if (hs) {
        held_out(p, x, lo, 1);
        we = x->w_state == 2 ? held_dot(p, x, lo) : 0.0;
    }
    held_before(p, x, t_new, plain && pend > 0.0, lo);
    if (plain && x->body_on) { /* body_fused implies plain */
        body_at(p, t_new, bn);
        drift_body(st, dt, h0, mu, pend, lo, hi, ke, x->body, bn, w);
    } else if (plain && x->wlanes && x->w_state == 2) { /* and the last step's end sum */
        drift_wlanes(st, dt, h0, mu, pend, lo, hi, ke, w, x->fe, 1);
        x->wfree[lo / VL_PERI_CHUNK] = hs ? w[0] + held_dot(p, x, lo) : w[0];
        x->wfree[n_chunks(n) + lo / VL_PERI_CHUNK] = hs ? w[1] + we : w[1];
    } else if (plain && x->wlanes) { /* the old fe . dy to wfree, no dy kept */
        drift_wlanes(st, dt, h0, mu, pend, lo, hi, ke, w, x->fe, 0);
        x->wfree[lo / VL_PERI_CHUNK] = hs ? w[0] + held_dot(p, x, lo) : w[0];
    } else if (plain) {
        drift_lanes(st, dt, h0, mu, pend, lo, hi, dy, ke, NULL, NULL, 0);
    } else {
        *ke = pend > 0.0 ? kick(p, st, pend, mu > 0.0 ? 0.5 * pend / mu : 0.0, lo, hi) : 0.0;
        for (size_t i = lo; i < hi; i++) {
            const int held = p->n_bcs > 0 && p->bc_of[i] >= 0;
            if (held && p->bc_c == NULL)
                continue; /* held_after sets it */
            const double h = h0 > 0.0 ? h0 : 0.5 * dt / p->mass[i];
            for (int c = 0; c < 3; c++) {
                if (held && held_c(p, i, c))
                    continue; /* ... and a partly held node's prescribed components */
                double vc = zeta > 0.0 ? keep * v[3 * i + c] + h * f[3 * i + c]
                                       : v[3 * i + c] + h * f[3 * i + c];
                double d = dt * vc;
                v[3 * i + c] = vc;
                y[3 * i + c] += d;
                if (dy != NULL)
                    dy[3 * i + c] = d;
                if (zeta > 0.0)
                    damp_work += zeta * p->mass[i] * vc * d;
            }
        }
    }
    held_after(p, x, dt, plain && pend > 0.0, lo, dy, bn, w);
    if (hs)
        held_out(p, x, lo, 0);
    if (x->body_on) {
        x->wfree[lo / VL_PERI_CHUNK] = w[0];
        x->wfree[n_chunks(n) + lo / VL_PERI_CHUNK] = w[1];
    }
    if (soa != NULL) {
        for (size_t i = lo; i < hi; i++) {
            soa[i] = y[3 * i];
            soa[n + i] = y[3 * i + 1];
            soa[2 * n + i] = y[3 * i + 2];
        }
    }
    return damp_work;
}

static double impactor_kinetic(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    if (!(p->features & VL_PERI_IMPACTOR))
        return 0.0;
    const double *v = st->imp_v;
    return 0.5 * p->imp.mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* The last step's external work, complete (w_state 1), into st->external_work. */
static void work_done(struct vl_peri_state *st)
{
    struct vl_peri_state_ext *x = ext_of(st);
    if (x->w_state != 0)
        st->external_work += x->w_step;
    x->w_state = 0;
}

/* step_fused's drift of one chunk (vl_peri_chunk_pre) */
struct drift_ctx {
    const struct vl_peri_plan *p;
    struct vl_peri_state *st;
    double dt, t_new, h0, pend;
    double *dy, *soa, *part;
    size_t nch;
};

static void drift_chunk(void *ctx, size_t ch)
{
    const struct drift_ctx *d = ctx;
    const size_t n = d->p->n;
    const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
    d->part[ch] = drift(d->p, d->st, d->dt, d->t_new, d->h0, d->pend, ch * VL_PERI_CHUNK, hi,
                        d->dy, d->soa, &d->part[d->nch + ch]);
}

/* After a drift pass: the kinetic energy (with the pending half kick), the damping's work and the
 * last step's external work from the chunk sums in part (the drift's, nch chunks), in chunk
 * order. */
static void drift_sums(const struct vl_peri_plan *p, struct vl_peri_state *st, const double *part,
                       size_t nch, double pend)
{
    struct vl_peri_state_ext *x = ext_of(st);
    if (pend > 0.0)
        st->kinetic = sum_chunks(part + nch, nch) + impactor_kinetic(p, st);
    if (p->damping > 0.0)
        st->dissipated += sum_chunks(part, nch);
    if (x->w_state == 2) /* the last step's end half, summed by the drift */
        x->w_step += 0.5 * sum_chunks(x->wfree + nch, nch);
    work_done(st);
}

/* step_deferred with the drift and the bond kernel in one region (fused.h): the same passes on
 * every chunk, the same sums in the same order. */
static int step_fused(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                      double *stored)
{
    struct vl_peri_state_ext *x = (struct vl_peri_state_ext *)st;
    const size_t n = p->n;
    const size_t nch = n_chunks(n);
    const double t_new = st->t + dt;
    const double pend = x->pending_dt;
    struct drift_ctx dc = {p, st, dt, t_new,
                           p->mass_uniform > 0.0 ? 0.5 * dt / p->mass_uniform : 0.0, pend,
                           x->fe != NULL && !x->kfe ? x->fe + 3 * n : NULL, st->work, x->dpart,
                           nch};
    const double t_old = st->t;
    st->t = t_new; /* the kernel's loads (forces_before); the drift takes t_new */
    forces_before(p, st);
    const double diss = vl_peri_fused_pass(p, st, dt, stored, drift_chunk, &dc, x->fz);
    st->t = t_old;
    drift_sums(p, st, x->dpart, nch, pend);
    const double none[3] = {0.0, 0.0, 0.0}; /* no impactor */
    double w = 0.5 * ext_dot(p, st, dt, none, none, 0);
    st->t = t_new;
    forces_after(p, st, stored);
    st->dissipated += diss;
    x->w_state = x->kfe ? 2 : 1;
    if (!x->kfe)
        w += 0.5 * ext_dot(p, st, dt, none, none, 1);
    x->w_step = w;
    x->pending_dt = dt;
    return pend > 0.0;
}

/* vl_peri_step_deferred; stored not NULL: the stored energy at its end to *stored. */
static int step_deferred(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                         double *stored)
{
    struct vl_peri_state_ext *x = (struct vl_peri_state_ext *)st;
    if (x->fz != NULL && vl_peri_fused_fits(p, x->fz))
        return step_fused(p, st, dt, stored);
    const size_t n = p->n;
    /* the step's displacement per node: dense mode only (else the sparse set keeps it) */
    double *dy = x->kfh ? x->dyk : x->fe != NULL && !x->kfe ? x->fe + 3 * n : NULL;
    /* the bond kernels read positions from their structure-of-arrays copy: the drift writes it */
    double *soa = p->fast != NULL ? st->work : NULL;
    const double t_new = st->t + dt;
    const double h0 = p->mass_uniform > 0.0 ? 0.5 * dt / p->mass_uniform : 0.0;
    const double pend = x->pending_dt;
    const size_t nch = n_chunks(n);
    double *part = st->work + 3 * n;
    if (pend > 0.0 && (p->features & VL_PERI_IMPACTOR)) {
        for (int c = 0; c < 3; c++)
            st->imp_v[c] += 0.5 * pend * st->imp_f[c] / p->imp.mass;
    }
    struct vl_peri_claims cl; /* its chunks, then the others' left (lattice.c) */
    vl_peri_claims_init(p, &cl);
#pragma omp parallel num_threads(p->threads)
    for (size_t k = 0, ch; (ch = vl_peri_claim(&cl, &k)) != VL_PERI_NO_CHUNK;) {
        const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
        part[ch] = drift(p, st, dt, t_new, h0, pend, ch * VL_PERI_CHUNK, hi, dy, soa,
                         &part[nch + ch]);
    }
    drift_sums(p, st, part, nch, pend);
    st->work_current = soa != NULL;
    double dimp[3] = {0.0, 0.0, 0.0};
    double fi_old[3], fi_new[3];
    imp_ext(p, st->t, fi_old);
    if (p->features & VL_PERI_IMPACTOR) {
        for (int c = 0; c < 3; c++) {
            st->imp_v[c] += 0.5 * dt * st->imp_f[c] / p->imp.mass;
            dimp[c] = dt * st->imp_v[c];
            st->imp_x[c] += dimp[c];
        }
    }
    double w = 0.5 * ext_dot(p, st, dt, dimp, fi_old, 0);
    st->t = t_new;
    st->dissipated += forces(p, st, dt, stored);
    st->work_current = 0;
    x->w_state = x->kfe ? 2 : 1;
    if (!x->kfe) {
        imp_ext(p, st->t, fi_new);
        w += 0.5 * ext_dot(p, st, dt, dimp, fi_new, 1);
    }
    x->w_step = w;
    x->pending_dt = dt;
    return pend > 0.0;
}

int vl_peri_step_deferred(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt)
{
    return step_deferred(p, st, dt, NULL);
}

int vl_peri_step_deferred_energy(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                 double dt, double *stored)
{
    return step_deferred(p, st, dt, stored);
}

void vl_peri_sync(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    struct vl_peri_state_ext *x = (struct vl_peri_state_ext *)st;
    const double dt = x->pending_dt;
    if (!(dt > 0.0))
        return;
    const size_t n = p->n;
    const double h0 = p->mass_uniform > 0.0 ? 0.5 * dt / p->mass_uniform : 0.0;
    const size_t nch = n_chunks(n);
    double *part = st->work + 3 * n;
    if (x->w_state == 2) { /* the last step's end half, before the kick (kfe: no impactor) */
        ext_parts(p, x, dt, part);
        x->w_step += 0.5 * sum_chunks(part, nch);
    }
    work_done(st);
    struct vl_peri_claims cl; /* its chunks, then the others' left (lattice.c) */
    vl_peri_claims_init(p, &cl);
#pragma omp parallel num_threads(p->threads)
    for (size_t k = 0, ch; (ch = vl_peri_claim(&cl, &k)) != VL_PERI_NO_CHUNK;) {
        const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
        part[nch + ch] = kick(p, st, dt, h0, ch * VL_PERI_CHUNK, hi);
    }
    if (p->features & VL_PERI_IMPACTOR) {
        for (int c = 0; c < 3; c++)
            st->imp_v[c] += 0.5 * dt * st->imp_f[c] / p->imp.mass;
    }
    st->kinetic = sum_chunks(part + nch, nch) + impactor_kinetic(p, st);
    x->pending_dt = 0.0;
}

void vl_peri_step(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt)
{
    vl_peri_step_deferred(p, st, dt);
    vl_peri_sync(p, st);
}

double vl_peri_kinetic_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    const size_t n = p->n;
    const size_t nch = n_chunks(n);
    double *part = st->work + 3 * n; /* scratch, not state */
#pragma omp parallel num_threads(p->threads) /* each thread its chunks */
    for (size_t e, ch = vl_peri_thread_chunks(p, &e); ch < e; ch++) {
        const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
        part[ch] = ke_range(p, st->v, ch * VL_PERI_CHUNK, hi);
    }
    return sum_chunks(part, nch) + impactor_kinetic(p, st);
}

/* The external force record of the last evaluation (peri_record.h): the body force, then the
 * external force per node (dense mode) or per entry of the sparse set. */
size_t vl_peri_record_len(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    const struct vl_peri_state_ext *x = (const struct vl_peri_state_ext *)st;
    return 3 + 3 * (x->fe != NULL ? p->n : x->ns);
}

void vl_peri_record_get(const struct vl_peri_plan *p, const struct vl_peri_state *st, double *out)
{
    const struct vl_peri_state_ext *x = (const struct vl_peri_state_ext *)st;
    memcpy(out, x->body, sizeof x->body);
    if (x->fe != NULL) {
        memcpy(out + 3, x->fe, 3 * p->n * sizeof *x->fe);
        return;
    }
    for (size_t m = 0; m < x->ns; m++)
        memcpy(out + 3 + 3 * m, &x->s_buf[SP_STRIDE * m + SP_FE], 3 * sizeof *x->s_buf);
}

void vl_peri_record_set(const struct vl_peri_plan *p, struct vl_peri_state *st, const double *in)
{
    struct vl_peri_state_ext *x = ext_of(st);
    memcpy(x->body, in, sizeof x->body);
    if (x->fe != NULL) {
        memcpy(x->fe, in + 3, 3 * p->n * sizeof *x->fe);
        return;
    }
    for (size_t m = 0; m < x->ns; m++)
        memcpy(&x->s_buf[SP_STRIDE * m + SP_FE], in + 3 + 3 * m, 3 * sizeof *x->s_buf);
}

int vl_peri_pressure_total(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                           double pressure, double out[3])
{
    const struct vl_peri_state_ext *x = (const struct vl_peri_state_ext *)st;
    if (!(x->kfe || x->kfh) || x->ns == 0)
        return vl_peri_pressure_resultant(p, st, pressure, out);
    /* press_n in node order (vl_peri_pressure_resultant's sums), each prescribed node's entry
     * from the sparse set (press_n holds its reaction) */
    double r0 = 0.0, r1 = 0.0, r2 = 0.0;
    const double *pn = st->press_n;
    size_t i = 0;
    for (size_t m = 0; m <= x->ns; m++) {
        const size_t end = m < x->ns ? (size_t)x->s_node[m] : p->n;
        for (; i < end; i++) {
            r0 += pn[3 * i];
            r1 += pn[3 * i + 1];
            r2 += pn[3 * i + 2];
        }
        if (m == x->ns)
            break;
        const double *b = &x->s_buf[SP_STRIDE * m + SP_FE];
        r0 += b[0];
        r1 += b[1];
        r2 += b[2];
        i++;
    }
    out[0] = r0;
    out[1] = r1;
    out[2] = r2;
    return 1;
}

/* The entry of node i in the sparse set (it is there). */
static int32_t sparse_find(const struct vl_peri_state_ext *x, int32_t i)
{
    size_t lo = 0, hi = x->ns;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (x->s_node[mid] <= i)
            lo = mid;
        else
            hi = mid;
    }
    return (int32_t)lo;
}

/* Builds the sparse set: the prescribed nodes, and in sparse mode the tractions' nodes. */
static int sparse_new(const struct vl_peri_plan *p, struct vl_peri_state_ext *x,
                      struct vl_error *err)
{
    int rc = VL_OK;
    const size_t n = p->n, nch = n_chunks(n);
    const int dense = x->fe != NULL;
    uint8_t *mark = vl_calloc(n, 1);
    if (mark == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu node flags", n);
    for (size_t i = 0; p->n_bcs > 0 && i < n; i++)
        mark[i] = p->bc_of[i] >= 0;
    for (int l = 0; l < p->n_loads && !dense; l++) {
        for (size_t m = 0; p->loads[l].type == VL_LOAD_TRACTION && m < p->loads[l].n_nodes; m++)
            mark[p->loads[l].nodes[m]] = 1;
    }
    size_t ns = 0;
    for (size_t i = 0; i < n; i++)
        ns += mark[i];
    if (ns == 0)
        goto cleanup;
    x->s_node = vl_malloc_array(ns, sizeof *x->s_node);
    x->s_chunk = vl_calloc(nch + 1, sizeof *x->s_chunk);
    x->s_buf = vl_calloc(ns * SP_STRIDE, sizeof *x->s_buf);
    if (x->s_node == NULL || x->s_chunk == NULL || x->s_buf == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu boundary nodes", ns);
    for (size_t i = 0; i < n; i++) {
        if (mark[i]) {
            x->s_node[x->ns++] = (int32_t)i;
            x->s_chunk[i / VL_PERI_CHUNK + 1]++;
        }
    }
    for (size_t c = 0; c < nch; c++)
        x->s_chunk[c + 1] += x->s_chunk[c];
    for (int l = 0; l < p->n_loads && !dense; l++) {
        const struct vl_peri_load *ld = &p->loads[l];
        if (ld->type != VL_LOAD_TRACTION || ld->n_nodes == 0)
            continue;
        x->s_of_load[l] = vl_malloc_array(ld->n_nodes, sizeof *x->s_of_load[l]);
        if (x->s_of_load[l] == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu traction nodes", ld->n_nodes);
        for (size_t m = 0; m < ld->n_nodes; m++)
            x->s_of_load[l][m] = sparse_find(x, ld->nodes[m]);
    }
cleanup:
    free(mark);
    return rc;
}

/* What the loads and prescribed edges need besides fe: the body force's chunk sums, the sparse
 * set, the pressure's data. */
static int loads_new(const struct vl_peri_plan *p, struct vl_peri_state_ext *x,
                     struct vl_error *err)
{
    int rc = VL_OK;
    x->body_on = body_fused(p);
    if (x->body_on) {
        x->wfree = vl_calloc(2 * n_chunks(p->n), sizeof *x->wfree);
        if (x->wfree == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu chunk sums", n_chunks(p->n));
    }
    VL_CHECK(sparse_new(p, x, err));
    if (vl_peri_pressure_new(p, &x->pres) != VL_OK)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the pressure of %zu nodes", p->n);
    x->st.press_n = vl_peri_pressure_cross(x->pres);
    /* the pressure alone, made by the kernel: kfe where the drift's lanes sum its work, else kfh */
    const int kp = x->st.press_n != NULL && p->n_loads == 1 &&
                   p->loads[0].type == VL_LOAD_PRESSURE && p->bend == NULL &&
                   !(p->features & VL_PERI_IMPACTOR);
    x->wlanes = dense_loads(p) && (x->ns == 0 || kp) && p->damping == 0.0 &&
                p->mass_uniform > 0.0;
    if (x->wlanes) { /* and the end sums of kfe (below) */
        x->wfree = vl_calloc(2 * n_chunks(p->n), sizeof *x->wfree);
        if (x->wfree == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu chunk sums", n_chunks(p->n));
    }
    x->kfe = x->wlanes && kp;
    if (x->kfe) { /* press_n is the external force, and no dy is kept (wlanes) */
        free(x->fe);
        x->fe = x->st.press_n;
    }
    x->kfh = !x->kfe && x->fe != NULL && kp;
    if (x->kfh) { /* press_n is the external force, dyk the step's displacement */
        x->dyk = vl_calloc(3 * p->n, sizeof *x->dyk);
        if (x->dyk == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu node displacements", p->n);
        free(x->fe);
        x->fe = x->st.press_n;
    }
cleanup:
    return rc;
}

int vl_peri_state_new(const struct vl_peri_plan *p, const struct vl_scene *s,
                      struct vl_peri_state **out, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_peri_state_ext *x = vl_calloc(1, sizeof *x);
    struct vl_peri_state *st = x != NULL ? &x->st : NULL;
    if (x == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    st->n = p->n;
    st->nb = p->nb;
    st->y = vl_malloc_array(3 * p->n, sizeof *st->y);
    st->v = vl_calloc(3 * p->n, sizeof *st->v);
    st->f = vl_calloc(3 * p->n, sizeof *st->f);
    /* fe, then the step's displacement: per node where a load acts on every node */
    if (dense_loads(p))
        x->fe = vl_calloc(6 * p->n, sizeof *x->fe);
    st->work = vl_calloc(3 * p->n + 2 * n_chunks(p->n), sizeof *st->work);
    if (st->y == NULL || st->v == NULL || st->f == NULL || (dense_loads(p) && x->fe == NULL) ||
        st->work == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu nodes", p->n);
    VL_CHECK(loads_new(p, x, err));
    if (p->fast != NULL && p->bend == NULL && !(p->features & VL_PERI_IMPACTOR) &&
        (x->fe == NULL || x->wlanes)) {
        if (vl_peri_fused_new(p, &x->fz) != VL_OK ||
            (x->fz != NULL &&
             (x->dpart = vl_calloc(2 * n_chunks(p->n), sizeof *x->dpart)) == NULL))
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu chunk flags", n_chunks(p->n));
    }
    if (p->features & VL_PERI_FRACTURE) {
        st->alive = vl_malloc_array(p->nb, 1);
        if (st->alive == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu bond flags", p->nb);
        memset(st->alive, 1, p->nb);
        if (p->fast != NULL && !(p->features & (VL_PERI_VISCO | VL_PERI_PLASTIC)) &&
            p->law->force == NULL) {
            /* elastic bonds: the blocks' summary (their bonds break only in the node loop) */
            st->intact = vl_malloc_array(p->n, 1);
            if (st->intact == NULL)
                VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu block flags", p->n);
            vl_peri_alive_changed(p, st);
        }
    }
    if (p->features & VL_PERI_VISCO) {
        st->d = vl_malloc_array(p->nb, sizeof *st->d);
        st->y_prev = vl_calloc(3 * p->n + 2 * n_chunks(p->n), sizeof *st->y_prev);
        if (st->d == NULL || st->y_prev == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu bond histories", p->nb);
    }
    if (p->features & VL_PERI_PLASTIC) {
        st->s_p = vl_calloc(p->nb, sizeof *st->s_p);
        st->kappa = vl_calloc(p->nb, sizeof *st->kappa);
        if (st->s_p == NULL || st->kappa == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu bond histories", p->nb);
        const size_t nw = vl_peri_yield_words(p);
        if (nw > 0) {
            st->yielded = vl_calloc(nw, sizeof *st->yielded); /* nothing has yielded */
            if (st->yielded == NULL)
                VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu yield flags", nw);
        }
    }
    if (p->law->history > 0 && p->law->force != NULL) { /* a generic law's (bond_law.h) */
        st->h = vl_calloc(p->nb * (size_t)p->law->history, sizeof *st->h);
        if (st->h == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu bond histories", p->nb);
    }
    /* initial configuration: affine prestretch, perturbation, velocity; then the edges */
    for (size_t i = 0; i < p->n; i++) {
        st->y[3 * i] = p->init_stretch[0] * p->X[2 * i];
        st->y[3 * i + 1] = p->init_stretch[1] * p->X[2 * i + 1];
        st->y[3 * i + 2] = p->perturbation != 0.0 ? p->perturbation * bump(p, i) : 0.0;
        for (int c = 0; c < 3; c++)
            st->v[3 * i + c] = p->init_velocity[c];
        if (p->n_bcs > 0 && p->bc_of[i] >= 0)
            held_motion(p, i, 0.0, &st->y[3 * i], &st->v[3 * i]);
    }
    if (s->initial.curvature != 0.0)
        vl_peri_bend_roll(p, s->initial.curvature, st->y); /* a sheet rolled to a cylinder */
    if (p->features & VL_PERI_VISCO) {
        /* the sheet starts in its instantaneous (unrelaxed) response: s_b = 0, d = s; the first
         * force evaluation's previous positions are the initial ones */
        for (size_t i = 0; i < p->n; i++) {
            for (int c = 0; c < 3; c++)
                st->y_prev[(size_t)c * p->n + i] = st->y[3 * i + c];
        }
        for (size_t i = 0; i < p->n; i++) {
            size_t hb, hs;
            vl_peri_history_map(p, i, &hb, &hs);
            for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
                size_t j = (size_t)p->nbr[k];
                double e2 = 0.0;
                for (int c = 0; c < 3; c++) {
                    double e = st->y[3 * j + c] - st->y[3 * i + c];
                    e2 += e * e;
                }
                double sk = sqrt(e2) * vl_peri_bond_inv_len(p, k) - 1.0;
                if (p->features & VL_PERI_THERMAL)
                    sk -= p->alpha * (0.5 * (p->theta[i] + p->theta[j]) - p->theta0);
                st->d[hb + hs * (k - p->off[i])] = sk;
            }
        }
    }
    for (int l = 0; l < s->n_loads; l++) {
        if (s->loads[l].type != VL_LOAD_IMPACTOR)
            continue;
        for (int c = 0; c < 3; c++) {
            st->imp_x[c] = s->loads[l].position[c];
            st->imp_v[c] = s->loads[l].velocity[c];
        }
    }
    st->t = 0.0;
    st->dissipated += vl_peri_forces(p, st, 0.0);
    st->kinetic = vl_peri_kinetic_energy(p, st);
    *out = st;
    st = NULL;
cleanup:
    vl_peri_state_free(st);
    return rc;
}

void vl_peri_state_free(struct vl_peri_state *st)
{
    if (st == NULL)
        return;
    struct vl_peri_state_ext *x = (struct vl_peri_state_ext *)st;
    if (!x->kfe && !x->kfh)
        free(x->fe);
    free(x->dyk);
    free(x->wfree);
    vl_peri_fused_free(x->fz);
    free(x->dpart);
    vl_peri_pressure_free(x->pres);
    free(x->s_node);
    free(x->s_chunk);
    free(x->s_buf);
    for (int l = 0; l < VL_MAX_LOADS; l++)
        free(x->s_of_load[l]);
    free(st->work);
    free(st->h);
    free(st->yielded);
    free(st->kappa);
    free(st->s_p);
    free(st->y_prev);
    free(st->d);
    free(st->alive);
    free(st->intact);
    free(st->f);
    free(st->v);
    free(st->y);
    free(x);
}
