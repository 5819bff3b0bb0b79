/* SPDX-License-Identifier: MIT */
/* test_gmsh.c: the mesh layer with the real gmsh program (velum/mesh_gmsh.h) and the .msh 4.1
 * reader and checks (velum/mesh_msh.h): a square with a circular hole meshed in triangles (ASCII)
 * and recombined quadrangles (binary) read back with every segment's group on its true curve;
 * a refinement near the hole; an unrefined arc's segment count; gmsh's timeout, a missing
 * program and a failing one as clear errors; and hand-written files that are another version,
 * inverted, disconnected, or have a group inside the mesh. */
#include "unit.h"
#include "velum/mesh_gmsh.h"
#include "velum/mesh_msh.h"
#include "velum/scene.h"

#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#define PI 3.14159265358979323846
#define RH 0.004 /* hole radius */

static struct vl_scene *plate(void)
{
    static const char text[] =
        "{\"model\": \"peridynamic\", \"material\": {\"law\": \"bond_based\", \"young\": 1e9, "
        "\"density\": 1000, \"thickness\": 1e-3}, \"solver\": {\"end_time\": 1e-6}, "
        "\"geometry\": {\"shape\": \"region\", \"spacing\": 0.001, \"outline\": [{\"name\": "
        "\"b\", \"to\": [0.02, -0.02]}, {\"name\": \"r\", \"to\": [0.02, 0.02]}, {\"name\": "
        "\"t\", \"to\": [-0.02, 0.02]}, {\"name\": \"l\", \"to\": [-0.02, -0.02]}], \"holes\": "
        "[[{\"name\": \"h\", \"type\": \"arc\", \"center\": [0, 0], \"to\": [0.004, 0]}]]}}";
    struct vl_scene *s = NULL;
    struct vl_problems p;
    struct vl_error err = {0};
    vl_problems_init(&p);
    vl_scene_parse(text, strlen(text), &s, &p, &err);
    vl_problems_free(&p);
    return s;
}

static int group(const struct vl_mesh *m, const char *name)
{
    for (int g = 0; g < m->n_groups; g++) {
        if (strcmp(m->group_name[g], name) == 0)
            return g;
    }
    return -1;
}

static double mesh_area(const struct vl_mesh *m)
{
    double a = 0.0;
    for (size_t k = 0; k < m->n_cells; k++) {
        int nv = m->cells[4 * k + 3] < 0 ? 3 : 4;
        for (int q = 0; q < nv; q++) {
            const double *p0 = &m->X[2 * m->cells[4 * k + q]];
            const double *p1 = &m->X[2 * m->cells[4 * k + (q + 1) % nv]];
            a += 0.5 * (p0[0] * p1[1] - p1[0] * p0[1]);
        }
    }
    return a;
}

/* Area within pi h^2 / 4 of the region's (the hole's chords of length <= h cut at most a
 * sagitta h^2 / (8 R) off along its 2 pi R perimeter); the hole's nodes on its circle and the
 * bottom's on y = -0.02 to rounding (gmsh places boundary nodes on the true curve). */
static void expect_plate_mesh(const struct vl_mesh *m, const struct vl_scene *s, double h)
{
    EXPECT(m->n_cells > 0);
    EXPECT_NEAR(mesh_area(m), vl_geometry_area(&s->geom), PI * h * h / 4);
    int gh = group(m, "h"), gb = group(m, "b");
    EXPECT(gh >= 0 && gb >= 0 && group(m, "r") >= 0 && group(m, "t") >= 0 && group(m, "l") >= 0);
    size_t on_hole = 0;
    for (size_t e = 0; e < m->n_edges; e++) {
        for (int q = 0; q < 2; q++) {
            const double *x = &m->X[2 * m->edges[2 * e + q]];
            if (m->edge_group[e] == gh) {
                EXPECT_NEAR(hypot(x[0], x[1]), RH, 1e-9 * RH);
                on_hole++;
            }
            if (m->edge_group[e] == gb)
                EXPECT_NEAR(x[1], -0.02, 1e-12);
        }
    }
    EXPECT(on_hole >= 2 * (size_t)(2 * PI * RH / h)); /* the hole is resolved at size h */
}

static struct vl_gmsh_opts opts(const char *dir, double size)
{
    struct vl_gmsh_opts o = {.dir = dir, .size = size, .timeout = 60, .max_nodes = 1000000};
    return o;
}

