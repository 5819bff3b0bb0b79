/* SPDX-License-Identifier: MIT */
/* membrane/mem_cond_validate.c: where the conditions of a membrane on an imported mesh or on a
 * region act, checked at validation without building the run's grid (mem_cond_validate.h):
 * points that miss every node, and components that two conditions fight over.
 *
 * Only nodes on the boundary or at a point can be held twice, so each check resolves the
 * conditions (velum/conditions.h, as mem_state.c does at run time) on a reduced node set: an
 * imported mesh's boundary nodes of its finest level, made with the levels' own split
 * arithmetic (grid_internal.h), and every point's nearest node; a region's chain vertices and
 * the nodes its points become (gmsh makes the rest of the region's mesh when the job runs, so
 * the parts of a segment two conditions share are compared as parts: see check_overlaps). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/conditions.h"
#include "velum/mesh.h"
#include "velum/mesh_shape.h"
#include "velum/sheet.h"

#include "grid_internal.h"
#include "mem_cond_validate.h"

#define RANGE_SLACK 1e-9 /* the relative slack of velum/conditions.h's from/to ends */

/* ---------------------------------------------------------------- a reduced node set */

/* Nodes (X, 2 per node) and, per node, the edge conditions whose edge or segment it lies on
 * (bit b for condition b: VL_MAX_BCS fits). */
_Static_assert(VL_MAX_BCS <= 32, "a node's conditions are one 32-bit mask");
struct reduced {
    size_t n, cap;
    double *X;
    uint32_t *on;
};

static int reduced_init(struct reduced *R, size_t cap)
{
    memset(R, 0, sizeof *R);
    R->cap = cap > 0 ? cap : 1;
    R->X = vl_malloc_array(2 * R->cap, sizeof *R->X);
    R->on = vl_calloc(R->cap, sizeof *R->on);
    return R->X != NULL && R->on != NULL;
}

static void reduced_free(struct reduced *R)
{
    free(R->X);
    free(R->on);
}

static size_t reduced_add(struct reduced *R, const double X[2])
{
    R->X[2 * R->n] = X[0];
    R->X[2 * R->n + 1] = X[1];
    return R->n++;
}

static int reduced_on(void *ctx, const struct vl_scene *s, int b, size_t i)
{
    (void)s;
    const struct reduced *R = ctx;
    return (R->on[i] >> b) & 1u;
}

/* The resolution of the run (vl_cond_resolve) on the reduced nodes: conflicts into probs. */
static void reduced_resolve(const struct vl_scene *s, const struct reduced *R,
                            struct vl_problems *probs)
{
    int16_t *comp = vl_malloc_array(3 * (R->n > 0 ? R->n : 1), sizeof *comp);
    if (comp == NULL) {
        probs->oom = 1;
        return;
    }
    vl_cond_resolve(s, R->X, R->n, reduced_on, (void *)R, comp, probs);
    free(comp);
}

/* ---------------------------------------------------------------- an imported mesh */

/* The nearest node of an imported mesh's finest level (mem_levels.c: the mesh split `splits`
 * times, once more when it has triangles), found without building the levels: only the cells
 * whose corners' box lies nearer P than the best node so far are split, with the levels'
 * arithmetic (grid_internal.h), so the node is the finest level's bitwise. A split cell's
 * nodes lie in its corners' convex hull, hence in their box. */
struct mesh_nearest {
    const struct vl_mesh *m;
    int depth;     /* splits down to the finest level */
    double P[2];
    double d;      /* the best distance so far */
    double at[2];  /* its node */
};

/* Distance from P to the box of the nv corners c. */
static double corners_distance(const double *const c[4], int nv, const double P[2])
{
    double lo[2] = {c[0][0], c[0][1]}, hi[2] = {c[0][0], c[0][1]};
    for (int q = 1; q < nv; q++) {
        for (int k = 0; k < 2; k++) {
            lo[k] = fmin(lo[k], c[q][k]);
            hi[k] = fmax(hi[k], c[q][k]);
        }
    }
    return vl_box_distance(lo, hi, P);
}

