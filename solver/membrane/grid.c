/* SPDX-License-Identifier: MIT */
/* membrane/grid.c: structured grids for rectangles, disks and annuli, and their sub-triangle
 * geometry (physics.md 3.1).
 *
 * Rectangle: (n1+1) x (n2+1) nodes. Annulus: n1 rings of n2 cells (periodic). Disk: an O-grid,
 * a central square block of (n2/4) x (n2/4) cells surrounded by n1 rings of n2 cells blending
 * from the square to the circle, so no cell is degenerate at the centre. */
#include "velum/membrane.h"

#include "grid_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void vl_mem_grid_free(struct vl_mem_grid *g)
{
    if (g == NULL)
        return;
    free(g->X);
    free(g->cells);
    free(g->cell_area);
    free(g->grad);
    free(g->qp_area);
    free(g->qp_X);
    free(g->node_area);
    free(g->edge_mask);
    free(g->segs);
    free(g->seg_edge);
    free(g->node_ptr);
    free(g->node_ref);
    free(g->cell_force);
    free(g->cell_energy);
    free(g->cell_arc);
    free(g->arc_F0);
    free(g->arc_seg);
    free(g->arc_cell);
    free(g->arc_q);
    free(g->arc_w);
    free(g->arc_M);
    free(g->arc_next);
    free(g->seg_name);
    memset(g, 0, sizeof *g);
}

int vl_mem_grid_alloc(struct vl_mem_grid *g, size_t nn, size_t nc, size_t ns)
{
    g->n_nodes = nn;
    g->n_cells = nc;
    g->n_segs = ns;
    g->X = vl_calloc(nn * 2, sizeof *g->X);
    g->cells = vl_calloc(nc * 4, sizeof *g->cells);
    g->cell_area = vl_calloc(nc, sizeof *g->cell_area);
    g->grad = vl_calloc(nc * VL_MEM_QP * 8, sizeof *g->grad);
    g->qp_area = vl_calloc(nc * VL_MEM_QP, sizeof *g->qp_area);
    g->qp_X = vl_calloc(nc * VL_MEM_QP * 2, sizeof *g->qp_X);
    g->node_area = vl_calloc(nn, sizeof *g->node_area);
    g->edge_mask = vl_calloc(nn, sizeof *g->edge_mask);
    g->segs = vl_calloc(ns * 2, sizeof *g->segs);
    g->seg_edge = vl_calloc(ns, sizeof *g->seg_edge);
    g->node_ptr = vl_calloc(nn + 1, sizeof *g->node_ptr);
    g->node_ref = vl_calloc(nc * 4, sizeof *g->node_ref);
    g->cell_force = vl_calloc(nc * 12, sizeof *g->cell_force);
    g->cell_energy = vl_calloc(nc, sizeof *g->cell_energy);
    return g->X && g->cells && g->cell_area && g->grad && g->qp_area && g->qp_X && g->node_area &&
           g->edge_mask && g->segs && g->seg_edge && g->node_ptr && g->node_ref &&
           g->cell_force && g->cell_energy;
}

static void set_cell(struct vl_mem_grid *g, size_t c, int32_t a, int32_t b, int32_t cc, int32_t d)
{
    int32_t *n = g->cells + 4 * c;
    n[0] = a;
    n[1] = b;
    n[2] = cc;
    n[3] = d;
}

static void set_seg(struct vl_mem_grid *g, size_t s, int32_t a, int32_t b, enum vl_edge e)
{
    g->segs[2 * s] = a;
    g->segs[2 * s + 1] = b;
    g->seg_edge[s] = (uint8_t)e;
    g->edge_mask[a] |= (uint8_t)((1u << e) | (1u << VL_EDGE_ALL));
    g->edge_mask[b] |= (uint8_t)((1u << e) | (1u << VL_EDGE_ALL));
}

