/* SPDX-License-Identifier: MIT */
/* test_thermal.c: unit tests of the conduction solver (solver/thermal/conduction.c): the affine
 * patch test on every grid shape (the crossed sub-triangles reproduce affine fields exactly),
 * nodal radiative equilibrium from a far start, the energy balance with flux edges, affine
 * exactness of the sub-triangle values and of the point interpolation, the grid at a spacing,
 * validation of ill-posed scenes, and a region's named segments on the grid of a mesh. */
#include <stdlib.h>
#include <string.h>

#include "unit.h"
#include "velum/membrane.h"
#include "velum/scene.h"
#include "velum/thermal.h"

#define PI 3.14159265358979323846

static struct vl_scene *parse(const char *json, size_t *n_problems)
{
    struct vl_scene *s = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    vl_scene_parse(json, strlen(json), &s, &probs, &err);
    if (n_problems != NULL)
        *n_problems = probs.n;
    for (size_t i = 0; i < probs.n && n_problems == NULL; i++)
        fprintf(stderr, "  problem %s: %s\n", probs.items[i].pointer, probs.items[i].message);
    vl_problems_free(&probs);
    return s;
}

/* An affine field T = 300 + 40 x - 25 y. */
static double affine(const double *X)
{
    return 300.0 + 40.0 * X[0] - 25.0 * X[1];
}

static void patch(const char *geometry)
{
    char json[1024];
    snprintf(json, sizeof json,
             "{\"model\":\"membrane\",\"geometry\":%s,"
             "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-4,\"conductivity\":1.0},"
             "\"temperature\":{\"type\":\"conduction\",\"tolerance\":1e-13,"
             "\"edges\":[{\"edge\":\"all\",\"type\":\"temperature\",\"value\":300}]}}",
             geometry);
    struct vl_scene *s = parse(json, NULL);
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_mem_grid g;
    struct vl_error err = {0};
    EXPECT(vl_mem_grid_build(&s->geom, &g, &err) == VL_OK);
    /* the whole boundary held at 300 K: the constant is the solution (K has constants in its
     * null space), at every node to round-off */
    double *T = calloc(g.n_nodes, sizeof *T);
    struct vl_thermal_info info;
    EXPECT(vl_thermal_solve_grid(s, &g, T, &info, &err) == VL_OK);
    for (size_t i = 0; i < g.n_nodes; i++)
        EXPECT_NEAR(T[i], 300.0, 1e-9);
    /* the sub-triangle values are the linear interpolant: exact for an affine field */
    double *Ta = malloc(g.n_nodes * sizeof *Ta);
    double *tq = malloc(g.n_cells * VL_MEM_QP * sizeof *tq);
    for (size_t i = 0; i < g.n_nodes; i++)
        Ta[i] = affine(g.X + 2 * i);
    vl_thermal_qp_values(&g, Ta, tq);
    for (size_t q = 0; q < g.n_cells * VL_MEM_QP; q++)
        EXPECT_NEAR(tq[q], affine(g.qp_X + 2 * q), 1e-10);
    free(Ta);
    free(tq);
    free(T);
    vl_mem_grid_free(&g);
    vl_scene_free(s);
}

TEST(uniform_dirichlet_and_affine_qp_values)
{
    patch("{\"shape\":\"rectangle\",\"width\":1.0,\"height\":0.5,\"cells\":[7,5]}");
    patch("{\"shape\":\"disk\",\"radius\":0.5,\"cells\":[3,12]}");
    patch("{\"shape\":\"annulus\",\"inner_radius\":0.1,\"outer_radius\":0.5,\"cells\":[4,16]}");
}

/* A linear profile between two fixed edges is exact on a non-square grid (the strip patch test
 * of the sub-triangle stiffness, including its boundary rows). */
TEST(strip_linear_profile_exact)
{
    const char *json =
        "{\"model\":\"membrane\",\"geometry\":{\"shape\":\"rectangle\",\"width\":2.0,\"height\":0.3,\"cells\":[11,3]},"
        "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-4,\"conductivity\":3.0},"
        "\"temperature\":{\"type\":\"conduction\",\"tolerance\":1e-13,\"edges\":["
        "{\"edge\":\"left\",\"type\":\"temperature\",\"value\":200},{\"edge\":\"right\",\"type\":\"temperature\",\"value\":500}]}}";
    struct vl_scene *s = parse(json, NULL);
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_mem_grid g;
    struct vl_error err = {0};
    EXPECT(vl_mem_grid_build(&s->geom, &g, &err) == VL_OK);
    double *T = calloc(g.n_nodes, sizeof *T);
    struct vl_thermal_info info;
    EXPECT(vl_thermal_solve_grid(s, &g, T, &info, &err) == VL_OK);
    for (size_t i = 0; i < g.n_nodes; i++)
        EXPECT_NEAR(T[i], 200.0 + 150.0 * g.X[2 * i], 1e-9);
    /* heat through the strip: kappa dT/dx H enters at the hot edge and leaves at the cold one */
    EXPECT_NEAR(info.edge_reaction, 0.0, 1e-15);
    EXPECT_REL(info.conductance, 3e-4, 1e-15);
    EXPECT(info.newton_iterations >= 1 && info.converged);
    free(T);
    vl_mem_grid_free(&g);
    vl_scene_free(s);
}

