/* SPDX-License-Identifier: MIT */
/* test_membrane.c: the membrane discretisation (physics.md 3.1): forces are the exact gradient of
 * the discrete energy, the patch test, rigid motions, no checkerboard (hourglass) mode, and the
 * pressure and grid geometry. */
#include <stdlib.h>

#include "unit.h"
#include "velum/membrane.h"

static struct vl_mem_material nh_material(void)
{
    struct vl_mem_material m;
    memset(&m, 0, sizeof m);
    m.law = VL_LAW_NEO_HOOKEAN;
    m.wrinkling = 1;
    m.n_layers = 1;
    m.layers[0].law = VL_LAW_NEO_HOOKEAN;
    m.layers[0].shear_modulus = 1e5;
    m.layers[0].thickness = 1e-3;
    m.layers[0].density = 1000;
    m.layers[0].reference_temperature = 293.15;
    return m;
}

static struct vl_geometry geometry(enum vl_shape shape, int n1, int n2)
{
    struct vl_geometry g;
    memset(&g, 0, sizeof g);
    g.shape = shape;
    g.width = 1.0;
    g.height = 0.6;
    g.radius = 0.5;
    g.inner_radius = 0.2;
    g.outer_radius = 0.7;
    g.cells[0] = n1;
    g.cells[1] = n2;
    return g;
}

/* deterministic pseudo-random numbers in [-1, 1] */
static double rnd(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (double)(*s >> 8) / (double)(1u << 24) * 2 - 1;
}

static double energy(const struct vl_mem_grid *g, const struct vl_mat_plan *p, const double *th,
                     const double *x, double *f)
{
    memset(f, 0, sizeof(double) * 3 * g->n_nodes);
    return vl_mem_internal_forces(g, p, th, x, f, NULL, NULL, NULL, NULL);
}

/* The largest difference between the forces f (at x) and central differences of the energy
 * (step 1e-6) over every stride-th coordinate; *scale: the largest |f_k| among them. f2 is
 * scratch; x comes back unchanged. */
static double fd_gradient_error(const struct vl_mem_grid *g, const struct vl_mat_plan *p,
                                const double *th, double *x, const double *f, double *f2,
                                size_t stride, double *scale)
{
    double worst = 0;
    *scale = 0;
    for (size_t k = 0; k < 3 * g->n_nodes; k += stride) {
        double h = 1e-6, keep = x[k];
        x[k] = keep + h;
        double ep = energy(g, p, th, x, f2);
        x[k] = keep - h;
        double em = energy(g, p, th, x, f2);
        x[k] = keep;
        worst = fmax(worst, fabs(-(ep - em) / (2 * h) - f[k]));
        *scale = fmax(*scale, fabs(f[k]));
    }
    return worst;
}

/* The largest |f_i|_1 over the edge nodes (fbnd) and over the interior nodes (fint). */
static void edge_interior_forces(const struct vl_mem_grid *g, const double *f, double *fbnd,
                                 double *fint)
{
    *fbnd = *fint = 0;
    for (size_t i = 0; i < g->n_nodes; i++) {
        double a = fabs(f[3 * i]) + fabs(f[3 * i + 1]) + fabs(f[3 * i + 2]);
        if (g->edge_mask[i])
            *fbnd = fmax(*fbnd, a);
        else
            *fint = fmax(*fint, a);
    }
}

