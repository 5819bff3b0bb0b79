/* SPDX-License-Identifier: MIT */
/* membrane/mem_lmg.c: the line-smoothed multigrid V-cycle of mem_lmg.h. */
#include "mem_lmg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"

/* Node index of (a + da, b + db) on level L, or -1 outside the grid. */
static inline long nbr(const struct lmg_level *L, int a, int b, int da, int db)
{
    a += da;
    b += db;
    if (a < 0 || a >= L->na)
        return -1;
    if (L->per)
        b = (b + L->nb) % L->nb;
    else if (b < 0 || b >= L->nb)
        return -1;
    return (long)b * L->na + a;
}

/* y (2) = B (2 x 2 row-major) x, y += B x. */
static inline void mv2(const double *B, const double *x, double *y)
{
    y[0] = B[0] * x[0] + B[1] * x[1];
    y[1] = B[2] * x[0] + B[3] * x[1];
}

static inline void mv2_sub(const double *B, const double *x, double *y)
{
    y[0] -= B[0] * x[0] + B[1] * x[1];
    y[1] -= B[2] * x[0] + B[3] * x[1];
}

/* C = A B (2 x 2). */
static inline void mm2(const double *A, const double *B, double *C)
{
    C[0] = A[0] * B[0] + A[1] * B[2];
    C[1] = A[0] * B[1] + A[1] * B[3];
    C[2] = A[2] * B[0] + A[3] * B[2];
    C[3] = A[2] * B[1] + A[3] * B[3];
}

/* inv = D^-1; 0 when D is singular to rounding. */
static int inv2(const double *D, double *inv)
{
    double det = D[0] * D[3] - D[1] * D[2];
    double scale = fabs(D[0] * D[3]) + fabs(D[1] * D[2]);
    if (!(fabs(det) > 1e-14 * scale))
        return 0;
    inv[0] = D[3] / det;
    inv[1] = -D[1] / det;
    inv[2] = -D[2] / det;
    inv[3] = D[0] / det;
    return 1;
}

/* r (2) at node (a, b) = f - A x over the stencil. */
static inline void node_residual(const struct lmg_level *L, int a, int b, const double *x,
                                 const double *f, double *r)
{
    long k = (long)b * L->na + a;
    r[0] = f[2 * k];
    r[1] = f[2 * k + 1];
    const double *Ak = L->A + 36 * (size_t)k;
    for (int s = 0; s < 9; s++) {
        long j = nbr(L, a, b, s % 3 - 1, s / 3 - 1);
        if (j >= 0)
            mv2_sub(Ak + 4 * s, x + 2 * j, r);
    }
}

/* The inverted pivots of the block-tridiagonal factorisation of every line along the axis
 * (0: a, lines of fixed b; 1: b, lines of fixed a, b not periodic) into inv (4 per node). */
static int factor_lines(const struct lmg_level *L, int axis, double *inv)
{
    const int len = axis == 0 ? L->na : L->nb, count = axis == 0 ? L->nb : L->na;
    const int lo = axis == 0 ? 3 : 1, hi = axis == 0 ? 5 : 7; /* stencil slots of the line's
                                                                 previous and next node */
    for (int l = 0; l < count; l++) {
        for (int t = 0; t < len; t++) {
            long k = axis == 0 ? (long)l * L->na + t : (long)t * L->na + l;
            double D[4];
            memcpy(D, L->A + 36 * (size_t)k + 16, sizeof D);
            if (t > 0) {
                long p = axis == 0 ? k - 1 : k - L->na;
                double T[4], S[4];
                mm2(L->A + 36 * (size_t)k + 4 * lo, inv + 4 * p, T);
                mm2(T, L->A + 36 * (size_t)p + 4 * hi, S);
                for (int q = 0; q < 4; q++)
                    D[q] -= S[q];
            }
            if (!inv2(D, inv + 4 * k))
                return VL_ENUMERIC;
        }
    }
    return VL_OK;
}

/* One block-line Gauss-Seidel update of line l along the axis: x += T^-1 (f - A x) on its nodes,
 * T the line's block-tridiagonal part (g: scratch). */