/* k = 0 with a source and sunlight: every node at (q / (sigma eps) + Ta^4)^(1/4), from a start
 * far above (an edge held at 2000 K). */
TEST(radiative_equilibrium_from_far_start)
{
    const char *json =
        "{\"model\":\"membrane\",\"geometry\":{\"shape\":\"disk\",\"radius\":0.4,\"cells\":[3,12]},"
        "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-4},"
        "\"temperature\":{\"type\":\"conduction\",\"source\":120,\"solar_flux\":1361,\"absorptivity\":0.2,"
        "\"emissivity_front\":0.3,\"emissivity_back\":0.7,\"ambient\":50,\"tolerance\":1e-12,"
        "\"edges\":[{\"edge\":\"outer\",\"type\":\"temperature\",\"value\":2000}]}}";
    struct vl_scene *s = parse(json, NULL);
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_mem_grid g;
    struct vl_error err = {0};
    EXPECT(vl_mem_grid_build(&s->geom, &g, &err) == VL_OK);
    double *T = calloc(g.n_nodes, sizeof *T);
    struct vl_thermal_info info;
    EXPECT(vl_thermal_solve_grid(s, &g, T, &info, &err) == VL_OK);
    double teq = pow((120.0 + 0.2 * 1361.0) / (VL_THERMAL_SIGMA * 1.0) + pow(50.0, 4), 0.25);
    size_t held = 0;
    for (size_t i = 0; i < g.n_nodes; i++) {
        if (g.edge_mask[i] & (1u << VL_EDGE_OUTER)) {
            EXPECT_NEAR(T[i], 2000.0, 0.0);
            held++;
        } else {
            EXPECT_REL(T[i], teq, 1e-11);
        }
    }
    EXPECT(held == 12);
    EXPECT(info.newton_iterations >= 5);
    EXPECT(info.balance < 1e-9);
    free(T);
    vl_mem_grid_free(&g);
    vl_scene_free(s);
}

/* Flux edges and radiation on an annulus: the energy balance absorbed + edge inflow = emitted. */
TEST(energy_balance_with_flux_edges)
{
    const char *json =
        "{\"model\":\"membrane\",\"geometry\":{\"shape\":\"annulus\",\"inner_radius\":0.05,\"outer_radius\":0.3,\"cells\":[6,24]},"
        "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-3,\"conductivity\":50},"
        "\"temperature\":{\"type\":\"conduction\",\"emissivity_front\":0.8,\"emissivity_back\":0.8,\"tolerance\":1e-12,"
        "\"edges\":[{\"edge\":\"inner\",\"type\":\"flux\",\"value\":300}]}}";
    struct vl_scene *s = parse(json, NULL);
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_mem_grid g;
    struct vl_error err = {0};
    EXPECT(vl_mem_grid_build(&s->geom, &g, &err) == VL_OK);
    double *T = calloc(g.n_nodes, sizeof *T);
    struct vl_thermal_info info;
    EXPECT(vl_thermal_solve_grid(s, &g, T, &info, &err) == VL_OK);
    /* the inner edge is a 24-gon inscribed in the circle: its perimeter times the flux */
    double perim = 24 * 2 * 0.05 * sin(PI / 24);
    EXPECT_REL(info.edge_flux, 300.0 * perim, 1e-12);
    EXPECT_REL(info.emitted, info.edge_flux, 1e-9);
    EXPECT(info.t_max > info.t_min); /* hot at the heated inner edge */
    for (size_t i = 0; i < g.n_nodes; i++) {
        double r = hypot(g.X[2 * i], g.X[2 * i + 1]);
        if (fabs(r - 0.05) < 1e-12)
            EXPECT_NEAR(T[i], info.t_max, 1e-9 * info.t_max); /* axisymmetric */
    }
    free(T);
    vl_mem_grid_free(&g);
    vl_scene_free(s);
}

/* Point interpolation: exact for affine nodal values inside the grid; points outside the
 * polygonal grid (between a chord and the circle) stay within the nodal range. */
