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

#include "grid_internal.h"
#include "mem_cond_validate.h"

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
    /* a region's grid comes from gmsh, which validation does not run, and a mesh's finest
     * level is not built here: their points and conflicts without them (mem_cond_validate.c) */
    if (probs->n == 0 && g->shape == VL_SHAPE_REGION)
        mem_validate_region_conditions(s, probs);
    if (probs->n == 0 && g->shape == VL_SHAPE_MESH && g->mesh != NULL)
        mem_validate_mesh_conditions(s, probs);
    if (probs->n == 0 && vl_cond_scene_partial(s) && g->shape != VL_SHAPE_REGION &&
        g->shape != VL_SHAPE_MESH)
        check_conditions(s, probs);
    if (s->output.frames > 1 && s->output.frames - 1 > 100 * s->solver.load_steps && s->output.frames > 200)
        vl_problems_add(probs, "/output/frames", "more frames than useful load points");
}
