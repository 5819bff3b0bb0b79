/* SPDX-License-Identifier: MIT */
/* membrane/forces.c: Green's-theorem internal forces, follower pressure and the Gerschgorin
 * stiffness bound (physics.md 3.1).
 *
 * Internal force: f_k = -sum_q A_q P_q g_kq, the exact gradient of Pi_h = sum_q A_q W_r(F_q).
 * Pressure: each sub-triangle (a, b, centroid) carries p times its current area vector
 * n dA = (x_b - x_a) x (x_c - x_a) / 2, a third to each vertex and the centroid's third shared
 * equally by the cell's four corners.
 *
 * Both run in two passes: cells in parallel write their four corner forces to the grid's
 * scratch, then every node gathers its cells' contributions in a fixed order. No atomics, no
 * races, and the same bits for any number of threads. Taut sub-triangles of a single
 * neo-Hookean, entropic or SVK layer take the closed form inlined (velum/material.h), four at a
 * time in AVX2 lanes where the machine has them (the same bits as one at a time); every other
 * sub-triangle goes through vl_mat_eval_force. */
#include "velum/membrane.h"

#include <math.h>

/* f_i += sum of the corner forces of node i's cells, in the grid's fixed order. */
static void gather(const struct vl_mem_grid *g, double *f)
{
    const double *cf = g->cell_force;
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < g->n_nodes; i++) {
        double s0 = 0, s1 = 0, s2 = 0;
        for (int32_t r = g->node_ptr[i]; r < g->node_ptr[i + 1]; r++) {
            const double *c = cf + 3 * (size_t)g->node_ref[r];
            s0 += c[0];
            s1 += c[1];
            s2 += c[2];
        }
        f[3 * i] += s0;
        f[3 * i + 1] += s1;
        f[3 * i + 2] += s2;
    }
}

/* The four corner positions of a cell (nodes n), copied once for its four sub-triangles. */
static inline void cell_corners(const double *x, const int32_t *n, double xk[4][3])
{
    for (int k = 0; k < 4; k++) {
        const double *xn = x + 3 * (size_t)n[k];
        xk[k][0] = xn[0];
        xk[k][1] = xn[1];
        xk[k][2] = xn[2];
    }
}

/* Follower pressure on the sub-triangles of a cell (corner positions xk), ps = p / 6 (p/3 of
 * the half cross product): adds p times each sub-triangle's area vector, a third to each vertex,
 * the centroid's third shared by the four corners, to the corner forces fc. Sub-triangle q has
 * the corners q and q + 1 (mod 4); the sums are written out per corner (in the order of a loop
 * over q), so no store waits on the one before. */
static inline void cell_pressure(const double xk[4][3], double ps, double fc[12])
{
    /* (scalars, not small arrays: a wide load of what was just stored narrow stalls) */
    const double c0 = 0.25 * (xk[0][0] + xk[1][0] + xk[2][0] + xk[3][0]);
    const double c1 = 0.25 * (xk[0][1] + xk[1][1] + xk[2][1] + xk[3][1]);
    const double c2 = 0.25 * (xk[0][2] + xk[1][2] + xk[2][2] + xk[3][2]);
    double sh[4][3];
    for (int q = 0; q < VL_MEM_QP; q++) {
        const double *xa = xk[q], *xb = xk[q == 3 ? 0 : q + 1];
        const double u0 = xb[0] - xa[0], u1 = xb[1] - xa[1], u2 = xb[2] - xa[2];
        const double v0 = c0 - xa[0], v1 = c1 - xa[1], v2 = c2 - xa[2];
        sh[q][0] = ps * (u1 * v2 - u2 * v1);
        sh[q][1] = ps * (u2 * v0 - u0 * v2);
        sh[q][2] = ps * (u0 * v1 - u1 * v0);
    }
    for (int d = 0; d < 3; d++) {
        double cs = sh[0][d] + sh[1][d] + sh[2][d] + sh[3][d]; /* the centroid's thirds */
        fc[d] = fc[d] + sh[0][d] + sh[3][d] + 0.25 * cs;
        fc[3 + d] = fc[3 + d] + sh[0][d] + sh[1][d] + 0.25 * cs;
        fc[6 + d] = fc[6 + d] + sh[1][d] + sh[2][d] + 0.25 * cs;
        fc[9 + d] = fc[9 + d] + sh[2][d] + sh[3][d] + 0.25 * cs;
    }
}