static void near_node(struct mesh_nearest *N, const double X[2])
{
    const double d = hypot(X[0] - N->P[0], X[1] - N->P[1]);
    if (d < N->d) {
        N->d = d;
        N->at[0] = X[0];
        N->at[1] = X[1];
    }
}

/* The cell with corners c (nv of them, in its order), split `depth` more times as
 * grid_mesh.c's split_cell orders the children: (corner q, middle of side q, centre, middle of
 * side q - 1). */
static void near_cell(struct mesh_nearest *N, const double *const c[4], int nv, int depth)
{
    if (corners_distance(c, nv, N->P) >= N->d)
        return;
    for (int q = 0; q < nv; q++)
        near_node(N, c[q]);
    if (depth == 0)
        return;
    double o[2], mid[4][2];
    vl_split_centre(c, nv, o);
    for (int q = 0; q < nv; q++)
        vl_split_mid(c[q], c[(q + 1) % nv], mid[q]);
    for (int q = 0; q < nv; q++) {
        const double *child[4] = {c[q], mid[q], o, mid[(q + nv - 1) % nv]};
        near_cell(N, child, 4, depth - 1);
    }
}

static double mesh_nearest(void *ctx, const double P[2], double tol, double at[2])
{
    (void)tol;
    struct mesh_nearest *N = ctx;
    const struct vl_mesh *m = N->m;
    N->P[0] = P[0];
    N->P[1] = P[1];
    N->d = HUGE_VAL;
    for (size_t i = 0; i < m->n_nodes; i++) /* the mesh's own nodes are nodes of every level */
        near_node(N, m->X + 2 * i);
    for (size_t k = 0; k < m->n_cells; k++) {
        const int32_t *n = m->cells + 4 * k;
        const int nv = n[3] < 0 ? 3 : 4;
        const double *c[4] = {NULL, NULL, NULL, NULL};
        for (int q = 0; q < nv; q++)
            c[q] = m->X + 2 * n[q];
        near_cell(N, c, nv, N->depth);
    }
    at[0] = N->at[0];
    at[1] = N->at[1];
    return N->d;
}

/* A boundary edge by its ends, for the lookup of group lines. */
struct edge_key {
    int32_t lo, hi;
    size_t e;
};

static int key_cmp(const void *pa, const void *pb)
{
    const struct edge_key *a = pa, *b = pb;
    if (a->lo != b->lo)
        return a->lo < b->lo ? -1 : 1;
    if (a->hi != b->hi)
        return a->hi < b->hi ? -1 : 1;
    return 0;
}

/* The group of each boundary edge of the finest level's grid: the last group line on its base
 * edge (grid_mesh.c's name_segments; a split line's halves keep its group and its order), or
 * -1 for an edge of no group. 0 when memory runs out. */
static int boundary_groups(const struct vl_mesh_shape *S, int *group)
{
    const struct vl_mesh *m = &S->m;
    struct edge_key *key = vl_malloc_array(S->n_bnd > 0 ? S->n_bnd : 1, sizeof *key);
    if (key == NULL)
        return 0;
    for (size_t e = 0; e < S->n_bnd; e++) {
        const int32_t a = S->bnd[2 * e], b = S->bnd[2 * e + 1];
        key[e] = (struct edge_key){a < b ? a : b, a < b ? b : a, e};
        group[e] = -1;
    }
    qsort(key, S->n_bnd, sizeof *key, key_cmp);
    for (size_t j = 0; j < m->n_edges; j++) {
        const int32_t a = m->edges[2 * j], b = m->edges[2 * j + 1];
        const struct edge_key want = {a < b ? a : b, a < b ? b : a, 0};
        const struct edge_key *hit = bsearch(&want, key, S->n_bnd, sizeof *key, key_cmp);
        if (hit != NULL)
            group[hit->e] = m->edge_group[j];
    }
    free(key);
    return 1;
}

