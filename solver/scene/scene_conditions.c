/* SPDX-License-Identifier: MIT */
/* scene/scene_conditions.c: where conditions and point loads act, and their resolution on a
 * grid or lattice (velum/conditions.h). */
#include "velum/conditions.h"
#include "velum/model.h"

#include "scene_mesh.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define RANGE_EPS 1e-9 /* relative slack at the ends of from/to: a node on an end is inside */

static void vec2(const json_t *o, const char *k, double out[2])
{
    const json_t *a = json_object_get(o, k);
    for (size_t i = 0; i < 2; i++) {
        const json_t *v = json_array_get(a, i);
        out[i] = json_is_number(v) ? json_number_value(v) : 0.0;
    }
}

void vl_cond_read_bc(const json_t *b, struct vl_bc *B)
{
    const json_t *c = json_object_get(b, "components");
    B->components = 7u;
    if (json_is_array(c)) {
        B->components = 0u;
        size_t i;
        const json_t *v;
        json_array_foreach(c, i, v) {
            const char *n = json_string_value(v);
            if (n != NULL && n[0] >= 'x' && n[0] <= 'z' && n[1] == '\0')
                B->components |= 1u << (n[0] - 'x');
        }
    }
    B->has_range = json_object_get(b, "from") != NULL || json_object_get(b, "to") != NULL;
    B->range[0] = vl_spec_num(b, "from", 0.0);
    B->range[1] = vl_spec_num(b, "to", 0.0);
    B->at_point = json_object_get(b, "point") != NULL;
    vec2(b, "point", B->point);
    B->tolerance = vl_spec_num(b, "tolerance", 0.0);
}

void vl_cond_read_load(const json_t *l, struct vl_load *L)
{
    vec2(l, "point", L->point);
    L->tolerance = vl_spec_num(l, "tolerance", 0.0);
}

unsigned vl_cond_components(const struct vl_bc *B)
{
    return B->components == 0u ? 7u : B->components;
}

int vl_cond_partial(const struct vl_bc *B)
{
    return vl_cond_components(B) != 7u || B->has_range || B->at_point;
}

int vl_cond_scene_partial(const struct vl_scene *s)
{
    for (int b = 0; b < s->n_bcs; b++) {
        if (vl_cond_partial(&s->bcs[b]))
            return 1;
    }
    for (int l = 0; l < s->n_loads; l++) {
        if (s->loads[l].type == VL_LOAD_POINT)
            return 1;
    }
    return 0;
}

double vl_cond_default_tolerance(const struct vl_scene *s)
{
    const struct vl_geometry *g = &s->geom;
    if (s->model == VL_MODEL_PERIDYNAMIC)
        return 0.5 * g->spacing;
    const double n1 = g->cells[0] > 0 ? g->cells[0] : 1, n2 = g->cells[1] > 0 ? g->cells[1] : 1;
    switch (g->shape) {
    case VL_SHAPE_RECTANGLE:
        return 0.5 * fmin(g->width / n1, g->height / n2);
    case VL_SHAPE_DISK:
        return 0.5 * g->radius / n1;
    case VL_SHAPE_ANNULUS:
        return 0.5 * (g->outer_radius - g->inner_radius) / n1;
    case VL_SHAPE_REGION:
        return 0.5 * g->region.size;
    case VL_SHAPE_MESH: /* a membrane: the side of the finest level's mean cell */
        return 0.5 * vl_scene_mesh_cell_side(s);
    }
    return 0.0;
}

/* The extent of a rectangle edge's coordinate along it (0 for other edges). */
static double rect_edge_length(const struct vl_geometry *g, enum vl_edge e)
{
    if (e == VL_EDGE_LEFT || e == VL_EDGE_RIGHT)
        return g->height;
    if (e == VL_EDGE_BOTTOM || e == VL_EDGE_TOP)
        return g->width;
    return 0.0;
}

/* from/to on condition i of a mesh: one group that is one open chain, within its length; not
 * on a clamp (its line is fitted to the whole group). */
