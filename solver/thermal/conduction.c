/* SPDX-License-Identifier: MIT */
/* thermal/conduction.c: the steady temperature of temperature.type "conduction" (velum/thermal.h,
 * docs/thermal.md): assembly on the membrane grid's crossed sub-triangles, Newton with an energy
 * line search, IC(0)-preconditioned conjugate gradients, interpolation to lattice nodes, the
 * validation of a conduction scene and its report.
 *
 * Discrete problem (per node i, W):
 *
 *     R_i(T) = (K T)_i + A_i [sigma eps (T_i^4 - T_amb^4) - q] - b_i = 0   at every free node,
 *
 * K = sum_cells sum_q A_q kappa g_q g_q^T (the mechanics' effective gradients, so the centroid
 * value is the mean of the four corners), A_i the lumped nodal area, eps = eps_f + eps_b,
 * q = source + absorptivity x solar_flux x cos(sun_angle) and b_i the prescribed edge flux on
 * the node's half segments. R is the gradient of the convex energy
 *
 *     Pi(T) = 1/2 T^T K T + sum_i A_i [sigma eps (T_i^5 / 5 - T_amb^4 T_i) - q T_i] - b^T T,
 *
 * whose Hessian K + diag(4 sigma eps A_i T_i^3) is symmetric positive definite on the free nodes
 * whenever some node is held (fixed temperature) or radiates; so Newton with a backtracking line
 * search on Pi converges from any positive start. */
#include "velum/common.h"
#include "velum/jsonb.h"
#include "velum/mesh_shape.h"
#include "velum/model.h"
#include "velum/thermal.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Cosine of the sun's angle from the sheet's normal (degrees, 0..90 by the schema): exactly 1 at
 * normal incidence and exactly 0 at grazing incidence, where cos(pi/2) would leave 6e-17. */
static double sun_cos(double deg)
{
    if (deg <= 0.0)
        return 1.0;
    if (deg >= 90.0)
        return 0.0;
    return cos(deg * (3.14159265358979323846 / 180.0));
}

#define CG_RTOL 1e-11        /* relative residual of each Newton system (inexact Newton) */
#define CG_MAX_ITER 20000L   /* conjugate-gradient iterations per Newton system */
#define IC_SHIFT0 1e-3       /* first diagonal shift of IC(0) after a breakdown (relative) */
#define IC_MAX_SHIFTS 8
#define LS_MAX_HALVINGS 40   /* line-search halvings */
#define ARMIJO_C 1e-4
#define STAGNATION 1e-15     /* Newton step below this x T_max: no further progress possible */
#define LOC_MAX_BINS 4096    /* point locator bins per direction */
#define PI 3.14159265358979323846

/* ---------------------------------------------------------------- the discrete system */

struct tsys {
    const struct vl_mem_grid *g;
    size_t n, nf;        /* nodes, free nodes */
    int32_t *fidx;       /* node -> free index, -1 when fixed */
    int32_t *fnode;      /* free index -> node */
    double *Tfix;        /* fixed values (fixed nodes) */
    double *Ke;          /* n_cells x 16 element conduction matrices */
    double *b;           /* edge-flux loads, W */
    size_t *ptr;         /* CSR over free nodes (full symmetric pattern, columns sorted) */
    int32_t *col;
    double *kval, *jval; /* conduction part and the Newton matrix */
    size_t *dpos;        /* position of each row's diagonal */
    size_t *lptr;        /* IC(0) factor: lower-triangular part of the pattern (diagonal last) */
    int32_t *lcol;
    double *lval;
    double kappa, es, tamb4, q; /* conductance, sigma eps, T_amb^4, absorbed + source per area */
};

static void tsys_free(struct tsys *S)
{
    free(S->fidx);
    free(S->fnode);
    free(S->Tfix);
    free(S->Ke);
    free(S->b);
    free(S->ptr);
    free(S->col);
    free(S->kval);
    free(S->jval);
    free(S->dpos);
    free(S->lptr);
    free(S->lcol);
    free(S->lval);
    memset(S, 0, sizeof *S);
}

double vl_thermal_conductance(const struct vl_scene *s)
{
    if (s->model == VL_MODEL_PERIDYNAMIC)
        return s->pmat.conductivity * s->pmat.thickness;
    double k = 0;
    for (int i = 0; i < s->mat.n_layers; i++)
        k += s->mat.layers[i].conductivity * s->mat.layers[i].thickness;
    return k;
}