/* The nodes the finest level puts inside edge a-b: its middle, then each half's, depth deep
 * (the levels' vl_split_mid on their own ends, so bitwise theirs), in order along the edge. */
static void edge_nodes(struct reduced *R, const double a[2], const double b[2], int depth)
{
    if (depth == 0)
        return;
    double mid[2];
    vl_split_mid(a, b, mid);
    edge_nodes(R, a, mid, depth - 1);
    reduced_add(R, mid);
    edge_nodes(R, mid, b, depth - 1);
}

/* Marks the nodes [lo, hi) and the ends ia, ib of boundary edge e for every condition on it. */
static void mark_edge(const struct vl_scene *s, struct reduced *R, int group, size_t ia,
                      size_t ib, size_t lo, size_t hi)
{
    for (int b = 0; b < s->n_bcs; b++) {
        const int seg = s->bcs[b].segment;
        if (s->bcs[b].at_point || !(seg == 0 || (group >= 0 && seg == group + 1)))
            continue;
        R->on[ia] |= 1u << b;
        R->on[ib] |= 1u << b;
        for (size_t i = lo; i < hi; i++)
            R->on[i] |= 1u << b;
    }
}

/* The boundary nodes of the finest level: the mesh's own (index order), then each boundary
 * edge's inner ones; each marked for the conditions on its edge. */
static void mesh_boundary(const struct vl_scene *s, const struct vl_mesh_shape *S, int depth,
                          const int *group, size_t *slot, struct reduced *R)
{
    const struct vl_mesh *m = &S->m;
    for (size_t i = 0; i < m->n_nodes; i++)
        slot[i] = SIZE_MAX;
    for (size_t e = 0; e < 2 * S->n_bnd; e++)
        slot[S->bnd[e]] = 0;
    for (size_t i = 0; i < m->n_nodes; i++) {
        if (slot[i] == 0)
            slot[i] = reduced_add(R, m->X + 2 * i);
    }
    for (size_t e = 0; e < S->n_bnd; e++) {
        const int32_t a = S->bnd[2 * e], b = S->bnd[2 * e + 1];
        const size_t lo = R->n;
        edge_nodes(R, m->X + 2 * a, m->X + 2 * b, depth);
        mark_edge(s, R, group[e], slot[a], slot[b], lo, R->n);
    }
}

/* Every point's nearest node of the finest level, added to R (a node the boundary has already
 * comes first in R, so the run's choice among equal distances is kept). */
static void mesh_point_nodes(const struct vl_scene *s, struct mesh_nearest *N, struct reduced *R)
{
    double at[2];
    for (int b = 0; b < s->n_bcs; b++) {
        if (s->bcs[b].at_point && mesh_nearest(N, s->bcs[b].point, 0, at) < HUGE_VAL)
            reduced_add(R, at);
    }
}

/* Components two conditions fight over on an imported mesh: the run's resolution on the
 * finest level's boundary nodes and the points' nodes. */
static void mesh_conflicts(const struct vl_scene *s, struct mesh_nearest *N,
                           struct vl_problems *probs)
{
    const struct vl_mesh_shape *S = s->geom.mesh;
    const size_t per_edge = ((size_t)1 << N->depth) - 1;
    const size_t cap = S->m.n_nodes + S->n_bnd * per_edge + (size_t)s->n_bcs;
    struct reduced R;
    int *group = vl_malloc_array(S->n_bnd > 0 ? S->n_bnd : 1, sizeof *group);
    size_t *slot = vl_malloc_array(S->m.n_nodes > 0 ? S->m.n_nodes : 1, sizeof *slot);
    if (!reduced_init(&R, cap) || group == NULL || slot == NULL) {
        probs->oom = 1;
    } else if (!boundary_groups(S, group)) {
        probs->oom = 1;
    } else {
        mesh_boundary(s, S, N->depth, group, slot, &R);
        mesh_point_nodes(s, N, &R);
        reduced_resolve(s, &R, probs);
    }
    free(group);
    free(slot);
    reduced_free(&R);
}