/* F = sum_k x_k (x) g_k (+ F0 on a curved prescribed edge) of a sub-triangle with effective
 * gradients gr (8: g_k1, g_k2 per corner), the same sums in the same order as vl_mem_qp_F. */
static inline void qp_F(const double xk[4][3], const double *gr, const double *F0, double f1[3],
                        double f2[3])
{
    for (int d = 0; d < 3; d++) {
        f1[d] = xk[0][d] * gr[0] + xk[1][d] * gr[2] + xk[2][d] * gr[4] + xk[3][d] * gr[6];
        f2[d] = xk[0][d] * gr[1] + xk[1][d] * gr[3] + xk[2][d] * gr[5] + xk[3][d] * gr[7];
    }
    if (F0 != NULL) {
        for (int d = 0; d < 3; d++) {
            f1[d] += F0[d];
            f2[d] += F0[3 + d];
        }
    }
}

/* The constant parts F0 (6 per sub-triangle, VL_MEM_QP of them) of cell c's gradients where it
 * lies on a curved prescribed edge (vl_mem_grid_arcs), else NULL. */
static inline const double *cell_F0(const struct vl_mem_grid *g, size_t c)
{
    if (g->cell_arc == NULL || g->cell_arc[c] < 0)
        return NULL;
    return g->arc_F0 + (size_t)g->cell_arc[c] * VL_MEM_QP * 6;
}

/* The lengths |g_k| of a sub-triangle's four effective gradients and their sum (the gradients
 * are of the order of an inverse cell size: no overflow for hypot to guard against). */
static inline double grad_lengths(const double *gr, double len[4])
{
    double sum = 0;
    for (int k = 0; k < 4; k++) {
        len[k] = sqrt(gr[2 * k] * gr[2 * k] + gr[2 * k + 1] * gr[2 * k + 1]);
        sum += len[k];
    }
    return sum;
}

/* What one force pass reads, the same for every cell. */
struct pass {
    const struct vl_mem_grid *g;
    const struct vl_mat_plan *plan;
    const double *theta_q; /* NULL: isothermal at theta0 */
    double theta0;
    double *wcache, *kq, *kg;
    int bound;
    struct vl_mat_taut taut; /* the closed-form constants (fast passes only) */
};

/* What the cells of one thread saw (reduced over the threads by the caller). The closed-form
 * sub-triangles give L1 = l1^2 and J^2; the square roots wait for the end (sqrt is monotone and
 * correctly rounded: the largest l1 is the same bits). */
struct tally {
    long n[3]; /* taut, wrinkled, slack */
    double max_stretch, min_j, max_l1sq, min_j2;
};

/* A closed-form sub-triangle iq (L1, J2 from vl_mat_taut_eval): its stiffness bounds when the
 * pass asks for them and the tally. Returns 0, touching nothing, when a bound is not finite:
 * then, as in vl_mat_eval_force, the general path decides. */
static inline int qp_closed(const struct pass *ps, size_t iq, double L1, double J2,
                            struct tally *t)
{
    if (ps->bound) {
        double st, sm;
        vl_mat_taut_bounds(ps->plan, L1, J2, ps->theta0, &st, &sm);
        if (!(isfinite(st) && isfinite(sm)))
            return 0;
        if (ps->kq != NULL)
            ps->kq[iq] = st;
        if (ps->kg != NULL)
            ps->kg[iq] = sm;
    }
    t->n[VL_TAUT]++;
    if (L1 > t->max_l1sq)
        t->max_l1sq = L1;
    if (J2 < t->min_j2)
        t->min_j2 = J2;
    return 1;
}