static void build_rectangle(struct vl_mem_grid *g, const struct vl_geometry *geo)
{
    int n1 = geo->cells[0], n2 = geo->cells[1];
    for (int j = 0; j <= n2; j++) {
        for (int i = 0; i <= n1; i++) {
            size_t k = (size_t)j * (size_t)(n1 + 1) + (size_t)i;
            g->X[2 * k] = geo->width * i / n1;
            g->X[2 * k + 1] = geo->height * j / n2;
        }
    }
#define RN(i, j) ((int32_t)((j) * (n1 + 1) + (i)))
    size_t c = 0;
    for (int j = 0; j < n2; j++) {
        for (int i = 0; i < n1; i++)
            set_cell(g, c++, RN(i, j), RN(i + 1, j), RN(i + 1, j + 1), RN(i, j + 1));
    }
    size_t s = 0;
    for (int i = 0; i < n1; i++)
        set_seg(g, s++, RN(i, 0), RN(i + 1, 0), VL_EDGE_BOTTOM);
    for (int j = 0; j < n2; j++)
        set_seg(g, s++, RN(n1, j), RN(n1, j + 1), VL_EDGE_RIGHT);
    for (int i = n1; i > 0; i--)
        set_seg(g, s++, RN(i, n2), RN(i - 1, n2), VL_EDGE_TOP);
    for (int j = n2; j > 0; j--)
        set_seg(g, s++, RN(0, j), RN(0, j - 1), VL_EDGE_LEFT);
    const int32_t corner[4] = {RN(0, 0), RN(n1, 0), RN(n1, n2), RN(0, n2)};
    for (int k = 0; k < 4; k++)
        g->edge_mask[corner[k]] |= (uint8_t)(1u << VL_EDGE_CORNERS);
#undef RN
}

static void build_annulus(struct vl_mem_grid *g, const struct vl_geometry *geo)
{
    int n1 = geo->cells[0], n2 = geo->cells[1];
    double a = geo->inner_radius, b = geo->outer_radius;
    for (int k = 0; k <= n1; k++) {
        double r = a + (b - a) * k / n1;
        for (int p = 0; p < n2; p++) {
            size_t n = (size_t)k * (size_t)n2 + (size_t)p;
            double t = 2.0 * M_PI * p / n2;
            g->X[2 * n] = r * cos(t);
            g->X[2 * n + 1] = r * sin(t);
        }
    }
#define AN(k, p) ((int32_t)((k) * n2 + ((p) % n2)))
    size_t c = 0;
    for (int k = 0; k < n1; k++) {
        for (int p = 0; p < n2; p++)
            set_cell(g, c++, AN(k, p), AN(k + 1, p), AN(k + 1, p + 1), AN(k, p + 1));
    }
    size_t s = 0;
    for (int p = 0; p < n2; p++)
        set_seg(g, s++, AN(n1, p), AN(n1, p + 1), VL_EDGE_OUTER);
    for (int p = 0; p < n2; p++)
        set_seg(g, s++, AN(0, p + 1), AN(0, p), VL_EDGE_INNER);
#undef AN
}

/* Index of perimeter node p (counterclockwise from the lower-left corner) of the m x m core. */
static int32_t core_perimeter(int m, int p)
{
    int i, j;
    if (p < m) {
        i = p;
        j = 0;
    } else if (p < 2 * m) {
        i = m;
        j = p - m;
    } else if (p < 3 * m) {
        i = m - (p - 2 * m);
        j = m;
    } else {
        i = 0;
        j = m - (p - 3 * m);
    }
    return (int32_t)(j * (m + 1) + i);
}

