/* SPDX-License-Identifier: MIT */
/* membrane/grid_arcs.c: the true geometry of curved prescribed edges (vl_mem_grid_arcs,
 * docs/membrane.md "Curved prescribed edges"), the part of the grid that follows a circular
 * edge with prescribed positions.
 *
 * A cell with an edge on a prescribed circle becomes a curved (blended) quadrilateral: the
 * bilinear map of its four corners plus, for each such edge e, the correction
 *     dX_e(xi, eta) = L_e(xi, eta) 4 t (1 - t) m_e,
 * t the edge's own coordinate (0 at its first corner, 1 at its second), L_e the bilinear
 * coordinate that is 1 on e and 0 on the opposite edge, and m_e the chord's normal scaled so that
 * the parabola between chord and curved edge holds exactly the circular segment's area dA_e,
 * m_e = (3 dA_e / (2 |ab|)) n_e (then the two curves differ by O(|ab|^4 / R^3)). The corrections
 * vanish on the cell's other edges, so the cell meets its neighbours along the same straight
 * edges with the same linear shape functions as before. Positions are isoparametric:
 *     x(xi, eta) = sum_k N_k x_k + sum_e M_e dX_e,
 * where the edge's prescribed motion is x = M_e X + b_e (every edge condition is affine in X, and
 * the corners on e are held, x_k = M_e X_k + b_e, so x is the prescribed motion on all of e). At a
 * quadrature point F = dx/dX = sum_k x_k (x) g_k + F0 with g_k = J^-T grad N_k and
 * F0 = sum_e M_e G_e, G_e = (d dX_e / d(xi, eta)) J^-1, J = dX / d(xi, eta). So any affine motion
 * x = M X + b gives F = M at every point (sum_k X_k (x) g_k + sum_e G_e = J J^-1 = I), and the
 * energy sum_q A_q W(F_q), A_q = w_q det J_q, has the corner forces -A_q P_q g_kq: the exact
 * gradient, as for the sub-triangles.
 *
 * The four quadrature points replace the cell's four sub-triangles (the same slots): the
 * degree-3 product-free rule with points (1/2, 1/2 -+ r), (1/2 +- r, 1/2), r = 1/sqrt(6), and
 * weights 1/4, point q nearest edge q. X is quadratic along an edge and linear across it, so
 * det J and adj(J) grad N are of degree 3 in (xi, eta) and the rule integrates both exactly: the
 * areas sum to the true cell area (polygon plus the circular segments) to rounding, and
 * sum_q A_q g_kq = int grad N_k dA exactly, which is the patch test (a homogeneous stress leaves
 * no force on any free node). With two curved edges (opposite edges of an annulus's single ring)
 * det J has a term of degree 4 that vanishes because both m_e lie along the cell's radial
 * bisector. Full (degree-3) quadrature of the bilinear field is what removes the one-point
 * sub-triangle's O(h) softening of the clamped rim (docs/accuracy.md). */
#include "velum/membrane.h"

#include <math.h>
#include <stdlib.h>

#include "grid_internal.h"

/* The signed area between the chord Xa Xb and the circle of radius R about the origin: positive
 * where the arc bulges out of the polygon (an outer edge), negative where into it (an annulus's
 * inner edge). */
static double segment_area(const double *Xa, const double *Xb, double R)
{
    double dx = Xb[0] - Xa[0], dy = Xb[1] - Xa[1];
    double len = hypot(dx, dy);
    double s = len / (2 * R);
    if (s > 1)
        s = 1;
    double phi = 2 * asin(s);
    double area = 0.5 * R * R * (phi - sin(phi));
    /* outward normal (dy, -dx) of a segment with the domain on its left: the arc bulges away
     * from the centre, so out of the domain where the normal points away from the centre */
    double out = 0.5 * (Xa[0] + Xb[0]) * dy - 0.5 * (Xa[1] + Xb[1]) * dx;
    return out > 0 ? area : -area;
}

