/* SPDX-License-Identifier: MIT */
/* test_mesh_shape.c: an imported mesh as a sheet's shape (velum/mesh_shape.h) on an L of three
 * unit squares (quadrilaterals), a sheet with a re-entrant corner at (1, 1): area, boundary
 * length, group lengths, the inside test on both sides of every edge, crossings (a segment
 * through the corner touches it), distances to a group within and beyond a radius, and outward
 * normals of group lines written in the opposite sense to their cells, and the arc length along
 * each group from its start as the boundary runs (from/to on a group). Every expected value is
 * the exact geometry of the L. */
#include "unit.h"

#include <math.h>
#include <string.h>

#include "velum/mesh_shape.h"

/* Nodes 1..8: (0,0) (1,0) (2,0) (0,1) (1,1) (2,1) (0,2) (1,2). Group bottom: y = 0, x in [0, 2];
 * group notch: the two edges at the re-entrant corner, given against their cells' sense. */
static const char L_MSH[] =
    "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
    "$PhysicalNames\n3\n1 1 \"bottom\"\n1 2 \"notch\"\n2 3 \"sheet\"\n$EndPhysicalNames\n"
    "$Entities\n0 2 1 0\n"
    "1 0 0 0 2 0 0 1 1 0\n"
    "2 1 1 0 2 2 0 1 2 0\n"
    "1 0 0 0 2 2 0 1 3 0\n"
    "$EndEntities\n"
    "$Nodes\n1 8 1 8\n2 1 0 8\n1\n2\n3\n4\n5\n6\n7\n8\n"
    "0 0 0\n1 0 0\n2 0 0\n0 1 0\n1 1 0\n2 1 0\n0 2 0\n1 2 0\n$EndNodes\n"
    "$Elements\n3 7 1 7\n"
    "1 1 1 2\n1 1 2\n2 2 3\n"
    "1 2 1 2\n3 5 6\n4 8 5\n"
    "2 1 3 3\n5 1 2 5 4\n6 2 3 6 5\n7 4 5 8 7\n"
    "$EndElements\n";

static int build(struct vl_mesh_shape *s)
{
    struct vl_mesh m;
    struct vl_error err = {0};
    memset(&m, 0, sizeof m);
    int rc = vl_mesh_read_msh(L_MSH, sizeof L_MSH - 1, 100, &m, &err);
    if (rc == VL_OK)
        rc = vl_mesh_check(&m, &err);
    if (rc == VL_OK)
        rc = vl_mesh_shape_build(&m, s, &err);
    else
        memset(s, 0, sizeof *s);
    if (rc != VL_OK)
        fprintf(stderr, "%s\n", err.msg);
    vl_mesh_free(&m);
    return rc;
}

TEST(measures)
{
    struct vl_mesh_shape s;
    EXPECT(build(&s) == VL_OK);
    EXPECT_NEAR(s.area, 3.0, 1e-15);
    EXPECT(s.n_bnd == 8);
    EXPECT_NEAR(s.length, 8.0, 1e-15);
    int b = vl_mesh_shape_group(&s, "bottom"), n = vl_mesh_shape_group(&s, "notch");
    EXPECT(b >= 0 && n >= 0 && vl_mesh_shape_group(&s, "sheet") != n);
    EXPECT(vl_mesh_shape_group(&s, "nope") == -1);
    EXPECT_NEAR(s.group_length[b], 2.0, 1e-15);
    EXPECT_NEAR(s.group_length[n], 2.0, 1e-15);
    vl_mesh_shape_free(&s);
}

TEST(inside_and_crossings)
{
    struct vl_mesh_shape s;
    EXPECT(build(&s) == VL_OK);
    static const double in[][2] = {{0.5, 0.5}, {1.5, 0.5}, {0.5, 1.5}, {0.99, 1.99}, {1.99, 0.99}};
    static const double out[][2] = {{1.5, 1.5}, {1.01, 1.01}, {2.5, 0.5}, {-0.1, 0.5},
                                    {0.5, 2.1}, {0.5, -0.1}};
    for (size_t k = 0; k < sizeof in / sizeof in[0]; k++)
        EXPECT(vl_mesh_shape_inside(&s, in[k][0], in[k][1]));
    for (size_t k = 0; k < sizeof out / sizeof out[0]; k++)
        EXPECT(!vl_mesh_shape_inside(&s, out[k][0], out[k][1]));
    double a[2] = {1.5, 0.5}, b[2] = {0.5, 1.5}; /* through the corner (1, 1): touches it */
    EXPECT(vl_mesh_shape_crosses(&s, a, b));
    double c[2] = {0.5, 0.5}, d[2] = {1.5, 0.5};
    EXPECT(!vl_mesh_shape_crosses(&s, c, d));
    double e[2] = {1.5, 0.9}, f[2] = {1.5, 1.1};
    EXPECT(vl_mesh_shape_crosses(&s, e, f));
    vl_mesh_shape_free(&s);
}

