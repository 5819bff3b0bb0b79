/* SPDX-License-Identifier: MIT */
/* membrane/mem_ncg_local.c: the nonlinear CG's tangent cell by cell (mem_ncg_local.h).
 *
 * The relaxed energy is smooth within a state map; where a sub-triangle turns taut, wrinkled or
 * slack its stiffness jumps, and a tangent taken before is wrong there by that jump (on the
 * corner-loaded square the prolonged start differs from the answer in 5% of its sub-triangles).
 * Only the cells holding such sub-triangles need their part of the tangent again: the stencil's
 * entries between their corners change by K_c(x) - K_c(then), so each cell's block is kept and
 * swapped where its states changed, at the cost of that share of the cells. */
#include "mem_ncg_local.h"

#include <stdlib.h>
#include <string.h>

/* The in-plane corner forces f (8: corner k, component d at 2 k + d; NULL: not wanted) of cell
 * c at x, and its sub-triangles' states: forces.c's Green's-theorem gradient and material
 * evaluation (the closed form where it takes the sub-triangle, else vl_mat_eval_force), without
 * its curved-edge part (the method excludes curved prescribed edges) and in scalar order. */
static void cell_force(const struct ncg_local *L, const struct mem *M, size_t c, const double *x,
                       double f[8], uint8_t st[4])
{
    const struct vl_mem_grid *g = &M->g;
    const int32_t *n = g->cells + 4 * c;
    const double theta0 = M->plan.m.layers[0].reference_temperature;
    if (f != NULL)
        memset(f, 0, 8 * sizeof *f);
    for (int q = 0; q < VL_MEM_QP; q++) {
        size_t iq = c * VL_MEM_QP + (size_t)q;
        const double *gr = g->grad + iq * 8;
        double f1[3] = {0, 0, 0}, f2[3] = {0, 0, 0};
        for (int k = 0; k < 4; k++) {
            for (int d = 0; d < 3; d++) {
                f1[d] += x[3 * (size_t)n[k] + (size_t)d] * gr[2 * k];
                f2[d] += x[3 * (size_t)n[k] + (size_t)d] * gr[2 * k + 1];
            }
        }
        struct vl_mat_eval e;
        double W, L1, J2;
        if (L->fast && vl_mat_taut_eval(&L->taut, f1, f2, e.P1, e.P2, &W, &L1, &J2))
            e.state = VL_TAUT;
        else
            vl_mat_eval_force(&M->plan, f1, f2, M->ld.theta_q ? M->ld.theta_q[iq] : theta0, NULL, 0, &e);
        st[q] = (uint8_t)e.state;
        if (f == NULL)
            continue;
        const double A = g->qp_area[iq];
        for (int k = 0; k < 4; k++)
            for (int d = 0; d < 2; d++)
                f[2 * k + d] -= A * (e.P1[d] * gr[2 * k] + e.P2[d] * gr[2 * k + 1]);
    }
}

/* K (8 x 8) = -df/dx of cell c at x by one-sided differences eps from f0 and s0, its corner
 * forces and sub-triangles' states at x, symmetrised (the cell's energy Hessian; the
 * differences are not exactly symmetric); x is restored. A column whose step switches one of
 * the cell's sub-triangles is taken from the other side, -eps: the stiffness jumps at the
 * taut/wrinkled threshold, and a difference across it blends the two branches' columns (a
 * secant, not the branch's derivative, and not even positive along every direction), which near
 * the answer's marginal band left the tangent's curvature along the search direction off by up
 * to a factor 5 (docs/dev/membrane-history.md, tenth round). Where -eps switches one as well
 * (two thresholds within eps), the -eps column stays. */
static void cell_tangent(const struct ncg_local *L, const struct mem *M, size_t c, double *x,
                         double eps, const double f0[8], const uint8_t s0[4], double K[64])
{
    const int32_t *n = M->g.cells + 4 * c;
    double f[8];
    uint8_t s[4];
    for (int j = 0; j < 8; j++) {
        double *xj = x + 3 * (size_t)n[j / 2] + (size_t)(j % 2), keep = *xj, h = eps;
        *xj = keep + h;
        cell_force(L, M, c, x, f, s);
        if (memcmp(s, s0, VL_MEM_QP) != 0) {
            h = -eps;
            *xj = keep + h;
            cell_force(L, M, c, x, f, s);
        }
        *xj = keep;
        for (int i = 0; i < 8; i++)
            K[8 * i + j] = -(f[i] - f0[i]) / h;
    }
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < i; j++)
            K[8 * i + j] = K[8 * j + i] = 0.5 * (K[8 * i + j] + K[8 * j + i]);
}