/* Sub-triangle iq through vl_mat_eval_force (any law, state and temperature). */
static void qp_general(const struct pass *ps, size_t iq, const double f1[3], const double f2[3],
                       double P1[3], double P2[3], double *W, struct tally *t)
{
    struct vl_mat_eval e;
    vl_mat_eval_force(ps->plan, f1, f2, ps->theta_q ? ps->theta_q[iq] : ps->theta0,
                      ps->wcache ? ps->wcache + iq : NULL, ps->bound, &e);
    *W = e.W;
    for (int d = 0; d < 3; d++) {
        P1[d] = e.P1[d];
        P2[d] = e.P2[d];
    }
    if (ps->kq != NULL)
        ps->kq[iq] = e.stiffness;
    if (ps->kg != NULL)
        ps->kg[iq] = e.s_max;
    t->n[e.state]++;
    if (e.lam[0] > t->max_stretch)
        t->max_stretch = e.lam[0];
    if (e.state == VL_TAUT && e.lam[0] * e.lam[1] < t->min_j)
        t->min_j = e.lam[0] * e.lam[1];
}

/* Internal corner forces fc and energy of cell c, one sub-triangle at a time: closed forms where
 * they apply (fast), vl_mat_eval_force elsewhere. */
static void cell_scalar(const struct pass *ps, int fast, size_t c, const double xk[4][3],
                        double fc[12], double *energy, struct tally *t)
{
    const struct vl_mem_grid *g = ps->g;
    const double *F0 = cell_F0(g, c);
    for (int q = 0; q < VL_MEM_QP; q++) {
        size_t iq = c * VL_MEM_QP + (size_t)q;
        const double *gr = g->grad + iq * 8;
        double f1[3], f2[3];
        qp_F(xk, gr, F0 ? F0 + 6 * q : NULL, f1, f2); /* the Green's-theorem gradient */
        double P1[3], P2[3], W, L1, J2;
        if (!(fast && vl_mat_taut_eval(&ps->taut, f1, f2, P1, P2, &W, &L1, &J2) &&
              qp_closed(ps, iq, L1, J2, t)))
            qp_general(ps, iq, f1, f2, P1, P2, &W, t);
        double A = g->qp_area[iq];
        *energy += A * W;
        /* f_k -= A (P e1 g_k1 + P e2 g_k2) */
        for (int k = 0; k < 4; k++) {
            double w1 = A * gr[2 * k], w2 = A * gr[2 * k + 1];
            for (int d = 0; d < 3; d++)
                fc[3 * k + d] -= P1[d] * w1 + P2[d] * w2;
        }
    }
}

/* --- the four sub-triangles of a cell in the lanes of a vector ---
 *
 * The same operations in the same order as qp_F, vl_mat_taut_eval and cell_scalar, lane by lane
 * (no fused multiply-add: ISO C compiles with -ffp-contract=off), so a cell gets bitwise the
 * same corner forces from either, on any instruction set. Lanes the closed form does not take
 * go through qp_general. Vectors travel by pointer only (no vector-ABI dependence). */
typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));

#define V4(a) ((v4d){(a), (a), (a), (a)})

/* The closed-form taut evaluation (vl_mat_taut_eval) in four lanes: P1, P2, W, tr, D2 and J2 of
 * every lane, and the mask of the lanes it takes. */