static void check_mesh_range(const struct vl_scene *s, int i, const char *ptr,
                             struct vl_problems *p)
{
    const struct vl_bc *B = &s->bcs[i];
    double L = 0.0;
    if (B->segment <= 0) {
        vl_problems_add(p, ptr, "from/to are for one group, not all");
        return;
    }
    const int part = vl_scene_mesh_group_part(s, B->segment - 1, &L);
    const char *name = vl_scene_mesh_bc_name(s, i);
    if (part < 0)
        return; /* no mesh, or no such group: reported where it is read */
    if (B->clamped) {
        vl_problems_add(p, ptr, "a clamp holds a whole group of a mesh (its clamp line is fitted "
                                "to the group): make the part a physical group of its own");
    } else if (part == 0) {
        vl_problems_add(p, ptr, "from/to measure the arc length along a group from its start, "
                                "and the lines of group %s are not one open chain (closed, "
                                "branched or in pieces): make the part a physical group of its "
                                "own", name);
    } else if (!(B->range[0] < B->range[1]) || B->range[0] < -RANGE_EPS * L ||
               B->range[1] > L * (1 + RANGE_EPS)) {
        vl_problems_add(p, ptr, "from %g m and to %g m must satisfy 0 <= from < to <= %g m (the "
                                "arc length along group %s from its start)",
                        B->range[0], B->range[1], L, name);
    }
}

/* from/to on condition i: a straight or circular edge of a built-in shape, within it. */
static void check_range(const struct vl_scene *s, int i, struct vl_problems *p)
{
    const struct vl_bc *B = &s->bcs[i];
    const struct vl_geometry *g = &s->geom;
    char ptr[64];
    snprintf(ptr, sizeof ptr, "/boundary/%d/from", i);
    if (g->shape == VL_SHAPE_MESH) {
        check_mesh_range(s, i, ptr, p);
        return;
    }
    if (g->shape == VL_SHAPE_REGION) {
        if (B->segment <= 0) {
            vl_problems_add(p, ptr, "from/to are for one segment, not all");
            return;
        }
        const struct vl_segment *S = &g->region.seg[B->segment - 1];
        const double L = vl_segment_length(S);
        if (!(B->range[0] < B->range[1]) || B->range[0] < -RANGE_EPS * L ||
            B->range[1] > L * (1 + RANGE_EPS))
            vl_problems_add(p, ptr, "from %g m and to %g m must satisfy 0 <= from < to <= %g m "
                                    "(the arc length along segment %s from its start)",
                            B->range[0], B->range[1], L, S->name);
        return;
    }
    if (g->shape == VL_SHAPE_RECTANGLE) {
        const double L = rect_edge_length(g, B->edge);
        if (!(L > 0)) {
            vl_problems_add(p, ptr, "from/to are for one straight edge (left, right, bottom, "
                                    "top), not %s", vl_edge_name(B->edge));
            return;
        }
        if (!(B->range[0] < B->range[1]) || B->range[0] < -RANGE_EPS * L ||
            B->range[1] > L * (1 + RANGE_EPS))
            vl_problems_add(p, ptr, "from %g m and to %g m must satisfy 0 <= from < to <= %g m "
                                    "(the coordinate along edge %s)", B->range[0], B->range[1], L,
                            vl_edge_name(B->edge));
        return;
    }
    if (B->edge != VL_EDGE_OUTER && B->edge != VL_EDGE_INNER) {
        vl_problems_add(p, ptr, "from/to are for one circular edge (outer, inner), not %s",
                        vl_edge_name(B->edge));
        return;
    }
    if (!(B->range[0] < B->range[1]) || B->range[1] - B->range[0] > 360)
        vl_problems_add(p, ptr, "from %g and to %g degrees must satisfy from < to <= from + 360 "
                                "(the polar angle, counter-clockwise)", B->range[0], B->range[1]);
}

/* Writes tolerance t into the spec's item `key`[i] when it has none; returns the tolerance. A
 * failed write marks p out of memory (the reader then fails with VL_ENOMEM rather than give a
 * normalized spec without the tolerance it used). */
