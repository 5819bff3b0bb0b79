/* SPDX-License-Identifier: MIT */
/* membrane/grid_arcs.c: the true geometry of curved prescribed edges (vl_mem_grid_arcs,
 * docs/membrane.md "Curved prescribed edges"), the part of the grid that follows a circular
 * edge with prescribed positions. */
#include "velum/membrane.h"

#include <math.h>
#include <stdlib.h>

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

int vl_mem_grid_arcs(const struct vl_geometry *geo, const uint8_t *prescribed,
                     struct vl_mem_grid *g, struct vl_error *err)
{
    size_t n = 0;
    for (size_t s = 0; s < g->n_segs; s++)
        n += prescribed[s] && edge_radius(geo, g->seg_edge[s]) > 0;
    if (n == 0)
        return VL_OK;
    g->cell_arc = vl_calloc(g->n_cells, sizeof *g->cell_arc);
    g->arc_F0 = vl_calloc(n * VL_MEM_QP * 6, sizeof *g->arc_F0);
    g->arc_seg = vl_calloc(n, sizeof *g->arc_seg);
    g->arc_cell = vl_calloc(n, sizeof *g->arc_cell);
    g->arc_q = vl_calloc(n, sizeof *g->arc_q);
    g->arc_w = vl_calloc(n, sizeof *g->arc_w);
    if (!g->cell_arc || !g->arc_F0 || !g->arc_seg || !g->arc_cell || !g->arc_q || !g->arc_w)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for %zu curved edge segments", n);
    for (size_t c = 0; c < g->n_cells; c++)
        g->cell_arc[c] = -1;
    size_t j = 0, slots = 0;
    for (size_t s = 0; s < g->n_segs; s++) {
        double R = edge_radius(geo, g->seg_edge[s]);
        if (!prescribed[s] || !(R > 0))
            continue;
        int32_t a = g->segs[2 * s], b = g->segs[2 * s + 1];
        int32_t cell = -1, q = -1;
        for (int32_t r = g->node_ptr[a]; r < g->node_ptr[a + 1]; r++) {
            int32_t c = g->node_ref[r] / 4, k = g->node_ref[r] % 4;
            if (g->cells[4 * (size_t)c + (size_t)((k + 1) % 4)] == b) {
                cell = c;
                q = k;
            }
        }
        if (cell < 0)
            return VL_FAIL(err, VL_EINTERNAL, "boundary segment %zu has no cell", s);
        size_t iq = (size_t)cell * VL_MEM_QP + (size_t)q;
        double A = g->qp_area[iq];
        double dA = segment_area(g->X + 2 * (size_t)a, g->X + 2 * (size_t)b, R);
        double At = A + dA;
        if (!(At > 0))
            return VL_FAIL(err, VL_EINTERNAL, "cell %d is inverted on its curved edge", cell);
        double *gr = g->grad + iq * 8;
        for (int k = 0; k < 8; k++)
            gr[k] *= A / At;
        g->qp_area[iq] = At;
        g->cell_area[cell] += dA;
        if (g->cell_arc[cell] < 0)
            g->cell_arc[cell] = (int32_t)slots++;
        g->arc_seg[j] = (int32_t)s;
        g->arc_cell[j] = cell;
        g->arc_q[j] = (uint8_t)q;
        g->arc_w[j] = dA / At;
        j++;
    }
    g->n_arcs = n;
    g->n_arc_slots = slots;
    const double identity[6] = {1, 0, 0, 0, 1, 0};
    for (size_t k = 0; k < n; k++)
        vl_mem_grid_arc_motion(g, k, identity);
    return VL_OK;
}

void vl_mem_grid_arc_motion(struct vl_mem_grid *g, size_t j, const double M[6])
{
    double *F0 = g->arc_F0 + ((size_t)g->cell_arc[g->arc_cell[j]] * VL_MEM_QP + g->arc_q[j]) * 6;
    for (int k = 0; k < 6; k++)
        F0[k] = g->arc_w[j] * M[k];
}
