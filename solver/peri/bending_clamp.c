/* SPDX-License-Identifier: MIT */
/* peri/bending_clamp.c: clamped edges of the bending sheet (docs/bending.md, "Boundaries";
 * include/velum/peri_bending.h for struct vl_peri_bend_clamp and the calls the lattice and the
 * validation make). The clamp lines (a built-in edge's row-aligned line or circle, a region's
 * segment or a mesh group fitted to one line or arc, half-planes of segments at any angle), the
 * ghosts' mirror-image maps (the mirror node, or a least-squares fit), corners of two clamps,
 * the pairs' weights and the stable-step stiffness, and the checks of clamps on regions and
 * meshes. The force and energy loops that read these arrays are bending.c's. */

#include "velum/common.h"
#include "velum/peri_bending.h"
#include "velum/mesh.h"
#include "velum/mesh_shape.h"
#include "bending_clamp.h"
#include "bending_pair.h"
#include "lattice_region.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define HOLD_BAND 0.5     /* clamps hold w = 0 within this many spacings of the line */

/* A clamp line at distance `depth` inside a straight or circular edge. s(X) is the signed
 * distance from the line into the plate, tau the coordinate along the line. A ghost g (a held
 * node beyond the line, s < 0, within reach of a weighted pair) has its image P on the normal
 * through g at s = -s(X_g): the mirror point across a straight line, the point at 2a - r on the
 * same ray for a circle of radius a. Its out-of-plane position in the pairs is w(P):
 *   - the plate node at P when there is one (straight edges, the axes of a disk);
 *   - else a weighted least-squares fit over the free nodes near P in the basis
 *     s^2, s^3, s^2 tau (tau = 0 at the foot of g), which spans the cubics with w = 0 and
 *     dw/ds = 0 on a straight line, so the image is exact for them;
 *   - 0 for the nodes within half a spacing of the line, on either side: they are held at
 *     w = 0 and carry the clamp's reaction (the support of the mirrored plate). On a straight
 *     edge whose line is a node row that row alone; on a circle the nearest ring of nodes,
 *     whose distance from the line (< dx/2) moves the outer solution only by O(dx^2) because
 *     the mirror keeps its slope zero there.
 * Pairs centred at a node count with the plate fraction of the node's cell: 1 inside, 1/2 on
 * a straight line through a node row, 0 beyond. Pairs centred at ghosts deeper than dx/sqrt2
 * are the mirror images of pairs centred in the plate and do not count: the plate holds
 * half the energy of the plate and its mirror image together (exactly so on a straight line
 * through a node row, where the ghosts are the mirror nodes). */

struct clamp_line {
    int circle;   /* 0: straight (axis, c, sign or o, n), 1: circle (a, sign, o) */
    int axis;     /* straight: 0 for x = c, 1 for y = c, 2 through o with unit normal n */
    double c;     /* straight, axis 0 or 1: the line's coordinate */
    double a;     /* circle: radius */
    double sign;  /* +1: the plate lies at larger x / y (axis 0, 1) or inside (circle) */
    double o[2];  /* circle: the centre (0 for disks and annuli); axis 2: a point of the line */
    double n[2];  /* axis 2: unit normal into the plate */
    /* Where the line acts. Built-in edges: everywhere (zoned 0). A region's segment or a mesh
     * group (zoned 1): only at points whose foot lies on the segment (from e0 along eu for
     * elen, or at angles th0 .. th0 + sw about o) and within zone of the line, so the line of
     * one segment never reaches the plate across a re-entrant corner or beyond its ends. */
    int zoned;
    double e0[2], eu[2], elen; /* straight: the segment's start, unit direction, length */
    double th0, sw;            /* circle: start angle and counter-clockwise sweep (>= 2 pi: all) */
    double zone;               /* m */
};

/* Signed distance of (x, y) from the line into the plate. */
static double line_s(const struct clamp_line *L, double x, double y)
{
    if (L->circle) {
        const double u = x - L->o[0], v = y - L->o[1];
        return L->sign * (L->a - sqrt(u * u + v * v));
    }
    if (L->axis == 2)
        return L->n[0] * (x - L->o[0]) + L->n[1] * (y - L->o[1]);
    return L->sign * ((L->axis == 0 ? x : y) - L->c);
}

/* Does the line act at (x, y)? (Always, for a built-in edge.) */
static int line_acts(const struct clamp_line *L, double x, double y)
{
    if (!L->zoned)
        return 1;
    if (!(fabs(line_s(L, x, y)) <= L->zone))
        return 0;
    if (L->circle) {
        if (L->sw >= 2.0 * PI)
            return 1;
        double d = atan2(y - L->o[1], x - L->o[0]) - L->th0;
        d -= 2.0 * PI * floor(d / (2.0 * PI));
        return d <= L->sw * (1.0 + 1e-9) || d >= 2.0 * PI * (1.0 - 1e-9);
    }
    const double t = (x - L->e0[0]) * L->eu[0] + (y - L->e0[1]) * L->eu[1];
    return t >= -1e-9 * L->elen && t <= L->elen * (1.0 + 1e-9);
}

/* Area fraction of the square of side dx centred at (x, y) where n.(X - o) >= 0: the square
 * clipped by the half-plane (Sutherland-Hodgman), its area by the shoelace formula. */
static double square_fraction(const struct clamp_line *L, double x, double y, double dx)
{
    const double h = 0.5 * dx;
    const double sq[4][2] = {{x - h, y - h}, {x + h, y - h}, {x + h, y + h}, {x - h, y + h}};
    double poly[8][2];
    int m = 0;
    for (int k = 0; k < 4; k++) {
        const double *A = sq[k], *B = sq[(k + 1) % 4];
        const double fa = line_s(L, A[0], A[1]), fb = line_s(L, B[0], B[1]);
        if (fa >= 0.0) {
            poly[m][0] = A[0];
            poly[m++][1] = A[1];
        }
        if ((fa >= 0.0) != (fb >= 0.0)) {
            const double t = fa / (fa - fb);
            poly[m][0] = A[0] + t * (B[0] - A[0]);
            poly[m++][1] = A[1] + t * (B[1] - A[1]);
        }
    }
    double area = 0.0;
    for (int k = 0; k < m; k++)
        area += poly[k][0] * poly[(k + 1) % m][1] - poly[(k + 1) % m][0] * poly[k][1];
    return fmin(1.0, fmax(0.0, 0.5 * area / (dx * dx)));
}