/* f = -dPi/dx, checked by central differences at a random taut state, on every shape. */
TEST(force_is_energy_gradient)
{
    enum vl_shape shapes[3] = {VL_SHAPE_RECTANGLE, VL_SHAPE_DISK, VL_SHAPE_ANNULUS};
    for (int s = 0; s < 3; s++) {
        struct vl_geometry geo = geometry(shapes[s], 3, 8);
        struct vl_mem_grid g;
        struct vl_mat_plan plan;
        struct vl_mem_material m = nh_material();
        m.wrinkling = 0; /* smooth energy everywhere, so central differences are exact to O(h^2) */
        EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
        EXPECT(vl_mat_plan_init(&plan, &m, NULL) == VL_OK);
        size_t n3 = 3 * g.n_nodes;
        double *x = calloc(n3, sizeof *x), *f = calloc(n3, sizeof *f), *f2 = calloc(n3, sizeof *f2);
        double *th = calloc(g.n_cells * VL_MEM_QP, sizeof *th);
        for (size_t q = 0; q < g.n_cells * VL_MEM_QP; q++)
            th[q] = 293.15;
        unsigned seed = 7;
        for (size_t i = 0; i < g.n_nodes; i++) {
            x[3 * i] = 1.3 * g.X[2 * i] + 0.01 * rnd(&seed);
            x[3 * i + 1] = 1.2 * g.X[2 * i + 1] + 0.01 * rnd(&seed);
            x[3 * i + 2] = 0.02 * rnd(&seed);
        }
        energy(&g, &plan, th, x, f);
        double scale, worst = fd_gradient_error(&g, &plan, th, x, f, f2, 5, &scale);
        EXPECT(worst <= 1e-6 * scale);
        free(x);
        free(f);
        free(f2);
        free(th);
        vl_mem_grid_free(&g);
    }
}

/* Patch test (B12): an affine deformation gives zero force at every interior node, and a rigid
 * rotation of the unstressed sheet gives zero force everywhere. */
TEST(patch_and_rigid_rotation)
{
    enum vl_shape shapes[3] = {VL_SHAPE_RECTANGLE, VL_SHAPE_DISK, VL_SHAPE_ANNULUS};
    for (int s = 0; s < 3; s++) {
        struct vl_geometry geo = geometry(shapes[s], 4, 12);
        struct vl_mem_grid g;
        struct vl_mat_plan plan;
        struct vl_mem_material m = nh_material();
        EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
        EXPECT(vl_mat_plan_init(&plan, &m, NULL) == VL_OK);
        size_t n3 = 3 * g.n_nodes;
        double *x = calloc(n3, sizeof *x), *f = calloc(n3, sizeof *f);
        double *th = calloc(g.n_cells * VL_MEM_QP, sizeof *th);
        for (size_t q = 0; q < g.n_cells * VL_MEM_QP; q++)
            th[q] = 293.15;
        /* F = [[1.4, 0.3], [0.1, 1.2], [0.2, -0.1]]: a taut affine state in 3-D */
        for (size_t i = 0; i < g.n_nodes; i++) {
            double X = g.X[2 * i], Y = g.X[2 * i + 1];
            x[3 * i] = 1.4 * X + 0.3 * Y;
            x[3 * i + 1] = 0.1 * X + 1.2 * Y;
            x[3 * i + 2] = 0.2 * X - 0.1 * Y;
        }
        energy(&g, &plan, th, x, f);
        double fint, fbnd;
        edge_interior_forces(&g, f, &fbnd, &fint);
        EXPECT(fbnd > 0);
        EXPECT(fint <= 1e-12 * fbnd);
        /* rigid rotation: 0.7 rad about z then 0.4 rad about x */
        double c1 = cos(0.7), s1 = sin(0.7), c2 = cos(0.4), s2 = sin(0.4);
        for (size_t i = 0; i < g.n_nodes; i++) {
            double X = g.X[2 * i], Y = g.X[2 * i + 1];
            double a = c1 * X - s1 * Y, b = s1 * X + c1 * Y;
            x[3 * i] = a;
            x[3 * i + 1] = c2 * b;
            x[3 * i + 2] = s2 * b;
        }
        double e = energy(&g, &plan, th, x, f);
        double fmaxv = 0;
        for (size_t k = 0; k < n3; k++)
            fmaxv = fmax(fmaxv, fabs(f[k]));
        EXPECT(fabs(e) <= 1e-12 * 1e5 * 1e-3);
        EXPECT(fmaxv <= 1e-9 * fbnd);
        free(x);
        free(f);
        free(th);
        vl_mem_grid_free(&g);
    }
}

/* The checkerboard x_ij = X_ij + eps (-1)^(i+j) e1 leaves one-point (cell-average) F at the
 * identity, so a one-point scheme stores no energy in it; the crossed sub-triangles must resist
 * it with energy of the order mu h (eps / dx)^2 per area, and the force must oppose it. */