TEST(triangles_ascii_and_quads_binary)
{
    char dir[] = "/tmp/velum-gmsh-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_scene *s = plate();
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_error err = {0};
    struct vl_mesh m;
    struct vl_gmsh_opts o = opts(dir, 0.002);
    int rc = vl_gmsh_mesh_region(&s->geom.region, &o, &m, &err);
    if (rc != VL_OK)
        fprintf(stderr, "gmsh: %s\n", err.msg);
    EXPECT(rc == VL_OK && m.n_tri > 0 && m.n_quad == 0);
    if (rc == VL_OK)
        expect_plate_mesh(&m, s, o.size);
    vl_mesh_free(&m);
    o.quads = 1;
    o.binary = 1;
    err = (struct vl_error){0};
    rc = vl_gmsh_mesh_region(&s->geom.region, &o, &m, &err);
    if (rc != VL_OK)
        fprintf(stderr, "gmsh: %s\n", err.msg);
    EXPECT(rc == VL_OK && m.n_quad > m.n_tri);
    if (rc == VL_OK)
        expect_plate_mesh(&m, s, o.size);
    vl_mesh_free(&m);
    /* a finer size near the hole: more nodes on it than the target size gives */
    s->geom.region.n_refine = 2;
    s->geom.region.refine[0] = (struct vl_refine){.segment = 4, .size = 0.0005, .distance = 0.001};
    s->geom.region.refine[1] = (struct vl_refine){.segment = -1, .point = {0.01, 0.01},
                                                  .size = 0.0005, .distance = 0.0};
    o.quads = 0;
    err = (struct vl_error){0};
    rc = vl_gmsh_mesh_region(&s->geom.region, &o, &m, &err);
    EXPECT(rc == VL_OK);
    if (rc == VL_OK) {
        int gh = group(&m, "h");
        size_t n = 0;
        for (size_t e = 0; e < m.n_edges; e++)
            n += m.edge_group[e] == gh;
        EXPECT(n >= (size_t)(0.9 * 2 * PI * RH / 0.0005));
        double near = HUGE_VAL; /* a node within one fine size of the refined point */
        for (size_t i = 0; i < m.n_nodes; i++)
            near = fmin(near, hypot(m.X[2 * i] - 0.01, m.X[2 * i + 1] - 0.01));
        EXPECT(near < 0.0005);
    } else {
        fprintf(stderr, "gmsh: %s\n", err.msg);
    }
    vl_mesh_free(&m);
    vl_scene_free(s);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    EXPECT(system(cmd) == 0);
}

/* The nodes of the mesh at x: how many lie within 1e-12 m. */
static int nodes_at(const struct vl_mesh *m, double x, double y)
{
    int n = 0;
    for (size_t i = 0; i < m->n_nodes; i++)
        n += hypot(m->X[2 * i] - x, m->X[2 * i + 1] - y) <= 1e-12;
    return n;
}

/* Points that must be nodes: refinement points at a corner, on a line and on the hole, and the
 * points of conditions (one inside, one just outside the boundary within its snap) are each one
 * node of the all-quadrilateral mesh, which passes the convexity check; a refinement centre in
 * the hole is no node. Before, a refinement point on the boundary was a second point at the
 * same place and made gmsh fail or leave a cell inverted. */
TEST(points_become_nodes)
{
    char dir[] = "/tmp/velum-gmsh-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_scene *s = plate();
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_region *R = &s->geom.region;
    R->n_refine = 4;
    R->refine[0] = (struct vl_refine){.segment = -1, .point = {0.02, 0.02}, .size = 0.0005};
    R->refine[1] = (struct vl_refine){.segment = -1, .point = {0.0, -0.02}, .size = 0.0005};
    R->refine[2] = (struct vl_refine){.segment = -1, .point = {0.0, RH}, .size = 0.0005};
    R->refine[3] = (struct vl_refine){.segment = -1, .point = {0.0, 0.001}, .size = 0.0005};
    R->n_points = 2;
    R->points[0][0] = 0.011;
    R->points[0][1] = -0.013;
    R->points[1][0] = -0.0201;
    R->points[1][1] = 0.005;
    R->point_snap[0] = R->point_snap[1] = 0.0002;
    struct vl_error err = {0};
    struct vl_mesh m;
    struct vl_gmsh_opts o = opts(dir, 0.004);
    o.quads = o.subdivide = 1;
    int rc = vl_gmsh_mesh_region(R, &o, &m, &err);
    if (rc != VL_OK)
        fprintf(stderr, "gmsh: %s\n", err.msg);
    EXPECT(rc == VL_OK && m.n_tri == 0);
    if (rc == VL_OK) {
        EXPECT(nodes_at(&m, 0.02, 0.02) == 1);
        EXPECT(nodes_at(&m, 0.0, -0.02) == 1);
        EXPECT(nodes_at(&m, 0.0, RH) == 1);
        EXPECT(nodes_at(&m, 0.011, -0.013) == 1);
        EXPECT(nodes_at(&m, -0.02, 0.005) == 1);
        EXPECT(nodes_at(&m, 0.0, 0.001) == 0);
        expect_plate_mesh(&m, s, o.size);
    }
    vl_mesh_free(&m);
    vl_scene_free(s);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    EXPECT(system(cmd) == 0);
}