static void build_disk(struct vl_mem_grid *g, const struct vl_geometry *geo)
{
    int n1 = geo->cells[0], n2 = geo->cells[1], m = n2 / 4;
    double R = geo->radius;
    double a = R * m / (m + 2.0 * n1); /* core half-side: core cells about as wide as the rings */
    if (a > 0.5 * R)
        a = 0.5 * R;
    for (int j = 0; j <= m; j++) {
        for (int i = 0; i <= m; i++) {
            size_t k = (size_t)j * (size_t)(m + 1) + (size_t)i;
            g->X[2 * k] = -a + 2.0 * a * i / m;
            g->X[2 * k + 1] = -a + 2.0 * a * j / m;
        }
    }
    size_t core = (size_t)(m + 1) * (size_t)(m + 1);
    for (int k = 1; k <= n1; k++) {
        /* blend from the square to the circle; grade so that rings near the core stay square */
        double t = (double)k / n1;
        for (int p = 0; p < n2; p++) {
            int32_t cp = core_perimeter(m, p);
            double th = -0.75 * M_PI + 2.0 * M_PI * p / n2;
            double xs = g->X[2 * cp], ys = g->X[2 * cp + 1];
            size_t n = core + (size_t)(k - 1) * (size_t)n2 + (size_t)p;
            g->X[2 * n] = (1 - t) * xs + t * R * cos(th);
            g->X[2 * n + 1] = (1 - t) * ys + t * R * sin(th);
        }
    }
#define RING(k, p) ((k) == 0 ? core_perimeter(m, (p) % n2) \
                             : (int32_t)(core + (size_t)((k) - 1) * (size_t)n2 + (size_t)((p) % n2)))
    size_t c = 0;
    for (int j = 0; j < m; j++) {
        for (int i = 0; i < m; i++) {
            int32_t n00 = (int32_t)(j * (m + 1) + i);
            set_cell(g, c++, n00, n00 + 1, n00 + m + 2, n00 + m + 1);
        }
    }
    for (int k = 0; k < n1; k++) {
        for (int p = 0; p < n2; p++)
            set_cell(g, c++, RING(k, p), RING(k + 1, p), RING(k + 1, p + 1), RING(k, p + 1));
    }
    size_t s = 0;
    for (int p = 0; p < n2; p++)
        set_seg(g, s++, RING(n1, p), RING(n1, p + 1), VL_EDGE_OUTER);
#undef RING
}

#define R6 0.40824829046386302 /* 1 / sqrt(6) */
const double vl_mem_qpt[VL_MEM_QP][2] = {{0.5, 0.5 - R6}, {0.5 + R6, 0.5}, {0.5, 0.5 + R6},
                                         {0.5 - R6, 0.5}};
#undef R6

void vl_mem_grid_qp_shape(int q, double N[4])
{
    double xi = vl_mem_qpt[q][0], eta = vl_mem_qpt[q][1];
    N[0] = (1 - xi) * (1 - eta);
    N[1] = xi * (1 - eta);
    N[2] = xi * eta;
    N[3] = (1 - xi) * eta;
}