static double default_tolerance(struct vl_scene *s, const char *key, int i, double t,
                                struct vl_problems *p)
{
    json_t *o = json_array_get(json_object_get(s->spec, key), (size_t)i);
    if (t > 0 || !json_is_object(o))
        return t;
    t = vl_cond_default_tolerance(s);
    if (json_object_set_new(o, "tolerance", json_real(t)) != 0)
        p->oom = 1;
    return t;
}

void vl_cond_check(struct vl_scene *s, struct vl_problems *p)
{
    char ptr[64];
    for (int i = 0; i < s->n_bcs; i++) {
        struct vl_bc *B = &s->bcs[i];
        if (B->at_point)
            B->tolerance = default_tolerance(s, "boundary", i, B->tolerance, p);
        if (vl_cond_components(B) != 7u &&
            !(B->type == VL_BC_FIXED || B->type == VL_BC_DISPLACE || B->type == VL_BC_VELOCITY)) {
            snprintf(ptr, sizeof ptr, "/boundary/%d/components", i);
            vl_problems_add(p, ptr, "components are for fixed, displace and velocity conditions "
                                    "(rotate, stretch and clamped prescribe every component)");
        }
        const size_t nc = json_array_size(json_object_get(
            json_array_get(json_object_get(s->spec, "boundary"), (size_t)i), "components"));
        if (nc > (size_t)__builtin_popcount(vl_cond_components(B))) {
            snprintf(ptr, sizeof ptr, "/boundary/%d/components", i);
            vl_problems_add(p, ptr, "a component is listed twice");
        }
        if (B->clamped && (vl_cond_components(B) != 7u || B->at_point)) {
            snprintf(ptr, sizeof ptr, "/boundary/%d/type", i);
            vl_problems_add(p, ptr, "a clamped edge holds every component along an edge or a "
                                    "part of one (from/to), not components or a point: its "
                                    "mirror image needs a clamp line");
        }
        if (B->has_range)
            check_range(s, i, p);
    }
    for (int l = 0; l < s->n_loads; l++) {
        struct vl_load *L = &s->loads[l];
        if (L->type == VL_LOAD_POINT)
            L->tolerance = default_tolerance(s, "loads", l, L->tolerance, p);
    }
}

/* The polar angle of X in degrees, in [0, 360). */
static double polar_degrees(const double X[2])
{
    double a = atan2(X[1], X[0]) * (180.0 / PI);
    return a < 0 ? a + 360.0 : a;
}

/* The arc length from segment S's start to the foot of X on it (a line's projection; an arc's
 * angle about its centre, measured in the arc's direction). */
static double segment_parameter(const struct vl_segment *S, const double X[2])
{
    if (S->kind != VL_SEGMENT_ARC) {
        const double d[2] = {S->to[0] - S->from[0], S->to[1] - S->from[1]};
        return ((X[0] - S->from[0]) * d[0] + (X[1] - S->from[1]) * d[1]) / hypot(d[0], d[1]);
    }
    const double phi = atan2(X[1] - S->center[1], X[0] - S->center[0]);
    double delta = S->sweep > 0 ? phi - S->angle0 : S->angle0 - phi;
    delta = fmod(delta + 4 * PI, 2 * PI);
    return delta * S->radius;
}