TEST(no_hourglass_mode)
{
    struct vl_geometry geo = geometry(VL_SHAPE_RECTANGLE, 10, 6);
    struct vl_mem_grid g;
    struct vl_mat_plan plan;
    struct vl_mem_material m = nh_material();
    m.wrinkling = 0;
    EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
    EXPECT(vl_mat_plan_init(&plan, &m, NULL) == VL_OK);
    size_t n3 = 3 * g.n_nodes;
    double *x = calloc(n3, sizeof *x), *f = calloc(n3, sizeof *f);
    double *th = calloc(g.n_cells * VL_MEM_QP, sizeof *th);
    for (size_t q = 0; q < g.n_cells * VL_MEM_QP; q++)
        th[q] = 293.15;
    double dx = geo.width / geo.cells[0], eps = 1e-4 * dx;
    for (int j = 0; j <= geo.cells[1]; j++) {
        for (int i = 0; i <= geo.cells[0]; i++) {
            size_t k = (size_t)j * (size_t)(geo.cells[0] + 1) + (size_t)i;
            x[3 * k] = g.X[2 * k] + (((i + j) & 1) ? eps : -eps);
            x[3 * k + 1] = g.X[2 * k + 1];
        }
    }
    /* one-point F is exactly the identity in every cell */
    double dev = 0;
    for (size_t c = 0; c < g.n_cells; c++) {
        double f1[3], f2[3];
        vl_mem_cell_F(&g, c, x, f1, f2);
        dev = fmax(dev, fabs(f1[0] - 1) + fabs(f1[1]) + fabs(f2[0]) + fabs(f2[1] - 1));
    }
    EXPECT(dev < 1e-12);
    double e = energy(&g, &plan, th, x, f);
    double area = geo.width * geo.height, mu_h = 1e5 * 1e-3;
    double scale = mu_h * (eps / dx) * (eps / dx) * area;
    EXPECT(e > 0.1 * scale);
    double work = 0;
    for (size_t k = 0; k < g.n_nodes; k++)
        work += f[3 * k] * (x[3 * k] - g.X[2 * k]);
    EXPECT(work < 0); /* restoring */
    free(x);
    free(f);
    free(th);
    vl_mem_grid_free(&g);
}

/* Grids: areas sum to the exact area (rectangle, annulus polygon, disk O-grid), every cell is
 * counterclockwise, edge masks and boundary segments are consistent. */
TEST(grid_geometry)
{
    struct vl_geometry geo = geometry(VL_SHAPE_RECTANGLE, 7, 5);
    struct vl_mem_grid g;
    EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
    double a = 0, na = 0;
    for (size_t c = 0; c < g.n_cells; c++)
        a += g.cell_area[c];
    for (size_t i = 0; i < g.n_nodes; i++)
        na += g.node_area[i];
    EXPECT_REL(a, 0.6, 1e-13);
    EXPECT_REL(na, 0.6, 1e-13);
    EXPECT(g.n_segs == 24);
    vl_mem_grid_free(&g);

    geo = geometry(VL_SHAPE_ANNULUS, 6, 48);
    EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
    a = 0;
    for (size_t c = 0; c < g.n_cells; c++)
        a += g.cell_area[c];
    double poly = 0.5 * 48 * sin(2 * M_PI / 48) * (0.7 * 0.7 - 0.2 * 0.2);
    EXPECT_REL(a, poly, 1e-12);
    vl_mem_grid_free(&g);

    geo = geometry(VL_SHAPE_DISK, 8, 64);
    EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
    a = 0;
    for (size_t c = 0; c < g.n_cells; c++) {
        a += g.cell_area[c];
        EXPECT(g.cell_area[c] > 0);
    }
    double disk_poly = 0.5 * 64 * sin(2 * M_PI / 64) * 0.25;
    EXPECT_REL(a, disk_poly, 1e-12);
    /* the outer edge: 64 segments whose outward normals point away from the centre */
    long outer = 0;
    for (size_t s = 0; s < g.n_segs; s++) {
        int32_t p = g.segs[2 * s], q = g.segs[2 * s + 1];
        double dx = g.X[2 * q] - g.X[2 * p], dy = g.X[2 * q + 1] - g.X[2 * p + 1];
        double mx = 0.5 * (g.X[2 * q] + g.X[2 * p]), my = 0.5 * (g.X[2 * q + 1] + g.X[2 * p + 1]);
        EXPECT(dy * mx - dx * my > 0);
        outer += g.seg_edge[s] == VL_EDGE_OUTER;
    }
    EXPECT(outer == 64);
    vl_mem_grid_free(&g);
}