/* The plate fraction of the square cell of side dx centred at (x, y). */
static double cell_fraction(const struct clamp_line *L, double x, double y, double dx)
{
    const double s = line_s(L, x, y);
    if (s >= dx)
        return 1.0;
    if (s <= -dx)
        return 0.0;
    if (!L->circle && L->axis == 2)
        return square_fraction(L, x, y, dx);
    if (!L->circle)
        return fmin(1.0, fmax(0.0, 0.5 + s / dx)); /* exact for a line along the rows */
    /* columns across the cell: the part of each inside the circle, in closed form */
    enum { COLS = 512 };
    const double xr = x - L->o[0], yr = y - L->o[1];
    const double y0 = yr - 0.5 * dx;
    const double y1 = yr + 0.5 * dx;
    double in = 0.0;
    for (int c = 0; c < COLS; c++) {
        const double xc = xr - 0.5 * dx + (c + 0.5) * dx / COLS;
        const double h2 = L->a * L->a - xc * xc;
        if (h2 <= 0.0)
            continue;
        const double h = sqrt(h2);
        const double lo = fmax(y0, -h);
        const double hi = fmin(y1, h);
        if (hi > lo)
            in += hi - lo;
    }
    in /= COLS * dx; /* fraction of the cell inside the circle */
    return L->sign > 0.0 ? in : 1.0 - in;
}

/* The image of (x, y) across the line. */
static void line_image(const struct clamp_line *L, double x, double y, double P[2])
{
    if (L->circle) {
        const double u = x - L->o[0], v = y - L->o[1];
        const double r = sqrt(u * u + v * v);
        const double f = (2.0 * L->a - r) / r;
        P[0] = L->o[0] + u * f;
        P[1] = L->o[1] + v * f;
    } else if (L->axis == 2) {
        const double s = line_s(L, x, y);
        P[0] = x - 2.0 * s * L->n[0];
        P[1] = y - 2.0 * s * L->n[1];
    } else if (L->axis == 0) {
        P[0] = 2.0 * L->c - x;
        P[1] = y;
    } else {
        P[0] = x;
        P[1] = 2.0 * L->c - y;
    }
}

/* Coordinate along the line of (x, y), measured from the foot of (xg, yg). */
static double line_tau(const struct clamp_line *L, double x, double y, double xg, double yg)
{
    if (L->circle) {
        double d = atan2(y - L->o[1], x - L->o[0]) - atan2(yg - L->o[1], xg - L->o[0]);
        if (d > PI)
            d -= 2.0 * PI;
        if (d < -PI)
            d += 2.0 * PI;
        return L->a * d;
    }
    if (L->axis == 2)
        return -L->n[1] * (x - xg) + L->n[0] * (y - yg);
    return L->axis == 0 ? y - yg : x - xg;
}

/* The clamp line `d` inside the straight segment from A to B whose outward normal (of the
 * sheet) is nout; tol: lengths below it are zero. A segment along x or y gives a line along
 * the node rows (axis 0 or 1), exactly as a rectangle's edge at the same coordinate does. */
static void straight_line(const double A[2], const double B[2], const double nout[2], double d,
                          double tol, struct clamp_line *L)
{
    const double len = hypot(B[0] - A[0], B[1] - A[1]);
    memset(L, 0, sizeof *L);
    L->n[0] = -(B[1] - A[1]) / len;
    L->n[1] = (B[0] - A[0]) / len;
    if (L->n[0] * nout[0] + L->n[1] * nout[1] > 0.0) {
        L->n[0] = -L->n[0];
        L->n[1] = -L->n[1];
    }
    if (fabs(B[1] - A[1]) <= tol || fabs(B[0] - A[0]) <= tol) {
        L->axis = fabs(B[1] - A[1]) <= tol ? 1 : 0;
        L->sign = L->n[L->axis] > 0.0 ? 1.0 : -1.0;
        L->c = (A[L->axis] == B[L->axis] ? A[L->axis] : 0.5 * (A[L->axis] + B[L->axis])) +
               L->sign * d;
    } else {
        L->axis = 2;
        L->sign = 1.0;
        L->o[0] = A[0] + d * L->n[0];
        L->o[1] = A[1] + d * L->n[1];
    }
    L->zoned = 1;
    L->e0[0] = A[0];
    L->e0[1] = A[1];
    L->eu[0] = (B[0] - A[0]) / len;
    L->eu[1] = (B[1] - A[1]) / len;
    L->elen = len;
}

/* The clamp circle `d` inside an arc of radius R about C (inside: the plate lies inside the
 * circle), from angle th0 over the counter-clockwise sweep sw. */
static void circle_line(const double C[2], double R, int inside, double th0, double sw, double d,
                        struct clamp_line *L)
{
    memset(L, 0, sizeof *L);
    L->circle = 1;
    L->a = inside ? R - d : R + d;
    L->sign = inside ? 1.0 : -1.0;
    L->o[0] = C[0];
    L->o[1] = C[1];
    L->zoned = 1;
    L->th0 = th0;
    L->sw = sw;
}

/* Segment k of a region as a clamp line (0, or -1 when the clamp circle has no radius). */
static int region_line(const struct vl_region *r, int k, double d, struct clamp_line *L)
{
    const struct vl_segment *sg = &r->seg[k];
    double mid[2] = {0.5 * (sg->from[0] + sg->to[0]), 0.5 * (sg->from[1] + sg->to[1])};
    if (sg->kind == VL_SEGMENT_ARC) {
        const double t = sg->angle0 + 0.5 * sg->sweep;
        mid[0] = sg->center[0] + sg->radius * cos(t);
        mid[1] = sg->center[1] + sg->radius * sin(t);
    }
    double nout[2];
    vl_outline_normal(r, k, mid[0], mid[1], nout);
    if (sg->kind == VL_SEGMENT_LINE) {
        straight_line(sg->from, sg->to, nout, d, vl_outline_tolerance(r), L);
        return 0;
    }
    const int inside =
        nout[0] * (mid[0] - sg->center[0]) + nout[1] * (mid[1] - sg->center[1]) > 0.0;
    const double th0 = sg->sweep > 0.0 ? sg->angle0 : sg->angle0 + sg->sweep;
    circle_line(sg->center, sg->radius, inside, th0, fabs(sg->sweep), d, L);
    return L->a > 0.0 ? 0 : -1;
}

/* The curve of mesh group g (velum/mesh_shape.h), fitted to its nodes. */
struct group_curve {
    int kind;         /* 1: one straight line, 2: one circular arc, 0: neither */
    double A[2], B[2]; /* line: the two nodes farthest apart */
    double C[2], R;   /* arc: centre and radius */
    double th0, sw;   /* arc: start angle and counter-clockwise sweep (2 pi: a full circle) */
    double dev;       /* largest distance of a node from the line or circle tried last, m */
    long e;           /* the group's first line (an index into m.edges), -1 for an empty group */
};

/* A group's nodes lie on one line or circle when none is off it by more than CURVE_TOL of
 * the group's extent: gmsh writes coordinates to 16 or 17 digits, and an arc of the group's
 * extent L would need a radius above L / (8 CURVE_TOL) to pass as straight. */
#define CURVE_TOL 1e-6

/* Farthest node of group g's lines from P. */
static void group_farthest(const struct vl_mesh_shape *M, int g, const double P[2], double F[2])
{
    double best = -1.0;
    for (size_t e = 0; e < M->m.n_edges; e++) {
        for (int q = 0; q < 2 && M->m.edge_group[e] == g; q++) {
            const double *X = &M->m.X[2 * M->m.edges[2 * e + (size_t)q]];
            const double dd = hypot(X[0] - P[0], X[1] - P[1]);
            if (dd > best) {
                best = dd;
                F[0] = X[0];
                F[1] = X[1];
            }
        }
    }
}