/* A refinement point inside the sheet, clear of the hole and the edges, is the centre of a
 * uniform patch: in the all-quadrilateral mesh the 5 x 5 nodes of its 4 x 4 square cells (side
 * a quarter of the refinement's size) are there; one too near the hole (its patch would reach
 * within a size of it) is a plain node with no patch around it, and without quadrangles there
 * is no patch either. */
TEST(refinement_points_are_patch_centres)
{
    char dir[] = "/tmp/velum-gmsh-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_scene *s = plate();
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_region *R = &s->geom.region;
    const double f = 0.002, c = f / 4, near = RH + 0.0015;
    R->n_refine = 2;
    R->refine[0] = (struct vl_refine){.segment = -1, .point = {0.012, 0.0}, .size = f};
    R->refine[1] = (struct vl_refine){.segment = -1, .point = {-near, 0.0}, .size = f};
    struct vl_error err = {0};
    struct vl_mesh m;
    struct vl_gmsh_opts o = opts(dir, 0.004);
    for (int quads = 1; quads >= 0; quads--) {
        o.quads = o.subdivide = quads;
        err = (struct vl_error){0};
        int rc = vl_gmsh_mesh_region(R, &o, &m, &err);
        if (rc != VL_OK)
            fprintf(stderr, "gmsh: %s\n", err.msg);
        EXPECT(rc == VL_OK);
        if (rc != VL_OK)
            continue;
        int patch = 0;
        for (int i = -2; i <= 2; i++) {
            for (int j = -2; j <= 2; j++)
                patch += nodes_at(&m, 0.012 + i * c, j * c);
        }
        EXPECT(patch == (quads ? 25 : 1));
        EXPECT(nodes_at(&m, 0.012, 0.0) == 1 && nodes_at(&m, -near, 0.0) == 1);
        EXPECT(nodes_at(&m, -near + c, c) == 0);
        expect_plate_mesh(&m, s, o.size);
        vl_mesh_free(&m);
    }
    vl_scene_free(s);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    EXPECT(system(cmd) == 0);
}

/* An arc that no refinement reaches gets the nearest whole number of cells per piece (a quarter
 * turn of 4.1 sizes: 4, where gmsh alone gave 6), written as Transfinite Curve and kept by gmsh;
 * a refined arc keeps gmsh's own count (no Transfinite line). */
TEST(unrefined_arcs_get_the_nearest_count)
{
    char dir[] = "/tmp/velum-gmsh-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_scene *s = plate();
    EXPECT(s != NULL);
    if (s == NULL)
        return;
    struct vl_region *R = &s->geom.region;
    const double h = 0.5 * PI * RH / 4.1;
    struct vl_gmsh_opts o = opts(dir, h);
    o.quads = o.subdivide = 1;
    char *geo = vl_gmsh_geo(R, &o);
    EXPECT(geo != NULL && strstr(geo, "Transfinite Curve{5, 6, 7, 8} = 5;") != NULL);
    free(geo);
    struct vl_mesh m;
    struct vl_error err = {0};
    int rc = vl_gmsh_mesh_region(R, &o, &m, &err);
    EXPECT(rc == VL_OK);
    if (rc == VL_OK) {
        size_t on_hole = 0;
        for (size_t e = 0; e < m.n_edges; e++)
            on_hole += m.edge_group[e] == group(&m, "h");
        EXPECT(on_hole == 2 * 16); /* gmsh's subdivision halves each of the 16 */
        vl_mesh_free(&m);
    }
    R->n_refine = 1;
    R->refine[0] = (struct vl_refine){.segment = vl_region_segment(R, "h"), .size = h};
    geo = vl_gmsh_geo(R, &o);
    EXPECT(geo != NULL && strstr(geo, "Transfinite Curve") == NULL);
    free(geo);
    vl_scene_free(s);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    EXPECT(system(cmd) == 0);
}

TEST(gmsh_failures_are_errors)
{
    char dir[] = "/tmp/velum-gmsh-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_scene *s = plate();
    if (s == NULL)
        return;
    struct vl_error err = {0};
    struct vl_mesh m;
    /* some 10 million triangles: far beyond 0.3 s */
    struct vl_gmsh_opts o = opts(dir, 2e-5);
    o.timeout = 0.3;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int rc = vl_gmsh_mesh_region(&s->geom.region, &o, &m, &err);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    EXPECT(rc == VL_EIO && strstr(err.msg, "did not finish") != NULL);
    EXPECT((double)(t1.tv_sec - t0.tv_sec) < 10.0); /* killed, not waited for */
    o = opts(dir, 0.002);
    o.program = "velum-no-such-gmsh";
    err = (struct vl_error){0};
    rc = vl_gmsh_mesh_region(&s->geom.region, &o, &m, &err);
    EXPECT(rc == VL_EIO && strstr(err.msg, "cannot run") != NULL);
    o.program = "false"; /* a program that fails */
    err = (struct vl_error){0};
    rc = vl_gmsh_mesh_region(&s->geom.region, &o, &m, &err);
    EXPECT(rc == VL_EIO && strstr(err.msg, "failed (exit 1)") != NULL);
    vl_scene_free(s);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    EXPECT(system(cmd) == 0);
}