TEST(distances_and_normals)
{
    struct vl_mesh_shape s;
    EXPECT(build(&s) == VL_OK);
    int b = vl_mesh_shape_group(&s, "bottom"), n = vl_mesh_shape_group(&s, "notch");
    long e;
    EXPECT_NEAR(vl_mesh_shape_distance(&s, b, 1.0, 0.5, HUGE_VAL, &e), 0.5, 1e-15);
    EXPECT(e >= 0);
    EXPECT(vl_mesh_shape_distance(&s, b, 1.0, 0.5, 0.1, &e) == HUGE_VAL && e == -1);
    EXPECT_NEAR(vl_mesh_shape_distance(&s, -1, 0.5, 0.3, HUGE_VAL, &e), 0.3, 1e-15); /* bottom */
    double nrm[2];
    EXPECT_NEAR(vl_mesh_shape_distance(&s, n, 1.5, 0.8, HUGE_VAL, &e), 0.2, 1e-15);
    vl_mesh_shape_normal(&s, n, e, nrm); /* y = 1, sheet below: outward +y */
    EXPECT_NEAR(nrm[0], 0.0, 1e-15);
    EXPECT_NEAR(nrm[1], 1.0, 1e-15);
    EXPECT_NEAR(vl_mesh_shape_distance(&s, n, 0.7, 1.5, HUGE_VAL, &e), 0.3, 1e-15);
    vl_mesh_shape_normal(&s, n, e, nrm); /* x = 1, sheet to the left: outward +x */
    EXPECT_NEAR(nrm[0], 1.0, 1e-15);
    EXPECT_NEAR(nrm[1], 0.0, 1e-15);
    EXPECT_NEAR(vl_mesh_shape_distance(&s, b, 1.5, 0.3, HUGE_VAL, &e), 0.3, 1e-15);
    vl_mesh_shape_normal(&s, b, e, nrm); /* y = 0: outward -y */
    EXPECT_NEAR(nrm[1], -1.0, 1e-15);
    vl_mesh_shape_free(&s);
}

/* Both groups are one open chain, turned to run as the boundary does (counter-clockwise): bottom
 * from (0, 0) in +x; notch from (2, 1) to the corner (1, 1), then up to (1, 2). */
TEST(chains)
{
    struct vl_mesh_shape s;
    EXPECT(build(&s) == VL_OK);
    int b = vl_mesh_shape_group(&s, "bottom"), n = vl_mesh_shape_group(&s, "notch");
    EXPECT(s.group_chain[b] && s.group_chain[n]);
    EXPECT_NEAR(vl_mesh_shape_parameter(&s, b, 1.7, -0.3), 1.7, 1e-15);
    EXPECT_NEAR(vl_mesh_shape_parameter(&s, b, 0.25, 0.5), 0.25, 1e-15);
    EXPECT_NEAR(vl_mesh_shape_parameter(&s, n, 1.5, 1.2), 0.5, 1e-15);
    EXPECT_NEAR(vl_mesh_shape_parameter(&s, n, 0.8, 1.5), 1.5, 1e-15);
    EXPECT_NEAR(vl_mesh_shape_parameter(&s, n, 1.0, 1.0), 1.0, 1e-15); /* the corner */
    EXPECT(isnan(vl_mesh_shape_parameter(&s, 7, 0.5, 0.5))); /* no such group */
    vl_mesh_shape_free(&s);
}

int main(void)
{
    RUN(measures);
    RUN(inside_and_crossings);
    RUN(distances_and_normals);
    RUN(chains);
    UNIT_END();
}