/* The arc's angular extent from the group's lines: the sweep is the sum of their turns
 * (a full circle when they close), starting after the largest gap between line ends. */
static void group_arc_extent(const struct vl_mesh_shape *M, int g, struct group_curve *gc)
{
    double sum = 0.0, gap_end = 0.0, gap = -1.0;
    for (size_t e = 0; e < M->m.n_edges; e++) {
        if (M->m.edge_group[e] != g)
            continue;
        const double *P = &M->m.X[2 * M->m.edges[2 * e]];
        const double *Q = &M->m.X[2 * M->m.edges[2 * e + 1]];
        double t = atan2(Q[1] - gc->C[1], Q[0] - gc->C[0]) -
                   atan2(P[1] - gc->C[1], P[0] - gc->C[0]);
        t -= 2.0 * PI * floor(t / (2.0 * PI) + 0.5);
        sum += fabs(t);
    }
    gc->sw = 2.0 * PI;
    if (sum >= 2.0 * PI * (1.0 - 1e-9))
        return;
    /* not closed: the largest angular gap between the ends of the group's nodes */
    for (size_t e = 0; e < M->m.n_edges; e++) {
        for (int q = 0; q < 2 && M->m.edge_group[e] == g; q++) {
            const double *X = &M->m.X[2 * M->m.edges[2 * e + (size_t)q]];
            const double a = atan2(X[1] - gc->C[1], X[0] - gc->C[0]);
            double next = 2.0 * PI; /* the ccw distance to the nearest other node */
            for (size_t f = 0; f < M->m.n_edges; f++) {
                for (int r = 0; r < 2 && M->m.edge_group[f] == g; r++) {
                    const double *Y = &M->m.X[2 * M->m.edges[2 * f + (size_t)r]];
                    double d = atan2(Y[1] - gc->C[1], Y[0] - gc->C[0]) - a;
                    d -= 2.0 * PI * floor(d / (2.0 * PI));
                    if (d > 1e-12 && d < next)
                        next = d;
                }
            }
            if (next > gap) {
                gap = next;
                gap_end = a + next;
            }
        }
    }
    gc->th0 = gap_end;
    gc->sw = 2.0 * PI - gap;
}

/* Largest distance of group g's nodes from the line A-B (circle 0) or the circle C, R. */
static double group_deviation(const struct vl_mesh_shape *M, int g, const struct group_curve *gc,
                              int circle)
{
    const double len = hypot(gc->B[0] - gc->A[0], gc->B[1] - gc->A[1]);
    double dev = 0.0;
    for (size_t e = 0; e < M->m.n_edges; e++) {
        for (int q = 0; q < 2 && M->m.edge_group[e] == g; q++) {
            const double *X = &M->m.X[2 * M->m.edges[2 * e + (size_t)q]];
            const double d =
                circle ? fabs(hypot(X[0] - gc->C[0], X[1] - gc->C[1]) - gc->R)
                       : fabs((X[0] - gc->A[0]) * (gc->B[1] - gc->A[1]) -
                              (X[1] - gc->A[1]) * (gc->B[0] - gc->A[0])) / len;
            dev = fmax(dev, d);
        }
    }
    return dev;
}

/* Node of group g farthest from the line A-B. */
static void group_off_line(const struct vl_mesh_shape *M, int g, const struct group_curve *gc,
                           double F[2])
{
    const double len = hypot(gc->B[0] - gc->A[0], gc->B[1] - gc->A[1]);
    double best = -1.0;
    for (size_t e = 0; e < M->m.n_edges; e++) {
        for (int q = 0; q < 2 && M->m.edge_group[e] == g; q++) {
            const double *X = &M->m.X[2 * M->m.edges[2 * e + (size_t)q]];
            const double d = fabs((X[0] - gc->A[0]) * (gc->B[1] - gc->A[1]) -
                                  (X[1] - gc->A[1]) * (gc->B[0] - gc->A[0])) / len;
            if (d > best) {
                best = d;
                F[0] = X[0];
                F[1] = X[1];
            }
        }
    }
}

/* Fits group g (0-based) of mesh M: one line, else one circle through the line's ends and the
 * node farthest from it. */
static void group_fit(const struct vl_mesh_shape *M, int g, struct group_curve *gc)
{
    memset(gc, 0, sizeof *gc);
    gc->e = -1;
    for (size_t e = 0; e < M->m.n_edges && gc->e < 0; e++) {
        if (M->m.edge_group[e] == g)
            gc->e = (long)e;
    }
    if (gc->e < 0)
        return;
    group_farthest(M, g, &M->m.X[2 * M->m.edges[2 * gc->e]], gc->A);
    group_farthest(M, g, gc->A, gc->B);
    const double len = hypot(gc->B[0] - gc->A[0], gc->B[1] - gc->A[1]);
    if (!(len > M->tol))
        return;
    gc->dev = group_deviation(M, g, gc, 0);
    if (gc->dev <= CURVE_TOL * len) {
        gc->kind = 1;
        return;
    }
    double F[2] = {gc->A[0], gc->A[1]};
    group_off_line(M, g, gc, F);
    /* the circumcentre of A, B, F */
    const double bx = gc->B[0] - gc->A[0], by = gc->B[1] - gc->A[1];
    const double fx = F[0] - gc->A[0], fy = F[1] - gc->A[1];
    const double den = 2.0 * (bx * fy - by * fx);
    const double b2 = bx * bx + by * by, f2 = fx * fx + fy * fy;
    gc->C[0] = gc->A[0] + (fy * b2 - by * f2) / den;
    gc->C[1] = gc->A[1] + (bx * f2 - fx * b2) / den;
    gc->R = hypot(gc->A[0] - gc->C[0], gc->A[1] - gc->C[1]);
    gc->dev = group_deviation(M, g, gc, 1);
    if (gc->dev <= CURVE_TOL * len) {
        gc->kind = 2;
        group_arc_extent(M, g, gc);
    }
}

/* Group g of a mesh as a clamp line (0, or -1 when it is neither one line nor one arc, or the
 * clamp circle has no radius). */
static int mesh_line(const struct vl_mesh_shape *M, int g, double d, struct clamp_line *L)
{
    struct group_curve gc;
    group_fit(M, g, &gc);
    if (gc.kind == 0)
        return -1;
    double nout[2];
    vl_mesh_shape_normal(M, g, gc.e, nout);
    if (gc.kind == 1) {
        straight_line(gc.A, gc.B, nout, d, M->tol, L);
        return 0;
    }
    const double *P = &M->m.X[2 * M->m.edges[2 * gc.e]];
    const double *Q = &M->m.X[2 * M->m.edges[2 * gc.e + 1]];
    const double mx = 0.5 * (P[0] + Q[0]) - gc.C[0], my = 0.5 * (P[1] + Q[1]) - gc.C[1];
    circle_line(gc.C, gc.R, nout[0] * mx + nout[1] * my > 0.0, gc.th0, gc.sw, d, L);
    return L->a > 0.0 ? 0 : -1;
}