void mem_validate_mesh_conditions(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_mesh *m = &s->geom.mesh->m;
    struct mesh_nearest N = {.m = m, .depth = s->geom.splits + (m->n_tri > 0)};
    vl_cond_check_points(s, mesh_nearest, &N, probs);
    if (probs->n == 0 && vl_cond_scene_partial(s))
        mesh_conflicts(s, &N, probs);
}

/* ---------------------------------------------------------------- a region */

/* A region's point conditions and point loads: each becomes a node of the mesh within its
 * tolerance (mem_levels.c embeds it, velum/mesh.h's vl_outline_place), so only a point outside
 * the sheet and farther than its tolerance from it can miss. */
static void region_points(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_region *r = &s->geom.region;
    char ptr[64];
    int k;
    double t, at[2];
    for (int i = 0; i < s->n_bcs; i++) {
        const struct vl_bc *B = &s->bcs[i];
        if (!B->at_point || vl_outline_place(r, B->point, B->tolerance, &k, &t, at) != VL_PLACE_OUTSIDE)
            continue;
        snprintf(ptr, sizeof ptr, "/boundary/%d/point", i);
        vl_problems_add(probs, ptr, "(%g, %g) lies outside the sheet, farther than its tolerance "
                                    "%g m from its boundary: it misses every node",
                        B->point[0], B->point[1], B->tolerance);
    }
    for (int l = 0; l < s->n_loads; l++) {
        const struct vl_load *L = &s->loads[l];
        if (L->type != VL_LOAD_POINT ||
            vl_outline_place(r, L->point, L->tolerance, &k, &t, at) != VL_PLACE_OUTSIDE)
            continue;
        snprintf(ptr, sizeof ptr, "/loads/%d/point", l);
        vl_problems_add(probs, ptr, "(%g, %g) lies outside the sheet, farther than its tolerance "
                                    "%g m from its boundary: it misses every node",
                        L->point[0], L->point[1], L->tolerance);
    }
}

/* The segment before k in its chain (whose end is k's start). */
static int previous_segment(const struct vl_region *r, int k)
{
    const int c = r->seg[k].chain;
    return k == r->chain_first[c] ? r->chain_first[c + 1] - 1 : k - 1;
}

/* Marks node i as lying on segment k for every edge condition on it. */
static void mark_segment(const struct vl_scene *s, struct reduced *R, int k, size_t i)
{
    for (int b = 0; b < s->n_bcs; b++) {
        const int seg = s->bcs[b].segment;
        if (!s->bcs[b].at_point && (seg == 0 || seg == k + 1))
            R->on[i] |= 1u << b;
    }
}

/* The nodes every mesh of the region has: each chain vertex (on the segment it starts and the
 * one it ends), and the node of each point condition where vl_outline_place puts it. */
static void region_nodes(const struct vl_scene *s, struct reduced *R)
{
    const struct vl_region *r = &s->geom.region;
    for (int k = 0; k < r->n_segments; k++) {
        const size_t i = reduced_add(R, r->seg[k].from);
        mark_segment(s, R, k, i);
        mark_segment(s, R, previous_segment(r, k), i);
    }
    for (int b = 0; b < s->n_bcs; b++) {
        const struct vl_bc *B = &s->bcs[b];
        int k;
        double t, at[2];
        if (!B->at_point)
            continue;
        const enum vl_place where = vl_outline_place(r, B->point, B->tolerance, &k, &t, at);
        if (where == VL_PLACE_OUTSIDE || where == VL_PLACE_VERTEX)
            continue; /* reported; or a vertex, a node already */
        const size_t i = reduced_add(R, at);
        if (where == VL_PLACE_SEGMENT)
            mark_segment(s, R, k, i);
    }
}

/* The part [lo, hi] of segment k (its length L) that edge condition B holds: its from/to, or
 * all of it; 0 when B is not on k. */