static void solve_line(struct lmg_level *L, int axis, int l)
{
    const int len = axis == 0 ? L->na : L->nb;
    const int lo = axis == 0 ? 3 : 1, hi = axis == 0 ? 5 : 7;
    const double *inv = axis == 0 ? L->la : L->lb;
    double *g = L->g, *x = L->x;
    const long stride = axis == 0 ? 1 : L->na;
    const long k0 = axis == 0 ? (long)l * L->na : l;
    for (int t = 0; t < len; t++) { /* the residual, then the forward elimination */
        long k = k0 + t * stride;
        node_residual(L, axis == 0 ? t : l, axis == 0 ? l : t, x, L->f, g + 2 * k);
        if (t > 0) {
            double T[4];
            mm2(L->A + 36 * (size_t)k + 4 * lo, inv + 4 * (k - stride), T);
            mv2_sub(T, g + 2 * (k - stride), g + 2 * k);
        }
    }
    for (int t = len - 1; t >= 0; t--) { /* back substitution; g becomes the correction */
        long k = k0 + t * stride;
        double y[2] = {g[2 * k], g[2 * k + 1]};
        if (t < len - 1)
            mv2_sub(L->A + 36 * (size_t)k + 4 * hi, g + 2 * (k + stride), y);
        mv2(inv + 4 * k, y, g + 2 * k);
    }
    for (int t = 0; t < len; t++) {
        long k = k0 + t * stride;
        x[2 * k] += g[2 * k];
        x[2 * k + 1] += g[2 * k + 1];
    }
}

/* Zebra sweeps: the even lines, then the odd ones, along a, then along b where it has lines;
 * reverse: the same in the opposite order (the symmetric smoother's second half). */
static void smooth(struct lmg_level *L, int reverse)
{
    const int n_sets = L->lb != NULL ? 4 : 2;
    for (int q = 0; q < n_sets; q++) {
        int set = reverse ? n_sets - 1 - q : q;
        int axis = set / 2, parity = set % 2;
        int count = axis == 0 ? L->nb : L->na;
        for (int l = parity; l < count; l += 2)
            solve_line(L, axis, l);
    }
}

/* The coarse parents of fine index i along an axis of n fine nodes (coarsened: c; periodic:
 * per; nc coarse nodes): up to two (index, weight). Returns their count. */
static int parents(int i, int c, int per, int nc, int idx[2], double w[2])
{
    if (!c) {
        idx[0] = i;
        w[0] = 1;
        return 1;
    }
    if (i % 2 == 0) {
        idx[0] = i / 2;
        w[0] = 1;
        return 1;
    }
    idx[0] = i / 2;
    idx[1] = per ? (i / 2 + 1) % nc : i / 2 + 1;
    w[0] = w[1] = 0.5;
    return 2;
}

/* Whether level L coarsens along a, along b. */
static void coarsens(const struct lmg_level *L, int *ca, int *cb)
{
    *ca = (L->na - 1) % 2 == 0 && L->na >= 5;
    *cb = L->per ? L->nb % 2 == 0 && L->nb / 2 >= 4 : (L->nb - 1) % 2 == 0 && L->nb >= 5;
}

/* The offset from coarse index J to K along an axis (-1, 0, 1; periodic: the shortest). */
static inline int offset(int J, int K, int per, int n)
{
    int d = K - J;
    if (per) {
        if (d > n / 2)
            d -= n;
        if (d < -n / 2)
            d += n;
    }
    return d;
}

/* C->A = P^T F->A P, P bilinear per component along the coarsened axes. */
static void galerkin(const struct lmg_level *F, struct lmg_level *C)
{
    int ca, cb;
    coarsens(F, &ca, &cb);
    memset(C->A, 0, 36 * C->n * sizeof *C->A);
    for (int b = 0; b < F->nb; b++) {
        for (int a = 0; a < F->na; a++) {
            const double *Ak = F->A + 36 * ((size_t)b * F->na + a);
            int pa[2], pb[2];
            double wa[2], wb[2];
            int npa = parents(a, ca, 0, C->na, pa, wa), npb = parents(b, cb, F->per, C->nb, pb, wb);
            for (int s = 0; s < 9; s++) {
                long j = nbr(F, a, b, s % 3 - 1, s / 3 - 1);
                if (j < 0)
                    continue;
                int qa[2], qb[2];
                double va[2], vb[2];
                int nqa = parents((int)(j % F->na), ca, 0, C->na, qa, va);
                int nqb = parents((int)(j / F->na), cb, F->per, C->nb, qb, vb);
                for (int u = 0; u < npa * npb; u++) {
                    int Ja = pa[u % npa], Jb = pb[u / npa];
                    double wJ = wa[u % npa] * wb[u / npa];
                    double *AJ = C->A + 36 * ((size_t)Jb * C->na + Ja);
                    for (int v = 0; v < nqa * nqb; v++) {
                        int oa = qa[v % nqa] - Ja, ob = offset(Jb, qb[v / nqa], C->per, C->nb);
                        double w = wJ * va[v % nqa] * vb[v / nqa];
                        double *B = AJ + 4 * (3 * (ob + 1) + (oa + 1));
                        for (int q = 0; q < 4; q++)
                            B[q] += w * Ak[4 * s + q];
                    }
                }
            }
        }
    }
}

