/* SPDX-License-Identifier: MIT */
/* peri/peri_cond_validate.c: the components that partial conditions fight over on a lattice too
 * large to build at validation (peri_cond_validate.h).
 *
 * A node can be held twice only where two conditions' bands meet (the nodes within
 * max(depth, spacing) of an edge, segment or group: lattice.c's vl_peri_edge_mask and
 * lattice_region.c's vl_peri_region_mask) or at a point's node. So the lattice cells near each
 * condition's curves are listed (squares of cells about points every half spacing along them,
 * reaching one spacing beyond the band), with every point's nearest node, and kept in the run's
 * node order (row by row, as make_nodes numbers them) where vl_peri_lattice_node says they are
 * nodes. The run's resolution (vl_cond_resolve) on that subset of its nodes, with the run's own
 * masks, sees every node a condition holds, in the same order: the same problems, node named. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lattice_region.h"
#include "peri_cond_validate.h"
#include "velum/conditions.h"
#include "velum/mesh_shape.h"

#define BAND_MAX_CELLS (1L << 22) /* listed cells beyond which the check is left to the run */

/* Lattice cells (i, j) listed so far; oom or over once the list cannot or may not grow. */
struct band {
    const struct vl_geometry *g;
    long box[4];
    double o[2], dx;
    long (*ij)[2];
    size_t n, cap;
    int oom, over;
};

static void band_add(struct band *B, long i, long j)
{
    if (B->oom || B->over)
        return;
    if (B->n == B->cap) {
        if (B->cap >= (size_t)BAND_MAX_CELLS) {
            B->over = 1;
            return;
        }
        size_t cap = B->cap > 0 ? 2 * B->cap : 1024;
        void *grown = realloc(B->ij, cap * sizeof *B->ij);
        if (grown == NULL) {
            B->oom = 1;
            return;
        }
        B->ij = grown;
        B->cap = cap;
    }
    B->ij[B->n][0] = j; /* row first: the run's node order */
    B->ij[B->n][1] = i;
    B->n++;
}

/* The cells of the frame within r of P in x and in y (a square about P). */
static void band_square(struct band *B, const double P[2], double r)
{
    long lo[2], hi[2];
    for (int c = 0; c < 2; c++) {
        lo[c] = (long)ceil((P[c] - r - B->o[c]) / B->dx);
        hi[c] = (long)floor((P[c] + r - B->o[c]) / B->dx);
        lo[c] = lo[c] < B->box[2 * c] ? B->box[2 * c] : lo[c];
        hi[c] = hi[c] > B->box[2 * c + 1] ? B->box[2 * c + 1] : hi[c];
    }
    for (long j = lo[1]; j <= hi[1]; j++) {
        for (long i = lo[0]; i <= hi[0]; i++)
            band_add(B, i, j);
    }
}

/* Squares of half-width r about points every half spacing along the line a-b. */
static void band_line(struct band *B, const double a[2], const double b[2], double r)
{
    const long n = (long)ceil(hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * B->dx)) + 1;
    for (long k = 0; k <= n; k++) {
        const double t = (double)k / (double)n;
        const double P[2] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])};
        band_square(B, P, r);
    }
}

/* The same along the arc about c of radius R from angle a0 turning by sweep (radians). */
static void band_arc(struct band *B, const double c[2], double R, double a0, double sweep,
                     double r)
{
    const long n = (long)ceil(fabs(sweep) * R / (0.5 * B->dx)) + 1;
    for (long k = 0; k <= n; k++) {
        const double a = a0 + sweep * (double)k / (double)n;
        const double P[2] = {c[0] + R * cos(a), c[1] + R * sin(a)};
        band_square(B, P, r);
    }
}

/* A built-in shape's edge e (all: every edge): its lines or circles. */
static void band_builtin(struct band *B, enum vl_edge e, double r)
{
    const struct vl_geometry *g = B->g;
    const double zero[2] = {0.0, 0.0};
    if (g->shape == VL_SHAPE_RECTANGLE) {
        const double c[4][2] = {{0.0, 0.0}, {g->width, 0.0}, {g->width, g->height}, {0.0, g->height}};
        /* bottom c0-c1, right c1-c2, top c2-c3, left c3-c0 */
        const enum vl_edge side[4] = {VL_EDGE_BOTTOM, VL_EDGE_RIGHT, VL_EDGE_TOP, VL_EDGE_LEFT};
        for (int k = 0; k < 4; k++) {
            if (e == side[k] || e == VL_EDGE_ALL)
                band_line(B, c[k], c[(k + 1) % 4], r);
        }
        return;
    }
    const double outer = g->shape == VL_SHAPE_DISK ? g->radius : g->outer_radius;
    if (e == VL_EDGE_OUTER || e == VL_EDGE_ALL)
        band_arc(B, zero, outer, 0.0, 2.0 * M_PI, r);
    if (g->shape == VL_SHAPE_ANNULUS && (e == VL_EDGE_INNER || e == VL_EDGE_ALL))
        band_arc(B, zero, g->inner_radius, 0.0, 2.0 * M_PI, r);
}

