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
 * races, and the same bits for any number of threads. */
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

/* Follower pressure p on the sub-triangles of cell c (nodes n): adds p times each
 * sub-triangle's area vector, a third to each vertex, the centroid's third shared by the four
 * corners, to the corner forces fc. */
static inline void cell_pressure(const double *x, const int32_t *n, double p, double fc[12])
{
    const double *xk[4] = {x + 3 * (size_t)n[0], x + 3 * (size_t)n[1], x + 3 * (size_t)n[2],
                           x + 3 * (size_t)n[3]};
    double xc[3];
    for (int d = 0; d < 3; d++)
        xc[d] = 0.25 * (xk[0][d] + xk[1][d] + xk[2][d] + xk[3][d]);
    const double ps = p / 6.0; /* p/3 of the half cross product */
    double cs[3] = {0, 0, 0};  /* the centroid's thirds, shared by the corners at the end */
    for (int q = 0; q < VL_MEM_QP; q++) {
        const double *xa = xk[q], *xb = xk[(q + 1) % 4];
        double u[3] = {xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]};
        double v[3] = {xc[0] - xa[0], xc[1] - xa[1], xc[2] - xa[2]};
        double sh[3] = {ps * (u[1] * v[2] - u[2] * v[1]), ps * (u[2] * v[0] - u[0] * v[2]),
                        ps * (u[0] * v[1] - u[1] * v[0])};
        for (int d = 0; d < 3; d++) {
            fc[3 * q + d] += sh[d];
            fc[3 * ((q + 1) % 4) + d] += sh[d];
            cs[d] += sh[d];
        }
    }
    for (int k = 0; k < 4; k++) {
        for (int d = 0; d < 3; d++)
            fc[3 * k + d] += 0.25 * cs[d];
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

/* F = sum_k x_k (x) g_k of a sub-triangle with effective gradients gr (8: g_k1, g_k2 per corner),
 * the same sums in the same order as vl_mem_qp_F. */
static inline void qp_F(const double xk[4][3], const double *gr, double f1[3], double f2[3])
{
    for (int d = 0; d < 3; d++) {
        f1[d] = xk[0][d] * gr[0] + xk[1][d] * gr[2] + xk[2][d] * gr[4] + xk[3][d] * gr[6];
        f2[d] = xk[0][d] * gr[1] + xk[1][d] * gr[3] + xk[2][d] * gr[5] + xk[3][d] * gr[7];
    }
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

double vl_mem_forces(const struct vl_mem_grid *g, const struct vl_mat_plan *plan,
                     const double *theta_q, const double *x, double pressure, double *f,
                     double *wcache, double *kq, double *kg, struct vl_mem_stats *stats)
{
    long n_taut = 0, n_wrinkled = 0, n_slack = 0;
    /* the closed-form sub-triangles report L1 = l1^2 and J^2; the square roots wait for the end
     * (sqrt is monotone and correctly rounded: the largest l1 is the same bits) */
    double max_stretch = 0, min_j = INFINITY, max_l1sq = 0, min_j2 = INFINITY;
    double *cf = g->cell_force, *ce = g->cell_energy;
    const long nc = (long)g->n_cells;
    const double theta0 = plan->m.layers[0].reference_temperature;
    const int bound = kq != NULL || kg != NULL;
    /* isothermal single-layer neo-Hookean, entropic or SVK sheets: the closed-form taut kernel
     * inlined (the same bits as vl_mat_eval_force's), the rest through vl_mat_eval_force */
    struct vl_mat_taut taut;
    const int fast = theta_q == NULL && vl_mat_taut_init(plan, theta0, &taut);
#pragma omp parallel for schedule(static) reduction(+ : n_taut, n_wrinkled, n_slack) \
    reduction(max : max_stretch, max_l1sq) reduction(min : min_j, min_j2)
    for (long cl = 0; cl < nc; cl++) {
        size_t c = (size_t)cl;
        const int32_t *n = g->cells + 4 * c;
        double xk[4][3];
        cell_corners(x, n, xk);
        double fc[12] = {0};
        double energy = 0;
        for (int q = 0; q < VL_MEM_QP; q++) {
            size_t iq = c * VL_MEM_QP + (size_t)q;
            const double *gr = g->grad + iq * 8;
            double f1[3], f2[3];
            qp_F(xk, gr, f1, f2); /* the sub-triangle's Green's-theorem gradient */
            double P1[3], P2[3], W, L1, J2;
            int closed = fast && vl_mat_taut_eval(&taut, f1, f2, P1, P2, &W, &L1, &J2);
            if (closed && bound) {
                double st, sm;
                vl_mat_taut_bounds(plan, L1, J2, theta0, &st, &sm);
                closed = isfinite(st) && isfinite(sm); /* else, as vl_mat_eval_force: general */
                if (closed && kq != NULL)
                    kq[iq] = st;
                if (closed && kg != NULL)
                    kg[iq] = sm;
            }
            if (closed) {
                n_taut++;
                if (L1 > max_l1sq)
                    max_l1sq = L1;
                if (J2 < min_j2)
                    min_j2 = J2;
            } else {
                struct vl_mat_eval e;
                vl_mat_eval_force(plan, f1, f2, theta_q ? theta_q[iq] : theta0,
                                  wcache ? wcache + iq : NULL, bound, &e);
                W = e.W;
                for (int d = 0; d < 3; d++) {
                    P1[d] = e.P1[d];
                    P2[d] = e.P2[d];
                }
                if (kq != NULL)
                    kq[iq] = e.stiffness;
                if (kg != NULL)
                    kg[iq] = e.s_max;
                n_taut += e.state == VL_TAUT;
                n_wrinkled += e.state == VL_WRINKLED;
                n_slack += e.state == VL_SLACK;
                if (e.lam[0] > max_stretch)
                    max_stretch = e.lam[0];
                if (e.state == VL_TAUT && e.lam[0] * e.lam[1] < min_j)
                    min_j = e.lam[0] * e.lam[1];
            }
            double A = g->qp_area[iq];
            energy += A * W;
            /* f_k -= A (P e1 g_k1 + P e2 g_k2) */
            for (int k = 0; k < 4; k++) {
                double w1 = A * gr[2 * k], w2 = A * gr[2 * k + 1];
                for (int d = 0; d < 3; d++)
                    fc[3 * k + d] -= P1[d] * w1 + P2[d] * w2;
            }
        }
        if (pressure != 0)
            cell_pressure(x, n, pressure, fc);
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
        cell_pressure(x, g->cells + 4 * c, p, fc);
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

void vl_mem_directional_rows(const struct vl_mem_grid *g, const double *x, const double *kq,
                             const double *kg, double pressure, double *rows_t, double *rows_n,
                             double *normals)
{
    const size_t nn = g->n_nodes, nc = g->n_cells;
    for (size_t i = 0; i < nn; i++) {
        rows_t[i] = rows_n[i] = 0;
        normals[3 * i] = normals[3 * i + 1] = normals[3 * i + 2] = 0;
    }
    /* node normals: the sum of the area vectors A_q (f1 x f2) of the node's sub-triangles */
    for (size_t c = 0; c < nc; c++) {
        const int32_t *n = g->cells + 4 * c;
        double xk[4][3];
        cell_corners(x, n, xk);
        for (int q = 0; q < VL_MEM_QP; q++) {
            double f1[3], f2[3];
            qp_F(xk, g->grad + (c * VL_MEM_QP + (size_t)q) * 8, f1, f2);
            double A = g->qp_area[c * VL_MEM_QP + (size_t)q];
            double a[3] = {A * (f1[1] * f2[2] - f1[2] * f2[1]), A * (f1[2] * f2[0] - f1[0] * f2[2]),
                           A * (f1[0] * f2[1] - f1[1] * f2[0])};
            for (int k = 0; k < 4; k++) {
                for (int d = 0; d < 3; d++)
                    normals[3 * (size_t)n[k] + (size_t)d] += a[d];
            }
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
            double f1[3], f2[3];
            qp_F(xk, gr, f1, f2);
            double nq[3] = {f1[1] * f2[2] - f1[2] * f2[1], f1[2] * f2[0] - f1[0] * f2[2],
                            f1[0] * f2[1] - f1[1] * f2[0]};
            double nl = sqrt(nq[0] * nq[0] + nq[1] * nq[1] + nq[2] * nq[2]);
            double len[4];
            double sum = grad_lengths(gr, len);
            double w = g->qp_area[iq] * sum * 1.7320508075688772;
            /* pressure load stiffness: |p| times the sub-triangle's current perimeter */
            double per = 0;
            if (p > 0) {
                const double *xa = x + 3 * (size_t)n[q], *xb = x + 3 * (size_t)n[(q + 1) % 4];
                per = sqrt((xb[0] - xa[0]) * (xb[0] - xa[0]) + (xb[1] - xa[1]) * (xb[1] - xa[1]) +
                           (xb[2] - xa[2]) * (xb[2] - xa[2])) +
                      sqrt((xc[0] - xa[0]) * (xc[0] - xa[0]) + (xc[1] - xa[1]) * (xc[1] - xa[1]) +
                           (xc[2] - xa[2]) * (xc[2] - xa[2])) +
                      sqrt((xc[0] - xb[0]) * (xc[0] - xb[0]) + (xc[1] - xb[1]) * (xc[1] - xb[1]) +
                           (xc[2] - xb[2]) * (xc[2] - xb[2]));
            }
            for (int k = 0; k < 4; k++) {
                size_t i = (size_t)n[k];
                const double *ni = normals + 3 * i;
                double ct = nl > 0 ? (ni[0] * nq[0] + ni[1] * nq[1] + ni[2] * nq[2]) / nl : 0;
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