/* A follower pressure on a flat sheet pushes along +z with total force p A. */
TEST(pressure_on_flat_sheet)
{
    struct vl_geometry geo = geometry(VL_SHAPE_DISK, 4, 16);
    struct vl_mem_grid g;
    EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
    size_t n3 = 3 * g.n_nodes;
    double *x = calloc(n3, sizeof *x), *f = calloc(n3, sizeof *f);
    double area = 0;
    for (size_t i = 0; i < g.n_nodes; i++) {
        x[3 * i] = g.X[2 * i];
        x[3 * i + 1] = g.X[2 * i + 1];
    }
    for (size_t c = 0; c < g.n_cells; c++)
        area += g.cell_area[c];
    vl_mem_pressure_forces(&g, 2.5, x, f);
    double fz = 0, fxy = 0;
    for (size_t i = 0; i < g.n_nodes; i++) {
        fz += f[3 * i + 2];
        fxy += fabs(f[3 * i]) + fabs(f[3 * i + 1]);
    }
    EXPECT_REL(fz, 2.5 * area, 1e-12);
    EXPECT(fxy < 1e-12);
    free(x);
    free(f);
    vl_mem_grid_free(&g);
}

/* Grid sequencing carries an affine displacement from the coarse grid to the fine one exactly,
 * on every shape (the arcs of disks and annuli included). */
TEST(prolongation_is_exact_for_affine_fields)
{
    struct vl_geometry fines[3] = {geometry(VL_SHAPE_RECTANGLE, 8, 6), geometry(VL_SHAPE_DISK, 4, 32),
                                   geometry(VL_SHAPE_ANNULUS, 4, 24)};
    for (int s = 0; s < 3; s++) {
        struct vl_geometry coarse = fines[s];
        EXPECT(vl_mem_grid_can_coarsen(&fines[s]));
        coarse.cells[0] /= 2;
        coarse.cells[1] /= 2;
        struct vl_mem_grid gf, gc;
        EXPECT(vl_mem_grid_build(&fines[s], &gf, NULL) == VL_OK);
        EXPECT(vl_mem_grid_build(&coarse, &gc, NULL) == VL_OK);
        double *uc = calloc(3 * gc.n_nodes, sizeof *uc), *uf = calloc(3 * gf.n_nodes, sizeof *uf);
        for (size_t i = 0; i < gc.n_nodes; i++) {
            double X = gc.X[2 * i], Y = gc.X[2 * i + 1];
            uc[3 * i] = 0.3 * X - 0.1 * Y + 0.01;
            uc[3 * i + 1] = 0.05 * X + 0.2 * Y;
            uc[3 * i + 2] = 0.4 * X + 0.7 * Y - 0.2;
        }
        vl_mem_grid_prolong(&fines[s], &gf, &gc, uc, uf);
        double worst = 0;
        for (size_t i = 0; i < gf.n_nodes; i++) {
            double X = gf.X[2 * i], Y = gf.X[2 * i + 1];
            worst = fmax(worst, fabs(uf[3 * i] - (0.3 * X - 0.1 * Y + 0.01)));
            worst = fmax(worst, fabs(uf[3 * i + 1] - (0.05 * X + 0.2 * Y)));
            worst = fmax(worst, fabs(uf[3 * i + 2] - (0.4 * X + 0.7 * Y - 0.2)));
        }
        EXPECT(worst < 1e-13);
        free(uc);
        free(uf);
        vl_mem_grid_free(&gf);
        vl_mem_grid_free(&gc);
    }
}

/* Curved prescribed edges (vl_mem_grid_arcs): the curved cells' quadrature takes the true area
 * (the disk's pi R^2, the annulus's pi (b^2 - a^2), where the polygon misses (2 pi / n)^2 / 6
 * of it; the degree-3 rule integrates det J exactly, to rounding); an affine motion x = M X + b
 * prescribed on the arcs gives F = M exactly at every point, curved cells included
 * (isoparametric: sum_k X_k (x) g_k + G = I), and the rule integrates grad N exactly, so
 * interior forces vanish (the patch test); and the force stays the exact gradient of the
 * energy with F0 != 0. */
