/* SPDX-License-Identifier: MIT */
/* test_mem_lmg.c: the line-smoothed multigrid V-cycle of solver/membrane/mem_lmg.c on
 * anisotropic model operators (-d_aa - eps d_bb on the index grid times [1 0.3; 0.3 1], two
 * coupled components; the first line a = 0 prescribed as identity rows):
 *   - on a grid small enough to be the coarsest level, one V-cycle is the exact solve;
 *   - preconditioned CG with one V-cycle reaches 1e-8 in a number of iterations that does not
 *     grow with the grid, for a strong anisotropy along a (eps = 1e-3: the wrinkled annulus'
 *     case, soft across the lines the smoother solves), on a periodic b (an annulus) and on a
 *     bounded one (a rectangle, lines both ways); a wrong Galerkin operator, transfer or line
 *     solve makes the count grow with the grid or the iteration fail;
 *   - mem_lmg_refresh_fine: the fine level taken from a new stencil is the fine level a build
 *     from that stencil makes (the same stencil and line factors, bit for bit), the coarse
 *     levels stay the old build's, and a one-level hierarchy is the exact solve of the new
 *     stencil. */
#include <stdlib.h>
#include <string.h>

#include "unit.h"
#include "velum/common.h"

#include "../../solver/membrane/mem_lmg.h"

/* The stencil of the model operator on na x nb nodes (36 per node, mem_lmg.h's layout). */
static double *model(int na, int nb, int per, double eps)
{
    size_t n = (size_t)na * (size_t)nb;
    double *A = calloc(36 * n, sizeof *A);
    for (int b = 0; A != NULL && b < nb; b++) {
        for (int a = 0; a < na; a++) {
            double *S = A + 36 * ((size_t)b * na + a);
            if (a == 0) { /* prescribed: identity */
                S[16] = S[19] = 1;
                continue;
            }
            const double w[9] = {0, -eps, 0, a > 1 ? -1 : 0, 2 + 2 * eps, a + 1 < na ? -1 : 0, 0, -eps, 0};
            for (int s = 0; s < 9; s++) {
                int bb = b + s / 3 - 1;
                if (s != 4 && !per && (bb < 0 || bb >= nb))
                    continue;
                S[4 * s] = S[4 * s + 3] = w[s];
                S[4 * s + 1] = S[4 * s + 2] = 0.3 * w[s]; /* coupled: the operator times
                                                             [1 0.3; 0.3 1], still definite */
            }
        }
    }
    return A;
}

/* Preconditioned CG iterations with one V-cycle of G that reduce the residual of G's fine
 * operator by tol (a smooth right-hand side, zero on the prescribed line). */
static int pcg_iterations(struct mem_lmg *G, size_t n2, double tol)
{
    double *w = calloc(5 * n2, sizeof *w);
    if (w == NULL)
        return -1;
    double *x = w, *r = w + n2, *z = w + 2 * n2, *p = w + 3 * n2, *q = w + 4 * n2;
    double rr0 = 0, rz = 0;
    for (size_t i = 0; i < n2; i++) {
        r[i] = i % (2 * (size_t)G->lv[0].na) < 2 ? 0 : sin(0.7 * (double)i) + 0.3; /* a = 0: 0 */
        rr0 += r[i] * r[i];
    }
    mem_lmg_apply(G, r, z);
    memcpy(p, z, n2 * sizeof *p);
    for (size_t i = 0; i < n2; i++)
        rz += r[i] * z[i];
    int it = 0;
    for (it = 1; it <= 500; it++) {
        mem_lmg_matvec(G, p, q);
        double pq = 0, rr = 0, rzn = 0;
        for (size_t i = 0; i < n2; i++)
            pq += p[i] * q[i];
        for (size_t i = 0; i < n2; i++) {
            x[i] += rz / pq * p[i];
            r[i] -= rz / pq * q[i];
            rr += r[i] * r[i];
        }
        if (rr < tol * tol * rr0)
            break;
        mem_lmg_apply(G, r, z);
        for (size_t i = 0; i < n2; i++)
            rzn += r[i] * z[i];
        for (size_t i = 0; i < n2; i++)
            p[i] = z[i] + rzn / rz * p[i];
        rz = rzn;
    }
    free(w);
    return it;
}

TEST(coarsest_level_is_exact)
{
    struct mem_lmg G;
    double *A = model(5, 8, 1, 0.1);
    EXPECT(A != NULL && mem_lmg_build(&G, 5, 8, 1, A) == VL_OK);
    EXPECT(G.n_levels == 1);
    double r[80], z[80], y[80];
    for (int i = 0; i < 80; i++)
        r[i] = (i % 10 < 2) ? 0 : cos(1.3 * i);
    mem_lmg_apply(&G, r, z);
    mem_lmg_matvec(&G, z, y);
    for (int i = 0; i < 80; i++)
        EXPECT_NEAR(y[i], r[i], 1e-9);
    mem_lmg_free(&G);
    free(A);
}