static int clamp_line_whole(const struct vl_peri_plan *p, const struct vl_bc *bc,
                            struct clamp_line *L)
{
    memset(L, 0, sizeof *L);
    const double d = bc->depth;
    if (vl_peri_region_on(p)) {
        if (bc->segment <= 0)
            return -1;
        const int rc = p->mesh != NULL ? mesh_line(p->mesh, bc->segment - 1, d, L)
                                       : region_line(p->region, bc->segment - 1, d, L);
        L->zone = d + p->horizon + 2.0 * p->spacing;
        return rc;
    }
    if (p->shape == VL_SHAPE_RECTANGLE) {
        switch (bc->edge) {
        case VL_EDGE_LEFT:
            *L = (struct clamp_line){.axis = 0, .c = d, .sign = 1.0};
            return 0;
        case VL_EDGE_RIGHT:
            *L = (struct clamp_line){.axis = 0, .c = p->size[0] - d, .sign = -1.0};
            return 0;
        case VL_EDGE_BOTTOM:
            *L = (struct clamp_line){.axis = 1, .c = d, .sign = 1.0};
            return 0;
        case VL_EDGE_TOP:
            *L = (struct clamp_line){.axis = 1, .c = p->size[1] - d, .sign = -1.0};
            return 0;
        default:
            return -1;
        }
    }
    if (p->shape == VL_SHAPE_DISK && bc->edge == VL_EDGE_OUTER) {
        *L = (struct clamp_line){.circle = 1, .a = p->size[0] - d, .sign = 1.0};
        return L->a > 0.0 ? 0 : -1;
    }
    if (p->shape == VL_SHAPE_ANNULUS && bc->edge == VL_EDGE_OUTER) {
        *L = (struct clamp_line){.circle = 1, .a = p->size[1] - d, .sign = 1.0};
        return 0;
    }
    if (p->shape == VL_SHAPE_ANNULUS && bc->edge == VL_EDGE_INNER) {
        *L = (struct clamp_line){.circle = 1, .a = p->size[0] + d, .sign = -1.0};
        return 0;
    }
    return -1;
}

/* A partial clamp (from/to, velum/conditions.h): the line acts only where a point's foot lies
 * between the two positions along the edge, as the condition holds the band there
 * (vl_cond_in_range measures the same coordinate): the range of a straight line's extent, or
 * of an arc's angles. r: the segment of a region (NULL on a built-in shape). */
static void line_range(const struct vl_bc *bc, const struct vl_segment *r, struct clamp_line *L)
{
    const double a = bc->range[0], b = bc->range[1];
    L->zoned = 1;
    if (r != NULL && r->kind == VL_SEGMENT_ARC) {
        L->th0 = r->sweep > 0.0 ? r->angle0 + a / r->radius : r->angle0 - b / r->radius;
        L->sw = (b - a) / r->radius;
    } else if (r != NULL) {
        L->e0[0] = r->from[0] + a * L->eu[0];
        L->e0[1] = r->from[1] + a * L->eu[1];
        L->elen = b - a;
    } else if (L->circle) { /* disk, annulus: polar angles in degrees, counter-clockwise */
        L->th0 = a * (PI / 180.0);
        L->sw = (b - a) * (PI / 180.0);
    } else { /* a rectangle's edge: the coordinate along it, y (axis 0) or x (axis 1) */
        L->e0[0] = L->axis == 0 ? L->c : a;
        L->e0[1] = L->axis == 0 ? a : L->c;
        L->eu[0] = L->axis == 0 ? 0.0 : 1.0;
        L->eu[1] = L->axis == 0 ? 1.0 : 0.0;
        L->elen = b - a;
    }
}

static int clamp_line_of(const struct vl_peri_plan *p, const struct vl_bc *bc,
                         struct clamp_line *L)
{
    const int rc = clamp_line_whole(p, bc, L);
    if (rc != 0 || !bc->has_range)
        return rc;
    if (p->mesh != NULL)
        return -1; /* a mesh group's lines have no parameter (validation refuses from/to) */
    line_range(bc, vl_peri_region_on(p) ? &p->region->seg[bc->segment - 1] : NULL, L);
    L->zone = bc->depth + p->horizon + 2.0 * p->spacing;
    return 0;
}

double vl_peri_bend_clamp_min_depth(double horizon, double spacing)
{
    /* a pair centred within dx / sqrt 2 of the line (weight > 0) reaches delta + dx / 2 */
    return horizon + (0.5 + sqrt(0.5)) * spacing;
}

/* The first distance >= dmin from an edge whose nearest node row (or ring) inside lies o
 * away, o in (0, dx]: o + k dx. */
static double row_depth(double o, double dmin, double dx)
{
    return o + ceil((dmin - o) / dx - 1e-9) * dx;
}

/* Snaps a row offset o (in (0, dx]) to half or whole spacings when it is one to 1e-9, so a
 * region's edge on a whole number of spacings gives a rectangle's depth to the last bit. */
static double snap_offset(double o, double dx)
{
    for (int h = 1; h <= 2; h++) {
        if (fabs(o / dx - 0.5 * h) < 1e-9)
            return 0.5 * h * dx;
    }
    return o;
}

/* Default depth on a region's segment: a segment along x or y has node rows parallel to it
 * (at (j + 1/2) dx), an arc about a node has rings through the nodes on its axes; elsewhere no
 * row is parallel and the default is the minimum. */
static double region_default_depth(const struct vl_scene *s, const struct vl_bc *bc, double dmin)
{
    const struct vl_region *r = &s->geom.region;
    const json_t *b = json_array_get(json_object_get(s->spec, "boundary"), (size_t)(bc - s->bcs));
    const char *name = json_string_value(json_object_get(b, "edge"));
    const int k = name != NULL ? vl_region_segment(r, name) : -1; /* a point has no edge */
    const double dx = s->geom.spacing;
    if (k < 0)
        return dmin;
    struct clamp_line L;
    if (region_line(r, k, 0.0, &L) != 0)
        return dmin;
    if (!L.circle && L.axis != 2) {
        /* rows at (j + 1/2) dx: the first one strictly on the plate side of c */
        const double u = L.c / dx - 0.5;
        const double j = L.sign > 0.0 ? floor(u + 1e-9) + 1.0 : ceil(u - 1e-9) - 1.0;
        return row_depth(snap_offset(L.sign * ((j + 0.5) * dx - L.c), dx), dmin, dx);
    }
    const double ci = L.o[0] / dx - 0.5, cj = L.o[1] / dx - 0.5;
    if (!L.circle || fabs(ci - round(ci)) > 1e-9 || fabs(cj - round(cj)) > 1e-9)
        return dmin;
    const double R = L.a; /* as on a disk (no snap: the disk's own formula) */
    const double o = L.sign > 0.0 ? R - floor(R / dx + 1e-9) * dx : ceil(R / dx - 1e-9) * dx - R;
    return row_depth(o, dmin, dx);
}