/* Adds w times the block K of cell c to the stencil A, held rows and columns left alone. */
static void add_block(const struct ncg_local *L, const struct mem *M, size_t c, const double *K,
                      double w, int na, int nb, int per, const uint8_t *held, double *A)
{
    const int32_t *n = M->g.cells + 4 * c;
    for (int i = 0; i < 4; i++) {
        const int32_t ki = L->pos[n[i]];
        const int ai = ki % na, bi = ki / na;
        for (int j = 0; j < 4; j++) {
            const int32_t kj = L->pos[n[j]];
            int da = kj % na - ai, db = kj / na - bi;
            if (per && db > 1)
                db -= nb;
            else if (per && db < -1)
                db += nb;
            double *B = A + 36 * (size_t)ki + 4 * (size_t)((da + 1) + 3 * (db + 1));
            for (int e = 0; e < 2; e++)
                for (int d = 0; d < 2; d++)
                    if (!held[2 * (size_t)ki + (size_t)e] && !held[2 * (size_t)kj + (size_t)d])
                        B[2 * e + d] += w * K[8 * (2 * i + e) + 2 * j + d];
        }
    }
}

void ncg_local_free(struct ncg_local *L)
{
    free(L->state);
    free(L->K);
    free(L->pos);
    memset(L, 0, sizeof *L);
}

int ncg_local_assemble(struct ncg_local *L, const struct mem *M, double *x, const int32_t *id,
                       int na, int nb, int per, const uint8_t *held, double eps, double *A)
{
    const size_t nc = M->g.n_cells, n = (size_t)na * (size_t)nb;
    if (L->state == NULL) {
        L->state = vl_malloc_array(nc * VL_MEM_QP, 1);
        L->K = vl_malloc_array(64 * nc, sizeof *L->K);
        L->pos = vl_malloc_array(M->N, sizeof *L->pos);
        if (L->state == NULL || L->K == NULL || L->pos == NULL)
            return VL_ENOMEM;
    }
    L->fast = M->ld.theta_q == NULL &&
              vl_mat_taut_init(&M->plan, M->plan.m.layers[0].reference_temperature, &L->taut);
    for (size_t k = 0; k < n; k++)
        L->pos[id[k]] = (int32_t)k;
    memset(A, 0, 36 * n * sizeof *A);
    for (size_t c = 0; c < nc; c++) {
        double f0[8];
        cell_force(L, M, c, x, f0, L->state + VL_MEM_QP * c);
        cell_tangent(L, M, c, x, eps, f0, L->state + VL_MEM_QP * c, L->K + 64 * c);
        add_block(L, M, c, L->K + 64 * c, 1.0, na, nb, per, held, A);
    }
    return VL_OK;
}

long ncg_local_update(struct ncg_local *L, const struct mem *M, double *x, int na, int nb,
                      int per, const uint8_t *held, double eps, double *A)
{
    long changed = 0;
    for (size_t c = 0; c < M->g.n_cells; c++) {
        double f[8], *Kc = L->K + 64 * c;
        uint8_t st[4];
        cell_force(L, M, c, x, NULL, st); /* the states only: most cells keep theirs */
        if (memcmp(st, L->state + VL_MEM_QP * c, VL_MEM_QP) == 0)
            continue;
        cell_force(L, M, c, x, f, st);
        add_block(L, M, c, Kc, -1.0, na, nb, per, held, A);
        memcpy(L->state + VL_MEM_QP * c, st, VL_MEM_QP); /* the states at x, f: x's forces */
        cell_tangent(L, M, c, x, eps, f, st, Kc);
        add_block(L, M, c, Kc, 1.0, na, nb, per, held, A);
        changed++;
    }
    L->updates += changed > 0;
    L->cells += changed;
    return changed;
}