static int count(int na, int nb, int per, double eps, int *levels)
{
    struct mem_lmg G;
    double *A = model(na, nb, per, eps);
    int it = -1;
    if (A != NULL && mem_lmg_build(&G, na, nb, per, A) == VL_OK) {
        *levels = G.n_levels;
        it = pcg_iterations(&G, 2 * (size_t)na * (size_t)nb, 1e-8);
    }
    mem_lmg_free(&G);
    free(A);
    return it;
}

TEST(iterations_bounded_on_anisotropic_grids)
{
    /* measured: 7 (periodic) and 4-5 (bounded) iterations at every size for eps = 1, 2-5 for
     * eps = 1e-3; a multigrid that works stays near these, one that does not grows with the
     * grid (a broken coarse solve needed 500 and more) */
    const double eps[2] = {1.0, 1e-3};
    for (int e = 0; e < 2; e++) {
        for (int per = 1; per >= 0; per--) {
            int prev = 0;
            for (int m = 16; m <= 128; m *= 2) {
                int levels = 0;
                int it = count(m + 1, per ? 4 * m : m + 1, per, eps[e], &levels);
                EXPECT(it > 0 && it <= 12);
                EXPECT(levels >= 2);
                if (prev > 0)
                    EXPECT(it <= prev + 2);
                prev = it;
            }
        }
    }
}

/* Whether levels l of F and G hold the same stencil and line factors, bit for bit. */
static int same_level(const struct mem_lmg *F, const struct mem_lmg *G, int l)
{
    const struct lmg_level *a = &F->lv[l], *b = &G->lv[l];
    if (a->n != b->n || (a->lb == NULL) != (b->lb == NULL))
        return 0;
    return memcmp(a->A, b->A, 36 * a->n * sizeof *a->A) == 0 &&
           memcmp(a->la, b->la, 4 * a->n * sizeof *a->la) == 0 &&
           (a->lb == NULL || memcmp(a->lb, b->lb, 4 * a->n * sizeof *a->lb) == 0);
}

TEST(refresh_fine_takes_the_new_fine_level_only)
{
    for (int per = 1; per >= 0; per--) {
        const int na = 33, nb = per ? 128 : 33;
        double *A1 = model(na, nb, per, 1.0), *A2 = model(na, nb, per, 1e-3);
        struct mem_lmg F, G, H; /* built on A1 then refreshed with A2; built on A2; on A1 */
        memset(&F, 0, sizeof F);
        memset(&G, 0, sizeof G);
        memset(&H, 0, sizeof H);
        EXPECT(A1 != NULL && A2 != NULL);
        if (A1 != NULL && A2 != NULL) {
            EXPECT(mem_lmg_build(&F, na, nb, per, A1) == VL_OK);
            EXPECT(mem_lmg_refresh_fine(&F, A2) == VL_OK);
            EXPECT(mem_lmg_build(&G, na, nb, per, A2) == VL_OK);
            EXPECT(mem_lmg_build(&H, na, nb, per, A1) == VL_OK);
            EXPECT(F.n_levels >= 2 && F.n_levels == G.n_levels);
            EXPECT(same_level(&F, &G, 0));  /* the fine level: A2's */
            EXPECT(!same_level(&F, &H, 0));
            EXPECT(same_level(&F, &H, 1));  /* the coarse ones: still A1's */
            EXPECT(!same_level(&F, &G, 1));
            /* a stale coarse hierarchy still preconditions A2 as a multigrid should (measured:
             * 3 and 4 iterations, periodic and bounded, against 3 and 3 with G; the bound is
             * iterations_bounded_on_anisotropic_grids' one) */
            int itf = pcg_iterations(&F, 2 * (size_t)na * (size_t)nb, 1e-8);
            EXPECT(itf > 0 && itf <= 12);
        }
        mem_lmg_free(&F);
        mem_lmg_free(&G);
        mem_lmg_free(&H);
        free(A1);
        free(A2);
    }
}

TEST(refresh_fine_of_one_level_is_exact)
{
    struct mem_lmg G;
    double *A1 = model(5, 8, 1, 0.1), *A2 = model(5, 8, 1, 1e-3);
    EXPECT(A1 != NULL && A2 != NULL && mem_lmg_build(&G, 5, 8, 1, A1) == VL_OK);
    EXPECT(G.n_levels == 1 && mem_lmg_refresh_fine(&G, A2) == VL_OK);
    double r[80], z[80], y[80];
    for (int i = 0; i < 80; i++)
        r[i] = (i % 10 < 2) ? 0 : cos(1.3 * i);
    mem_lmg_apply(&G, r, z);
    mem_lmg_stencil_matvec(5, 8, 1, A2, z, y);
    for (int i = 0; i < 80; i++)
        EXPECT_NEAR(y[i], r[i], 1e-9);
    mem_lmg_free(&G);
    free(A1);
    free(A2);
}

int main(void)
{
    RUN(coarsest_level_is_exact);
    RUN(iterations_bounded_on_anisotropic_grids);
    RUN(refresh_fine_takes_the_new_fine_level_only);
    RUN(refresh_fine_of_one_level_is_exact);
    UNIT_END();
}