double vl_peri_bend_clamp_default_depth(const struct vl_scene *s, const struct vl_bc *bc)
{
    const double dx = s->geom.spacing;
    const double dmin = vl_peri_bend_clamp_min_depth(s->pmat.horizon, dx);
    if (s->geom.shape == VL_SHAPE_REGION)
        return region_default_depth(s, bc, dmin);
    if (s->geom.shape == VL_SHAPE_MESH)
        return dmin; /* the mesh is read after the defaults: no row is known to be parallel */
    double o = 0.0; /* distance of the first node row from the edge */
    if (s->geom.shape == VL_SHAPE_RECTANGLE) {
        /* lattice.c make_nodes: round(size / dx) rows centred in the size */
        const double size =
            (bc->edge == VL_EDGE_BOTTOM || bc->edge == VL_EDGE_TOP) ? s->geom.height : s->geom.width;
        long nr = lround(size / dx);
        if (nr < 1)
            nr = 1;
        o = 0.5 * (size - (double)nr * dx) + 0.5 * dx;
    } else {
        /* rows at whole multiples of dx from the centre */
        if (bc->edge == VL_EDGE_INNER) {
            const double R = s->geom.inner_radius;
            o = ceil(R / dx - 1e-9) * dx - R;
        } else {
            const double R = s->geom.shape == VL_SHAPE_DISK ? s->geom.radius : s->geom.outer_radius;
            o = R - floor(R / dx + 1e-9) * dx;
        }
    }
    return row_depth(o, dmin, dx);
}

/* Solves the 3 x 3 symmetric positive system G z = r by Cholesky; -1 when G is (nearly)
 * singular. */
static int solve3(double G[3][3], const double r[3], double z[3])
{
    double Lm[3][3] = {{0}};
    const double tr = G[0][0] + G[1][1] + G[2][2];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j <= i; j++) {
            double v = G[i][j];
            for (int k = 0; k < j; k++)
                v -= Lm[i][k] * Lm[j][k];
            if (i == j) {
                if (!(v > 1e-9 * tr))
                    return -1;
                Lm[i][i] = sqrt(v);
            } else {
                Lm[i][j] = v / Lm[j][j];
            }
        }
    }
    double u[3];
    for (int i = 0; i < 3; i++) {
        double v = r[i];
        for (int k = 0; k < i; k++)
            v -= Lm[i][k] * u[k];
        u[i] = v / Lm[i][i];
    }
    for (int i = 2; i >= 0; i--) {
        double v = u[i];
        for (int k = i + 1; k < 3; k++)
            v -= Lm[k][i] * z[k];
        z[i] = v / Lm[i][i];
    }
    return 0;
}

/* Growable map entries. */
struct map_buf {
    size_t n, cap;
    int32_t *src;
    double *c;
};

static int map_push(struct map_buf *m, int32_t src, double c)
{
    if (m->n == m->cap) {
        size_t cap = m->cap ? 2 * m->cap : 1024;
        int32_t *s2 = realloc(m->src, cap * sizeof *s2);
        if (s2 == NULL)
            return -1;
        m->src = s2;
        double *c2 = realloc(m->c, cap * sizeof *c2);
        if (c2 == NULL)
            return -1;
        m->c = c2;
        m->cap = cap;
    }
    m->src[m->n] = src;
    m->c[m->n] = c;
    m->n++;
    return 0;
}

/* The lattice cell map of the plan: integer coordinates of node i are (cell[i] % gx,
 * cell[i] / gx) from (xmin, ymin). */
struct cell_map {
    long gx, gy;
    double xmin, ymin;
    int32_t *grid;
};

static int cell_map_new(const struct vl_peri_plan *p, struct cell_map *cm)
{
    const double dx = p->spacing;
    double lo[2], hi[2];
    vl_peri_plan_bbox(p, lo, hi);
    const double xmin = lo[0], ymin = lo[1], xmax = hi[0], ymax = hi[1];
    cm->gx = lround((xmax - xmin) / dx) + 1;
    cm->gy = lround((ymax - ymin) / dx) + 1;
    cm->xmin = xmin;
    cm->ymin = ymin;
    cm->grid = NULL;
    if (cm->gx <= 0 || cm->gy <= 0 || (double)cm->gx * (double)cm->gy > 8.0 * (double)p->n + 1e6)
        return -1;
    cm->grid = vl_malloc_array((size_t)(cm->gx * cm->gy), sizeof *cm->grid);
    if (cm->grid == NULL)
        return -1;
    for (long c = 0; c < cm->gx * cm->gy; c++)
        cm->grid[c] = -1;
    for (size_t i = 0; i < p->n; i++) {
        long ci = lround((p->X[2 * i] - xmin) / dx);
        long cj = lround((p->X[2 * i + 1] - ymin) / dx);
        cm->grid[cj * cm->gx + ci] = (int32_t)i;
    }
    return 0;
}

/* Is the image P of a ghost in the plate: inside the sheet and on the plate side of every
 * clamp line that acts there (within half a spacing)? */
static int image_in_plate(const struct vl_peri_plan *p, const double P[2],
                          const struct clamp_line *const *all, int nall)
{
    if (!vl_peri_region_inside(p, P[0], P[1]))
        return 0;
    for (int l = 0; l < nall; l++) {
        if (line_s(all[l], P[0], P[1]) < -HOLD_BAND * p->spacing && line_acts(all[l], P[0], P[1]))
            return 0;
    }
    return 1;
}

/* The map of one ghost: entries pushed onto mb. L is the ghost's own clamp line, all[0..nall)
 * every clamp line of the plan: the image is reflected across each line it lies beyond (a
 * corner of two clamped edges: the image across both). check: the image must lie in the plate
 * (a used ghost of a region or mesh; on the built-in shapes it always does). Returns 0, -1
 * when no fit exists, -2 when the image lies outside the plate (P set). */
