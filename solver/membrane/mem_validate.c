/* SPDX-License-Identifier: MIT */
/* membrane/mem_validate.c: the membrane's own validation (beyond the schema and scene checks):
 * grid constraints, reachable tolerances and the memory the run will need. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "velum/conditions.h"

#include "velum/membrane.h"
#include "velum/mesh.h"
#include "velum/mesh_shape.h"
#include "velum/run.h"
#include "velum/sheet.h"

#include "grid_internal.h"

#define MEM_BYTES_LIMIT (16.0 * 1024 * 1024 * 1024) /* a single membrane job's working set */

/* Cells of a region's mesh at its size (quadrilaterals of about size^2), with the refinements'
 * bands: the area within distance + 4 sizes of each refined segment or point (where the size
 * grows back to the target) at the finer size. An estimate from above for the memory check. */
static double region_cells(const struct vl_region *r)
{
    double h = r->size;
    if (!(h > 0))
        return 0;
    double cells = 1.5 * vl_region_area(r) / (h * h);
    for (int i = 0; i < r->n_refine; i++) {
        const struct vl_refine *f = &r->refine[i];
        double d = f->distance + 4 * h;
        double band = f->segment >= 0 ? 2 * d * vl_segment_length(&r->seg[f->segment]) + M_PI * d * d
                                      : M_PI * d * d;
        if (f->size > 0)
            cells += 1.5 * band / (f->size * f->size);
    }
    return cells;
}

double vl_mem_bytes_estimate(const struct vl_geometry *g)
{
    double n1 = g->cells[0], n2 = g->cells[1];
    double nodes, cells;
    if (g->shape == VL_SHAPE_REGION) {
        /* the finer levels add a third to the finest; nodes about as many as cells */
        cells = region_cells(&g->region) * 4.0 / 3.0;
        nodes = cells;
    } else if (g->shape == VL_SHAPE_MESH) {
        /* an imported mesh split `splits` times (triangles into three quadrilaterals first);
         * the coarser levels add a third */
        const struct vl_mesh *m = g->mesh != NULL ? &g->mesh->m : NULL;
        cells = m != NULL ? ((double)m->n_quad + 3.0 * (double)m->n_tri) * pow(4.0, g->splits) : 0;
        cells *= 4.0 / 3.0;
        nodes = cells + (m != NULL ? (double)m->n_nodes : 0);
    } else if (g->shape == VL_SHAPE_RECTANGLE) {
        nodes = (n1 + 1) * (n2 + 1);
        cells = n1 * n2;
    } else if (g->shape == VL_SHAPE_ANNULUS) {
        nodes = (n1 + 1) * n2;
        cells = n1 * n2;
    } else {
        nodes = (n2 / 4 + 1) * (n2 / 4 + 1) + n1 * n2;
        cells = (n2 / 4) * (n2 / 4) + n1 * n2;
    }
    /* per node: X, x, v, r, rprev, snapshot, dead loads, displacement frame, mass, rows;
     * per cell: 4 sub-triangles x (8 gradients + area + centroid 2 + theta 2 + cache + k) */
    return nodes * 8.0 * (2 + 3 * 7 + 2) + cells * (16.0 + 8.0 * (1 + 4 * 16) + 40);
}

static int on_edge(void *ctx, const struct vl_scene *s, int b, size_t i)
{
    const struct vl_mem_grid *g = ctx;
    return (g->edge_mask[i] & (1u << s->bcs[b].edge)) != 0;
}

/* Partial conditions and point loads, resolved on the grid the run will build (mem_state.c
 * does the same): points that miss every node, components two conditions fight over. */
static void check_conditions(const struct vl_scene *s, struct vl_problems *probs)
{
    struct vl_mem_grid g;
    struct vl_error e = {0};
    if (vl_mem_grid_build(&s->geom, &g, &e) != VL_OK) {
        vl_problems_add(probs, "/geometry", "%s", e.msg);
        return;
    }
    int16_t *comp = vl_malloc_array(3 * g.n_nodes, sizeof *comp);
    long node[VL_MAX_LOADS];
    if (comp == NULL) {
        probs->oom = 1;
    } else {
        vl_cond_resolve(s, g.X, g.n_nodes, on_edge, &g, comp, probs);
        vl_cond_point_loads(s, g.X, g.n_nodes, node, probs);
    }
    free(comp);
    vl_mem_grid_free(&g);
}

/* A region's point conditions and point loads: each becomes a node of the mesh within its
 * tolerance (mem_levels.c embeds it, velum/mesh.h's vl_outline_place), so only a point outside
 * the sheet and farther than its tolerance from it can miss. */
static void check_region_points(const struct vl_scene *s, struct vl_problems *probs)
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

/* An imported mesh's point conditions and point loads against the nodes of its finest level,
 * as the run resolves them (mem_state.c). */
static void check_mesh_points(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_mesh *m = &s->geom.mesh->m;
    struct mesh_nearest N = {.m = m, .depth = s->geom.splits + (m->n_tri > 0)};
    vl_cond_check_points(s, mesh_nearest, &N, probs);
}

void vl_mem_validate(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_geometry *g = &s->geom;
    if (g->shape == VL_SHAPE_DISK && g->cells[1] % 4 != 0)
        vl_problems_add(probs, "/geometry/cells/1",
                        "a disk's cells around must be a multiple of 4 (its O-grid has a square core)");
    if (s->solver.tolerance < 1e-14)
        vl_problems_add(probs, "/solver/tolerance",
                        "%g is below what double precision can reach (1e-14)", s->solver.tolerance);
    double bytes = vl_mem_bytes_estimate(g);
    if (bytes > MEM_BYTES_LIMIT)
        vl_problems_add(probs, g->shape == VL_SHAPE_REGION ? "/geometry/size" : g->shape == VL_SHAPE_MESH ? "/geometry/splits" : "/geometry/cells", "needs about %.1f GiB of memory; the limit is %.0f GiB",
                        bytes / (1024.0 * 1024 * 1024), MEM_BYTES_LIMIT / (1024.0 * 1024 * 1024));
    /* a region's grid comes from gmsh, which validation does not run: its point conditions
     * and point loads are nodes of it unless they lie outside (checked here); what partial
     * conditions fight over is resolved when the run starts, with the same pointers */
    if (probs->n == 0 && g->shape == VL_SHAPE_REGION)
        check_region_points(s, probs);
    if (probs->n == 0 && g->shape == VL_SHAPE_MESH && g->mesh != NULL)
        check_mesh_points(s, probs);
    if (probs->n == 0 && vl_cond_scene_partial(s) && g->shape != VL_SHAPE_REGION &&
        g->shape != VL_SHAPE_MESH)
        check_conditions(s, probs);
    if (s->output.frames > 1 && s->output.frames - 1 > 100 * s->solver.load_steps && s->output.frames > 200)
        vl_problems_add(probs, "/output/frames", "more frames than useful load points");
}