TEST(interpolation_affine_and_bounded)
{
    struct vl_geometry geo;
    memset(&geo, 0, sizeof geo);
    geo.shape = VL_SHAPE_ANNULUS;
    geo.inner_radius = 0.1;
    geo.outer_radius = 0.5;
    geo.cells[0] = 5;
    geo.cells[1] = 20;
    struct vl_mem_grid g;
    struct vl_error err = {0};
    EXPECT(vl_mem_grid_build(&geo, &g, &err) == VL_OK);
    double *Tg = malloc(g.n_nodes * sizeof *Tg);
    double lo = 1e300, hi = -1e300;
    for (size_t i = 0; i < g.n_nodes; i++) {
        Tg[i] = affine(g.X + 2 * i);
        lo = fmin(lo, Tg[i]);
        hi = fmax(hi, Tg[i]);
    }
    enum { NP = 400 };
    double X[2 * NP], T[NP];
    for (int k = 0; k < NP; k++) {
        double r = 0.1 + 0.4 * ((k * 37) % 101) / 100.0, a = 2 * PI * ((k * 53) % 97) / 97.0;
        X[2 * k] = r * cos(a);
        X[2 * k + 1] = r * sin(a);
    }
    EXPECT(vl_thermal_interpolate(&g, Tg, X, NP, T, &err) == VL_OK);
    double cmid = cos(PI / 20); /* chord midpoints of the 20-gon sit at r cos(pi/20) */
    for (int k = 0; k < NP; k++) {
        double r = hypot(X[2 * k], X[2 * k + 1]);
        EXPECT(T[k] >= lo - 1e-9 && T[k] <= hi + 1e-9);
        if (r > 0.1 / cmid + 1e-9 && r < 0.5 * cmid - 1e-9)
            EXPECT_NEAR(T[k], affine(X + 2 * k), 1e-9);
    }
    free(Tg);
    vl_mem_grid_free(&g);
}

/* Grids at a spacing: about one cell per spacing, and the node cap is honoured. */
TEST(grid_cells_at_spacing)
{
    struct vl_geometry geo;
    memset(&geo, 0, sizeof geo);
    int c[2];
    geo.shape = VL_SHAPE_RECTANGLE;
    geo.width = 0.02;
    geo.height = 0.01;
    vl_thermal_grid_cells(&geo, 0.0005, 1L << 22, c);
    EXPECT(c[0] == 40 && c[1] == 20);
    vl_thermal_grid_cells(&geo, 0.0005, 200, c);
    EXPECT((c[0] + 1) * (c[1] + 1) <= 200 && c[0] >= 8);
    geo.shape = VL_SHAPE_DISK;
    geo.radius = 0.01;
    vl_thermal_grid_cells(&geo, 0.001, 1L << 22, c);
    EXPECT(c[1] == 64 && c[0] == 2); /* 4 ceil(pi R / 2h) around: 2 pi R / h = 62.8; (2R/h - m)/2 rings */
    geo.shape = VL_SHAPE_ANNULUS;
    geo.inner_radius = 0.1;
    geo.outer_radius = 0.5;
    vl_thermal_grid_cells(&geo, 0.01, 1L << 22, c);
    EXPECT(c[0] == 40 && c[1] >= 188 && c[1] <= 189);
}

TEST(validation_of_ill_posed_scenes)
{
    size_t n = 0;
    struct vl_scene *s = parse(
        "{\"model\":\"membrane\",\"geometry\":{\"shape\":\"rectangle\",\"width\":1,\"height\":1,\"cells\":[4,4]},"
        "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-4,\"conductivity\":1},"
        "\"temperature\":{\"type\":\"conduction\",\"source\":5}}", &n);
    EXPECT(s == NULL && n == 1); /* insulated, no radiation: no steady state */
    s = parse(
        "{\"model\":\"membrane\",\"geometry\":{\"shape\":\"disk\",\"radius\":1,\"cells\":[2,8]},"
        "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-4},"
        "\"temperature\":{\"type\":\"conduction\",\"emissivity_back\":0.5,"
        "\"edges\":[{\"edge\":\"left\",\"type\":\"temperature\",\"value\":300}]}}", &n);
    EXPECT(s == NULL && n == 1); /* left is not a disk's edge */
    s = parse(
        "{\"model\":\"membrane\",\"geometry\":{\"shape\":\"disk\",\"radius\":1,\"cells\":[2,8]},"
        "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-4},"
        "\"temperature\":{\"type\":\"conduction\",\"emissivity_back\":0.5,\"solar_flux\":1361,\"absorptivity\":0.1}}", &n);
    EXPECT(s != NULL && n == 0);
    vl_scene_free(s);
}