static int ghost_map(const struct vl_peri_plan *p, const struct cell_map *cm,
                     const struct clamp_line *L, const struct clamp_line *const *all, int nall,
                     size_t g, int check, struct map_buf *mb, double P[2], int *oom)
{
    const double dx = p->spacing;
    const double xg = p->X[2 * g];
    const double yg = p->X[2 * g + 1];
    for (int l = 0; l < nall; l++) {
        if (fabs(line_s(all[l], xg, yg)) <= HOLD_BAND * dx && line_acts(all[l], xg, yg))
            return 0; /* on a line: held at w = 0 */
    }
    line_image(L, xg, yg, P);
    for (int l = 0; l < nall; l++) {
        if (all[l] != L && line_s(all[l], P[0], P[1]) < 0.0 && line_acts(all[l], P[0], P[1]))
            line_image(all[l], P[0], P[1], P);
    }
    if (check && !image_in_plate(p, P, all, nall))
        return -2;
    const double sP = line_s(L, P[0], P[1]) / dx;
    const double tP = line_tau(L, P[0], P[1], xg, yg) / dx;
    const long pi = lround((P[0] - cm->xmin) / dx);
    const long pj = lround((P[1] - cm->ymin) / dx);
    if (pi >= 0 && pi < cm->gx && pj >= 0 && pj < cm->gy) {
        const int32_t k = cm->grid[pj * cm->gx + pi];
        if (k >= 0 && p->bc_of[k] < 0 &&
            hypot(p->X[2 * k] - P[0], p->X[2 * k + 1] - P[1]) < 1e-6 * dx) {
            if (map_push(mb, k, 1.0) != 0)
                *oom = 1;
            return 0;
        }
    }
    for (double rho = 2.0; rho <= 3.01; rho += 0.5) {
        const long R = (long)ceil(rho) + 1;
        double G[3][3] = {{0}};
        int cnt = 0;
        for (int pass = 0; pass < 2; pass++) {
            double z[3] = {0, 0, 0};
            if (pass == 1) {
                const double bp[3] = {sP * sP, sP * sP * sP, sP * sP * tP};
                if (cnt < 5 || solve3(G, bp, z) != 0)
                    break;
            }
            for (long j = pj - R; j <= pj + R; j++) {
                for (long i = pi - R; i <= pi + R; i++) {
                    if (i < 0 || i >= cm->gx || j < 0 || j >= cm->gy)
                        continue;
                    const int32_t k = cm->grid[j * cm->gx + i];
                    if (k < 0 || p->bc_of[k] >= 0)
                        continue;
                    const double xk = p->X[2 * (size_t)k];
                    const double yk = p->X[2 * (size_t)k + 1];
                    const double d2 = ((xk - P[0]) * (xk - P[0]) + (yk - P[1]) * (yk - P[1])) /
                                      (dx * dx);
                    if (d2 >= rho * rho)
                        continue;
                    const double om = (1.0 - d2 / (rho * rho)) * (1.0 - d2 / (rho * rho));
                    const double s = line_s(L, xk, yk) / dx;
                    const double tau = line_tau(L, xk, yk, xg, yg) / dx;
                    const double b[3] = {s * s, s * s * s, s * s * tau};
                    if (pass == 0) {
                        for (int r = 0; r < 3; r++)
                            for (int c = 0; c < 3; c++)
                                G[r][c] += om * b[r] * b[c];
                        cnt++;
                    } else {
                        const double cf = om * (b[0] * z[0] + b[1] * z[1] + b[2] * z[2]);
                        if (map_push(mb, k, cf) != 0)
                            *oom = 1;
                    }
                }
            }
            if (pass == 1)
                return 0;
        }
    }
    return -1;
}

void vl_peri_bend_clamp_free(struct vl_peri_bend_clamp *c)
{
    if (c == NULL)
        return;
    void *const arrays[] = {c->ghost_of, c->node, c->moff, c->msrc, c->mc,
                            c->weight, c->kstab, c->gy, c->gf};
    bend_block_free(c, arrays, sizeof arrays / sizeof *arrays);
}

/* The clamped boundaries' lines (is_clamp[k], lines[k]), their depths checked; *any when the
 * scene has one. */
static int clamp_lines_of(const struct vl_peri_plan *p, const struct vl_scene *s,
                          struct clamp_line lines[VL_MAX_BCS], int is_clamp[VL_MAX_BCS], int *any,
                          struct vl_error *err)
{
    int rc = VL_OK;
    *any = 0;
    for (int k = 0; k < p->n_bcs && k < s->n_bcs; k++) {
        is_clamp[k] = s->bcs[k].clamped != 0;
        if (!is_clamp[k])
            continue;
        *any = 1;
        if (clamp_line_of(p, &s->bcs[k], &lines[k]) != 0 && vl_peri_region_on(p))
            VL_FAIL_GOTO(err, VL_ESPEC, "/boundary/%d/edge: a clamped edge is one segment of the "
                                        "sheet, one straight line or one circular arc, whose clamp "
                                        "line lies inside it", k);
        if (clamp_line_of(p, &s->bcs[k], &lines[k]) != 0)
            VL_FAIL_GOTO(err, VL_ESPEC, "boundary %d: a clamped edge is one straight or circular edge "
                                        "(left, right, bottom, top, outer, inner), not %s",
                         k, vl_edge_name(s->bcs[k].edge));
        const double dmin = vl_peri_bend_clamp_min_depth(p->horizon, p->spacing);
        if (s->bcs[k].depth < dmin * (1.0 - 1e-9))
            VL_FAIL_GOTO(err, VL_ESPEC, "boundary %d: a clamped edge needs depth >= horizon + 1.21 "
                                        "spacing = %g m (got %g)", k, dmin, s->bcs[k].depth);
    }
cleanup:
    return rc;
}

/* Holds the nodes on a clamp line, sets the pairs' weights and numbers the ghosts; returns
 * their count. */
static size_t clamp_hold(struct vl_peri_plan *p, const struct vl_scene *s,
                         struct vl_peri_bend_clamp *c, const struct clamp_line *lines,
                         const int *is_clamp)
{
    const double dx = p->spacing;
    const double reach = p->horizon + 1.25 * dx;
    size_t ng = 0;
    for (size_t i = 0; i < p->n; i++) {
        const double x = p->X[2 * i];
        const double y = p->X[2 * i + 1];
        c->weight[i] = 1.0;
        c->ghost_of[i] = -1;
        for (int k = 0; k < p->n_bcs && k < s->n_bcs; k++) {
            if (!is_clamp[k])
                continue;
            const double sk = line_s(&lines[k], x, y);
            if (p->bc_of[i] != k && !line_acts(&lines[k], x, y))
                continue; /* beyond the ends of a region's segment, or far from it */
            if (p->bc_of[i] < 0 && fabs(sk) <= HOLD_BAND * dx)
                p->bc_of[i] = (int8_t)k;
            c->weight[i] = fmin(c->weight[i], cell_fraction(&lines[k], x, y, dx));
        }
        const int k = p->bc_of[i];
        if (k >= 0 && is_clamp[k]) {
            const double sk = line_s(&lines[k], x, y);
            if (sk <= HOLD_BAND * dx && -sk <= reach)
                c->ghost_of[i] = (int32_t)ng++;
        }
    }
    return ng;
}

/* used[g] = 1 for each ghost g that a pair with weight reaches (scratch of ng bytes, cleared). */
static void clamp_used(const struct vl_peri_plan *p, const struct vl_peri_bend_clamp *c,
                       uint8_t *used)
{
    const struct vl_peri_bend *b = p->bend;
    for (size_t n = 0; n < p->n; n++) {
        if (!(c->weight[n] > 0.0))
            continue;
        for (size_t k = p->off[n]; k < p->off[n + 1]; k++) {
            if (b->partner[k] <= (int32_t)k)
                continue;
            const int32_t q = p->nbr[b->partner[k]];
            const int32_t gm = c->ghost_of[p->nbr[k]], gq = c->ghost_of[q];
            if (gm >= 0)
                used[gm] = 1;
            if (gq >= 0)
                used[gq] = 1;
        }
    }
}