static inline __attribute__((always_inline)) int taut4(const struct vl_mat_taut *t,
                                                       const v4d *f1, const v4d *f2, v4d *P1,
                                                       v4d *P2, v4d *W, v4d *TR, v4d *DD2,
                                                       v4d *JJ2)
{
    const v4d C11 = f1[0] * f1[0] + f1[1] * f1[1] + f1[2] * f1[2];
    const v4d C22 = f2[0] * f2[0] + f2[1] * f2[1] + f2[2] * f2[2];
    const v4d C12 = f1[0] * f2[0] + f1[1] * f2[1] + f1[2] * f2[2];
    const v4d n0 = f1[1] * f2[2] - f1[2] * f2[1];
    const v4d n1 = f1[2] * f2[0] - f1[0] * f2[2];
    const v4d n2 = f1[0] * f2[1] - f1[1] * f2[0];
    const v4d j2 = n0 * n0 + n1 * n1 + n2 * n2;
    const v4d d = C11 - C22;
    const v4d tr = C11 + C22;
    const v4d D2 = d * d + V4(4.0) * C12 * C12;
    const v4d inf = V4(INFINITY);
    v4l ok = (j2 > V4(VL_MAT_FAST_MIN_RATIO * VL_MAT_FAST_MIN_RATIO) * tr * tr) & (tr < inf) &
             (D2 < inf) & (j2 < inf);
    if (t->wrinkling) {
        const v4d lo = V4(t->lo2) - tr;
        ok &= ~((lo >= V4(0.0)) & ~(D2 > lo * lo));
        v4d hi;
        if (t->law == VL_LAW_SVK)
            hi = V4(t->hi_s) * (tr - V4(t->hi_c)) - tr;
        else
            hi = V4(2.0) * j2 * j2 * V4(t->hi_c) - tr;
        ok &= (hi > V4(0.0)) & (D2 < hi * hi);
    }
    v4d S11, S22, S12, w;
    if (t->law == VL_LAW_SVK) {
        const v4d e11 = V4(0.5) * (C11 - V4(t->lt2)), e22 = V4(0.5) * (C22 - V4(t->lt2));
        const v4d e12 = V4(0.5) * C12;
        const v4d tre = e11 + e22;
        S11 = V4(t->b) * e11 + V4(t->c) * tre;
        S22 = V4(t->b) * e22 + V4(t->c) * tre;
        S12 = V4(t->b) * e12;
        w = V4(0.5) * V4(t->b) * (e11 * e11 + e22 * e22 + V4(2.0) * e12 * e12) +
            V4(0.5) * V4(t->c) * tre * tre;
    } else {
        const v4d iJ2 = V4(1.0) / j2;
        const v4d pp = V4(t->c) * iJ2;
        const v4d q = V4(t->b) * pp * iJ2;
        S11 = V4(t->a) - q * C22;
        S22 = V4(t->a) - q * C11;
        S12 = q * C12;
        w = V4(t->w) * (tr * V4(t->ilt2) + pp - V4(3.0));
    }
    v4d sum = w;
    for (int i = 0; i < 3; i++) {
        P1[i] = f1[i] * S11 + f2[i] * S12;
        P2[i] = f1[i] * S12 + f2[i] * S22;
        sum += P1[i] + P2[i];
    }
    ok &= (sum - sum == V4(0.0));
    *W = w;
    *TR = tr;
    *DD2 = D2;
    *JJ2 = j2;
    return (ok[0] != 0) | (ok[1] != 0) << 1 | (ok[2] != 0) << 2 | (ok[3] != 0) << 3;
}

/* cell_scalar's result for a fast pass, the four sub-triangles at once. */
static inline __attribute__((always_inline)) void cell_vector(const struct pass *ps, size_t c,
                                                              const double xk[4][3],
                                                              double fc[12], double *energy,
                                                              struct tally *t)
{
    const struct vl_mem_grid *g = ps->g;
    const double *gr = g->grad + c * VL_MEM_QP * 8;
    v4d G[8]; /* G[2k + j]: lane q holds g_kj of sub-triangle q */
    for (int j = 0; j < 8; j++)
        G[j] = (v4d){gr[j], gr[8 + j], gr[16 + j], gr[24 + j]};
    v4d f1[3], f2[3];
    for (int d = 0; d < 3; d++) {
        f1[d] = V4(xk[0][d]) * G[0] + V4(xk[1][d]) * G[2] + V4(xk[2][d]) * G[4] +
                V4(xk[3][d]) * G[6];
        f2[d] = V4(xk[0][d]) * G[1] + V4(xk[1][d]) * G[3] + V4(xk[2][d]) * G[5] +
                V4(xk[3][d]) * G[7];
    }
    const double *F0 = cell_F0(g, c); /* qp_F's constant part, lane q from F0 + 6 q */
    if (F0 != NULL) {
        for (int d = 0; d < 3; d++) {
            f1[d] = f1[d] + (v4d){F0[d], F0[6 + d], F0[12 + d], F0[18 + d]};
            f2[d] = f2[d] + (v4d){F0[3 + d], F0[9 + d], F0[15 + d], F0[21 + d]};
        }
    }
    v4d P1[3], P2[3], W, tr, D2, J2;
    int ok = taut4(&ps->taut, f1, f2, P1, P2, &W, &tr, &D2, &J2);
    for (int q = 0; q < VL_MEM_QP; q++) {
        size_t iq = c * VL_MEM_QP + (size_t)q;
        /* L1 as vl_mat_taut_eval gives it */
        if ((ok >> q & 1) && qp_closed(ps, iq, 0.5 * (tr[q] + sqrt(D2[q])), J2[q], t))
            continue;
        double a1[3], a2[3], p1[3], p2[3], wq;
        for (int d = 0; d < 3; d++) {
            a1[d] = f1[d][q];
            a2[d] = f2[d][q];
        }
        qp_general(ps, iq, a1, a2, p1, p2, &wq, t);
        W[q] = wq;
        for (int d = 0; d < 3; d++) {
            P1[d][q] = p1[d];
            P2[d][q] = p2[d];
        }
    }
    const double *qa = g->qp_area + c * VL_MEM_QP;
    const v4d A = {qa[0], qa[1], qa[2], qa[3]};
    const v4d AW = A * W;
    *energy = *energy + AW[0] + AW[1] + AW[2] + AW[3];
    /* f_k -= A (P e1 g_k1 + P e2 g_k2), sub-triangle by sub-triangle */
    for (int k = 0; k < 4; k++) {
        const v4d w1 = A * G[2 * k], w2 = A * G[2 * k + 1];
        for (int d = 0; d < 3; d++) {
            const v4d tk = P1[d] * w1 + P2[d] * w2;
            fc[3 * k + d] = fc[3 * k + d] - tk[0] - tk[1] - tk[2] - tk[3];
        }
    }
}