/* A region's named segments on the grid of a hand-made mesh (3 x 1 unit quadrilaterals, the
 * boundary lines in groups named as the region's segments): left held at 200 K with right at
 * 500 K, then right a flux of 0.6 W/m; both profiles are affine, so exact to round-off, and the
 * top and bottom (insulated) keep their free nodes. */
static void region_strip(const char *right, double (*exact)(double))
{
    char json[1400];
    snprintf(json, sizeof json,
             "{\"model\":\"membrane\",\"geometry\":{\"shape\":\"region\",\"size\":1.0,\"outline\":["
             "{\"name\":\"bottom\",\"to\":[3,0]},{\"name\":\"right\",\"to\":[3,1]},"
             "{\"name\":\"top\",\"to\":[0,1]},{\"name\":\"left\",\"to\":[0,0]}]},"
             "\"material\":{\"law\":\"neo_hookean\",\"shear_modulus\":1e5,\"thickness\":1e-3,\"conductivity\":2.0},"
             "\"temperature\":{\"type\":\"conduction\",\"tolerance\":1e-13,\"edges\":["
             "{\"edge\":\"left\",\"type\":\"temperature\",\"value\":200},%s]}}", right);
    struct vl_scene *s = parse(json, NULL);
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    EXPECT(s->temp.edges[0].segment == 4 && s->temp.edges[1].segment == 2);
    struct vl_mesh m;
    memset(&m, 0, sizeof m);
    m.n_nodes = 8;
    m.n_cells = m.n_quad = 3;
    m.n_edges = 8;
    m.n_groups = 4;
    m.X = malloc(16 * sizeof *m.X);
    m.cells = malloc(12 * sizeof *m.cells);
    m.edges = malloc(16 * sizeof *m.edges);
    m.edge_group = malloc(8 * sizeof *m.edge_group);
    EXPECT(m.X && m.cells && m.edges && m.edge_group);
    for (int i = 0; i < 4 && m.X && m.cells; i++) { /* nodes i (y = 0) and 4 + i (y = 1) */
        m.X[2 * i] = m.X[2 * (4 + i)] = i;
        m.X[2 * i + 1] = 0.0;
        m.X[2 * (4 + i) + 1] = 1.0;
        if (i < 3) {
            const int32_t c[4] = {i, i + 1, 5 + i, 4 + i};
            memcpy(m.cells + 4 * i, c, sizeof c);
        }
    }
    /* groups: 0 bottom, 1 right, 2 top, 3 left (the region's segment order) */
    const int32_t lines[16] = {0, 1, 1, 2, 2, 3, 3, 7, 7, 6, 6, 5, 5, 4, 4, 0};
    const int32_t group[8] = {0, 0, 0, 1, 2, 2, 2, 3};
    for (int k = 0; k < 4; k++)
        snprintf(m.group_name[k], sizeof m.group_name[k], "%s", s->geom.region.seg[k].name);
    if (m.edges && m.edge_group) {
        memcpy(m.edges, lines, sizeof lines);
        memcpy(m.edge_group, group, sizeof group);
    }
    const char *names[4];
    for (int k = 0; k < 4; k++)
        names[k] = s->geom.region.seg[k].name;
    struct vl_mem_grid g;
    struct vl_error err = {0};
    EXPECT(vl_mem_grid_from_mesh(&m, names, 4, &g, &err) == VL_OK);
    double *T = calloc(g.n_nodes, sizeof *T);
    struct vl_thermal_info info;
    EXPECT(T != NULL && vl_thermal_solve_grid(s, &g, T, &info, &err) == VL_OK);
    for (size_t i = 0; T != NULL && i < g.n_nodes; i++)
        EXPECT_NEAR(T[i], exact(g.X[2 * i]), 1e-9);
    EXPECT(info.converged);
    free(T);
    vl_mem_grid_free(&g);
    vl_mesh_free(&m);
    vl_scene_free(s);
}

static double fixed_profile(double x)
{
    return 200.0 + 100.0 * x;
}

static double flux_profile(double x)
{
    return 200.0 + 0.6 * x / 2e-3; /* q x / (k h) */
}

TEST(region_segments_on_a_mesh_grid)
{
    region_strip("{\"edge\":\"right\",\"type\":\"temperature\",\"value\":500}", fixed_profile);
    region_strip("{\"edge\":\"right\",\"type\":\"flux\",\"value\":0.6}", flux_profile);
}

int main(void)
{
    RUN(uniform_dirichlet_and_affine_qp_values);
    RUN(strip_linear_profile_exact);
    RUN(radiative_equilibrium_from_far_start);
    RUN(energy_balance_with_flux_edges);
    RUN(interpolation_affine_and_bounded);
    RUN(grid_cells_at_spacing);
    RUN(validation_of_ill_posed_scenes);
    RUN(region_segments_on_a_mesh_grid);
    UNIT_END();
}
