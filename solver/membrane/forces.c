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

double vl_mem_forces(const struct vl_mem_grid *g, const struct vl_mat_plan *plan,
                     const double *theta_q, const double *x, double pressure, double *f,
                     double *wcache, double *kq, double *kg, struct vl_mem_stats *stats)
{
    long n_taut = 0, n_wrinkled = 0, n_slack = 0;
    double max_stretch = 0, min_j = INFINITY;
    double *cf = g->cell_force, *ce = g->cell_energy;
    const long nc = (long)g->n_cells;
    const double theta0 = plan->m.layers[0].reference_temperature;
    const int bound = kq != NULL || kg != NULL;
#pragma omp parallel for schedule(static) reduction(+ : n_taut, n_wrinkled, n_slack) \
    reduction(max : max_stretch) reduction(min : min_j)
    for (long cl = 0; cl < nc; cl++) {
        size_t c = (size_t)cl;
        const int32_t *n = g->cells + 4 * c;
        double fc[12] = {0};
        double energy = 0;
        const double *arc = NULL; /* F0 of the cell's sub-triangles on a curved edge */
        if (g->cell_arc != NULL && g->cell_arc[c] >= 0)
            arc = g->arc_F0 + (size_t)g->cell_arc[c] * VL_MEM_QP * 6;
        for (int q = 0; q < VL_MEM_QP; q++) {
            size_t iq = c * VL_MEM_QP + (size_t)q;
            const double *gr = g->grad + iq * 8;
            double f1[3] = {0, 0, 0}, f2[3] = {0, 0, 0};
            for (int k = 0; k < 4; k++) {
                const double *xk = x + 3 * (size_t)n[k];
                for (int d = 0; d < 3; d++) {
                    f1[d] += xk[d] * gr[2 * k];
                    f2[d] += xk[d] * gr[2 * k + 1];
                }
            }
            if (arc != NULL) {
                for (int d = 0; d < 3; d++) {
                    f1[d] += arc[6 * q + d];
                    f2[d] += arc[6 * q + 3 + d];
                }
            }
            struct vl_mat_eval e;
            vl_mat_eval_force(plan, f1, f2, theta_q ? theta_q[iq] : theta0,
                              wcache ? wcache + iq : NULL, bound, &e);
            double A = g->qp_area[iq];
            energy += A * e.W;
            /* f_k -= A (P e1 g_k1 + P e2 g_k2) */
            for (int k = 0; k < 4; k++) {
                double w1 = A * gr[2 * k], w2 = A * gr[2 * k + 1];
                for (int d = 0; d < 3; d++)
                    fc[3 * k + d] -= e.P1[d] * w1 + e.P2[d] * w2;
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
        stats->max_stretch = max_stretch;
        stats->min_taut_j = min_j;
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
            double len[4], sum = 0;
            for (int k = 0; k < 4; k++) {
                len[k] = hypot(gr[2 * k], gr[2 * k + 1]);
                sum += len[k];
            }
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
        for (int q = 0; q < VL_MEM_QP; q++) {
            double f1[3], f2[3];
            vl_mem_qp_F(g, c, q, x, f1, f2);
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
        double xc[3] = {0, 0, 0};
        for (int k = 0; k < 4; k++) {
            for (int d = 0; d < 3; d++)
                xc[d] += 0.25 * x[3 * (size_t)n[k] + (size_t)d];
        }
        for (int q = 0; q < VL_MEM_QP; q++) {
            size_t iq = c * VL_MEM_QP + (size_t)q;
            const double *gr = g->grad + iq * 8;
            double f1[3], f2[3];
            vl_mem_qp_F(g, c, q, x, f1, f2);
            double nq[3] = {f1[1] * f2[2] - f1[2] * f2[1], f1[2] * f2[0] - f1[0] * f2[2],
                            f1[0] * f2[1] - f1[1] * f2[0]};
            double nl = sqrt(nq[0] * nq[0] + nq[1] * nq[1] + nq[2] * nq[2]);
            double len[4], sum = 0;
            for (int k = 0; k < 4; k++) {
                len[k] = hypot(gr[2 * k], gr[2 * k + 1]);
                sum += len[k];
            }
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