TEST(curved_edges_true_geometry)
{
    /* the third case, an annulus of one ring, has cells with both edges curved */
    enum vl_shape shapes[3] = {VL_SHAPE_DISK, VL_SHAPE_ANNULUS, VL_SHAPE_ANNULUS};
    for (int s = 0; s < 3; s++) {
        struct vl_geometry geo = geometry(shapes[s], s == 2 ? 1 : 3, 12);
        struct vl_mem_grid g;
        struct vl_mat_plan plan;
        struct vl_mem_material m = nh_material();
        m.wrinkling = 0;
        EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
        EXPECT(vl_mat_plan_init(&plan, &m, NULL) == VL_OK);
        double poly = 0, area = 0;
        for (size_t q = 0; q < g.n_cells * VL_MEM_QP; q++)
            poly += g.qp_area[q];
        uint8_t *held = calloc(g.n_segs, 1);
        for (size_t k = 0; k < g.n_segs; k++)
            held[k] = 1;
        EXPECT(vl_mem_grid_arcs(&geo, held, &g, NULL) == VL_OK);
        EXPECT(g.n_arcs == g.n_segs);
        for (size_t q = 0; q < g.n_cells * VL_MEM_QP; q++)
            area += g.qp_area[q];
        double exact = s == 0 ? M_PI * geo.radius * geo.radius
                              : M_PI * (geo.outer_radius * geo.outer_radius -
                                        geo.inner_radius * geo.inner_radius);
        EXPECT(fabs(poly - exact) > 1e-3 * exact); /* the polygon's deficit is real ... */
        EXPECT(fabs(area - exact) <= 1e-13 * exact); /* ... and gone */
        /* x = M X + b everywhere, M prescribed on the arcs */
        const double M[6] = {1.3, 0.1, 0.2, 0.25, 1.1, -0.1}, b[3] = {0.05, -0.02, 0.3};
        for (size_t j = 0; j < g.n_arcs; j++)
            vl_mem_grid_arc_motion(&g, j, M);
        size_t n3 = 3 * g.n_nodes;
        double *x = calloc(n3, sizeof *x), *f = calloc(n3, sizeof *f), *f2 = calloc(n3, sizeof *f2);
        for (size_t i = 0; i < g.n_nodes; i++) {
            for (int d = 0; d < 3; d++)
                x[3 * i + (size_t)d] = M[d] * g.X[2 * i] + M[3 + d] * g.X[2 * i + 1] + b[d];
        }
        double worstF = 0;
        for (size_t c = 0; c < g.n_cells; c++) {
            for (int q = 0; q < VL_MEM_QP; q++) {
                double q1[3], q2[3];
                vl_mem_qp_F(&g, c, q, x, q1, q2);
                for (int d = 0; d < 3; d++)
                    worstF = fmax(worstF, fmax(fabs(q1[d] - M[d]), fabs(q2[d] - M[3 + d])));
            }
        }
        EXPECT(worstF <= 1e-13);
        energy(&g, &plan, NULL, x, f);
        double fint, fbnd;
        edge_interior_forces(&g, f, &fbnd, &fint);
        EXPECT(fbnd > 0);
        EXPECT(fint <= 1e-12 * fbnd);
        /* exact gradient at a perturbed state, with F0 != 0 on the arcs */
        unsigned seed = 11;
        for (size_t k = 0; k < n3; k++)
            x[k] += 0.01 * rnd(&seed);
        energy(&g, &plan, NULL, x, f);
        double scale, worst = fd_gradient_error(&g, &plan, NULL, x, f, f2, 3, &scale);
        EXPECT(worst <= 1e-6 * scale);
        free(held);
        free(x);
        free(f);
        free(f2);
        vl_mem_grid_free(&g);
    }
}

int main(void)
{
    RUN(force_is_energy_gradient);
    RUN(patch_and_rigid_rotation);
    RUN(no_hourglass_mode);
    RUN(grid_geometry);
    RUN(pressure_on_flat_sheet);
    RUN(prolongation_is_exact_for_affine_fields);
    RUN(curved_edges_true_geometry);
    UNIT_END();
}