/* Sub-triangle q of cell c: corners (q, q+1) and the centroid. Fills grad, area, centroid. */
static int cell_geometry(struct vl_mem_grid *g, size_t c)
{
    const int32_t *n = g->cells + 4 * c;
    double P[4][2], C[2] = {0, 0};
    for (int k = 0; k < 4; k++) {
        P[k][0] = g->X[2 * n[k]];
        P[k][1] = g->X[2 * n[k] + 1];
        C[0] += 0.25 * P[k][0];
        C[1] += 0.25 * P[k][1];
    }
    double total = 0;
    for (int q = 0; q < VL_MEM_QP; q++) {
        const double *A = P[q], *B = P[(q + 1) % 4];
        double area = 0.5 * ((B[0] - A[0]) * (C[1] - A[1]) - (C[0] - A[0]) * (B[1] - A[1]));
        if (!(area > 0))
            return -1;
        /* linear-triangle gradients: grad N_a = (y_b - y_c, x_c - x_b) / (2 A), cyclic */
        double gA[2] = {(B[1] - C[1]) / (2 * area), (C[0] - B[0]) / (2 * area)};
        double gB[2] = {(C[1] - A[1]) / (2 * area), (A[0] - C[0]) / (2 * area)};
        double gC[2] = {(A[1] - B[1]) / (2 * area), (B[0] - A[0]) / (2 * area)};
        double *gr = g->grad + (c * VL_MEM_QP + (size_t)q) * 8;
        for (int k = 0; k < 4; k++) {
            gr[2 * k] = 0.25 * gC[0];
            gr[2 * k + 1] = 0.25 * gC[1];
        }
        gr[2 * q] += gA[0];
        gr[2 * q + 1] += gA[1];
        gr[2 * ((q + 1) % 4)] += gB[0];
        gr[2 * ((q + 1) % 4) + 1] += gB[1];
        g->qp_area[c * VL_MEM_QP + (size_t)q] = area;
        g->qp_X[(c * VL_MEM_QP + (size_t)q) * 2] = (A[0] + B[0] + C[0]) / 3;
        g->qp_X[(c * VL_MEM_QP + (size_t)q) * 2 + 1] = (A[1] + B[1] + C[1]) / 3;
        /* consistent lumping: each triangle vertex gets A/3; the centroid's third is shared */
        g->node_area[n[q]] += area / 3;
        g->node_area[n[(q + 1) % 4]] += area / 3;
        for (int k = 0; k < 4; k++)
            g->node_area[n[k]] += area / 12;
        total += area;
        for (int k = 0; k < 4; k++) {
            double dx = P[(k + 1) % 4][0] - P[k][0], dy = P[(k + 1) % 4][1] - P[k][1];
            double len = hypot(dx, dy);
            if (len < g->h_min)
                g->h_min = len;
        }
    }
    g->cell_area[c] = total;
    return 0;
}

int vl_mem_grid_finish(struct vl_mem_grid *g, struct vl_error *err)
{
    const size_t nn = g->n_nodes, nc = g->n_cells;
    /* node -> (cell, corner) incidence, counting sort by node: refs stay in cell order */
    for (size_t r = 0; r < 4 * nc; r++)
        g->node_ptr[g->cells[r] + 1]++;
    for (size_t i = 0; i < nn; i++)
        g->node_ptr[i + 1] += g->node_ptr[i];
    for (size_t r = 0; r < 4 * nc; r++)
        g->node_ref[g->node_ptr[g->cells[r]]++] = (int32_t)r;
    for (size_t i = nn; i > 0; i--)
        g->node_ptr[i] = g->node_ptr[i - 1];
    g->node_ptr[0] = 0;
    g->h_min = INFINITY;
    for (size_t c = 0; c < nc; c++) {
        if (cell_geometry(g, c) != 0) {
            vl_mem_grid_free(g);
            return VL_FAIL(err, VL_EINTERNAL, "cell %zu of the grid is inverted", c);
        }
    }
    return VL_OK;
}

int vl_mem_grid_build(const struct vl_geometry *geo, struct vl_mem_grid *g, struct vl_error *err)
{
    memset(g, 0, sizeof *g);
    size_t n1 = (size_t)geo->cells[0], n2 = (size_t)geo->cells[1];
    size_t nn, nc, ns;
    switch (geo->shape) {
    case VL_SHAPE_RECTANGLE:
        nn = (n1 + 1) * (n2 + 1);
        nc = n1 * n2;
        ns = 2 * (n1 + n2);
        g->size = hypot(geo->width, geo->height);
        break;
    case VL_SHAPE_ANNULUS:
        nn = (n1 + 1) * n2;
        nc = n1 * n2;
        ns = 2 * n2;
        g->size = 2 * geo->outer_radius;
        break;
    case VL_SHAPE_REGION:
        return VL_FAIL(err, VL_EINTERNAL, "a region's grid comes from its mesh "
                                          "(vl_mem_levels_region)");
    case VL_SHAPE_DISK:
    default:
        if (n2 % 4 != 0 || n2 < 4)
            return VL_FAIL(err, VL_EINTERNAL, "disk needs a multiple of 4 cells around");
        nn = (n2 / 4 + 1) * (n2 / 4 + 1) + n1 * n2;
        nc = (n2 / 4) * (n2 / 4) + n1 * n2;
        ns = n2;
        g->size = 2 * geo->radius;
        break;
    }
    if (!vl_mem_grid_alloc(g, nn, nc, ns)) {
        vl_mem_grid_free(g);
        return VL_FAIL(err, VL_ENOMEM, "out of memory for a grid of %zu nodes", nn);
    }
    if (geo->shape == VL_SHAPE_RECTANGLE)
        build_rectangle(g, geo);
    else if (geo->shape == VL_SHAPE_ANNULUS)
        build_annulus(g, geo);
    else
        build_disk(g, geo);
    return vl_mem_grid_finish(g, err);
}