typedef void (*cell_fn)(const struct pass *ps, size_t c, const double xk[4][3], double fc[12],
                        double *energy, struct tally *t);

/* cell_vector compiled for AVX2 (the four lanes in one register). Without AVX2 the compiler
 * splits the vectors into halves and spills them (Hencky [32,128]: 1.8 times slower than the
 * scalar loop), so there cell_scalar runs instead: the same bits either way. */
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) static void cell_vector_avx2(const struct pass *ps, size_t c,
                                                             const double xk[4][3],
                                                             double fc[12], double *energy,
                                                             struct tally *t)
{
    cell_vector(ps, c, xk, fc, energy, t);
}

static cell_fn cell_vector_for_cpu(void)
{
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2"))
        return cell_vector_avx2;
    return NULL;
}
#else
static cell_fn cell_vector_for_cpu(void)
{
    return NULL;
}
#endif

double vl_mem_forces(const struct vl_mem_grid *g, const struct vl_mat_plan *plan,
                     const double *theta_q, const double *x, double pressure, double *f,
                     double *wcache, double *kq, double *kg, struct vl_mem_stats *stats)
{
    long n_taut = 0, n_wrinkled = 0, n_slack = 0;
    double max_stretch = 0, min_j = INFINITY, max_l1sq = 0, min_j2 = INFINITY;
    double *cf = g->cell_force, *ce = g->cell_energy;
    const long nc = (long)g->n_cells;
    struct pass ps = {.g = g, .plan = plan, .theta_q = theta_q,
                      .theta0 = plan->m.layers[0].reference_temperature, .wcache = wcache,
                      .kq = kq, .kg = kg, .bound = kq != NULL || kg != NULL};
    /* isothermal single-layer neo-Hookean, entropic or SVK sheets: the closed-form taut kernel
     * inlined, four sub-triangles at a time (the same bits as vl_mat_eval_force's); the rest
     * through vl_mat_eval_force */
    const int fast = theta_q == NULL && vl_mat_taut_init(plan, ps.theta0, &ps.taut);
    const cell_fn vec = fast ? cell_vector_for_cpu() : NULL;
    const double ps6 = pressure / 6.0;
#pragma omp parallel for schedule(static) reduction(+ : n_taut, n_wrinkled, n_slack) \
    reduction(max : max_stretch, max_l1sq) reduction(min : min_j, min_j2)
    for (long cl = 0; cl < nc; cl++) {
        size_t c = (size_t)cl;
        const int32_t *n = g->cells + 4 * c;
        double xk[4][3];
        cell_corners(x, n, xk);
        double fc[12] = {0};
        double energy = 0;
        struct tally t = {{0, 0, 0}, 0, INFINITY, 0, INFINITY};
        if (vec != NULL)
            vec(&ps, c, (const double(*)[3])xk, fc, &energy, &t);
        else
            cell_scalar(&ps, fast, c, (const double(*)[3])xk, fc, &energy, &t);
        n_taut += t.n[VL_TAUT];
        n_wrinkled += t.n[VL_WRINKLED];
        n_slack += t.n[VL_SLACK];
        if (t.max_stretch > max_stretch)
            max_stretch = t.max_stretch;
        if (t.min_j < min_j)
            min_j = t.min_j;
        if (t.max_l1sq > max_l1sq)
            max_l1sq = t.max_l1sq;
        if (t.min_j2 < min_j2)
            min_j2 = t.min_j2;
        if (pressure != 0)
            cell_pressure((const double(*)[3])xk, ps6, fc);
        for (int k = 0; k < 12; k++)
            cf[12 * c + (size_t)k] = fc[k];
        ce[c] = energy;
    }
    gather(g, f);
    double energy = 0;
    for (size_t c = 0; c < g->n_cells; c++)
        energy += ce[c]; /* serial: the same sum for any thread count */
    if (stats != NULL) {
        stats->states[0] = n_taut;
        stats->states[1] = n_wrinkled;
        stats->states[2] = n_slack;
        stats->max_stretch = fmax(max_stretch, sqrt(max_l1sq));
        stats->min_taut_j = fmin(min_j, sqrt(min_j2));
    }
    return energy;
}