/* Restriction (fine r to coarse f, P^T) or prolongation (coarse x added to fine x, P). */
static void transfer(const struct lmg_level *F, const struct lmg_level *C, const double *in,
                     double *out, int restrict_)
{
    int ca, cb;
    coarsens(F, &ca, &cb);
    if (restrict_)
        memset(out, 0, 2 * C->n * sizeof *out);
    for (int b = 0; b < F->nb; b++) {
        for (int a = 0; a < F->na; a++) {
            size_t k = (size_t)b * F->na + a;
            int pa[2], pb[2];
            double wa[2], wb[2];
            int npa = parents(a, ca, 0, C->na, pa, wa), npb = parents(b, cb, F->per, C->nb, pb, wb);
            for (int u = 0; u < npa * npb; u++) {
                size_t J = (size_t)pb[u / npa] * C->na + pa[u % npa];
                double w = wa[u % npa] * wb[u / npa];
                if (restrict_) {
                    out[2 * J] += w * in[2 * k];
                    out[2 * J + 1] += w * in[2 * k + 1];
                } else {
                    out[2 * k] += w * in[2 * J];
                    out[2 * k + 1] += w * in[2 * J + 1];
                }
            }
        }
    }
}

static int level_alloc(struct lmg_level *L, int na, int nb, int per)
{
    L->na = na;
    L->nb = nb;
    L->per = per;
    L->n = (size_t)na * (size_t)nb;
    L->A = vl_malloc_array(36 * L->n, sizeof *L->A);
    L->la = vl_malloc_array(4 * L->n, sizeof *L->la);
    L->lb = per ? NULL : vl_malloc_array(4 * L->n, sizeof *L->lb);
    L->x = vl_malloc_array(6 * L->n, sizeof *L->x);
    if (L->A == NULL || L->la == NULL || (!per && L->lb == NULL) || L->x == NULL)
        return VL_ENOMEM;
    L->f = L->x + 2 * L->n;
    L->g = L->x + 4 * L->n;
    return VL_OK;
}

/* The coarsest level's dense matrix, shifted by 1e-10 of its mean diagonal (a free sheet's
 * operator is singular up to its rigid motions), factorised by LU with partial pivoting. */
static int coarse_factor(struct mem_lmg *G)
{
    const struct lmg_level *L = &G->lv[G->n_levels - 1];
    const size_t nd = 2 * L->n;
    G->nd = nd;
    G->lu = vl_calloc(nd * nd, sizeof *G->lu);
    G->piv = vl_malloc_array(nd, sizeof *G->piv);
    if (G->lu == NULL || G->piv == NULL)
        return VL_ENOMEM;
    double *M = G->lu, diag = 0;
    for (int b = 0; b < L->nb; b++) {
        for (int a = 0; a < L->na; a++) {
            size_t k = (size_t)b * L->na + a;
            for (int s = 0; s < 9; s++) {
                long j = nbr(L, a, b, s % 3 - 1, s / 3 - 1);
                for (int q = 0; j >= 0 && q < 4; q++)
                    M[(2 * k + (size_t)(q / 2)) * nd + 2 * (size_t)j + (size_t)(q % 2)] += L->A[36 * k + 4 * (size_t)s + (size_t)q];
            }
        }
    }
    for (size_t i = 0; i < nd; i++)
        diag += fabs(M[i * nd + i]) / (double)nd;
    for (size_t i = 0; i < nd; i++)
        M[i * nd + i] += 1e-10 * diag;
    for (size_t c = 0; c < nd; c++) {
        size_t p = c;
        for (size_t i = c + 1; i < nd; i++)
            if (fabs(M[i * nd + c]) > fabs(M[p * nd + c]))
                p = i;
        if (!(fabs(M[p * nd + c]) > 0))
            return VL_ENUMERIC;
        G->piv[c] = (int)p;
        for (size_t q = 0; p != c && q < nd; q++) {
            double t = M[c * nd + q];
            M[c * nd + q] = M[p * nd + q];
            M[p * nd + q] = t;
        }
        for (size_t i = c + 1; i < nd; i++) {
            double m = M[i * nd + c] /= M[c * nd + c];
            for (size_t q = c + 1; q < nd; q++)
                M[i * nd + q] -= m * M[c * nd + q];
        }
    }
    return VL_OK;
}

/* x = the coarsest level's solve of f. */
static void coarse_solve(const struct mem_lmg *G, const double *f, double *x)
{
    const size_t nd = G->nd;
    const double *M = G->lu;
    memcpy(x, f, nd * sizeof *x);
    for (size_t c = 0; c < nd; c++) { /* the row swaps (whole rows, multipliers included) */
        size_t p = (size_t)G->piv[c];
        double t = x[c];
        x[c] = x[p];
        x[p] = t;
    }
    for (size_t c = 0; c < nd; c++)
        for (size_t i = c + 1; i < nd; i++)
            x[i] -= M[i * nd + c] * x[c];
    for (size_t c = nd; c-- > 0;) {
        for (size_t q = c + 1; q < nd; q++)
            x[c] -= M[c * nd + q] * x[q];
        x[c] /= M[c * nd + c];
    }
}