int vl_cond_in_range(const struct vl_scene *s, const struct vl_bc *B, const double X[2])
{
    if (!B->has_range)
        return 1;
    if (s->geom.shape == VL_SHAPE_REGION) {
        const struct vl_segment *S = &s->geom.region.seg[B->segment - 1];
        const double u = segment_parameter(S, X), eps = RANGE_EPS * vl_segment_length(S);
        return u >= B->range[0] - eps && u <= B->range[1] + eps;
    }
    if (s->geom.shape == VL_SHAPE_MESH) {
        double L = 0.0;
        vl_scene_mesh_group_part(s, B->segment - 1, &L);
        const double u = vl_scene_mesh_parameter(s, B->segment - 1, X), eps = RANGE_EPS * L;
        return u >= B->range[0] - eps && u <= B->range[1] + eps;
    }
    if (s->geom.shape == VL_SHAPE_RECTANGLE) {
        const double L = rect_edge_length(&s->geom, B->edge), eps = RANGE_EPS * L;
        const double u = (B->edge == VL_EDGE_LEFT || B->edge == VL_EDGE_RIGHT) ? X[1] : X[0];
        return u >= B->range[0] - eps && u <= B->range[1] + eps;
    }
    const double span = B->range[1] - B->range[0];
    double d = fmod(polar_degrees(X) - B->range[0], 360.0);
    if (d < 0)
        d += 360.0;
    const double eps = RANGE_EPS * 360.0;
    return d <= span + eps || d >= 360.0 - eps;
}

long vl_cond_nearest(const double *X, size_t n, const double P[2], double *dist)
{
    long best = -1;
    double bd = HUGE_VAL;
    for (size_t i = 0; i < n; i++) {
        const double d = hypot(X[2 * i] - P[0], X[2 * i + 1] - P[1]);
        if (d < bd) {
            bd = d;
            best = (long)i;
        }
    }
    *dist = bd;
    return best;
}

/* Whether the nearest node (at, d away; d as vl_cond_nearest_fn returns it) is within tol of
 * P; a problem at pointer when not. */
static int point_hit(const double P[2], double tol, const double at[2], double d,
                     const char *pointer, struct vl_problems *probs)
{
    if (d >= 0 && d <= tol)
        return 1;
    if (d == HUGE_VAL)
        vl_problems_add(probs, pointer, "the sheet has no nodes");
    else if (d < 0)
        vl_problems_add(probs, pointer, "no node lies within %g m of (%g, %g) m: every node is at "
                                        "least %g m away (raise tolerance or move the point)",
                        tol, P[0], P[1], -d);
    else
        vl_problems_add(probs, pointer, "no node lies within %g m of (%g, %g) m: the nearest is "
                                        "(%g, %g) m, %g m away (raise tolerance or move the point)",
                        tol, P[0], P[1], at[0], at[1], d);
    return 0;
}

/* The point condition's or load's node, or -1 with a problem at pointer. */
static long point_node(const double *X, size_t n, const double P[2], double tol,
                       const char *pointer, struct vl_problems *probs)
{
    double d;
    long k = vl_cond_nearest(X, n, P, &d);
    if (k < 0)
        d = HUGE_VAL;
    return point_hit(P, tol, k >= 0 ? X + 2 * k : NULL, d, pointer, probs) ? k : -1;
}

/* Whether condition b may take component c of node i from condition a (who held it before):
 * two whole-edge conditions (the later wins at a shared corner), or two that hold it in place. */
static int may_override(const struct vl_scene *s, int a, int b)
{
    const struct vl_bc *A = &s->bcs[a], *B = &s->bcs[b];
    if (!vl_cond_partial(A) && !vl_cond_partial(B))
        return 1;
    return A->type == VL_BC_FIXED && B->type == VL_BC_FIXED;
}

/* Condition b's claim on node i: its components, each checked against an earlier holder. */
static void claim(const struct vl_scene *s, int b, size_t i, const double *X, int16_t *comp_of,
                  uint32_t *reported, struct vl_problems *probs)
{
    for (int c = 0; c < 3; c++) {
        if (!(vl_cond_components(&s->bcs[b]) & (1u << c)))
            continue;
        int16_t *o = &comp_of[3 * i + (size_t)c];
        if (*o >= 0 && *o != b && !may_override(s, *o, b)) {
            if (!(reported[b] & (1u << *o))) {
                reported[b] |= 1u << *o;
                char ptr[32];
                snprintf(ptr, sizeof ptr, "/boundary/%d", b);
                vl_problems_add(probs, ptr, "prescribes component %c of the node at (%g, %g) m, "
                                            "which /boundary/%d prescribes too (two conditions "
                                            "may share a component only when both are fixed)",
                                'x' + c, X[2 * i], X[2 * i + 1], *o);
            }
            continue;
        }
        *o = (int16_t)b;
    }
}

