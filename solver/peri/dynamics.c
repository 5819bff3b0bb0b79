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

#include "velum-internal/check.h"
#include "velum/peri.h"
#include "velum/peri_bending.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

struct vl_peri_state_ext {
    struct vl_peri_state st;
    double *fe; /* n x 3: external force of the last evaluation (see above) */
    double pending_dt; /* > 0: the last step's second half kick (of this dt) is not applied yet
                          (vl_peri_step_deferred); 0: v is the velocity at st->t */
};

static double *fe_of(struct vl_peri_state *st)
{
    return ((struct vl_peri_state_ext *)st)->fe;
}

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
    }
    return 0.0;
}

/* Follower pressure (physics.md 5.1): F_i = [sum w eta (x) xi][sum w xi (x) xi]^-1 over the
 * node's intact bonds (w = beta A_j), force p (F e1 x F e2) A_i. */
static void add_pressure(const struct vl_peri_plan *p, struct vl_peri_state *st, double pr)
{
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    double *f = st->f;
    double *fe = fe_of(st);
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t i = 0; i < p->n; i++) {
        const double *yi = &st->y[3 * i];
        double a[3][2] = {{0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}};
        double kxx = 0.0, kxy = 0.0, kyy = 0.0;
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            if (frac && !st->alive[k])
                continue;
            size_t j = (size_t)p->nbr[k];
            double w = vl_peri_bond_beta(p, k) * p->area[j];
            double xx = p->X[2 * j] - p->X[2 * i];
            double xy = p->X[2 * j + 1] - p->X[2 * i + 1];
            for (int c = 0; c < 3; c++) {
                double e = st->y[3 * j + c] - yi[c];
                a[c][0] += w * e * xx;
                a[c][1] += w * e * xy;
            }
            kxx += w * xx * xx;
            kxy += w * xx * xy;
            kyy += w * xy * xy;
        }
        double ixx, ixy, iyy;
        if (frac) {
            double det = kxx * kyy - kxy * kxy;
            if (!(det > 1e-12 * kxx * kyy) || !(det > 0.0))
                continue;
            ixx = kyy / det;
            ixy = -kxy / det;
            iyy = kxx / det;
        } else {
            ixx = p->Kinv[3 * i];
            ixy = p->Kinv[3 * i + 1];
            iyy = p->Kinv[3 * i + 2];
        }
        double f1[3], f2[3];
        for (int c = 0; c < 3; c++) {
            f1[c] = a[c][0] * ixx + a[c][1] * ixy;
            f2[c] = a[c][0] * ixy + a[c][1] * iyy;
        }
        double s = pr * p->area[i];
        double nx = s * (f1[1] * f2[2] - f1[2] * f2[1]);
        double ny = s * (f1[2] * f2[0] - f1[0] * f2[2]);
        double nz = s * (f1[0] * f2[1] - f1[1] * f2[0]);
        f[3 * i] += nx;
        f[3 * i + 1] += ny;
        f[3 * i + 2] += nz;
        fe[3 * i] += nx;
        fe[3 * i + 1] += ny;
        fe[3 * i + 2] += nz;
    }
}

/* Penalty contact of the rigid sphere: node i inside the sphere is pushed out along the radius
 * with k (R - |y_i - x_c|); the sphere gets the opposite force. */
static void add_contact(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    const double R = p->imp.radius;
    const double k = p->imp.k_contact;
    const double *c = st->imp_x;
    double fx = 0.0, fy = 0.0, fz = 0.0, en = 0.0;
    /* one thread, in node order: the sphere's force is the same for any thread count */
    for (size_t i = 0; i < p->n; i++) {
        double dx = st->y[3 * i] - c[0];
        double dy = st->y[3 * i + 1] - c[1];
        double dz = st->y[3 * i + 2] - c[2];
        double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= R * R || r2 <= 0.0)
            continue;
        double r = sqrt(r2);
        double pen = R - r;
        double g = k * pen / r;
        st->f[3 * i] += g * dx;
        st->f[3 * i + 1] += g * dy;
        st->f[3 * i + 2] += g * dz;
        fx -= g * dx;
        fy -= g * dy;
        fz -= g * dz;
        en += 0.5 * k * pen * pen;
    }
    st->imp_f[0] += fx;
    st->imp_f[1] += fy;
    st->imp_f[2] += fz;
    st->contact_energy = en;
}

size_t vl_peri_state_scratch_bytes(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    return ((const struct vl_peri_state_ext *)st)->fe != NULL ? 6 * p->n * sizeof(double) : 0;
}

/* vl_peri_forces; stored not NULL: also the stored energy after it (bonds and contact, bitwise
 * vl_peri_strain_energy) to *stored. */
