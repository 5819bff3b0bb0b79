/* SPDX-License-Identifier: MIT */
/* test_grid_mesh.c: membrane grids on unstructured meshes and their nested levels
 * (velum/membrane.h, solver/membrane/grid_mesh.c): a hand-made mesh of a quadrilateral and two
 * triangles split into all-quadrilateral levels (areas kept exactly, nested nodes, bilinear
 * prolongation exact for affine fields, boundary segments with their group names and lengths,
 * triangles refused by the grid builder), bilinear cells that pass the patch test, and a disk
 * meshed by the real gmsh whose finer levels put their new rim nodes on the circle. */
#include "unit.h"
#include "velum/membrane.h"
#include "velum/scene.h"

#include <math.h>
#include <stdlib.h>

#define PI 3.14159265358979323846

/* The unit square: the quadrilateral [0, 0.5] x [0, 1] and two triangles on the right half;
 * the left side is group 0 ("left"), the other sides group 1 ("rest"). */
static void square(struct vl_mesh *m)
{
    static const double X[] = {0, 0, 0.5, 0, 1, 0, 1, 1, 0.5, 1, 0, 1};
    static const int32_t cells[] = {0, 1, 4, 5, 1, 2, 3, -1, 1, 3, 4, -1};
    static const int32_t edges[] = {5, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5};
    static const int32_t group[] = {0, 1, 1, 1, 1, 1};
    memset(m, 0, sizeof *m);
    m->n_nodes = 6;
    m->n_cells = 3;
    m->n_tri = 2;
    m->n_quad = 1;
    m->n_edges = 6;
    m->X = malloc(sizeof X);
    m->cells = malloc(sizeof cells);
    m->edges = malloc(sizeof edges);
    m->edge_group = malloc(sizeof group);
    memcpy(m->X, X, sizeof X);
    memcpy(m->cells, cells, sizeof cells);
    memcpy(m->edges, edges, sizeof edges);
    memcpy(m->edge_group, group, sizeof group);
    m->n_groups = 2;
    snprintf(m->group_name[0], VL_MESH_NAME_LEN, "left");
    snprintf(m->group_name[1], VL_MESH_NAME_LEN, "rest");
}

static double grid_area(const struct vl_mem_grid *g)
{
    double a = 0;
    for (size_t c = 0; c < g->n_cells; c++)
        a += g->cell_area[c];
    return a;
}

/* Total length of the boundary segments named `name` (index into names). */
static double named_length(const struct vl_mem_grid *g, int name)
{
    double len = 0;
    for (size_t s = 0; s < g->n_segs; s++) {
        const double *a = g->X + 2 * g->segs[2 * s], *b = g->X + 2 * g->segs[2 * s + 1];
        if (name < 0 || g->seg_name[s] == name)
            len += hypot(b[0] - a[0], b[1] - a[1]);
    }
    return len;
}