/* The error of a ghost without a map (rc of ghost_map), at the pointer of its condition on a
 * region or mesh. */
static int ghost_error(const struct vl_peri_plan *p, size_t i, int rc, const double P[2],
                       struct vl_error *err)
{
    const double x = p->X[2 * i], y = p->X[2 * i + 1];
    if (!vl_peri_region_on(p))
        return VL_FAIL(err, VL_ESPEC, "clamped edge: no free plate nodes around the mirror image of "
                                      "the node at (%g, %g); the plate is too small or another "
                                      "condition covers it", x, y);
    if (rc == -2)
        return VL_FAIL(err, VL_ESPEC, "/boundary/%d/edge: the mirror image (%g, %g) of the held "
                                      "node at (%g, %g) across the clamp line lies outside the "
                                      "plate: the plate beside a clamp line must be at least depth "
                                      "across, and clamp lines must meet at interior angles from "
                                      "90 to 180 degrees (an arc's clamp circle meets a line's at a "
                                      "right angle where the line passes through the arc's centre: "
                                      "choose the depths so)", p->bc_of[i], P[0], P[1], x, y);
    return VL_FAIL(err, VL_ESPEC, "/boundary/%d/edge: no free plate nodes around the mirror image "
                                  "(%g, %g) of the held node at (%g, %g); another condition covers "
                                  "them", p->bc_of[i], P[0], P[1], x, y);
}

/* The ghosts' arrays and maps: each ghost's mirror image interpolated from free plate nodes.
 * On a region or mesh a ghost no weighted pair reaches keeps an empty map (w = 0) when its
 * image has none. */