double vl_mem_internal_forces(const struct vl_mem_grid *g, const struct vl_mat_plan *plan,
                              const double *theta_q, const double *x, double *f, double *wcache,
                              double *kq, double *kg, struct vl_mem_stats *stats)
{
    return vl_mem_forces(g, plan, theta_q, x, 0.0, f, wcache, kq, kg, stats);
}

void vl_mem_pressure_forces(const struct vl_mem_grid *g, double p, const double *x, double *f)
{
    double *cf = g->cell_force;
    const long nc = (long)g->n_cells;
#pragma omp parallel for schedule(static)
    for (long cl = 0; cl < nc; cl++) {
        size_t c = (size_t)cl;
        double fc[12] = {0};
        double xk[4][3];
        cell_corners(x, g->cells + 4 * c, xk);
        cell_pressure((const double(*)[3])xk, p / 6.0, fc);
        for (int k = 0; k < 12; k++)
            cf[12 * c + (size_t)k] = fc[k];
    }
    gather(g, f);
}

void vl_mem_gerschgorin(const struct vl_mem_grid *g, const double *kq, double *rows)
{
    for (size_t i = 0; i < g->n_nodes; i++)
        rows[i] = 0;
    for (size_t c = 0; c < g->n_cells; c++) {
        const int32_t *n = g->cells + 4 * c;
        for (int q = 0; q < VL_MEM_QP; q++) {
            size_t iq = c * VL_MEM_QP + (size_t)q;
            const double *gr = g->grad + iq * 8;
            double len[4];
            double sum = grad_lengths(gr, len);
            /* |K_ab| block norm <= k A |g_a| |g_b|; a row of 3 scalar entries <= sqrt(3) x that */
            double w = kq[iq] * g->qp_area[iq] * sum * 1.7320508075688772;
            for (int k = 0; k < 4; k++)
                rows[n[k]] += w * len[k];
        }
    }
}

/* Node normals: the sum of the area vectors A_q (f1 x f2) of the node's sub-triangles,
 * normalised (zero at a fold, where no normal direction can be trusted); every sub-triangle has
 * all four corners of its cell as vertices (the centroid is their mean), so a cell adds one sum
 * to each corner. The per-cell scratch (g->cell_force) keeps each f1 x f2 (3 per sub-triangle,
 * as many as the corner forces) for vl_mem_directional_rows. */
static void node_normals(const struct vl_mem_grid *g, const double *x, double *normals)
{
    const size_t nn = g->n_nodes, nc = g->n_cells;
    double *nqs = g->cell_force;
    for (size_t c = 0; c < nc; c++) {
        const int32_t *n = g->cells + 4 * c;
        double xk[4][3];
        cell_corners(x, n, xk);
        const double *F0 = cell_F0(g, c);
        double a[3] = {0, 0, 0};
        for (int q = 0; q < VL_MEM_QP; q++) {
            size_t iq = c * VL_MEM_QP + (size_t)q;
            double f1[3], f2[3];
            qp_F(xk, g->grad + iq * 8, F0 ? F0 + 6 * q : NULL, f1, f2);
            double *nq = nqs + 3 * iq;
            nq[0] = f1[1] * f2[2] - f1[2] * f2[1];
            nq[1] = f1[2] * f2[0] - f1[0] * f2[2];
            nq[2] = f1[0] * f2[1] - f1[1] * f2[0];
            double A = g->qp_area[iq];
            for (int d = 0; d < 3; d++)
                a[d] += A * nq[d];
        }
        for (int k = 0; k < 4; k++) {
            for (int d = 0; d < 3; d++)
                normals[3 * (size_t)n[k] + (size_t)d] += a[d];
        }
    }
    for (size_t i = 0; i < nn; i++) {
        double *v = normals + 3 * i;
        double len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        double scale = g->node_area[i] * 1e-12;
        if (len > scale && len > 0) {
            v[0] /= len;
            v[1] /= len;
            v[2] /= len;
        } else {
            v[0] = v[1] = v[2] = 0; /* a fold: no normal direction to trust */
        }
    }
}