/* Curved prescribed edges. A sub-triangle T (area A) on a chord ab of a circular edge stands
 * for the true cell T' = T + S, S the segment between chord and arc (signed area dA: positive
 * where the arc bulges out of the polygon, negative on an annulus's inner edge). By Green's
 * theorem over T', A' F' = oint_{dT'} x (x) N ds = A F_T + (int_arc - int_chord) x (x) N ds.
 * On the arc x is the prescribed motion x = M X + b; on the chord x is linear between
 * x_a = M X_a + b and x_b = M X_b + b, which is the same affine map; so the difference is
 * oint_{dS} (M X + b) (x) N ds = M int_S grad X dA = dA M, and
 *     F' = (A / A') F_T + (dA / A') M,   A' = A + dA,
 * exactly, for any affine prescribed motion. The discrete energy A' W(F') then has the force
 * -A' P(F') (A / A') g_k = -A P g_k on each corner: the scaled gradients g'_k = (A / A') g_k
 * and the area A' keep f = -dPi/dx exact. In one dimension this is the element stretched to
 * the true edge; on the disk it removes the polygon's area deficit, (2 pi / n)^2 / 6. */
void vl_mem_qp_F(const struct vl_mem_grid *g, size_t c, int q, const double *x, double f1[3],
                 double f2[3])
{
    const int32_t *n = g->cells + 4 * c;
    const double *gr = g->grad + (c * VL_MEM_QP + (size_t)q) * 8;
    for (int d = 0; d < 3; d++) {
        f1[d] = 0;
        f2[d] = 0;
    }
    for (int k = 0; k < 4; k++) {
        const double *xk = x + 3 * (size_t)n[k];
        for (int d = 0; d < 3; d++) {
            f1[d] += xk[d] * gr[2 * k];
            f2[d] += xk[d] * gr[2 * k + 1];
        }
    }
    if (g->cell_arc != NULL && g->cell_arc[c] >= 0) {
        const double *F0 = g->arc_F0 + ((size_t)g->cell_arc[c] * VL_MEM_QP + (size_t)q) * 6;
        for (int d = 0; d < 3; d++) {
            f1[d] += F0[d];
            f2[d] += F0[3 + d];
        }
    }
}

void vl_mem_cell_F(const struct vl_mem_grid *g, size_t c, const double *x, double f1[3],
                   double f2[3])
{
    double a1[3] = {0, 0, 0}, a2[3] = {0, 0, 0};
    for (int q = 0; q < VL_MEM_QP; q++) {
        double q1[3], q2[3];
        double A = g->qp_area[c * VL_MEM_QP + (size_t)q];
        vl_mem_qp_F(g, c, q, x, q1, q2);
        for (int d = 0; d < 3; d++) {
            a1[d] += A * q1[d];
            a2[d] += A * q2[d];
        }
    }
    for (int d = 0; d < 3; d++) {
        f1[d] = a1[d] / g->cell_area[c];
        f2[d] = a2[d] / g->cell_area[c];
    }
}