/* The radius of the circular edge e of the geometry, or 0 when e is not circular. */
static double edge_radius(const struct vl_geometry *geo, int e)
{
    if (geo->shape == VL_SHAPE_DISK && e == VL_EDGE_OUTER)
        return geo->radius;
    if (geo->shape == VL_SHAPE_ANNULUS && e == VL_EDGE_OUTER)
        return geo->outer_radius;
    if (geo->shape == VL_SHAPE_ANNULUS && e == VL_EDGE_INNER)
        return geo->inner_radius;
    return 0;
}

/* The cell and edge (corner k to corner k + 1) of boundary segment s, or -1. */
static int32_t segment_cell(const struct vl_mem_grid *g, size_t s, int *edge)
{
    int32_t a = g->segs[2 * s], b = g->segs[2 * s + 1], cell = -1;
    for (int32_t r = g->node_ptr[a]; r < g->node_ptr[a + 1]; r++) {
        int32_t c = g->node_ref[r] / 4, k = g->node_ref[r] % 4;
        if (g->cells[4 * (size_t)c + (size_t)((k + 1) % 4)] == b) {
            cell = c;
            *edge = k;
        }
    }
    return cell;
}

/* The blend b_e = L_e 4 t (1 - t) of edge e at (xi, eta) and its gradient db[2]. */
static double edge_blend(int e, double xi, double eta, double db[2])
{
    /* t along the edge and L (1 on it, 0 on the opposite edge), with their constant gradients */
    static const double dt[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    static const double dL[4][2] = {{0, -1}, {1, 0}, {0, 1}, {-1, 0}};
    const double t[4] = {xi, eta, 1 - xi, 1 - eta}, L[4] = {1 - eta, xi, eta, 1 - xi};
    double bub = 4 * t[e] * (1 - t[e]), dbub = 4 * (1 - 2 * t[e]);
    for (int a = 0; a < 2; a++)
        db[a] = bub * dL[e][a] + L[e] * dbub * dt[e][a];
    return L[e] * bub;
}

/* The curved edges of one cell: n of them, on edges edge[i], with scaled normals m[i] and the
 * arcs' indices arc[i]. */
struct curved_cell {
    int n;
    int edge[4];
    double m[4][2];
    size_t arc[4];
};

/* Quadrature point q of curved cell c: its gradients, area, position and each edge's G_e. */
static int curved_point(struct vl_mem_grid *g, size_t c, int q, const struct curved_cell *cc)
{
    const int32_t *n = g->cells + 4 * c;
    double xi = vl_mem_qpt[q][0], eta = vl_mem_qpt[q][1]; /* grid_internal.h */
    const double dN[4][2] = {{-(1 - eta), -(1 - xi)}, {1 - eta, -xi}, {eta, xi}, {-eta, 1 - xi}};
    const double N[4] = {(1 - xi) * (1 - eta), xi * (1 - eta), xi * eta, (1 - xi) * eta};
    double X[2] = {0, 0}, J[2][2] = {{0, 0}, {0, 0}}, D[4][2][2];
    for (int k = 0; k < 4; k++) {
        const double *P = g->X + 2 * (size_t)n[k];
        for (int i = 0; i < 2; i++) {
            X[i] += N[k] * P[i];
            for (int a = 0; a < 2; a++)
                J[i][a] += P[i] * dN[k][a];
        }
    }
    for (int e = 0; e < cc->n; e++) {
        double db[2], b = edge_blend(cc->edge[e], xi, eta, db);
        for (int i = 0; i < 2; i++) {
            X[i] += b * cc->m[e][i];
            for (int a = 0; a < 2; a++) {
                D[e][i][a] = cc->m[e][i] * db[a];
                J[i][a] += D[e][i][a];
            }
        }
    }
    double det = J[0][0] * J[1][1] - J[0][1] * J[1][0];
    if (!(det > 0))
        return -1;
    /* Ji = J^-1 = d(xi, eta) / dX */
    const double Ji[2][2] = {{J[1][1] / det, -J[0][1] / det}, {-J[1][0] / det, J[0][0] / det}};
    size_t iq = c * VL_MEM_QP + (size_t)q;
    double *gr = g->grad + iq * 8;
    for (int k = 0; k < 4; k++) {
        for (int j = 0; j < 2; j++)
            gr[2 * k + j] = dN[k][0] * Ji[0][j] + dN[k][1] * Ji[1][j];
    }
    g->qp_area[iq] = 0.25 * det;
    g->qp_X[2 * iq] = X[0];
    g->qp_X[2 * iq + 1] = X[1];
    for (int e = 0; e < cc->n; e++) {
        double *G = g->arc_w + (cc->arc[e] * VL_MEM_QP + (size_t)q) * 4;
        for (int i = 0; i < 2; i++) {
            for (int j = 0; j < 2; j++)
                G[2 * i + j] = D[e][i][0] * Ji[0][j] + D[e][i][1] * Ji[1][j];
        }
    }
    return 0;
}

/* Every quadrature point of cell c (curved_point) and the cell's area, the sum of theirs, to
 * g->cell_area[c]; -1 where the cell is inverted at one of them. */
static int cell_points(struct vl_mem_grid *g, size_t c, const struct curved_cell *cc)
{
    double area = 0;
    for (int q = 0; q < VL_MEM_QP; q++) {
        if (curved_point(g, c, q, cc) != 0)
            return -1;
        area += g->qp_area[c * VL_MEM_QP + (size_t)q];
    }
    g->cell_area[c] = area;
    return 0;
}

/* Gathers the curved edges of arc j's cell (the ring of arcs through arc_next). */
static void gather_cell(const struct vl_mem_grid *g, size_t j, struct curved_cell *cc,
                        const double (*m)[2])
{
    cc->n = 0;
    size_t e = j;
    do {
        cc->edge[cc->n] = g->arc_q[e];
        cc->m[cc->n][0] = m[e][0];
        cc->m[cc->n][1] = m[e][1];
        cc->arc[cc->n] = e;
        cc->n++;
        e = (size_t)g->arc_next[e];
    } while (e != j && cc->n < 4);
}

static int alloc_arcs(struct vl_mem_grid *g, size_t n)
{
    g->cell_arc = vl_calloc(g->n_cells, sizeof *g->cell_arc);
    g->arc_F0 = vl_calloc(n * VL_MEM_QP * 6, sizeof *g->arc_F0);
    g->arc_seg = vl_calloc(n, sizeof *g->arc_seg);
    g->arc_cell = vl_calloc(n, sizeof *g->arc_cell);
    g->arc_q = vl_calloc(n, sizeof *g->arc_q);
    g->arc_w = vl_calloc(n * VL_MEM_QP * 4, sizeof *g->arc_w);
    g->arc_M = vl_calloc(n * 6, sizeof *g->arc_M);
    g->arc_next = vl_calloc(n, sizeof *g->arc_next);
    return g->cell_arc && g->arc_F0 && g->arc_seg && g->arc_cell && g->arc_q && g->arc_w &&
           g->arc_M && g->arc_next;
}

/* Finds the arcs (segment, cell, edge, scaled normal m) and links the arcs of each cell. */
static int find_arcs(const struct vl_geometry *geo, const uint8_t *prescribed,
                     struct vl_mem_grid *g, double (*m)[2], struct vl_error *err)
{
    int32_t *last = vl_calloc(g->n_cells, sizeof *last);
    if (last == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %zu cells", g->n_cells);
    for (size_t c = 0; c < g->n_cells; c++)
        g->cell_arc[c] = last[c] = -1;
    size_t j = 0, slots = 0;
    for (size_t s = 0; s < g->n_segs; s++) {
        double R = edge_radius(geo, g->seg_edge[s]);
        if (!prescribed[s] || !(R > 0))
            continue;
        int edge = -1;
        int32_t cell = segment_cell(g, s, &edge);
        if (cell < 0) {
            free(last);
            return VL_FAIL(err, VL_EINTERNAL, "boundary segment %zu has no cell", s);
        }
        const double *Xa = g->X + 2 * (size_t)g->segs[2 * s], *Xb = g->X + 2 * (size_t)g->segs[2 * s + 1];
        double dx = Xb[0] - Xa[0], dy = Xb[1] - Xa[1], len2 = dx * dx + dy * dy;
        double k = 1.5 * segment_area(Xa, Xb, R) / len2; /* m = (3 dA / 2|ab|) (dy, -dx)/|ab| */
        m[j][0] = k * dy;
        m[j][1] = -k * dx;
        /* the arcs of one cell form a ring through arc_next (a cell has at most two) */
        if (g->cell_arc[cell] < 0) {
            g->cell_arc[cell] = (int32_t)slots++;
            g->arc_next[j] = (int32_t)j;
        } else {
            g->arc_next[j] = g->arc_next[last[cell]];
            g->arc_next[last[cell]] = (int32_t)j;
        }
        last[cell] = (int32_t)j;
        g->arc_seg[j] = (int32_t)s;
        g->arc_cell[j] = cell;
        g->arc_q[j] = (uint8_t)edge;
        j++;
    }
    g->n_arc_slots = slots;
    free(last);
    return VL_OK;
}

/* Replaces the sub-triangles of every cell with a curved edge by the curved cell's quadrature. */
static int curve_cells(struct vl_mem_grid *g, const double (*m)[2], struct vl_error *err)
{
    for (size_t j = 0; j < g->n_arcs; j++) {
        size_t c = (size_t)g->arc_cell[j];
        struct curved_cell cc;
        gather_cell(g, j, &cc, m);
        int first = 1; /* each cell once, from the lowest arc of its ring */
        for (int e = 1; e < cc.n; e++)
            first &= cc.arc[e] > j;
        if (!first)
            continue;
        if (cell_points(g, c, &cc) != 0)
            return VL_FAIL(err, VL_EINTERNAL, "cell %zu is inverted on its curved edge", c);
    }
    return VL_OK;
}

/* Every cell of g as a bilinear quadrilateral (a curved cell without curved edges): the four
 * points of the degree-3 rule replace its sub-triangles. */
int vl_mem_grid_bilinear(struct vl_mem_grid *g, struct vl_error *err)
{
    struct curved_cell cc = {.n = 0};
    g->bilinear = 1;
    for (size_t c = 0; c < g->n_cells; c++) {
        if (cell_points(g, c, &cc) != 0)
            return VL_FAIL(err, VL_EINTERNAL, "cell %zu is inverted", c);
    }
    return VL_OK;
}

int vl_mem_grid_arcs(const struct vl_geometry *geo, const uint8_t *prescribed,
                     struct vl_mem_grid *g, struct vl_error *err)
{
    size_t n = 0;
    for (size_t s = 0; s < g->n_segs; s++)
        n += prescribed[s] && edge_radius(geo, g->seg_edge[s]) > 0;
    if (n == 0)
        return VL_OK;
    if (!alloc_arcs(g, n))
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %zu curved edge segments", n);
    double (*m)[2] = vl_calloc(n, sizeof *m);
    if (m == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %zu curved edge segments", n);
    g->n_arcs = n;
    int rc = find_arcs(geo, prescribed, g, m, err);
    if (rc == VL_OK)
        rc = curve_cells(g, (const double (*)[2])m, err);
    free(m);
    if (rc != VL_OK)
        return rc;
    const double identity[6] = {1, 0, 0, 0, 1, 0};
    for (size_t k = 0; k < n; k++)
        vl_mem_grid_arc_motion(g, k, identity);
    return VL_OK;
}

/* F0 of every point of arc j's cell: the sum over the cell's arcs e of M_e G_e (column col of
 * F0 is sum_i (M_e e_i) G_e[i][col]). */
void vl_mem_grid_arc_motion(struct vl_mem_grid *g, size_t j, const double M[6])
{
    for (int k = 0; k < 6; k++)
        g->arc_M[6 * j + (size_t)k] = M[k];
    double *F0 = g->arc_F0 + (size_t)g->cell_arc[g->arc_cell[j]] * VL_MEM_QP * 6;
    for (int k = 0; k < VL_MEM_QP * 6; k++)
        F0[k] = 0;
    size_t e = j;
    do {
        const double *Me = g->arc_M + 6 * e;
        for (int q = 0; q < VL_MEM_QP; q++) {
            const double *G = g->arc_w + (e * VL_MEM_QP + (size_t)q) * 4;
            for (int col = 0; col < 2; col++) {
                for (int d = 0; d < 3; d++)
                    F0[6 * q + 3 * col + d] += Me[d] * G[col] + Me[3 + d] * G[2 + col];
            }
        }
        e = (size_t)g->arc_next[e];
    } while (e != j);
}