size_t vl_cond_resolve(const struct vl_scene *s, const double *X, size_t n,
                       vl_cond_on_edge on_edge, void *ctx, int16_t *comp_of,
                       struct vl_problems *probs)
{
    uint32_t reported[VL_MAX_BCS];
    memset(reported, 0, sizeof reported);
    for (size_t k = 0; k < 3 * n; k++)
        comp_of[k] = -1;
    for (int b = 0; b < s->n_bcs && b < VL_MAX_BCS; b++) {
        const struct vl_bc *B = &s->bcs[b];
        if (B->at_point) {
            char ptr[48];
            snprintf(ptr, sizeof ptr, "/boundary/%d/point", b);
            long k = point_node(X, n, B->point, B->tolerance, ptr, probs);
            if (k >= 0)
                claim(s, b, (size_t)k, X, comp_of, reported, probs);
            continue;
        }
        for (size_t i = 0; i < n; i++) {
            if (on_edge(ctx, s, b, i) && vl_cond_in_range(s, B, X + 2 * i))
                claim(s, b, i, X, comp_of, reported, probs);
        }
    }
    size_t held = 0;
    for (size_t i = 0; i < n; i++)
        held += comp_of[3 * i] >= 0 || comp_of[3 * i + 1] >= 0 || comp_of[3 * i + 2] >= 0;
    return held;
}

void vl_cond_point_loads(const struct vl_scene *s, const double *X, size_t n, long *node_of,
                         struct vl_problems *probs)
{
    for (int l = 0; l < s->n_loads; l++) {
        node_of[l] = -1;
        const struct vl_load *L = &s->loads[l];
        if (L->type != VL_LOAD_POINT)
            continue;
        char ptr[48];
        snprintf(ptr, sizeof ptr, "/loads/%d/point", l);
        node_of[l] = point_node(X, n, L->point, L->tolerance, ptr, probs);
    }
}

int vl_cond_result(struct vl_problems *probs, struct vl_error *err)
{
    int rc = VL_OK;
    if (probs->oom)
        rc = VL_FAIL(err, VL_ENOMEM, "out of memory while resolving the boundary conditions");
    else if (probs->n > 0)
        rc = VL_FAIL(err, VL_ESPEC, "%s: %s", probs->items[0].pointer, probs->items[0].message);
    vl_problems_free(probs);
    return rc;
}

void vl_cond_problem(const struct vl_error *e, struct vl_problems *probs)
{
    const char *sep = strstr(e->msg, ": ");
    if (e->msg[0] != '/' || sep == NULL) {
        vl_problems_add(probs, "/boundary", "%s", e->msg);
        return;
    }
    char ptr[64];
    snprintf(ptr, sizeof ptr, "%.*s", (int)(sep - e->msg), e->msg);
    vl_problems_add(probs, ptr, "%s", sep + 2);
}

void vl_cond_check_points(const struct vl_scene *s, vl_cond_nearest_fn nearest, void *ctx,
                          struct vl_problems *probs)
{
    char ptr[48];
    double at[2];
    for (int b = 0; b < s->n_bcs; b++) {
        const struct vl_bc *B = &s->bcs[b];
        if (!B->at_point)
            continue;
        snprintf(ptr, sizeof ptr, "/boundary/%d/point", b);
        point_hit(B->point, B->tolerance, at, nearest(ctx, B->point, B->tolerance, at), ptr,
                  probs);
    }
    for (int l = 0; l < s->n_loads; l++) {
        const struct vl_load *L = &s->loads[l];
        if (L->type != VL_LOAD_POINT)
            continue;
        snprintf(ptr, sizeof ptr, "/loads/%d/point", l);
        point_hit(L->point, L->tolerance, at, nearest(ctx, L->point, L->tolerance, at), ptr,
                  probs);
    }
}