/* Grid sequencing. Every fine node lies in (or, on a curved edge, just outside) a known coarse
 * cell; its coarse-cell coordinates (xi, eta) come from inverting that cell's bilinear map at the
 * node's reference position, and the coarse displacement is interpolated bilinearly there. The
 * bilinear map reproduces linear fields, so an affine displacement is carried over exactly on
 * every shape (an average in index space would not be, on arcs). */

int vl_mem_grid_can_coarsen(const struct vl_geometry *g)
{
    int n1 = g->cells[0], n2 = g->cells[1];
    if (n1 % 2 != 0 || n2 % 2 != 0 || n1 < 4 || n2 < 4)
        return 0;
    if (g->shape == VL_SHAPE_DISK)
        return n2 % 8 == 0 && n2 >= 16;
    if (g->shape == VL_SHAPE_ANNULUS)
        return n2 >= 16;
    return 1;
}

static int imin(int a, int b)
{
    return a < b ? a : b;
}

/* The coarse cell that holds fine node (i, j) of a block with n1c x n2c coarse cells. */
static size_t block_cell(int i, int j, int n1c, int n2c, int periodic)
{
    int I = imin(i / 2, n1c - 1);
    int J = periodic ? (j / 2) % n2c : imin(j / 2, n2c - 1);
    return periodic ? (size_t)I * (size_t)n2c + (size_t)J : (size_t)J * (size_t)n1c + (size_t)I;
}

/* Bilinear shape functions of the corner order (0,0), (1,0), (1,1), (0,1) in (xi, eta) in [0,1]^2. */
static void bilinear(double xi, double eta, double N[4], double dN[4][2])
{
    N[0] = (1 - xi) * (1 - eta);
    N[1] = xi * (1 - eta);
    N[2] = xi * eta;
    N[3] = (1 - xi) * eta;
    dN[0][0] = -(1 - eta);
    dN[0][1] = -(1 - xi);
    dN[1][0] = 1 - eta;
    dN[1][1] = -xi;
    dN[2][0] = eta;
    dN[2][1] = xi;
    dN[3][0] = -eta;
    dN[3][1] = 1 - xi;
}

/* Bilinear weights N of the reference point X in coarse cell `cell` (Newton on the cell's
 * bilinear map) and the cell's nodes. */
static void weights(const struct vl_mem_grid *gc, size_t cell, const double X[2], int32_t idx[4],
                    double w[4])
{
    const int32_t *n = gc->cells + 4 * cell;
    double xi = 0.5, eta = 0.5, N[4], dN[4][2];
    for (int it = 0; it < 20; it++) {
        bilinear(xi, eta, N, dN);
        double r0 = -X[0], r1 = -X[1], j00 = 0, j01 = 0, j10 = 0, j11 = 0;
        for (int k = 0; k < 4; k++) {
            const double *P = gc->X + 2 * (size_t)n[k];
            r0 += N[k] * P[0];
            r1 += N[k] * P[1];
            j00 += dN[k][0] * P[0];
            j01 += dN[k][1] * P[0];
            j10 += dN[k][0] * P[1];
            j11 += dN[k][1] * P[1];
        }
        double det = j00 * j11 - j01 * j10;
        if (det == 0)
            break;
        double dxi = (j11 * r0 - j01 * r1) / det, deta = (-j10 * r0 + j00 * r1) / det;
        xi -= dxi;
        eta -= deta;
        if (fabs(dxi) + fabs(deta) < 1e-15)
            break;
    }
    bilinear(xi, eta, N, dN);
    for (int k = 0; k < 4; k++) {
        idx[k] = n[k];
        w[k] = N[k];
    }
}

/* Visits every fine node k with the coarse cell that holds it (the nested-grid pairing of
 * block_cell) and its reference point X. */