/* The current perimeter of sub-triangle q of a cell with corners n and centroid xc. */
static double subtri_perimeter(const double *x, const int32_t *n, int q, const double xc[3])
{
    const double *xa = x + 3 * (size_t)n[q], *xb = x + 3 * (size_t)n[(q + 1) % 4];
    return sqrt((xb[0] - xa[0]) * (xb[0] - xa[0]) + (xb[1] - xa[1]) * (xb[1] - xa[1]) +
                (xb[2] - xa[2]) * (xb[2] - xa[2])) +
           sqrt((xc[0] - xa[0]) * (xc[0] - xa[0]) + (xc[1] - xa[1]) * (xc[1] - xa[1]) +
                (xc[2] - xa[2]) * (xc[2] - xa[2])) +
           sqrt((xc[0] - xb[0]) * (xc[0] - xb[0]) + (xc[1] - xb[1]) * (xc[1] - xb[1]) +
                (xc[2] - xb[2]) * (xc[2] - xb[2]));
}

void vl_mem_directional_rows(const struct vl_mem_grid *g, const double *x, const double *kq,
                             const double *kg, double pressure, double *rows_t, double *rows_n,
                             double *normals)
{
    const size_t nn = g->n_nodes, nc = g->n_cells;
    for (size_t i = 0; i < nn; i++) {
        rows_t[i] = rows_n[i] = 0;
        normals[3 * i] = normals[3 * i + 1] = normals[3 * i + 2] = 0;
    }
    node_normals(g, x, normals);
    const double *nqs = g->cell_force;
    const double p = fabs(pressure);
    for (size_t c = 0; c < nc; c++) {
        const int32_t *n = g->cells + 4 * c;
        double xk[4][3];
        cell_corners(x, n, xk);
        double xc[3] = {0, 0, 0};
        for (int k = 0; k < 4; k++) {
            for (int d = 0; d < 3; d++)
                xc[d] += 0.25 * xk[k][d];
        }
        for (int q = 0; q < VL_MEM_QP; q++) {
            size_t iq = c * VL_MEM_QP + (size_t)q;
            const double *gr = g->grad + iq * 8;
            const double *nq = nqs + 3 * iq;
            double nl = sqrt(nq[0] * nq[0] + nq[1] * nq[1] + nq[2] * nq[2]);
            double inl = nl > 0 ? 1.0 / nl : 0;
            double len[4];
            double sum = grad_lengths(gr, len);
            double w = g->qp_area[iq] * sum * 1.7320508075688772;
            /* pressure load stiffness: |p| times the sub-triangle's current perimeter */
            double per = p > 0 ? subtri_perimeter(x, n, q, xc) : 0;
            for (int k = 0; k < 4; k++) {
                size_t i = (size_t)n[k];
                const double *ni = normals + 3 * i;
                double ct = (ni[0] * nq[0] + ni[1] * nq[1] + ni[2] * nq[2]) * inl;
                double sin2 = 1 - ct * ct;
                if (sin2 < 0)
                    sin2 = 0;
                if (ni[0] == 0 && ni[1] == 0 && ni[2] == 0)
                    sin2 = 1;
                rows_t[i] += w * kq[iq] * len[k] + p * per;
                rows_n[i] += w * (kg[iq] + kq[iq] * sin2) * len[k] + p * per;
            }
        }
    }
    for (size_t i = 0; i < nn; i++) {
        if (rows_n[i] > rows_t[i])
            rows_n[i] = rows_t[i];
    }
}