TEST(split_levels_nest_and_keep_names)
{
    struct vl_mesh base;
    struct vl_mem_levels lv;
    struct vl_error err = {0};
    square(&base);
    EXPECT(vl_mem_levels_build(&base, NULL, 2, &lv, &err) == VL_OK);
    EXPECT(lv.n == 3);
    /* level 0: the quad in four, each triangle in three */
    EXPECT(lv.mesh[0].n_cells == 10 && lv.mesh[0].n_tri == 0);
    EXPECT(lv.mesh[2].n_cells == 160);
    const char *names[] = {"rest", "left"};
    struct vl_mem_grid g[3];
    memset(g, 0, sizeof g);
    for (int l = 0; l < lv.n; l++) {
        EXPECT(vl_mem_grid_from_mesh(&lv.mesh[l], names, 2, &g[l], &err) == VL_OK);
        /* straight sides: the split keeps the area exactly (to rounding) */
        EXPECT_NEAR(grid_area(&g[l]), 1.0, 1e-14);
        EXPECT_NEAR(named_length(&g[l], 1), 1.0, 1e-14);
        EXPECT_NEAR(named_length(&g[l], 0), 3.0, 1e-14);
        EXPECT_NEAR(named_length(&g[l], -1), 4.0, 1e-14);
        EXPECT(g[l].n_segs == 12u << l);
    }
    /* nested: coarse nodes keep their number and place; affine fields prolong exactly */
    for (int l = 1; l < lv.n; l++) {
        const struct vl_mesh *c = &lv.mesh[l - 1], *f = &lv.mesh[l];
        for (size_t i = 0; i < c->n_nodes; i++)
            EXPECT(f->X[2 * i] == c->X[2 * i] && f->X[2 * i + 1] == c->X[2 * i + 1]);
        size_t nf = f->n_nodes;
        int32_t *idx = malloc(4 * nf * sizeof *idx);
        double *w = malloc(4 * nf * sizeof *w);
        vl_mem_levels_prolong_weights(&lv, l, &g[l], &g[l - 1], idx, w);
        double worst = 0;
        for (size_t i = 0; i < nf; i++) {
            double u = 0, sum = 0;
            for (int k = 0; k < 4; k++) {
                const double *Xc = c->X + 2 * idx[4 * i + (size_t)k];
                u += w[4 * i + (size_t)k] * (0.3 + 2 * Xc[0] - 5 * Xc[1]);
                sum += w[4 * i + (size_t)k];
                EXPECT(w[4 * i + (size_t)k] > -1e-12 && w[4 * i + (size_t)k] < 1 + 1e-12);
            }
            worst = fmax(worst, fabs(u - (0.3 + 2 * f->X[2 * i] - 5 * f->X[2 * i + 1])));
            EXPECT_NEAR(sum, 1.0, 1e-13);
        }
        EXPECT(worst < 1e-13);
        free(idx);
        free(w);
    }
    for (int l = 0; l < lv.n; l++)
        vl_mem_grid_free(&g[l]);
    /* the grid builder takes quadrilaterals only */
    struct vl_mem_grid bad;
    EXPECT(vl_mem_grid_from_mesh(&base, NULL, 0, &bad, &err) == VL_EINTERNAL);
    vl_mem_levels_free(&lv);
    vl_mesh_free(&base);
}

TEST(gmsh_disk_levels_put_rim_nodes_on_the_circle)
{
    static const char text[] =
        "{\"model\": \"membrane\", \"material\": {\"law\": \"neo_hookean\", \"shear_modulus\": "
        "1e5, \"thickness\": 1e-3}, \"geometry\": {\"shape\": \"region\", \"size\": 0.05, "
        "\"outline\": [{\"name\": \"rim\", \"type\": \"arc\", \"center\": [0, 0], \"to\": [1, "
        "0]}]}}";
    struct vl_scene *s = NULL;
    struct vl_problems p;
    struct vl_error err = {0};
    vl_problems_init(&p);
    EXPECT(vl_scene_parse(text, strlen(text), &s, &p, &err) == VL_OK);
    vl_problems_free(&p);
    if (s == NULL)
        return;
    struct vl_mem_levels lv;
    EXPECT(vl_mem_levels_region(&s->geom.region, 0.05, 60, NULL, &lv, &err) == VL_OK);
    EXPECT(lv.n >= 3);
    EXPECT(lv.gmsh_seconds > 0 && lv.msh_bytes > 0);
    const char *names[] = {"rim"};
    double deficit_prev = INFINITY;
    for (int l = 0; l < lv.n; l++) {
        struct vl_mem_grid g;
        EXPECT(vl_mem_grid_from_mesh(&lv.mesh[l], names, 1, &g, &err) == VL_OK);
        for (size_t k = 0; k < g.n_segs; k++) {
            const double *X = g.X + 2 * g.segs[2 * k];
            EXPECT(g.seg_name[k] == 0);
            EXPECT_NEAR(hypot(X[0], X[1]), 1.0, 1e-12);
        }
        /* the inscribed polygon's deficit (2 pi / n)^2 / 6 of pi falls fourfold per level */
        double deficit = PI - grid_area(&g);
        EXPECT(deficit > 0 && deficit < deficit_prev / 3.5);
        deficit_prev = deficit;
        if (l == lv.n - 1) /* the finest cells are about the size asked for */
            EXPECT(g.n_cells > 0.5 * PI / (0.05 * 0.05) && g.n_cells < 2.0 * PI / (0.05 * 0.05));
        vl_mem_grid_free(&g);
    }
    vl_mem_levels_free(&lv);
    vl_scene_free(s);
}