typedef void (*fine_node_visit)(const struct vl_mem_grid *gc, size_t cell, const double X[2],
                                size_t k, void *ctx);

static void each_fine_node(const struct vl_geometry *fine, const struct vl_mem_grid *gf,
                           const struct vl_mem_grid *gc, fine_node_visit visit, void *ctx)
{
    int n1 = fine->cells[0], n2 = fine->cells[1], n1c = n1 / 2, n2c = n2 / 2;
    if (fine->shape == VL_SHAPE_RECTANGLE) {
        for (int j = 0; j <= n2; j++) {
            for (int i = 0; i <= n1; i++) {
                size_t k = (size_t)j * (size_t)(n1 + 1) + (size_t)i;
                visit(gc, block_cell(i, j, n1c, n2c, 0), gf->X + 2 * k, k, ctx);
            }
        }
    } else if (fine->shape == VL_SHAPE_ANNULUS) {
        for (int k = 0; k <= n1; k++) {
            for (int p = 0; p < n2; p++) {
                size_t i = (size_t)k * (size_t)n2 + (size_t)p;
                visit(gc, block_cell(k, p, n1c, n2c, 1), gf->X + 2 * i, i, ctx);
            }
        }
    } else {
        int mf = n2 / 4, mc = mf / 2;
        size_t core_cells = (size_t)mc * (size_t)mc;
        for (int j = 0; j <= mf; j++) {
            for (int i = 0; i <= mf; i++) {
                size_t k = (size_t)j * (size_t)(mf + 1) + (size_t)i;
                visit(gc, block_cell(i, j, mc, mc, 0), gf->X + 2 * k, k, ctx);
            }
        }
        size_t coref = (size_t)(mf + 1) * (size_t)(mf + 1);
        for (int k = 1; k <= n1; k++) {
            for (int p = 0; p < n2; p++) {
                size_t i = coref + (size_t)(k - 1) * (size_t)n2 + (size_t)p;
                visit(gc, core_cells + block_cell(k, p, n1c, n2c, 1), gf->X + 2 * i, i, ctx);
            }
        }
    }
}

struct prolong_ctx {
    const double *uc;
    double *uf;
};

static void visit_interpolate(const struct vl_mem_grid *gc, size_t cell, const double X[2],
                              size_t k, void *ctx)
{
    const struct prolong_ctx *c = ctx;
    int32_t idx[4];
    double w[4];
    weights(gc, cell, X, idx, w);
    double *out = c->uf + 3 * k;
    out[0] = out[1] = out[2] = 0;
    for (int m = 0; m < 4; m++) {
        for (int d = 0; d < 3; d++)
            out[d] += w[m] * c->uc[3 * (size_t)idx[m] + (size_t)d];
    }
}

void vl_mem_grid_prolong(const struct vl_geometry *fine, const struct vl_mem_grid *gf,
                         const struct vl_mem_grid *gc, const double *uc, double *uf)
{
    struct prolong_ctx c = {uc, uf};
    each_fine_node(fine, gf, gc, visit_interpolate, &c);
}

struct weights_ctx {
    int32_t *idx;
    double *w;
};

static void visit_weights(const struct vl_mem_grid *gc, size_t cell, const double X[2], size_t k,
                          void *ctx)
{
    const struct weights_ctx *c = ctx;
    weights(gc, cell, X, c->idx + 4 * k, c->w + 4 * k);
}

void vl_mem_grid_prolong_weights(const struct vl_geometry *fine, const struct vl_mem_grid *gf,
                                 const struct vl_mem_grid *gc, int32_t *idx, double *w)
{
    struct weights_ctx c = {idx, w};
    each_fine_node(fine, gf, gc, visit_weights, &c);
}

void vl_mem_grid_point_weights(const struct vl_mem_grid *gc, size_t cell, const double X[2],
                               int32_t idx[4], double w[4])
{
    weights(gc, cell, X, idx, w);
}