/* A region's segment (1 + index; 0: all) or a mesh's group (0: the whole boundary). */
static void band_segment(struct band *B, int segment, double r)
{
    const struct vl_geometry *g = B->g;
    if (g->shape == VL_SHAPE_MESH) {
        const struct vl_mesh_shape *M = g->mesh;
        const int32_t *E = segment == 0 ? M->bnd : M->m.edges;
        const size_t n = segment == 0 ? M->n_bnd : M->m.n_edges;
        for (size_t e = 0; e < n; e++) {
            if (segment == 0 || M->m.edge_group[e] == segment - 1)
                band_line(B, M->m.X + 2 * E[2 * e], M->m.X + 2 * E[2 * e + 1], r);
        }
        return;
    }
    const struct vl_region *R = &g->region;
    for (int k = 0; k < R->n_segments; k++) {
        const struct vl_segment *S = &R->seg[k];
        if (segment != 0 && segment != k + 1)
            continue;
        if (S->kind == VL_SEGMENT_ARC)
            band_arc(B, S->center, S->radius, S->angle0, S->sweep, r);
        else
            band_line(B, S->from, S->to, r);
    }
}

/* The cells of every edge condition's band, and every point's nearest node. */
static void band_list(struct band *B, const struct vl_scene *s)
{
    const struct vl_geometry *g = B->g;
    for (int b = 0; b < s->n_bcs; b++) {
        const struct vl_bc *C = &s->bcs[b];
        double at[2] = {NAN, NAN};
        if (C->at_point) {
            const double d = vl_peri_lattice_nearest((void *)g, C->point, C->tolerance, at);
            if (d >= 0 && isfinite(at[0]) && isfinite(at[1]))
                band_add(B, lround((at[0] - B->o[0]) / B->dx), lround((at[1] - B->o[1]) / B->dx));
            else if (d >= 0)
                B->over = 1; /* a search that decided nothing: the point's node is the run's */
            continue;
        }
        const double r = fmax(C->depth, B->dx) + B->dx; /* a spacing beyond the band */
        if (g->shape == VL_SHAPE_REGION || g->shape == VL_SHAPE_MESH)
            band_segment(B, C->segment, r);
        else
            band_builtin(B, C->edge, r);
    }
}

static int ij_cmp(const void *x, const void *y)
{
    const long *a = x, *b = y;
    if (a[0] != b[0])
        return a[0] < b[0] ? -1 : 1;
    return (a[1] > b[1]) - (a[1] < b[1]);
}

/* The listed cells that are nodes, once each, in the run's order: their positions into X (a
 * new array, *n of them), or NULL when memory runs out. */
static double *band_nodes(struct band *B, size_t *n)
{
    qsort(B->ij, B->n, sizeof *B->ij, ij_cmp);
    double *X = vl_malloc_array(2 * (B->n > 0 ? B->n : 1), sizeof *X);
    *n = 0;
    for (size_t k = 0; X != NULL && k < B->n; k++) {
        if (k > 0 && B->ij[k][0] == B->ij[k - 1][0] && B->ij[k][1] == B->ij[k - 1][1])
            continue;
        const double x = B->o[0] + (double)B->ij[k][1] * B->dx;
        const double y = B->o[1] + (double)B->ij[k][0] * B->dx;
        if (!vl_peri_lattice_node(B->g, x, y))
            continue;
        X[2 * *n] = x;
        X[2 * *n + 1] = y;
        (*n)++;
    }
    return X;
}

/* A plan holding only what the masks read: the shape, its sizes, the spacing, the nodes. */
static void band_plan(const struct vl_geometry *g, double *X, size_t n, struct vl_peri_plan *p)
{
    p->n = n;
    p->X = X;
    p->spacing = g->spacing;
    p->shape = g->shape;
    p->size[0] = g->shape == VL_SHAPE_RECTANGLE ? g->width
                 : g->shape == VL_SHAPE_DISK    ? g->radius
                                                : g->inner_radius;
    p->size[1] = g->shape == VL_SHAPE_RECTANGLE ? g->height
                 : g->shape == VL_SHAPE_ANNULUS ? g->outer_radius
                                                : 0.0;
    p->region = g->shape == VL_SHAPE_REGION ? &g->region : NULL;
    p->mesh = g->shape == VL_SHAPE_MESH ? g->mesh : NULL;
}

void vl_peri_validate_large_conditions(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_geometry *g = &s->geom;
    struct band B = {.g = g, .dx = g->spacing};
    struct vl_peri_plan *p = vl_calloc(1, sizeof *p);
    double *X = NULL;
    uint8_t *mask = NULL;
    int16_t *comp = NULL;
    size_t n = 0;
    vl_peri_lattice_frame(g, B.box, B.o);
    if (p != NULL)
        band_list(&B, s);
    if (p != NULL && !B.oom && !B.over)
        X = band_nodes(&B, &n);
    if (X != NULL) {
        mask = vl_malloc_array(n > 0 ? n : 1, 1);
        comp = vl_malloc_array(3 * (n > 0 ? n : 1), sizeof *comp);
    }
    if (p == NULL || B.oom || (!B.over && (X == NULL || mask == NULL || comp == NULL))) {
        probs->oom = 1;
    } else if (!B.over) { /* over: too many cells to list; left to the run */
        band_plan(g, X, n, p);
        struct vl_peri_edge_masks c = {p, mask, -1}; /* the run's masks, on the listed nodes */
        vl_cond_resolve(s, X, n, vl_peri_cond_on_edge, &c, comp, probs);
    }
    free(B.ij);
    free(X);
    free(mask);
    free(comp);
    free(p);
}