static double forces(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                     double *stored)
{
    double *fe = fe_of(st);
    double diss = p->kernel(p, st, dt, stored);
    if (p->bend != NULL)
        vl_peri_bend_forces(p, st); /* bond-pair bending (bending.c) */
    if (has_external(p))
        memset(fe, 0, 3 * p->n * sizeof *fe);
    st->imp_f[0] = 0.0;
    st->imp_f[1] = 0.0;
    st->imp_f[2] = 0.0;
    st->contact_energy = 0.0;
    for (int l = 0; l < p->n_loads; l++) {
        const struct vl_peri_load *ld = &p->loads[l];
        double a = ramp_factor(ld->ramp, st->t);
        if (ld->type == VL_LOAD_PRESSURE) {
            if (ld->pressure != 0.0 && a > 0.0)
                add_pressure(p, st, a * ld->pressure);
        } else if (ld->type == VL_LOAD_GRAVITY) {
            for (size_t i = 0; i < p->n; i++) {
                for (int c = 0; c < 3; c++) {
                    double g = a * p->mass[i] * ld->g[c];
                    st->f[3 * i + c] += g;
                    fe[3 * i + c] += g;
                }
            }
            if (p->features & VL_PERI_IMPACTOR) {
                for (int c = 0; c < 3; c++)
                    st->imp_f[c] += a * p->imp.mass * ld->g[c];
            }
        } else if (ld->type == VL_LOAD_TRACTION) {
            for (size_t m = 0; m < ld->n_nodes; m++) {
                size_t i = (size_t)ld->nodes[m];
                for (int c = 0; c < 3; c++) {
                    double g = a * ld->force[3 * m + c];
                    st->f[3 * i + c] += g;
                    fe[3 * i + c] += g;
                }
            }
        }
    }
    if (p->features & VL_PERI_IMPACTOR)
        add_contact(p, st);
    /* prescribed nodes: the external force is the reaction that cancels everything else */
    if (p->n_bcs > 0) {
        for (size_t i = 0; i < p->n; i++) {
            if (p->bc_of[i] < 0)
                continue;
            for (int c = 0; c < 3; c++)
                fe[3 * i + c] = fe[3 * i + c] - st->f[3 * i + c];
        }
    }
    if (stored != NULL)
        *stored += st->contact_energy; /* vl_peri_strain_energy's order: bonds + contact */
    return diss;
}

double vl_peri_forces(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt)
{
    return forces(p, st, dt, NULL);
}