int mem_lmg_build(struct mem_lmg *G, int na, int nb, int per, const double *A)
{
    memset(G, 0, sizeof *G);
    int rc = level_alloc(&G->lv[0], na, nb, per);
    G->n_levels = 1;
    if (rc != VL_OK)
        return rc;
    memcpy(G->lv[0].A, A, 36 * G->lv[0].n * sizeof *A);
    for (;;) {
        struct lmg_level *L = &G->lv[G->n_levels - 1];
        int ca, cb;
        coarsens(L, &ca, &cb);
        if (2 * L->n <= LMG_COARSE_DOFS || !(ca || cb) || G->n_levels == LMG_MAX_LEVELS)
            break;
        struct lmg_level *C = &G->lv[G->n_levels++];
        rc = level_alloc(C, ca ? (L->na - 1) / 2 + 1 : L->na,
                         cb ? (L->per ? L->nb / 2 : (L->nb - 1) / 2 + 1) : L->nb, L->per);
        if (rc != VL_OK)
            return rc;
        galerkin(L, C);
    }
    for (int l = 0; l < G->n_levels - 1; l++) {
        struct lmg_level *L = &G->lv[l];
        rc = factor_lines(L, 0, L->la);
        if (rc == VL_OK && L->lb != NULL)
            rc = factor_lines(L, 1, L->lb);
        if (rc != VL_OK)
            return rc;
    }
    return coarse_factor(G);
}

int mem_lmg_refresh_fine(struct mem_lmg *G, const double *A)
{
    struct lmg_level *L = &G->lv[0];
    memcpy(L->A, A, 36 * L->n * sizeof *A);
    if (G->n_levels == 1) { /* the dense LU of the new stencil in place of the old */
        free(G->lu);
        free(G->piv);
        G->lu = NULL;
        G->piv = NULL;
        return coarse_factor(G);
    }
    int rc = factor_lines(L, 0, L->la);
    if (rc == VL_OK && L->lb != NULL)
        rc = factor_lines(L, 1, L->lb);
    return rc;
}

static void residual_all(struct lmg_level *L)
{
    for (int b = 0; b < L->nb; b++)
        for (int a = 0; a < L->na; a++)
            node_residual(L, a, b, L->x, L->f, L->g + 2 * ((size_t)b * L->na + a));
}

static void vcycle(struct mem_lmg *G, int l)
{
    struct lmg_level *L = &G->lv[l];
    if (l == G->n_levels - 1) {
        coarse_solve(G, L->f, L->x);
        return;
    }
    struct lmg_level *C = &G->lv[l + 1];
    memset(L->x, 0, 2 * L->n * sizeof *L->x);
    smooth(L, 0);
    residual_all(L);
    transfer(L, C, L->g, C->f, 1);
    vcycle(G, l + 1);
    transfer(L, C, C->x, L->x, 0);
    smooth(L, 1);
}

void mem_lmg_apply(struct mem_lmg *G, const double *r, double *z)
{
    struct lmg_level *L = &G->lv[0];
    memcpy(L->f, r, 2 * L->n * sizeof *r);
    vcycle(G, 0);
    memcpy(z, L->x, 2 * L->n * sizeof *z);
}

void mem_lmg_stencil_matvec(int na, int nb, int per, const double *A, const double *x, double *y)
{
    const struct lmg_level L = {.na = na, .nb = nb, .per = per, .A = (double *)A};
    for (int b = 0; b < L.nb; b++) {
        for (int a = 0; a < L.na; a++) {
            size_t k = (size_t)b * L.na + a;
            double *yk = y + 2 * k;
            yk[0] = yk[1] = 0;
            for (int s = 0; s < 9; s++) {
                long j = nbr(&L, a, b, s % 3 - 1, s / 3 - 1);
                if (j >= 0) {
                    double t[2];
                    mv2(L.A + 36 * k + 4 * (size_t)s, x + 2 * j, t);
                    yk[0] += t[0];
                    yk[1] += t[1];
                }
            }
        }
    }
}

void mem_lmg_matvec(const struct mem_lmg *G, const double *x, double *y)
{
    const struct lmg_level *L = &G->lv[0];
    mem_lmg_stencil_matvec(L->na, L->nb, L->per, L->A, x, y);
}

void mem_lmg_free(struct mem_lmg *G)
{
    for (int l = 0; l < G->n_levels; l++) {
        free(G->lv[l].A);
        free(G->lv[l].la);
        free(G->lv[l].lb);
        free(G->lv[l].x);
    }
    free(G->lu);
    free(G->piv);
    memset(G, 0, sizeof *G);
}