static int cmp_i32(const void *a, const void *b)
{
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

/* Position of column j in free row i (binary search; the pattern holds it by construction). */
static size_t csr_find(const struct tsys *S, size_t i, int32_t j)
{
    size_t lo = S->ptr[i], hi = S->ptr[i + 1];
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (S->col[mid] < j)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Whether thermal condition e acts on boundary segment k of a mesh's grid: its named segment
 * (seg_name, the region's segment or the mesh's group index), or every segment for all. */
static int on_segment(const struct vl_temp_edge *e, const struct vl_mem_grid *g, size_t k)
{
    return e->segment == 0 || (e->segment > 0 && g->seg_name[k] == e->segment - 1);
}

/* A fixed flux q (W/m into the sheet) on boundary segment k: half of the segment's share to
 * each of its two nodes. */
static void flux_segment(struct tsys *S, const struct vl_mem_grid *g, size_t k, double q)
{
    int32_t a = g->segs[2 * k], c = g->segs[2 * k + 1];
    double len = hypot(g->X[2 * c] - g->X[2 * a], g->X[2 * c + 1] - g->X[2 * a + 1]);
    S->b[a] += 0.5 * q * len;
    S->b[c] += 0.5 * q * len;
}

/* On a mesh's grid: the nodes of the boundary segments of each fixed-temperature condition are
 * held (a later condition wins at the node two segments share); each segment of a fixed-flux
 * condition loads its two nodes as on the structured grids. */
static void tsys_segment_edges(struct tsys *S, const struct vl_temperature *T,
                               const struct vl_mem_grid *g)
{
    for (size_t i = 0; i < S->n; i++)
        S->fidx[i] = 0;
    for (int e = 0; e < T->n_edges; e++) {
        for (size_t k = 0; k < g->n_segs && !T->edges[e].is_flux; k++) {
            if (!on_segment(&T->edges[e], g, k))
                continue;
            for (int end = 0; end < 2; end++) {
                S->fidx[g->segs[2 * k + (size_t)end]] = -1;
                S->Tfix[g->segs[2 * k + (size_t)end]] = T->edges[e].value;
            }
        }
    }
    for (size_t k = 0; k < g->n_segs; k++) {
        int which = -1;
        for (int e = 0; e < T->n_edges; e++) {
            if (on_segment(&T->edges[e], g, k))
                which = e;
        }
        if (which >= 0 && T->edges[which].is_flux)
            flux_segment(S, g, k, T->edges[which].value);
    }
}

/* On a structured grid: fixed-temperature edges hold their nodes (the later condition wins);
 * fixed-flux edges load theirs. */
static void tsys_builtin_edges(struct tsys *S, const struct vl_temperature *T,
                               const struct vl_mem_grid *g)
{
    /* fixed-temperature edges: a node on any of them is held (the later condition wins) */
    for (size_t i = 0; i < S->n; i++) {
        S->fidx[i] = 0;
        for (int e = 0; e < T->n_edges; e++) {
            if (!T->edges[e].is_flux && (g->edge_mask[i] & (1u << T->edges[e].edge))) {
                S->fidx[i] = -1;
                S->Tfix[i] = T->edges[e].value;
            }
        }
    }
    /* fixed-flux edges: W/m into the sheet, half of each segment's share to each end */
    for (size_t k = 0; k < g->n_segs; k++) {
        int which = -1;
        for (int e = 0; e < T->n_edges; e++) {
            if (T->edges[e].edge == (enum vl_edge)g->seg_edge[k] || T->edges[e].edge == VL_EDGE_ALL)
                which = e;
        }
        if (which >= 0 && T->edges[which].is_flux)
            flux_segment(S, g, k, T->edges[which].value);
    }
}

/* The edge conditions (on the named segments of a mesh's grid, else on the built-in edges);
 * the free nodes are numbered. */
static void tsys_edges(struct tsys *S, const struct vl_temperature *T, const struct vl_mem_grid *g)
{
    if (g->seg_name != NULL)
        tsys_segment_edges(S, T, g);
    else
        tsys_builtin_edges(S, T, g);
    for (size_t i = 0; i < S->n; i++) {
        if (S->fidx[i] == 0) {
            S->fnode[S->nf] = (int32_t)i;
            S->fidx[i] = (int32_t)S->nf++;
        }
    }
}

/* The element matrices Ke_ab = sum_q A_q kappa g_aq . g_bq. */
static void tsys_element_matrices(struct tsys *S, const struct vl_mem_grid *g)
{
    for (size_t c = 0; c < g->n_cells; c++) {
        double *K = S->Ke + 16 * c;
        for (int q = 0; q < VL_MEM_QP; q++) {
            const double *gr = g->grad + (c * VL_MEM_QP + (size_t)q) * 8;
            double w = g->qp_area[c * VL_MEM_QP + (size_t)q] * S->kappa;
            for (int a = 0; a < 4; a++) {
                for (int bb = 0; bb < 4; bb++)
                    K[4 * a + bb] += w * (gr[2 * a] * gr[2 * bb] + gr[2 * a + 1] * gr[2 * bb + 1]);
            }
        }
    }
}

/* The free-node pattern (CSR: ptr, col) and the value arrays it sizes. */
static int tsys_pattern(struct tsys *S, const struct vl_mem_grid *g, struct vl_error *err)
{
    int rc = VL_OK;
    int32_t *nb = NULL;
    /* pattern: free row i holds the free corners of every cell around its node */
    S->ptr = vl_calloc(S->nf + 1, sizeof *S->ptr);
    if (S->ptr == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal system");
    size_t cap = 0;
    for (size_t f = 0; f < S->nf; f++) {
        size_t i = (size_t)S->fnode[f];
        size_t deg = 4 * (size_t)(g->node_ptr[i + 1] - g->node_ptr[i]);
        cap = deg > cap ? deg : cap;
    }
    nb = vl_malloc_array(cap + 1, sizeof *nb);
    if (nb == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal system");
    /* two passes: count, then fill */
    for (int pass = 0; pass < 2; pass++) {
        size_t nnz = 0;
        for (size_t f = 0; f < S->nf; f++) {
            size_t i = (size_t)S->fnode[f];
            size_t m = 0;
            nb[m++] = (int32_t)f;
            for (int32_t r = g->node_ptr[i]; r < g->node_ptr[i + 1]; r++) {
                size_t c = (size_t)g->node_ref[r] / 4;
                for (int k = 0; k < 4; k++) {
                    int32_t j = S->fidx[g->cells[4 * c + (size_t)k]];
                    if (j >= 0)
                        nb[m++] = j;
                }
            }
            qsort(nb, m, sizeof *nb, cmp_i32);
            size_t u = 0;
            for (size_t k = 0; k < m; k++) {
                if (u == 0 || nb[k] != nb[u - 1])
                    nb[u++] = nb[k];
            }
            if (pass == 1)
                memcpy(S->col + S->ptr[f], nb, u * sizeof *nb);
            nnz += u;
            if (pass == 0)
                S->ptr[f + 1] = nnz;
        }
        if (pass == 0) {
            S->col = vl_malloc_array(nnz + 1, sizeof *S->col);
            S->kval = vl_calloc(nnz + 1, sizeof *S->kval);
            S->jval = vl_calloc(nnz + 1, sizeof *S->jval);
            S->dpos = vl_malloc_array(S->nf + 1, sizeof *S->dpos);
            if (!S->col || !S->kval || !S->jval || !S->dpos)
                VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal system (%zu entries)", nnz);
        }
    }
cleanup:
    free(nb);
    return rc;
}

/* The diagonal positions and the assembled conductance matrix of the free nodes. */
static void tsys_assemble(struct tsys *S, const struct vl_mem_grid *g)
{
    for (size_t f = 0; f < S->nf; f++)
        S->dpos[f] = csr_find(S, f, (int32_t)f);
    for (size_t c = 0; c < g->n_cells; c++) {
        const int32_t *nd = g->cells + 4 * c;
        for (int a = 0; a < 4; a++) {
            int32_t fa = S->fidx[nd[a]];
            if (fa < 0)
                continue;
            for (int bb = 0; bb < 4; bb++) {
                int32_t fb = S->fidx[nd[bb]];
                if (fb >= 0)
                    S->kval[csr_find(S, (size_t)fa, fb)] += S->Ke[16 * c + 4 * (size_t)a + (size_t)bb];
            }
        }
    }
}

/* The IC(0) preconditioner's pattern: the lower triangle of each row, diagonal last. */
static int tsys_ic0_pattern(struct tsys *S, struct vl_error *err)
{
    int rc = VL_OK;
    S->lptr = vl_calloc(S->nf + 1, sizeof *S->lptr);
    if (S->lptr == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal preconditioner");
    for (size_t f = 0; f < S->nf; f++)
        S->lptr[f + 1] = S->lptr[f] + (S->dpos[f] - S->ptr[f] + 1);
    S->lcol = vl_malloc_array(S->lptr[S->nf] + 1, sizeof *S->lcol);
    S->lval = vl_calloc(S->lptr[S->nf] + 1, sizeof *S->lval);
    if (!S->lcol || !S->lval)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal preconditioner");
    for (size_t f = 0; f < S->nf; f++)
        memcpy(S->lcol + S->lptr[f], S->col + S->ptr[f], (S->lptr[f + 1] - S->lptr[f]) * sizeof *S->lcol);
cleanup:
    return rc;
}

/* Marks fixed nodes, edge-flux loads and the element matrices; builds the free-node pattern. */
static int tsys_build(struct tsys *S, const struct vl_scene *s, const struct vl_mem_grid *g,
                      struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_temperature *T = &s->temp;
    memset(S, 0, sizeof *S);
    S->g = g;
    S->n = g->n_nodes;
    S->kappa = vl_thermal_conductance(s);
    S->es = VL_THERMAL_SIGMA * (T->emissivity_front + T->emissivity_back);
    S->tamb4 = pow(T->ambient, 4);
    S->q = T->source + T->absorptivity * T->solar_flux * sun_cos(T->sun_angle);
    S->fidx = vl_malloc_array(S->n, sizeof *S->fidx);
    S->fnode = vl_malloc_array(S->n, sizeof *S->fnode);
    S->Tfix = vl_calloc(S->n, sizeof *S->Tfix);
    S->b = vl_calloc(S->n, sizeof *S->b);
    S->Ke = vl_calloc(g->n_cells * 16, sizeof *S->Ke);
    if (!S->fidx || !S->fnode || !S->Tfix || !S->b || !S->Ke)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal system (%zu nodes)", S->n);
    tsys_edges(S, T, g);
    tsys_element_matrices(S, g);
    VL_CHECK(tsys_pattern(S, g, err));
    tsys_assemble(S, g);
    VL_CHECK(tsys_ic0_pattern(S, err));
cleanup:
    return rc;
}

/* Nodal residual R (every node) and the gross heat flow G_i = sum_j |K_ij T_j| + A_i (sigma eps
 * (T_i^4 + T_amb^4) + |q|) + |b_i| that scales it. */
static void residual(const struct tsys *S, const double *T, double *R, double *G)
{
    const struct vl_mem_grid *g = S->g;
    for (size_t i = 0; i < S->n; i++) {
        double t = T[i] > 0 ? T[i] : 0;
        double t4 = t * t * t * t;
        double A = g->node_area[i];
        R[i] = A * (S->es * (t4 - S->tamb4) - S->q) - S->b[i];
        G[i] = A * (S->es * (t4 + S->tamb4) + fabs(S->q)) + fabs(S->b[i]);
    }
    for (size_t c = 0; c < g->n_cells; c++) {
        const int32_t *nd = g->cells + 4 * c;
        const double *K = S->Ke + 16 * c;
        for (int a = 0; a < 4; a++) {
            double s = 0, sa = 0;
            for (int bb = 0; bb < 4; bb++) {
                double v = K[4 * a + bb] * T[nd[bb]];
                s += v;
                sa += fabs(v);
            }
            R[nd[a]] += s;
            G[nd[a]] += sa;
        }
    }
}

/* max over free nodes of |R_i| / max_i G_i */
static double rel_residual(const struct tsys *S, const double *R, const double *G)
{
    double rmax = 0, gmax = 0;
    for (size_t f = 0; f < S->nf; f++) {
        size_t i = (size_t)S->fnode[f];
        rmax = fmax(rmax, fabs(R[i]));
        gmax = fmax(gmax, G[i]);
    }
    return gmax > 0 ? rmax / gmax : rmax;
}

/* The convex energy Pi(T) (the radiative part uses max(T, 0), convex everywhere). */
static double energy(const struct tsys *S, const double *T)
{
    const struct vl_mem_grid *g = S->g;
    double e = 0;
    for (size_t i = 0; i < S->n; i++) {
        double t = T[i] > 0 ? T[i] : 0;
        double t5 = t * t * t * t * t;
        e += g->node_area[i] * (S->es * (t5 / 5 - S->tamb4 * T[i]) - S->q * T[i]) - S->b[i] * T[i];
    }
    for (size_t c = 0; c < g->n_cells; c++) {
        const int32_t *nd = g->cells + 4 * c;
        const double *K = S->Ke + 16 * c;
        for (int a = 0; a < 4; a++) {
            for (int bb = 0; bb < 4; bb++)
                e += 0.5 * T[nd[a]] * K[4 * a + bb] * T[nd[bb]];
        }
    }
    return e;
}

/* Newton matrix J = K_ff + diag(4 sigma eps A T^3) on the free nodes. */
static void jacobian(struct tsys *S, const double *T)
{
    memcpy(S->jval, S->kval, S->ptr[S->nf] * sizeof *S->jval);
    for (size_t f = 0; f < S->nf; f++) {
        size_t i = (size_t)S->fnode[f];
        double t = T[i] > 0 ? T[i] : 0;
        S->jval[S->dpos[f]] += 4 * S->es * S->g->node_area[i] * t * t * t;
    }
}

/* IC(0) of J with the diagonal scaled by (1 + shift): returns 0, or -1 on a non-positive pivot. */
static int ic0(struct tsys *S, double shift)
{
    for (size_t i = 0; i < S->nf; i++) {
        size_t lo = S->lptr[i], hi = S->lptr[i + 1] - 1; /* hi: the diagonal */
        for (size_t p = lo; p < hi; p++)
            S->lval[p] = S->jval[S->ptr[i] + (p - lo)];
        for (size_t p = lo; p < hi; p++) {
            size_t k = (size_t)S->lcol[p];
            /* L_ik = (a_ik - sum_{j<k} L_ij L_kj) / L_kk, merging rows i and k */
            double s = S->lval[p];
            size_t a = lo, b = S->lptr[k], bend = S->lptr[k + 1] - 1;
            while (a < p && b < bend) {
                if (S->lcol[a] == S->lcol[b]) {
                    s -= S->lval[a] * S->lval[b];
                    a++;
                    b++;
                } else if (S->lcol[a] < S->lcol[b]) {
                    a++;
                } else {
                    b++;
                }
            }
            S->lval[p] = s / S->lval[bend];
        }
        double d = S->jval[S->dpos[i]] * (1 + shift);
        for (size_t p = lo; p < hi; p++)
            d -= S->lval[p] * S->lval[p];
        if (!(d > 0))
            return -1;
        S->lval[hi] = sqrt(d);
    }
    return 0;
}

/* z = (L L^T)^-1 r */
static void ic0_apply(const struct tsys *S, const double *r, double *z)
{
    for (size_t i = 0; i < S->nf; i++) {
        double s = r[i];
        size_t hi = S->lptr[i + 1] - 1;
        for (size_t p = S->lptr[i]; p < hi; p++)
            s -= S->lval[p] * z[S->lcol[p]];
        z[i] = s / S->lval[hi];
    }
    for (size_t i = S->nf; i-- > 0;) {
        size_t hi = S->lptr[i + 1] - 1;
        z[i] /= S->lval[hi];
        for (size_t p = S->lptr[i]; p < hi; p++)
            z[S->lcol[p]] -= S->lval[p] * z[i];
    }
}

static void matvec(const struct tsys *S, const double *x, double *y)
{
    for (size_t i = 0; i < S->nf; i++) {
        double s = 0;
        for (size_t p = S->ptr[i]; p < S->ptr[i + 1]; p++)
            s += S->jval[p] * x[S->col[p]];
        y[i] = s;
    }
}

static double dot(const double *a, const double *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

/* Preconditioned CG for J x = rhs from x = 0 (work: 4 nf doubles). Returns the iterations. */
static long pcg(const struct tsys *S, const double *rhs, double *x, double *work)
{
    size_t n = S->nf;
    double *r = work, *z = work + n, *p = work + 2 * n, *qv = work + 3 * n;
    memset(x, 0, n * sizeof *x);
    memcpy(r, rhs, n * sizeof *r);
    double bn = sqrt(dot(rhs, rhs, n));
    if (!(bn > 0))
        return 0;
    ic0_apply(S, r, z);
    memcpy(p, z, n * sizeof *p);
    double rz = dot(r, z, n);
    long it = 0;
    while (it < CG_MAX_ITER) {
        matvec(S, p, qv);
        double pq = dot(p, qv, n);
        if (!(pq > 0))
            break;
        double alpha = rz / pq;
        for (size_t i = 0; i < n; i++) {
            x[i] += alpha * p[i];
            r[i] -= alpha * qv[i];
        }
        it++;
        if (sqrt(dot(r, r, n)) <= CG_RTOL * bn)
            break;
        ic0_apply(S, r, z);
        double rz_new = dot(r, z, n);
        double beta = rz_new / rz;
        rz = rz_new;
        for (size_t i = 0; i < n; i++)
            p[i] = z[i] + beta * p[i];
    }
    return it;
}

/* The start: the uniform radiative equilibrium of the absorbed power (edge inflow spread over
 * the sheet) or the hottest fixed edge, whichever is hotter (Newton on T^4 from above never
 * overshoots to negative values); without radiation the mean fixed temperature (the problem is
 * linear). */
static double start_temperature(const struct tsys *S, const struct vl_scene *s)
{
    double fmax_t = 0, fsum = 0, area = 0, bin = 0;
    size_t nfix = 0;
    for (size_t i = 0; i < S->n; i++) {
        area += S->g->node_area[i];
        bin += S->b[i] > 0 ? S->b[i] : 0;
        if (S->fidx[i] < 0) {
            fmax_t = fmax(fmax_t, S->Tfix[i]);
            fsum += S->Tfix[i];
            nfix++;
        }
    }
    if (S->es > 0) {
        double p = S->q > 0 ? S->q : 0;
        double teq = pow((p + bin / area) / S->es + S->tamb4, 0.25);
        return fmax(teq, fmax_t);
    }
    return nfix ? fsum / (double)nfix : s->temp.ambient;
}

/* The Newton iteration's work arrays: residuals and their gross flows at T and at the trial
 * point, the trial point, the free rows' right-hand side and step, the CG work. */
struct newton_buf {
    double *R, *G, *Rn, *Tn, *rhs, *d, *work;
};

static int newton_alloc(struct newton_buf *B, size_t n, size_t nf)
{
    B->R = vl_malloc_array(n, sizeof *B->R);
    B->G = vl_malloc_array(n, sizeof *B->G);
    B->Rn = vl_malloc_array(n, sizeof *B->Rn);
    B->Tn = vl_malloc_array(n, sizeof *B->Tn);
    B->rhs = vl_malloc_array(nf + 1, sizeof *B->rhs);
    B->d = vl_malloc_array(nf + 1, sizeof *B->d);
    B->work = vl_malloc_array(4 * nf + 1, sizeof *B->work);
    return B->R && B->G && B->Rn && B->Tn && B->rhs && B->d && B->work;
}

static void newton_free(struct newton_buf *B)
{
    free(B->R);
    free(B->G);
    free(B->Rn);
    free(B->Tn);
    free(B->rhs);
    free(B->d);
    free(B->work);
}

/* Backtracking along B->d from T on the energy (Armijo) or on the residual, whichever is met
 * first; the accepted point in B->Tn (its residual in B->Rn), its step in *step. Returns 1 when
 * a step was accepted. */
static int line_search(struct tsys *S, struct newton_buf *B, const double *T, double *step)
{
    const size_t n = S->n, nf = S->nf;
    double pi0 = energy(S, T);
    double slope = -dot(B->rhs, B->d, nf); /* grad Pi . d = R . d < 0 */
    double rmax0 = 0;
    for (size_t f = 0; f < nf; f++)
        rmax0 = fmax(rmax0, fabs(B->rhs[f]));
    *step = 1;
    for (int h = 0; h <= LS_MAX_HALVINGS; h++) {
        memcpy(B->Tn, T, n * sizeof *B->Tn);
        for (size_t f = 0; f < nf; f++)
            B->Tn[S->fnode[f]] += *step * B->d[f];
        residual(S, B->Tn, B->Rn, B->G);
        double rmax = 0;
        for (size_t f = 0; f < nf; f++)
            rmax = fmax(rmax, fabs(B->Rn[S->fnode[f]]));
        if (energy(S, B->Tn) <= pi0 + ARMIJO_C * *step * slope || rmax < (1 - ARMIJO_C * *step) * rmax0)
            return 1;
        *step *= 0.5;
    }
    return 0;
}

/* One Newton iteration from T with residual B->R (relative *rel): 0 when it moved T, 1 when
 * it counts but ends the solve (info->why says why), -1 when it could not start. */
static int newton_iteration(struct tsys *S, struct newton_buf *B, double *T, double *rel,
                            struct vl_thermal_info *info)
{
    const size_t n = S->n, nf = S->nf;
    jacobian(S, T);
    double shift = 0;
    int k = 0;
    while (ic0(S, shift) != 0 && k < IC_MAX_SHIFTS) {
        shift = shift > 0 ? 10 * shift : IC_SHIFT0;
        k++;
    }
    if (k == IC_MAX_SHIFTS) {
        snprintf(info->why, sizeof info->why, "the Newton matrix has no incomplete Cholesky factor (not positive definite)");
        return -1;
    }
    for (size_t f = 0; f < nf; f++)
        B->rhs[f] = -B->R[S->fnode[f]];
    info->cg_iterations += pcg(S, B->rhs, B->d, B->work);
    double dmax = 0, tmax = 0, step;
    for (size_t f = 0; f < nf; f++)
        dmax = fmax(dmax, fabs(B->d[f]));
    for (size_t i = 0; i < n; i++)
        tmax = fmax(tmax, fabs(T[i]));
    if (!line_search(S, B, T, &step)) {
        snprintf(info->why, sizeof info->why, "the line search found no decrease after %d halvings "
                 "(relative residual %.3e)", LS_MAX_HALVINGS, *rel);
        return 1;
    }
    memcpy(T, B->Tn, n * sizeof *T);
    memcpy(B->R, B->Rn, n * sizeof *B->R);
    *rel = rel_residual(S, B->R, B->G);
    if (step * dmax <= STAGNATION * tmax && *rel > info->tolerance) {
        snprintf(info->why, sizeof info->why, "the Newton step stagnated at round-off with relative "
                 "residual %.3e above the tolerance %.3g", *rel, info->tolerance);
        return 1;
    }
    return 0;
}

/* The energy balance of the solved field T (residual R): absorbed + edge flux + fixed-edge
 * reactions = emitted, scaled by the largest gross flow (heat can enter at one fixed edge and
 * leave at another); the field's range. */
static void energy_balance(const struct tsys *S, const struct vl_mem_grid *g, const double *T,
                           const double *R, struct vl_thermal_info *info)
{
    double gross = 0;
    info->t_min = INFINITY;
    info->t_max = -INFINITY;
    for (size_t i = 0; i < S->n; i++) {
        double A = g->node_area[i];
        double t = T[i] > 0 ? T[i] : 0;
        info->t_min = fmin(info->t_min, T[i]);
        info->t_max = fmax(info->t_max, T[i]);
        info->absorbed += A * S->q;
        info->emitted += A * S->es * (t * t * t * t - S->tamb4);
        info->edge_flux += S->b[i];
        if (S->fidx[i] < 0) {
            info->edge_reaction += R[i];
            gross += fabs(R[i]);
        }
    }
    double in = info->absorbed + info->edge_flux + info->edge_reaction;
    double scale = fmax(fmax(fabs(info->absorbed), fabs(info->emitted)), fmax(fabs(info->edge_flux), gross));
    info->balance = scale > 0 ? fabs(in - info->emitted) / scale : 0;
}

int vl_thermal_solve_grid(const struct vl_scene *s, const struct vl_mem_grid *g, double *T,
                          struct vl_thermal_info *info, struct vl_error *err)
{
    int rc = VL_OK;
    struct tsys S;
    struct vl_thermal_info local;
    struct newton_buf B;
    memset(&B, 0, sizeof B);
    double t0 = vl_wall_seconds();
    if (info == NULL)
        info = &local;
    memset(info, 0, sizeof *info);
    info->tolerance = s->temp.tolerance > 0 ? s->temp.tolerance : 1e-10;
    info->nodes = g->n_nodes;
    info->cells = g->n_cells;
    info->grid_cells[0] = s->geom.cells[0];
    info->grid_cells[1] = s->geom.cells[1];
    VL_CHECK(tsys_build(&S, s, g, err));
    info->conductance = S.kappa;
    if (!newton_alloc(&B, S.n, S.nf))
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal solve (%zu nodes)", S.n);
    double ts = start_temperature(&S, s);
    for (size_t i = 0; i < S.n; i++)
        T[i] = S.fidx[i] < 0 ? S.Tfix[i] : ts;
    residual(&S, T, B.R, B.G);
    double rel = rel_residual(&S, B.R, B.G);
    int it = 0;
    while (rel > info->tolerance && it < VL_THERMAL_MAX_NEWTON) {
        int nr = newton_iteration(&S, &B, T, &rel, info);
        if (nr < 0)
            break;
        it++;
        if (nr > 0)
            break;
    }
    info->newton_iterations = it;
    info->residual = rel;
    info->converged = rel <= info->tolerance;
    if (!info->converged && info->why[0] == '\0')
        snprintf(info->why, sizeof info->why, "%d Newton iterations left the relative residual at %.3e "
                 "(tolerance %.3g)", it, rel, info->tolerance);
    energy_balance(&S, g, T, B.R, info);
    if (!info->converged)
        rc = VL_FAIL(err, VL_ENUMERIC, "thermal solve did not converge: %s", info->why);
cleanup:
    info->seconds = vl_wall_seconds() - t0;
    newton_free(&B);
    tsys_free(&S);
    return rc;
}

void vl_thermal_qp_values(const struct vl_mem_grid *g, const double *T, double *theta_q)
{
    if (g->bilinear) { /* bilinear cells: the nodal field interpolated at each point */
        double N[VL_MEM_QP][4];
        for (int q = 0; q < VL_MEM_QP; q++)
            vl_mem_grid_qp_shape(q, N[q]);
        for (size_t c = 0; c < g->n_cells; c++) {
            const int32_t *nd = g->cells + 4 * c;
            for (int q = 0; q < VL_MEM_QP; q++)
                theta_q[c * VL_MEM_QP + (size_t)q] = N[q][0] * T[nd[0]] + N[q][1] * T[nd[1]] +
                                                     N[q][2] * T[nd[2]] + N[q][3] * T[nd[3]];
        }
        return;
    }
    for (size_t c = 0; c < g->n_cells; c++) {
        const int32_t *nd = g->cells + 4 * c;
        double tc = 0.25 * (T[nd[0]] + T[nd[1]] + T[nd[2]] + T[nd[3]]);
        for (int q = 0; q < VL_MEM_QP; q++)
            theta_q[c * VL_MEM_QP + (size_t)q] = (T[nd[q]] + T[nd[(q + 1) % 4]] + tc) / 3.0;
    }
}

/* ---------------------------------------------------------------- grids at a spacing */

static double grid_nodes(const struct vl_geometry *geo, const int c[2])
{
    double n1 = c[0], n2 = c[1];
    if (geo->shape == VL_SHAPE_RECTANGLE)
        return (n1 + 1) * (n2 + 1);
    if (geo->shape == VL_SHAPE_ANNULUS)
        return (n1 + 1) * n2;
    return (n2 / 4 + 1) * (n2 / 4 + 1) + n1 * n2;
}

static int clamp_cells(double v, int lo)
{
    if (!(v < VL_MAX_CELLS_PER_DIM))
        return VL_MAX_CELLS_PER_DIM;
    int k = (int)ceil(v - 1e-9);
    return k < lo ? lo : k;
}

void vl_thermal_grid_cells(const struct vl_geometry *geo, double h, long max_nodes, int cells[2])
{
    for (int tries = 0; tries < 200; tries++) {
        if (geo->shape == VL_SHAPE_RECTANGLE) {
            cells[0] = clamp_cells(geo->width / h, 1);
            cells[1] = clamp_cells(geo->height / h, 1);
        } else if (geo->shape == VL_SHAPE_ANNULUS) {
            cells[0] = clamp_cells((geo->outer_radius - geo->inner_radius) / h, 1);
            cells[1] = clamp_cells(PI * (geo->inner_radius + geo->outer_radius) / h, 4);
        } else {
            /* O-grid: core cells 2R/(m + 2 n1) wide, m = n2/4, and rings about as wide */
            int m = clamp_cells(PI * geo->radius / (2 * h), 1);
            if (m > VL_MAX_CELLS_PER_DIM / 4)
                m = VL_MAX_CELLS_PER_DIM / 4;
            cells[1] = 4 * m;
            cells[0] = clamp_cells((2 * geo->radius / h - m) / 2, 2);
        }
        double nodes = grid_nodes(geo, cells);
        if (nodes <= (double)max_nodes)
            return;
        h *= 1.02 * sqrt(nodes / (double)max_nodes);
    }
}

/* ---------------------------------------------------------------- interpolation to points */

struct locator {
    double x0, y0, bw, bh;
    int nbx, nby;
    size_t *bptr;
    int32_t *bcell;
};

static void loc_free(struct locator *L)
{
    free(L->bptr);
    free(L->bcell);
}

static void cell_bbox(const struct vl_mem_grid *g, size_t c, double lo[2], double hi[2])
{
    lo[0] = lo[1] = INFINITY;
    hi[0] = hi[1] = -INFINITY;
    for (int k = 0; k < 4; k++) {
        const double *P = g->X + 2 * g->cells[4 * c + (size_t)k];
        for (int d = 0; d < 2; d++) {
            lo[d] = fmin(lo[d], P[d]);
            hi[d] = fmax(hi[d], P[d]);
        }
    }
}

static int bin_of(double v, double v0, double w, int nb)
{
    double f = (v - v0) / w;
    if (!(f > 0))
        return 0;
    if (f >= nb)
        return nb - 1;
    return (int)f;
}

static int loc_build(struct locator *L, const struct vl_mem_grid *g)
{
    memset(L, 0, sizeof *L);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY}, area = 0;
    for (size_t i = 0; i < g->n_nodes; i++) {
        for (int d = 0; d < 2; d++) {
            lo[d] = fmin(lo[d], g->X[2 * i + (size_t)d]);
            hi[d] = fmax(hi[d], g->X[2 * i + (size_t)d]);
        }
    }
    for (size_t c = 0; c < g->n_cells; c++)
        area += g->cell_area[c];
    double h = sqrt(area / (double)g->n_cells);
    L->x0 = lo[0];
    L->y0 = lo[1];
    L->nbx = (int)fmin(LOC_MAX_BINS, fmax(1, ceil((hi[0] - lo[0]) / h)));
    L->nby = (int)fmin(LOC_MAX_BINS, fmax(1, ceil((hi[1] - lo[1]) / h)));
    L->bw = fmax(hi[0] - lo[0], 1e-300) / L->nbx;
    L->bh = fmax(hi[1] - lo[1], 1e-300) / L->nby;
    size_t nb = (size_t)L->nbx * (size_t)L->nby;
    L->bptr = vl_calloc(nb + 1, sizeof *L->bptr);
    if (L->bptr == NULL)
        return -1;
    for (int pass = 0; pass < 2; pass++) {
        for (size_t c = 0; c < g->n_cells; c++) {
            double a[2], b[2];
            cell_bbox(g, c, a, b);
            int i0 = bin_of(a[0], L->x0, L->bw, L->nbx), i1 = bin_of(b[0], L->x0, L->bw, L->nbx);
            int j0 = bin_of(a[1], L->y0, L->bh, L->nby), j1 = bin_of(b[1], L->y0, L->bh, L->nby);
            for (int j = j0; j <= j1; j++) {
                for (int i = i0; i <= i1; i++) {
                    size_t k = (size_t)j * (size_t)L->nbx + (size_t)i;
                    if (pass == 0)
                        L->bptr[k + 1]++;
                    else
                        L->bcell[L->bptr[k]++] = (int32_t)c;
                }
            }
        }
        if (pass == 0) {
            for (size_t k = 0; k < nb; k++)
                L->bptr[k + 1] += L->bptr[k];
            L->bcell = vl_malloc_array(L->bptr[nb] + 1, sizeof *L->bcell);
            if (L->bcell == NULL)
                return -1;
        }
    }
    /* the fill advanced each start to the next bin's start: shift back */
    for (size_t k = nb; k > 0; k--)
        L->bptr[k] = L->bptr[k - 1];
    L->bptr[0] = 0;
    return 0;
}

/* Barycentric coordinates of p in triangle (A, B, C). */
static void barycentric(const double A[2], const double B[2], const double C[2], const double p[2],
                        double l[3])
{
    double det = (B[0] - A[0]) * (C[1] - A[1]) - (C[0] - A[0]) * (B[1] - A[1]);
    l[1] = ((p[0] - A[0]) * (C[1] - A[1]) - (C[0] - A[0]) * (p[1] - A[1])) / det;
    l[2] = ((B[0] - A[0]) * (p[1] - A[1]) - (p[0] - A[0]) * (B[1] - A[1])) / det;
    l[0] = 1 - l[1] - l[2];
}

static double loc_value(const struct locator *L, const struct vl_mem_grid *g, const double *Tg,
                        const double p[2])
{
    int bi = bin_of(p[0], L->x0, L->bw, L->nbx), bj = bin_of(p[1], L->y0, L->bh, L->nby);
    double best = -INFINITY, val = 0;
    int rmax = L->nbx > L->nby ? L->nbx : L->nby;
    for (int rad = 1; rad <= rmax && best == -INFINITY; rad *= 2) {
        for (int j = bj - rad; j <= bj + rad; j++) {
            for (int i = bi - rad; i <= bi + rad; i++) {
                if (i < 0 || j < 0 || i >= L->nbx || j >= L->nby)
                    continue;
                size_t k = (size_t)j * (size_t)L->nbx + (size_t)i;
                for (size_t e = L->bptr[k]; e < L->bptr[k + 1]; e++) {
                    size_t c = (size_t)L->bcell[e];
                    const int32_t *nd = g->cells + 4 * c;
                    double C[2] = {0, 0}, tc = 0;
                    for (int m = 0; m < 4; m++) {
                        C[0] += 0.25 * g->X[2 * nd[m]];
                        C[1] += 0.25 * g->X[2 * nd[m] + 1];
                        tc += 0.25 * Tg[nd[m]];
                    }
                    for (int q = 0; q < VL_MEM_QP; q++) {
                        int32_t a = nd[q], b = nd[(q + 1) % 4];
                        double l[3];
                        barycentric(g->X + 2 * a, g->X + 2 * b, C, p, l);
                        double m = fmin(l[0], fmin(l[1], l[2]));
                        if (m > best) {
                            best = m;
                            double w[3], sw = 0;
                            for (int z = 0; z < 3; z++) {
                                w[z] = l[z] > 0 ? l[z] : 0;
                                sw += w[z];
                            }
                            val = (w[0] * Tg[a] + w[1] * Tg[b] + w[2] * tc) / sw;
                        }
                    }
                }
            }
        }
    }
    return val;
}

int vl_thermal_interpolate(const struct vl_mem_grid *g, const double *Tg, const double *X,
                           size_t n, double *T, struct vl_error *err)
{
    int rc = VL_OK;
    struct locator L;
    if (loc_build(&L, g) != 0)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal point locator");
    for (size_t i = 0; i < n; i++)
        T[i] = loc_value(&L, g, Tg, X + 2 * i);
cleanup:
    loc_free(&L);
    return rc;
}

int vl_thermal_solve_points(const struct vl_scene *s, const double *X, size_t n, double *T,
                            struct vl_thermal_info *info, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_mem_grid g;
    memset(&g, 0, sizeof g);
    double *Tg = NULL;
    struct vl_scene cs = *s;
    vl_thermal_grid_cells(&s->geom, s->geom.spacing, VL_THERMAL_MAX_NODES, cs.geom.cells);
    VL_CHECK(vl_mem_grid_build(&cs.geom, &g, err));
    Tg = vl_malloc_array(g.n_nodes, sizeof *Tg);
    if (Tg == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the thermal grid");
    VL_CHECK(vl_thermal_solve_grid(&cs, &g, Tg, info, err));
    VL_CHECK(vl_thermal_interpolate(&g, Tg, X, n, T, err));
cleanup:
    free(Tg);
    vl_mem_grid_free(&g);
    return rc;
}

/* ---------------------------------------------------------------- validation and report */

static int edge_fits(enum vl_shape shape, enum vl_edge e)
{
    if (e == VL_EDGE_ALL)
        return 1;
    if (shape == VL_SHAPE_RECTANGLE)
        return e == VL_EDGE_LEFT || e == VL_EDGE_RIGHT || e == VL_EDGE_BOTTOM || e == VL_EDGE_TOP;
    if (shape == VL_SHAPE_DISK)
        return e == VL_EDGE_OUTER;
    return e == VL_EDGE_INNER || e == VL_EDGE_OUTER;
}

/* Name of a region's segment or a mesh's group: 1 + index, 0 for all. */
static const char *segment_label(const struct vl_scene *s, int k)
{
    if (k <= 0)
        return "all";
    if (s->geom.shape == VL_SHAPE_MESH)
        return s->geom.mesh != NULL ? s->geom.mesh->m.group_name[k - 1] : "?";
    return s->geom.region.seg[k - 1].name;
}

/* The thermal edge conditions of a region or a mesh: one per named segment, and all alone (the
 * rules of the built-in edges); an unknown name is reported where the scene resolves it. */
static int validate_segment_edges(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_temperature *T = &s->temp;
    int fixed = 0;
    for (int i = 0; i < T->n_edges; i++) {
        int a = T->edges[i].segment;
        char ptr[64];
        snprintf(ptr, sizeof ptr, "/temperature/edges/%d/edge", i);
        for (int j = 0; j < i && a >= 0; j++) {
            int b = T->edges[j].segment;
            if (b < 0 || (a != b && a != 0 && b != 0))
                continue;
            if (a == 0)
                vl_problems_add(probs, ptr, "all conflicts with the other thermal edge conditions");
            else
                vl_problems_add(probs, ptr, "%s %s already has a thermal condition "
                                "(/temperature/edges/%d)", b == 0 ? "edge" : "segment",
                                segment_label(s, b), j);
            break;
        }
        fixed |= !T->edges[i].is_flux;
    }
    return fixed;
}

/* The thermal edge conditions: each on an edge of the shape, one per edge; returns whether
 * one fixes the temperature. */
static int validate_edges(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_temperature *T = &s->temp;
    static const char *const fits[] = {"a rectangle's edges are left, right, bottom, top and all",
                                       "a disk's edges are outer and all",
                                       "an annulus's edges are inner, outer and all"};
    if (s->geom.shape == VL_SHAPE_REGION || s->geom.shape == VL_SHAPE_MESH)
        return validate_segment_edges(s, probs);
    int owner[VL_EDGE_COUNT];
    int fixed = 0;
    for (int e = 0; e < VL_EDGE_COUNT; e++)
        owner[e] = -1;
    for (int i = 0; i < T->n_edges; i++) {
        enum vl_edge e = T->edges[i].edge;
        char ptr[64];
        snprintf(ptr, sizeof ptr, "/temperature/edges/%d/edge", i);
        if (!edge_fits(s->geom.shape, e)) {
            vl_problems_add(probs, ptr, "%s", fits[s->geom.shape]);
            continue;
        }
        if (owner[e] >= 0)
            vl_problems_add(probs, ptr, "edge %s already has a thermal condition (/temperature/edges/%d)",
                            vl_edge_name(e), owner[e]);
        else if (e != VL_EDGE_ALL && owner[VL_EDGE_ALL] >= 0)
            vl_problems_add(probs, ptr, "edge all already has a thermal condition (/temperature/edges/%d)",
                            owner[VL_EDGE_ALL]);
        else if (e == VL_EDGE_ALL && i > 0)
            vl_problems_add(probs, ptr, "all conflicts with the other thermal edge conditions");
        if (owner[e] < 0)
            owner[e] = i;
        fixed |= !T->edges[i].is_flux;
    }
    return fixed;
}

/* The cells of the grid the check solves on: the run's own when it is small enough, else a
 * coarser one of the same shape. */
static void validate_cells(const struct vl_scene *s, int cells[2])
{
    cells[0] = s->geom.cells[0];
    cells[1] = s->geom.cells[1];
    if (s->model == VL_MODEL_PERIDYNAMIC) {
        vl_thermal_grid_cells(&s->geom, s->geom.spacing, VL_THERMAL_CHECK_NODES, cells);
    } else if (grid_nodes(&s->geom, s->geom.cells) > (double)VL_THERMAL_CHECK_NODES) {
        double f = sqrt(grid_nodes(&s->geom, s->geom.cells) / (double)VL_THERMAL_CHECK_NODES);
        for (int tries = 0; tries < 100; tries++, f *= 1.05) {
            cells[0] = clamp_cells(s->geom.cells[0] / f, s->geom.shape == VL_SHAPE_DISK ? 2 : 1);
            cells[1] = clamp_cells(s->geom.cells[1] / f, s->geom.shape == VL_SHAPE_RECTANGLE ? 1 : 4);
            if (s->geom.shape == VL_SHAPE_DISK)
                cells[1] = 4 * ((cells[1] + 3) / 4);
            if (grid_nodes(&s->geom, cells) <= (double)VL_THERMAL_CHECK_NODES)
                break;
        }
    }
}

/* Solves the field itself (on validate_cells' grid) and checks it: positive, and within the
 * thermal stretch range of every layer. */
static void validate_field(const struct vl_scene *s, struct vl_problems *probs)
{
    if (s->geom.shape == VL_SHAPE_REGION || s->geom.shape == VL_SHAPE_MESH)
        return; /* meshed when the job runs (gmsh, or the mesh's levels): the run's own solve
                 * reports a bad field */
    struct vl_scene cs = *s;
    validate_cells(s, cs.geom.cells);
    struct vl_mem_grid g;
    struct vl_error e = {0};
    struct vl_thermal_info info;
    memset(&info, 0, sizeof info);
    double *Tg = NULL;
    if (vl_mem_grid_build(&cs.geom, &g, &e) != VL_OK) {
        vl_mem_grid_free(&g);
        return; /* the geometry checks report why */
    }
    Tg = vl_malloc_array(g.n_nodes, sizeof *Tg);
    int rc = Tg != NULL ? vl_thermal_solve_grid(&cs, &g, Tg, &info, &e) : VL_ENOMEM;
    if (rc == VL_ENUMERIC) {
        vl_problems_add(probs, "/temperature", "the steady temperature cannot be solved: %s", info.why);
    } else if (rc == VL_OK) {
        if (!(info.t_min > 0))
            vl_problems_add(probs, "/temperature", "the solved field falls to %g K on the sheet; it must "
                            "stay above 0 K", info.t_min);
        /* the model's material over the solved range, as the reader checks a prescribed one */
        const struct vl_model_def *model = vl_model_get(s->model);
        if (model != NULL && model->check_temperature != NULL)
            model->check_temperature(s, info.t_min, info.t_max, " (the solved conduction field)",
                                     probs);
    }
    free(Tg);
    vl_mem_grid_free(&g);
}

void vl_thermal_validate(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_temperature *T = &s->temp;
    if (T->type != VL_TEMP_CONDUCTION)
        return;
    size_t before = probs->n;
    int fixed = validate_edges(s, probs);
    double kappa = vl_thermal_conductance(s);
    double eps = T->emissivity_front + T->emissivity_back;
    if (!(eps > 0) && !(kappa > 0 && fixed))
        vl_problems_add(probs, "/temperature",
                        "no steady temperature: the sheet neither radiates (emissivity_front + "
                        "emissivity_back = 0) nor conducts to a fixed-temperature edge (%s)",
                        kappa > 0 ? "no edge has a fixed temperature" : "every conductivity is 0");
    if (probs->n > before)
        return;
    validate_field(s, probs);
}

json_t *vl_thermal_report(const struct vl_thermal_info *i)
{
    struct vl_jb jb = {0};
    json_t *o = json_object();
    if (o == NULL)
        return NULL;
    vl_jb_set(&jb, o, "method", json_string("newton"));
    vl_jb_set(&jb, o, "linear_solver", json_string("pcg_ic0"));
    vl_jb_set(&jb, o, "converged", json_boolean(i->converged));
    vl_jb_set(&jb, o, "iterations", json_integer(i->newton_iterations));
    vl_jb_set(&jb, o, "linear_iterations", json_integer((json_int_t)i->cg_iterations));
    vl_jb_set(&jb, o, "residual", json_real(isfinite(i->residual) ? i->residual : -1.0));
    vl_jb_set(&jb, o, "tolerance", json_real(i->tolerance));
    vl_jb_set(&jb, o, "min", json_real(isfinite(i->t_min) ? i->t_min : 0.0));
    vl_jb_set(&jb, o, "max", json_real(isfinite(i->t_max) ? i->t_max : 0.0));
    vl_jb_set(&jb, o, "conductance", json_real(i->conductance));
    vl_jb_set(&jb, o, "nodes", json_integer((json_int_t)i->nodes));
    vl_jb_set(&jb, o, "cells", json_pack("[i, i]", i->grid_cells[0], i->grid_cells[1]));
    vl_jb_set(&jb, o, "seconds", json_real(i->seconds));
    vl_jb_set(&jb, o, "balance", json_pack("{s:f, s:f, s:f, s:f, s:f}", "absorbed", i->absorbed,
                                                "emitted", i->emitted, "edge_flux", i->edge_flux,
                                                "edge_reaction", i->edge_reaction,
                                                "relative_error", i->balance));
    if (!i->converged)
        vl_jb_set(&jb, o, "detail", json_string(i->why));
    return vl_jb_take(&jb, o);
}