/* Sum of F_ext . (y_new - y_old) over the nodes (and the impactor's weight). */
static double ext_dot(const struct vl_peri_plan *p, struct vl_peri_state *st, const double *dy,
                      const double dimp[3], const double fimp_ext[3])
{
    const double *fe = fe_of(st);
    double w = 0.0;
    if (has_external(p)) {
        const size_t n = p->n;
        const size_t nch = n_chunks(n);
        double *part = st->work + 3 * n;
#pragma omp parallel for schedule(static) num_threads(p->threads)
        for (size_t c = 0; c < nch; c++) {
            size_t hi = (c + 1) * VL_PERI_CHUNK < n ? (c + 1) * VL_PERI_CHUNK : n;
            double sc = 0.0;
            for (size_t i = 3 * c * VL_PERI_CHUNK; i < 3 * hi; i++)
                sc += fe[i] * dy[i];
            part[c] = sc;
        }
        w = sum_chunks(part, nch);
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

/* Does no node of [lo, hi) have a prescribed motion? */
static int chunk_free(const struct vl_peri_plan *p, size_t lo, size_t hi)
{
    if (p->n_bcs == 0)
        return 1;
    for (size_t i = lo; i < hi; i++) {
        if (p->bc_of[i] >= 0)
            return 0;
    }
    return 1;
}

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

/* The second half kick of nodes [lo, hi) (v += (dt/2m) f, damped; prescribed nodes left alone);
 * returns their kinetic energy after it (ke_range). `h0` is dt/2m when every node has the same
 * mass (0: per node). */
static double kick(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt, double h0,
                   size_t lo, size_t hi)
{
    double *restrict v = st->v;
    const double *restrict f = st->f;
    const double zeta = p->damping;
    if (zeta == 0.0 && h0 > 0.0 && chunk_free(p, lo, hi)) {
        /* every component alike: v + h f, as below */
        size_t q = 3 * lo;
        const size_t e = 3 * hi;
        for (; q + 8 <= e; q += 8)
            V8_STORE(v + q, V8_LOAD(v + q) + h0 * V8_LOAD(f + q));
        for (; q < e; q++)
            v[q] = v[q] + h0 * f[q];
        return ke_range(p, v, lo, hi);
    }
    for (size_t i = lo; i < hi; i++) {
        if (!(p->n_bcs > 0 && p->bc_of[i] >= 0)) {
            const double h = h0 > 0.0 ? h0 : 0.5 * dt / p->mass[i];
            for (int c = 0; c < 3; c++) {
                double vc = v[3 * i + c] + h * f[3 * i + c];
                v[3 * i + c] = zeta > 0.0 ? vc / (1.0 + 0.5 * zeta * dt) : vc;
            }
        }
    }
    return ke_range(p, v, lo, hi);
}

/* The drift of nodes [lo, hi): first the previous step's pending second half kick when pend > 0
 * (its kinetic energy to *ke, else 0), then v += (dt/2m) f (damping: v *= keep first),
 * dy = dt v, y += dy; prescribed nodes take their motion. Writes the kernels' structure-of-
 * arrays copy of the new positions (soa) and dy (NULL: not kept) on the way; returns the damping
 * work. `h0` is dt/2m when every node has the same mass (0: per node). */
static double drift(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                    double t_new, double h0, double pend, size_t lo, size_t hi,
                    double *restrict dy, double *restrict soa, double *ke)
{
    double *restrict y = st->y;
    double *restrict v = st->v;
    const double *restrict f = st->f;
    const double zeta = p->damping;
    const double keep = 1.0 - 0.5 * zeta * dt; /* damping -zeta m v: explicit in the first half */
    const size_t n = p->n;
    const double mu = p->mass_uniform;
    double damp_work = 0.0;
    const int plain = zeta == 0.0 && h0 > 0.0 && chunk_free(p, lo, hi);
    if (plain && pend > 0.0) {
        /* the pending kick, its kinetic energy and the drift in one pass: kick()'s, ke_range()'s
         * and the loop below's expressions in their order (eight components at a time from 3 lo,
         * then one at a time), so the same bits as the three passes */
        const double hk = 0.5 * pend / mu;
        size_t q = 3 * lo;
        const size_t e = 3 * hi;
        v8d acc = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (; q + 8 <= e; q += 8) {
            const v8d fq = V8_LOAD(f + q);
            const v8d vk = V8_LOAD(v + q) + hk * fq;
            acc += vk * vk;
            const v8d vc = vk + h0 * fq;
            const v8d d = dt * vc;
            V8_STORE(v + q, vc);
            V8_STORE(y + q, V8_LOAD(y + q) + d);
            if (dy != NULL)
                V8_STORE(dy + q, d);
        }
        double sum = 0.0;
        for (; q < e; q++) {
            const double vk = v[q] + hk * f[q];
            sum += vk * vk;
            const double vc = vk + h0 * f[q];
            const double d = dt * vc;
            v[q] = vc;
            y[q] += d;
            if (dy != NULL)
                dy[q] = d;
        }
        for (int l = 0; l < 8; l++)
            sum += acc[l];
        *ke = 0.5 * mu * sum;
    } else if (plain) {
        *ke = 0.0;
        /* every component alike, the expressions of the loop below */
        size_t q = 3 * lo;
        const size_t e = 3 * hi;
        for (; q + 8 <= e; q += 8) {
            const v8d vc = V8_LOAD(v + q) + h0 * V8_LOAD(f + q);
            const v8d d = dt * vc;
            V8_STORE(v + q, vc);
            V8_STORE(y + q, V8_LOAD(y + q) + d);
            if (dy != NULL)
                V8_STORE(dy + q, d);
        }
        for (; q < e; q++) {
            const double vc = v[q] + h0 * f[q];
            const double d = dt * vc;
            v[q] = vc;
            y[q] += d;
            if (dy != NULL)
                dy[q] = d;
        }
    } else {
        *ke = pend > 0.0 ? kick(p, st, pend, mu > 0.0 ? 0.5 * pend / mu : 0.0, lo, hi) : 0.0;
        for (size_t i = lo; i < hi; i++) {
            if (p->n_bcs > 0 && p->bc_of[i] >= 0) {
                double yb[3], vb[3];
                bc_motion(p, &p->bcs[p->bc_of[i]], i, t_new, yb, vb);
                for (int c = 0; c < 3; c++) {
                    if (dy != NULL)
                        dy[3 * i + c] = yb[c] - y[3 * i + c];
                    y[3 * i + c] = yb[c];
                    v[3 * i + c] = vb[c];
                }
                continue;
            }
            const double h = h0 > 0.0 ? h0 : 0.5 * dt / p->mass[i];
            for (int c = 0; c < 3; c++) {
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

/* vl_peri_step_deferred; stored not NULL: the stored energy at its end to *stored. */
static int step_deferred(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                         double *stored)
{
    struct vl_peri_state_ext *x = (struct vl_peri_state_ext *)st;
    const size_t n = p->n;
    /* the step's displacement, kept only where external work is integrated */
    double *dy = has_external(p) ? x->fe + 3 * n : NULL;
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
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t ch = 0; ch < nch; ch++) {
        const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
        part[ch] = drift(p, st, dt, t_new, h0, pend, ch * VL_PERI_CHUNK, hi, dy, soa,
                         &part[nch + ch]);
    }
    if (pend > 0.0)
        st->kinetic = sum_chunks(part + nch, nch) + impactor_kinetic(p, st);
    if (p->damping > 0.0)
        st->dissipated += sum_chunks(part, nch);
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
    double w = 0.5 * ext_dot(p, st, dy, dimp, fi_old);
    st->t = t_new;
    st->dissipated += forces(p, st, dt, stored);
    st->work_current = 0;
    imp_ext(p, st->t, fi_new);
    w += 0.5 * ext_dot(p, st, dy, dimp, fi_new);
    st->external_work += w;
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
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t ch = 0; ch < nch; ch++) {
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
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t ch = 0; ch < nch; ch++) {
        const size_t hi = (ch + 1) * VL_PERI_CHUNK < n ? (ch + 1) * VL_PERI_CHUNK : n;
        part[ch] = ke_range(p, st->v, ch * VL_PERI_CHUNK, hi);
    }
    return sum_chunks(part, nch) + impactor_kinetic(p, st);
}

int vl_peri_state_new(const struct vl_peri_plan *p, const struct vl_scene *s,
                      struct vl_peri_state **out, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_peri_state_ext *x = vl_calloc(1, sizeof *x);
    struct vl_peri_state *st = x != NULL ? &x->st : NULL;
    if (x == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    st->n = p->n;
    st->nb = p->nb;
    st->y = vl_malloc_array(3 * p->n, sizeof *st->y);
    st->v = vl_calloc(3 * p->n, sizeof *st->v);
    st->f = vl_calloc(3 * p->n, sizeof *st->f);
    /* fe, then the step's displacement: only where something external does work */
    if (has_external(p))
        x->fe = vl_calloc(6 * p->n, sizeof *x->fe);
    st->work = vl_calloc(3 * p->n + 2 * n_chunks(p->n), sizeof *st->work);
    if (st->y == NULL || st->v == NULL || st->f == NULL || (has_external(p) && x->fe == NULL) ||
        st->work == NULL)
        FAIL(err, VL_ENOMEM, "out of memory for %zu nodes", p->n);
    if (p->features & VL_PERI_FRACTURE) {
        st->alive = vl_malloc_array(p->nb, 1);
        if (st->alive == NULL)
            FAIL(err, VL_ENOMEM, "out of memory for %zu bond flags", p->nb);
        memset(st->alive, 1, p->nb);
        if (p->fast != NULL && !(p->features & (VL_PERI_VISCO | VL_PERI_PLASTIC))) {
            /* elastic bonds: the blocks' summary (their bonds break only in the node loop) */
            st->intact = vl_malloc_array(p->n, 1);
            if (st->intact == NULL)
                FAIL(err, VL_ENOMEM, "out of memory for %zu block flags", p->n);
            vl_peri_alive_changed(p, st);
        }
    }
    if (p->features & VL_PERI_VISCO) {
        st->d = vl_malloc_array(p->nb, sizeof *st->d);
        st->y_prev = vl_calloc(3 * p->n + 2 * n_chunks(p->n), sizeof *st->y_prev);
        if (st->d == NULL || st->y_prev == NULL)
            FAIL(err, VL_ENOMEM, "out of memory for %zu bond histories", p->nb);
    }
    if (p->features & VL_PERI_PLASTIC) {
        st->s_p = vl_calloc(p->nb, sizeof *st->s_p);
        st->kappa = vl_calloc(p->nb, sizeof *st->kappa);
        if (st->s_p == NULL || st->kappa == NULL)
            FAIL(err, VL_ENOMEM, "out of memory for %zu bond histories", p->nb);
        const size_t nw = vl_peri_yield_words(p);
        if (nw > 0) {
            st->yielded = vl_calloc(nw, sizeof *st->yielded); /* nothing has yielded */
            if (st->yielded == NULL)
                FAIL(err, VL_ENOMEM, "out of memory for %zu yield flags", nw);
        }
    }
    /* initial configuration: affine prestretch, perturbation, velocity; then the edges */
    for (size_t i = 0; i < p->n; i++) {
        st->y[3 * i] = p->init_stretch[0] * p->X[2 * i];
        st->y[3 * i + 1] = p->init_stretch[1] * p->X[2 * i + 1];
        st->y[3 * i + 2] = p->perturbation != 0.0 ? p->perturbation * bump(p, i) : 0.0;
        for (int c = 0; c < 3; c++)
            st->v[3 * i + c] = p->init_velocity[c];
        if (p->n_bcs > 0 && p->bc_of[i] >= 0)
            bc_motion(p, &p->bcs[p->bc_of[i]], i, 0.0, &st->y[3 * i], &st->v[3 * i]);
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
    free(x->fe);
    free(st->work);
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