/* The cells of a mesh grid are bilinear with the four-point rule (vl_mem_grid_bilinear), also on
 * the kites and trapezoids the triangles' splits leave: an affine motion gives its F at every
 * point, the points' weights are the shape functions at qp_X, the areas are the cells', and
 * sum_q A_q g_kq vanishes at every interior node (a homogeneous stress leaves no force). */
TEST(mesh_cells_are_bilinear_and_pass_the_patch_test)
{
    struct vl_mesh base;
    struct vl_mem_levels lv;
    struct vl_error err = {0};
    square(&base);
    EXPECT(vl_mem_levels_build(&base, NULL, 1, &lv, &err) == VL_OK);
    struct vl_mem_grid g;
    EXPECT(vl_mem_grid_from_mesh(&lv.mesh[1], NULL, 0, &g, &err) == VL_OK);
    EXPECT(g.bilinear == 1);
    const double M[3][2] = {{1.1, 0.3}, {-0.2, 0.9}, {0.05, -0.4}}, b[3] = {0.7, -0.1, 0.2};
    double *x = malloc(3 * g.n_nodes * sizeof *x), *sum = calloc(2 * g.n_nodes, sizeof *sum);
    for (size_t i = 0; i < g.n_nodes; i++) {
        for (int d = 0; d < 3; d++)
            x[3 * i + (size_t)d] = M[d][0] * g.X[2 * i] + M[d][1] * g.X[2 * i + 1] + b[d];
    }
    double worst_F = 0, worst_X = 0, worst_A = 0, worst_sum = 0;
    for (size_t c = 0; c < g.n_cells; c++) {
        double area = 0;
        for (int q = 0; q < VL_MEM_QP; q++) {
            size_t iq = c * VL_MEM_QP + (size_t)q;
            double f1[3], f2[3], N[4], X[2] = {0, 0};
            vl_mem_qp_F(&g, c, q, x, f1, f2);
            for (int d = 0; d < 3; d++)
                worst_F = fmax(worst_F, fmax(fabs(f1[d] - M[d][0]), fabs(f2[d] - M[d][1])));
            vl_mem_grid_qp_shape(q, N);
            for (int k = 0; k < 4; k++) {
                int32_t n = g.cells[4 * c + (size_t)k];
                X[0] += N[k] * g.X[2 * n];
                X[1] += N[k] * g.X[2 * n + 1];
                sum[2 * n] += g.qp_area[iq] * g.grad[iq * 8 + 2 * (size_t)k];
                sum[2 * n + 1] += g.qp_area[iq] * g.grad[iq * 8 + 2 * (size_t)k + 1];
            }
            worst_X = fmax(worst_X, hypot(X[0] - g.qp_X[2 * iq], X[1] - g.qp_X[2 * iq + 1]));
            area += g.qp_area[iq];
        }
        worst_A = fmax(worst_A, fabs(area - g.cell_area[c]));
    }
    for (size_t i = 0; i < g.n_nodes; i++) {
        if (g.edge_mask[i] == 0)
            worst_sum = fmax(worst_sum, hypot(sum[2 * i], sum[2 * i + 1]));
    }
    EXPECT(worst_F < 1e-13);
    EXPECT(worst_X < 1e-15);
    EXPECT(worst_A < 1e-15);
    EXPECT(worst_sum < 1e-15);
    EXPECT_NEAR(grid_area(&g), 1.0, 1e-14);
    free(x);
    free(sum);
    vl_mem_grid_free(&g);
    vl_mem_levels_free(&lv);
    vl_mesh_free(&base);
}

int main(void)
{
    RUN(split_levels_nest_and_keep_names);
    RUN(mesh_cells_are_bilinear_and_pass_the_patch_test);
    RUN(gmsh_disk_levels_put_rim_nodes_on_the_circle);
    UNIT_END();
}