static int part_on(const struct vl_bc *B, int k, double L, double *lo, double *hi)
{
    if (B->at_point || !(B->segment == 0 || B->segment == k + 1))
        return 0;
    *lo = B->has_range ? B->range[0] : 0.0;
    *hi = B->has_range ? B->range[1] : L;
    return 1;
}

/* Whether conditions a and b may share a component of a node (velum/conditions.h): two
 * whole-segment ones, or two fixed ones; else the components they share. */
static unsigned fought(const struct vl_scene *s, int a, int b)
{
    const struct vl_bc *A = &s->bcs[a], *B = &s->bcs[b];
    if (!vl_cond_partial(A) && !vl_cond_partial(B))
        return 0;
    if (A->type == VL_BC_FIXED && B->type == VL_BC_FIXED)
        return 0;
    return vl_cond_components(A) & vl_cond_components(B);
}

/* Whether a node of R lies on both conditions' edges within both ranges (the resolution then
 * names the pair at that node). */
static int share_node(const struct vl_scene *s, const struct reduced *R, int a, int b)
{
    for (size_t i = 0; i < R->n; i++) {
        if (((R->on[i] >> a) & 1u) && ((R->on[i] >> b) & 1u) &&
            vl_cond_in_range(s, &s->bcs[a], R->X + 2 * i) &&
            vl_cond_in_range(s, &s->bcs[b], R->X + 2 * i))
            return 1;
    }
    return 0;
}

/* Two edge conditions whose parts of one segment overlap or touch, fighting over a component,
 * with no vertex or point node in common: the nodes there are gmsh's, made when the job runs,
 * so whether one lies in the common part is not known here. Any node the run gives them both
 * lies in it, so the part itself is the problem (at the later condition). */
static void check_overlaps(const struct vl_scene *s, const struct reduced *R,
                           struct vl_problems *probs)
{
    const struct vl_region *r = &s->geom.region;
    for (int b = 1; b < s->n_bcs; b++) {
        for (int a = 0; a < b; a++) {
            const unsigned both = fought(s, a, b);
            if (both == 0 || s->bcs[a].at_point || s->bcs[b].at_point || share_node(s, R, a, b))
                continue;
            for (int k = 0; k < r->n_segments; k++) {
                const double L = vl_segment_length(&r->seg[k]);
                double la, ha, lb, hb;
                if (!part_on(&s->bcs[a], k, L, &la, &ha) || !part_on(&s->bcs[b], k, L, &lb, &hb))
                    continue;
                const double lo = fmax(la, lb), hi = fmin(ha, hb);
                if (lo - hi > 2 * RANGE_SLACK * L)
                    continue;
                char ptr[32];
                snprintf(ptr, sizeof ptr, "/boundary/%d", b);
                vl_problems_add(probs, ptr, "prescribes component %c along segment %s from %g to "
                                            "%g m, which /boundary/%d prescribes too (the mesh's "
                                            "nodes there are made when the job runs, so the parts "
                                            "may not meet: two conditions may share a component "
                                            "only when both are fixed)",
                                'x' + __builtin_ctz(both), r->seg[k].name, fmin(lo, hi),
                                fmax(lo, hi), a);
                break;
            }
        }
    }
}

/* Components two conditions fight over on a region: the run's resolution on the nodes every
 * mesh of it has, then the parts of segments that could share nodes gmsh makes. */
static void region_conflicts(const struct vl_scene *s, struct vl_problems *probs)
{
    struct reduced R;
    if (!reduced_init(&R, (size_t)s->geom.region.n_segments + (size_t)s->n_bcs)) {
        probs->oom = 1;
    } else {
        region_nodes(s, &R);
        reduced_resolve(s, &R, probs);
        check_overlaps(s, &R, probs);
    }
    reduced_free(&R);
}

void mem_validate_region_conditions(const struct vl_scene *s, struct vl_problems *probs)
{
    region_points(s, probs);
    if (probs->n == 0 && vl_cond_scene_partial(s))
        region_conflicts(s, probs);
}