static int clamp_maps(const struct vl_peri_plan *p, const struct vl_scene *s,
                      struct vl_peri_bend_clamp *c, const struct cell_map *cm,
                      struct map_buf *mb, const struct clamp_line *lines, const int *is_clamp,
                      struct vl_error *err)
{
    int rc = VL_OK;
    const size_t ng = c->ng;
    uint8_t *used = NULL;
    c->node = vl_malloc_array(ng ? ng : 1, sizeof *c->node);
    c->moff = vl_malloc_array(ng + 1, sizeof *c->moff);
    c->gy = vl_malloc_array(3 * (ng ? ng : 1), sizeof *c->gy);
    c->gf = vl_malloc_array(ng ? ng : 1, sizeof *c->gf);
    if (c->node == NULL || c->moff == NULL || c->gy == NULL || c->gf == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu clamp ghosts", ng);
    c->moff[0] = 0;
    const int zoned = vl_peri_region_on(p);
    if (zoned) {
        used = vl_calloc(ng ? ng : 1, 1);
        if (used == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu clamp ghosts", ng);
        clamp_used(p, c, used);
    }
    const struct clamp_line *all[VL_MAX_BCS];
    int nall = 0;
    for (int k = 0; k < p->n_bcs && k < s->n_bcs; k++) {
        if (is_clamp[k])
            all[nall++] = &lines[k];
    }
    for (size_t i = 0; i < p->n; i++) {
        const int32_t g = c->ghost_of[i];
        if (g < 0)
            continue;
        int oom = 0;
        double P[2] = {0.0, 0.0};
        c->node[g] = (int32_t)i;
        const int gr = ghost_map(p, cm, &lines[p->bc_of[i]], all, nall, i, zoned, mb, P, &oom);
        if (gr != 0 && !(zoned && !used[g])) {
            rc = ghost_error(p, i, gr, P, err);
            goto cleanup;
        }
        if (oom)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the clamp map");
        c->moff[g + 1] = mb->n;
    }
    c->msrc = mb->src;
    c->mc = mb->c;
    mb->src = NULL;
    mb->c = NULL;
cleanup:
    free(used);
    return rc;
}

/* Stable-step stiffness: each node's own weighted roles (as vl_peri_bend_node_stiffness), then
 * a ghost's passed to its sources through the map (Gerschgorin of M^T H M: the row of a source
 * gains |c| L_g K_g, L_g = sum |c| of the ghost; a row coupled to a ghost is scaled by the
 * largest L). own: n doubles, touch: n bytes cleared, both scratch. */
static void clamp_stiffness(const struct vl_peri_plan *p, struct vl_peri_bend_clamp *c,
                            double *own, uint8_t *touch)
{
    const struct vl_peri_bend *b = p->bend;
    const size_t ng = c->ng;
    for (size_t i = 0; i < p->n; i++) {
        double K = 0.0;
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            const size_t m = (size_t)p->nbr[k];
            const double il = vl_peri_bond_inv_len(p, k);
            const double il2 = il * il;
            const int32_t q = b->partner[k] > (int32_t)k ? p->nbr[b->partner[k]] : -1;
            if (q >= 0 && c->weight[i] > 0.0) {
                K += c->weight[i] * 4.0 * pair_k(p, i, m, (size_t)q, k) * il2;
                if (c->ghost_of[m] >= 0 || c->ghost_of[q] >= 0)
                    touch[i] = 1;
            }
            const int32_t r = b->far[k] >= 0 ? (int32_t)pair_far_node(p, k) : -1;
            if (r >= 0 && c->weight[m] > 0.0) {
                K += c->weight[m] * 2.0 * pair_k(p, m, i, (size_t)r, k) * il2;
                if (c->ghost_of[m] >= 0 || c->ghost_of[r] >= 0)
                    touch[i] = 1;
            }
        }
        own[i] = K;
    }
    double Lmax = 1.0;
    for (size_t g = 0; g < ng; g++) {
        double Lg = 0.0;
        for (size_t e = c->moff[g]; e < c->moff[g + 1]; e++)
            Lg += fabs(c->mc[e]);
        Lmax = fmax(Lmax, Lg);
    }
    for (size_t i = 0; i < p->n; i++)
        c->kstab[i] = own[i] * (touch[i] ? Lmax : 1.0);
    for (size_t g = 0; g < ng; g++) {
        double Lg = 0.0;
        for (size_t e = c->moff[g]; e < c->moff[g + 1]; e++)
            Lg += fabs(c->mc[e]);
        for (size_t e = c->moff[g]; e < c->moff[g + 1]; e++)
            c->kstab[c->msrc[e]] += fabs(c->mc[e]) * Lg * own[c->node[g]];
    }
}

int vl_peri_bend_clamp_new(struct vl_peri_plan *p, const struct vl_scene *s,
                           struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_peri_bend_clamp *c = NULL;
    struct cell_map cm = {0, 0, 0.0, 0.0, NULL};
    struct map_buf mb = {0, 0, NULL, NULL};
    double *own = NULL;
    uint8_t *touch = NULL;
    struct clamp_line lines[VL_MAX_BCS];
    int is_clamp[VL_MAX_BCS];
    int any = 0;
    memset(lines, 0, sizeof lines);
    memset(is_clamp, 0, sizeof is_clamp);
    if (p->bend == NULL)
        return VL_OK;
    VL_CHECK(clamp_lines_of(p, s, lines, is_clamp, &any, err));
    if (!any)
        return VL_OK;
    c = vl_calloc(1, sizeof *c);
    if (c == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    c->ghost_of = vl_malloc_array(p->n, sizeof *c->ghost_of);
    c->weight = vl_malloc_array(p->n, sizeof *c->weight);
    c->kstab = vl_malloc_array(p->n, sizeof *c->kstab);
    own = vl_malloc_array(p->n, sizeof *own);
    touch = vl_calloc(p->n, 1);
    if (c->ghost_of == NULL || c->weight == NULL || c->kstab == NULL || own == NULL ||
        touch == NULL || cell_map_new(p, &cm) != 0)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the clamped edges");
    c->ng = clamp_hold(p, s, c, lines, is_clamp);
    VL_CHECK(clamp_maps(p, s, c, &cm, &mb, lines, is_clamp, err));
    clamp_stiffness(p, c, own, touch);
    p->bend->clamp = c;
    c = NULL;
cleanup:
    free(touch);
    free(own);
    free(cm.grid);
    free(mb.src);
    free(mb.c);
    vl_peri_bend_clamp_free(c);
    return rc;
}

/* ---- validation of clamps on regions and meshes (docs/bending.md, "Regions and meshes") */

/* Unit tangent of segment sg, in its direction of travel, at its start (end 0) or end (1). */
static void segment_tangent(const struct vl_segment *sg, int end, double t[2])
{
    if (sg->kind == VL_SEGMENT_LINE) {
        const double len = hypot(sg->to[0] - sg->from[0], sg->to[1] - sg->from[1]);
        t[0] = (sg->to[0] - sg->from[0]) / len;
        t[1] = (sg->to[1] - sg->from[1]) / len;
        return;
    }
    const double phi = sg->angle0 + (end ? sg->sweep : 0.0);
    const double dir = sg->sweep > 0.0 ? 1.0 : -1.0;
    t[0] = -dir * sin(phi);
    t[1] = dir * cos(phi);
}

/* Interior angle of the sheet (radians) at the start (end 0) or the end (1) of segment k,
 * between it and its neighbour in the chain. */
static double corner_angle(const struct vl_region *r, int k, int end)
{
    const int c = r->seg[k].chain;
    const int first = r->chain_first[c], last = r->chain_first[c + 1] - 1;
    const int nb = end ? (k == last ? first : k + 1) : (k == first ? last : k - 1);
    double tin[2], tout[2];
    segment_tangent(&r->seg[end ? k : nb], 1, tin);
    segment_tangent(&r->seg[end ? nb : k], 0, tout);
    const double turn = atan2(tin[0] * tout[1] - tin[1] * tout[0],
                              tin[0] * tout[0] + tin[1] * tout[1]);
    const double side = (vl_region_chain_area(r, c) > 0.0) == (c == 0) ? 1.0 : -1.0;
    return PI - side * turn;
}

/* A region's clamped segment k: its clamp circle has a radius, and it meets its neighbours at
 * interior angles from 90 to 180 degrees (below 90 the mirror images of the layer fall outside
 * the plate; above 180, at a re-entrant corner, the plate wraps around the layer): at each end
 * a partial clamp (from/to) reaches within its line's zone. */
static void check_region_clamp(const struct vl_scene *s, int i, int k, struct vl_problems *probs)
{
    const struct vl_region *r = &s->geom.region;
    char ptr[64];
    struct clamp_line L;
    if (region_line(r, k, s->bcs[i].depth, &L) != 0) {
        snprintf(ptr, sizeof ptr, "/boundary/%d/depth", i);
        vl_problems_add(probs, ptr, "the clamp line of arc %s, depth %g m inside it, has no radius "
                                    "(the arc's radius is %g m)", r->seg[k].name,
                        s->bcs[i].depth, r->seg[k].radius);
        return;
    }
    snprintf(ptr, sizeof ptr, "/boundary/%d/edge", i);
    /* a partial clamp (from/to) meets a corner only when its clamp line reaches near it */
    const struct vl_bc *B = &s->bcs[i];
    const double len = vl_segment_length(&r->seg[k]);
    const double zone = B->depth + s->pmat.horizon + 2.0 * s->geom.spacing;
    const int reach[2] = {!B->has_range || B->range[0] <= zone,
                          !B->has_range || B->range[1] >= len - zone};
    for (int end = 0; end < 2; end++) {
        if (!reach[end])
            continue;
        const double ang = corner_angle(r, k, end);
        if (ang < 0.5 * PI - 1e-6 || ang > PI + 1e-6) {
            vl_problems_add(probs, ptr, "clamped segment %s meets its neighbour at its %s at an "
                                        "interior angle of %.4g degrees; a clamp needs 90 to 180 "
                                        "degrees there", r->seg[k].name, end ? "end" : "start",
                            ang * 180.0 / PI);
            return;
        }
    }
}

/* A mesh's clamped group g: one straight line or one circular arc, with a clamp circle. */
static void check_mesh_clamp(const struct vl_scene *s, int i, int g, struct vl_problems *probs)
{
    const struct vl_mesh_shape *M = s->geom.mesh;
    struct group_curve gc;
    char ptr[64];
    group_fit(M, g, &gc);
    snprintf(ptr, sizeof ptr, "/boundary/%d/edge", i);
    if (gc.kind == 0) {
        vl_problems_add(probs, ptr, "group %s is neither one straight line nor one circular arc (its "
                                    "nodes lie up to %g m off the circle through its ends and its "
                                    "node farthest from their line); a clamp needs one",
                        M->m.group_name[g], gc.dev);
        return;
    }
    struct clamp_line L;
    if (mesh_line(M, g, s->bcs[i].depth, &L) != 0) {
        snprintf(ptr, sizeof ptr, "/boundary/%d/depth", i);
        vl_problems_add(probs, ptr, "the clamp line of group %s, an arc of radius %g m, lies %g m "
                                    "inside it: it has no radius", M->m.group_name[g], gc.R,
                        s->bcs[i].depth);
    }
}

void vl_peri_bend_clamp_check(const struct vl_scene *s, struct vl_problems *probs)
{
    const int region = s->geom.shape == VL_SHAPE_REGION;
    if (!(region || (s->geom.shape == VL_SHAPE_MESH && s->geom.mesh != NULL)))
        return;
    for (int i = 0; i < s->n_bcs; i++) {
        const struct vl_bc *B = &s->bcs[i];
        if (!B->clamped || B->segment <= 0)
            continue; /* "all" and unknown names: the spec reader's */
        if (region)
            check_region_clamp(s, i, B->segment - 1, probs);
        else
            check_mesh_clamp(s, i, B->segment - 1, probs);
    }
}
