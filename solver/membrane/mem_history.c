/* SPDX-License-Identifier: MIT */
/* membrane/mem_history.c: the error against a reference and the history samples (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"
#include "velum/reactions.h"

#include "mem_internal.h"

/* --- error against the reference --- */

void mem_cell_eval(const struct mem *M, size_t c, const double *x, struct vl_mat_eval *e)
{
    double f1[3], f2[3], th = 0, w = -1;
    vl_mem_cell_F(&M->g, c, x, f1, f2);
    for (int q = 0; q < VL_MEM_QP; q++)
        th += 0.25 * (M->ld.theta_q ? M->ld.theta_q[c * VL_MEM_QP + (size_t)q] : M->ld.theta_start);
    vl_mat_eval(&M->plan, f1, f2, th, &w, e);
}

static void mem_cell_centroid(const struct mem *M, size_t c, double X[2])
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
void mem_tension_error(const struct mem *M, double *l2, double *linf, double *wrinkled_area)
{
    double num = 0, den = 0, dmax = 0, rmax = 0;
    *wrinkled_area = 0;
    for (size_t c = 0; c < M->g.n_cells; c++) {
        struct vl_mat_eval e;
        double X[2], t[2];
        mem_cell_eval(M, c, M->st.x, &e);
        mem_cell_centroid(M, c, X);
        vl_ref_tension(&M->hi.ref, X, t);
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

/* Relative, area-weighted l2 and max errors of the displacement the reference predicts. */
static void displacement_error(const struct mem *M, double *l2, double *linf)
{
    double num = 0, den = 0, dmax = 0, rmax = 0;
    const struct vl_ref *R = &M->hi.ref;
    for (size_t i = 0; i < M->N; i++) {
        double u[3];
        vl_ref_displacement(R, M->g.X + 2 * i, u);
        double A = M->g.node_area[i], d2 = 0, u2 = 0;
        for (int d = 0; d < 3; d++) {
            double uh = M->st.x[3 * i + (size_t)d] - (d < 2 ? M->g.X[2 * i + (size_t)d] : 0);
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

/* The Lame annulus's wrinkle radius L (its headline quantity). */
static double lame_radius(const struct mem *M, double wrinkled_area)
{
    const struct vl_ref *R = &M->hi.ref;
    /* L from the ring-mean hoop tension: in the taut zone sigma_tt = A (1 - L^2/r^2) is zero
     * at L; extrapolate linearly in 1/r^2 from the first two rings that are taut. Falls back
     * to the wrinkled area pi (L^2 - a^2) when fewer than two taut rings exist. */
    double a = R->p[0];
    double qval = sqrt(a * a + wrinkled_area / M_PI);
    int n1 = M->s->geom.cells[0], n2 = M->s->geom.cells[1], found = 0;
    double r_prev = 0, t_prev = 0;
    for (int k = 0; k < n1 && found < 2; k++) {
        double tsum = 0, rsum = 0;
        int taut = 1;
        for (int p = 0; p < n2; p++) {
            size_t c = (size_t)k * (size_t)n2 + (size_t)p;
            struct vl_mat_eval e;
            double X[2];
            mem_cell_eval(M, c, M->st.x, &e);
            mem_cell_centroid(M, c, X);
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
                qval = 1 / sqrt(u0);
        }
        r_prev = r;
        t_prev = t;
        found++;
    }
    return qval;
}

/* The headline quantity of the reference (*qval) and its relative error (*qerr); NAN where the
 * reference has none. */
static void headline_quantity(const struct mem *M, double wrinkled_area, double *qval, double *qerr)
{
    const struct vl_ref *R = &M->hi.ref;
    *qval = NAN;
    *qerr = NAN;
    if (R->kind == VL_REF_LAME_ANNULUS) {
        *qval = lame_radius(M, wrinkled_area);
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
        *qval = M->st.x[3 * best + 2];
        *qerr = fabs(*qval - R->scalar) / fabs(R->scalar);
    } else if (R->kind == VL_REF_UNIAXIAL) {
        /* mean stretch along the load, from the positions of the right and left edges */
        double xl = 0, xr = 0;
        long nl = 0, nr = 0;
        for (size_t i = 0; i < M->N; i++) {
            if (M->g.edge_mask[i] & (1u << VL_EDGE_LEFT)) {
                xl += M->st.x[3 * i];
                nl++;
            }
            if (M->g.edge_mask[i] & (1u << VL_EDGE_RIGHT)) {
                xr += M->st.x[3 * i];
                nr++;
            }
        }
        *qval = (xr / (double)nr - xl / (double)nl) / M->s->geom.width;
        *qerr = fabs(*qval - R->scalar) / R->scalar;
    }
}

/* Relative, area-weighted l2 and max errors of the field the reference predicts; the headline
 * quantity's relative error in *qerr. */
void mem_reference_error(const struct mem *M, double *l2, double *linf, double *qval,
                         double *qerr)
{
    double wrinkled_area = 0;
    if (M->hi.ref.field == VL_REF_FIELD_TENSION)
        mem_tension_error(M, l2, linf, &wrinkled_area);
    else
        displacement_error(M, l2, linf);
    headline_quantity(M, wrinkled_area, qval, qerr);
}

/* One history sample. The true error (with a reference) costs about a quarter of a step, so it
 * is computed only while the time spent on it stays under ERROR_BUDGET of the run so far (and
 * always for the final sample); residual samples are free. */
#define ERROR_BUDGET 0.01

void mem_take_sample(struct mem *M, int final)
{
    if (M->hi.n_samples == MAX_SAMPLES) {
        /* keep every other sample (the first and the latest stay) */
        size_t k = 0;
        for (size_t i = 0; i < M->hi.n_samples; i += 2)
            M->hi.samples[k++] = M->hi.samples[i];
        M->hi.n_samples = k;
        if (M->rx.react != NULL)
            vl_react_thin(M->rx.react);
    }
    struct sample *sm = &M->hi.samples[M->hi.n_samples++];
    sm->wall = vl_wall_seconds() - M->run->t_start;
    sm->step = (double)M->st.steps;
    sm->t = M->st.t;
    sm->residual = M->st.residual;
    sm->ke = M->st.kinetic;
    sm->strain = M->st.strain_energy;
    sm->wext = M->st.wext;
    sm->error = NAN;
    if (M->hi.has_ref) {
        double now = vl_wall_seconds();
        if (final || M->hi.error_seconds <= ERROR_BUDGET * (now - M->run->t_start)) {
            double l2, linf, qv, qe;
            mem_reference_error(M, &l2, &linf, &qv, &qe);
            sm->error = l2;
            M->hi.error_seconds += vl_wall_seconds() - now;
        }
    }
    if (M->rx.react != NULL) {
        mem_react_now(M);
        if (vl_react_sample(M->rx.react, NULL) != VL_OK)
            M->rx.react_oom = 1;
    }
}

void mem_maybe_sample(struct mem *M)
{
    if (M->st.steps < M->hi.next_sample)
        return;
    mem_take_sample(M, 0);
    M->hi.next_sample = (long)(M->hi.next_sample * 1.06) + 1;
}