/* A .msh 4.1 ASCII text of nodes (x, y) and triangles, with the line (l0, l1) in group "g". */
static void msh_text(char *out, size_t len, const double (*x)[2], int n, const int (*tri)[3],
                     int nt, int l0, int l1)
{
    size_t u = (size_t)snprintf(out, len, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
                                          "$PhysicalNames\n1\n1 7 \"g\"\n$EndPhysicalNames\n"
                                          "$Entities\n0 1 1 0\n1 0 0 0 1 1 0 1 7 0\n"
                                          "1 0 0 0 1 1 0 0 0\n$EndEntities\n"
                                          "$Nodes\n1 %d 1 %d\n2 1 0 %d\n", n, n, n);
    for (int i = 0; i < n; i++)
        u += (size_t)snprintf(out + u, len - u, "%d\n", i + 1);
    for (int i = 0; i < n; i++)
        u += (size_t)snprintf(out + u, len - u, "%g %g 0\n", x[i][0], x[i][1]);
    u += (size_t)snprintf(out + u, len - u, "$EndNodes\n$Elements\n2 %d 1 %d\n1 1 1 1\n%d %d %d\n"
                                            "2 1 2 %d\n", nt + 1, nt + 1, nt + 1, l0 + 1, l1 + 1, nt);
    for (int k = 0; k < nt; k++)
        u += (size_t)snprintf(out + u, len - u, "%d %d %d %d\n", k + 1, tri[k][0] + 1,
                              tri[k][1] + 1, tri[k][2] + 1);
    snprintf(out + u, len - u, "$EndElements\n");
}

static int read_and_check(const char *text, struct vl_error *err)
{
    struct vl_mesh m;
    *err = (struct vl_error){0}; /* an error record keeps its first failure */
    int rc = vl_mesh_read_msh(text, strlen(text), 1000, &m, err);
    if (rc == VL_OK)
        rc = vl_mesh_check(&m, err);
    vl_mesh_free(&m);
    return rc;
}

TEST(bad_meshes_are_named)
{
    static const double sq[6][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {3, 0}, {4, 0}};
    static const int good[2][3] = {{0, 1, 2}, {0, 2, 3}};
    static const int flipped[2][3] = {{0, 1, 2}, {0, 3, 2}};
    static const int apart[2][3] = {{0, 1, 2}, {4, 5, 3}};
    char text[4096];
    struct vl_error err = {0};
    msh_text(text, sizeof text, sq, 4, good, 2, 0, 1);
    EXPECT(read_and_check(text, &err) == VL_OK);
    msh_text(text, sizeof text, sq, 4, good, 2, 0, 2); /* the diagonal: inside */
    EXPECT(read_and_check(text, &err) == VL_ESPEC && strstr(err.msg, "not on its boundary"));
    msh_text(text, sizeof text, sq, 4, flipped, 2, 0, 1);
    EXPECT(read_and_check(text, &err) == VL_ESPEC && strstr(err.msg, "inverted"));
    msh_text(text, sizeof text, sq, 6, apart, 2, 0, 1);
    EXPECT(read_and_check(text, &err) == VL_ESPEC && strstr(err.msg, "not connected"));
    EXPECT(read_and_check("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n", &err) == VL_ESPEC &&
           strstr(err.msg, "not a .msh 4.1"));
    EXPECT(read_and_check("solid stl\n", &err) == VL_ESPEC);
    msh_text(text, sizeof text, sq, 4, good, 2, 0, 1);
    text[strlen(text) / 2] = '\0'; /* truncated */
    EXPECT(read_and_check(text, &err) == VL_ESPEC);
    struct vl_mesh m;
    msh_text(text, sizeof text, sq, 4, good, 2, 0, 1);
    err = (struct vl_error){0};
    EXPECT(vl_mesh_read_msh(text, strlen(text), 3, &m, &err) == VL_ESPEC &&
           strstr(err.msg, "allowed 1 to 3"));
    vl_mesh_free(&m);
}

int main(void)
{
    RUN(triangles_ascii_and_quads_binary);
    RUN(points_become_nodes);
    RUN(refinement_points_are_patch_centres);
    RUN(unrefined_arcs_get_the_nearest_count);
    RUN(gmsh_failures_are_errors);
    RUN(bad_meshes_are_named);
    UNIT_END();
}
