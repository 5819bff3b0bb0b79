/* SPDX-License-Identifier: MIT */
/* test_conditions.c: unit tests of velum/conditions.h on parsed scenes and hand-made node sets.
 *
 * The resolution is checked against node sets whose answers are known by construction: a 5 x 5
 * grid of nodes 0.25 m apart on a 1 m square (edges by coordinate), and 12 nodes on a circle every
 * 30 degrees (from/to by angle, across 0 degrees). Everything is compared exactly: the
 * resolution stores condition indices, and the ranges' ends are nodes (inclusive). */

#include "velum/conditions.h"

#include <math.h>
#include <stdlib.h>

#include "unit.h"

#define PI 3.14159265358979323846

static struct vl_scene *parse(const char *boundary, const char *loads)
{
    char text[4096];
    snprintf(text, sizeof text,
             "{\"model\": \"membrane\", \"geometry\": {\"shape\": \"rectangle\", \"width\": 1.0, "
             "\"height\": 1.0, \"cells\": [4, 4]}, \"material\": {\"law\": \"neo_hookean\", "
             "\"shear_modulus\": 1e5, \"thickness\": 1e-3}, \"boundary\": %s, \"loads\": %s}",
             boundary, loads);
    struct vl_scene *s = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    int rc = vl_scene_parse(text, strlen(text), &s, &probs, &err);
    if (rc != VL_OK)
        vl_problems_print(&probs, stderr);
    EXPECT(rc == VL_OK);
    vl_problems_free(&probs);
    return s;
}

static double GX[50];

static void grid(void)
{
    for (int j = 0; j < 5; j++) {
        for (int i = 0; i < 5; i++) {
            GX[2 * (5 * j + i)] = 0.25 * i;
            GX[2 * (5 * j + i) + 1] = 0.25 * j;
        }
    }
}

/* The square's edges by coordinate (what the membrane's edge mask says on this grid). */
static int on_edge(void *ctx, const struct vl_scene *s, int b, size_t i)
{
    (void)ctx;
    const double x = GX[2 * i], y = GX[2 * i + 1];
    switch (s->bcs[b].edge) {
    case VL_EDGE_LEFT:
        return x == 0.0;
    case VL_EDGE_RIGHT:
        return x == 1.0;
    case VL_EDGE_BOTTOM:
        return y == 0.0;
    case VL_EDGE_TOP:
        return y == 1.0;
    case VL_EDGE_ALL:
        return x == 0.0 || x == 1.0 || y == 0.0 || y == 1.0;
    default:
        return 0;
    }
}

static size_t resolve(const struct vl_scene *s, int16_t *comp, struct vl_problems *probs)
{
    vl_problems_init(probs);
    return vl_cond_resolve(s, GX, 25, on_edge, NULL, comp, probs);
}

TEST(rollers_share_a_corner)
{
    struct vl_scene *s = parse("[{\"edge\": \"left\", \"type\": \"fixed\", \"components\": [\"x\"]},"
                               " {\"edge\": \"bottom\", \"type\": \"fixed\", \"components\": [\"y\"]}]",
                               "[]");
    int16_t comp[75];
    struct vl_problems probs;
    EXPECT(resolve(s, comp, &probs) == 9);
    EXPECT(probs.n == 0);
    EXPECT(comp[0] == 0 && comp[1] == 1 && comp[2] == -1); /* the corner: x by left, y by bottom */
    EXPECT(comp[3 * 5] == 0 && comp[3 * 5 + 1] == -1);     /* (0, 0.25): left only, x */
    EXPECT(comp[3 * 1] == -1 && comp[3 * 1 + 1] == 1);     /* (0.25, 0): bottom only, y */
    EXPECT(comp[3 * 12] == -1 && comp[3 * 12 + 1] == -1 && comp[3 * 12 + 2] == -1);
    EXPECT(vl_cond_partial(&s->bcs[0]) && s->bcs[0].components == 1u);
    vl_problems_free(&probs);
    vl_scene_free(s);
}

TEST(range_ends_are_inside)
{
    struct vl_scene *s = parse("[{\"edge\": \"left\", \"type\": \"displace\", \"value\": [0, 0, 0.1],"
                               " \"from\": 0.25, \"to\": 0.5}]", "[]");
    int16_t comp[75];
    struct vl_problems probs;
    EXPECT(resolve(s, comp, &probs) == 2); /* y = 0.25 and 0.5 */
    EXPECT(comp[3 * 5 + 2] == 0 && comp[3 * 10 + 2] == 0);
    EXPECT(comp[3 * 0] == -1 && comp[3 * 15] == -1);
    vl_problems_free(&probs);
    vl_scene_free(s);
}

TEST(fixed_over_displaced_conflicts)
{
    /* parsed as two fixed conditions (which agree), then the second made a displacement */
    struct vl_scene *s = parse("[{\"edge\": \"left\", \"type\": \"fixed\"},"
                               " {\"edge\": \"left\", \"type\": \"fixed\","
                               " \"components\": [\"z\"], \"from\": 0.5, \"to\": 1.0}]", "[]");
    s->bcs[1].type = VL_BC_DISPLACE;
    int16_t comp[75];
    struct vl_problems probs;
    resolve(s, comp, &probs);
    EXPECT(probs.n == 1); /* one problem per pair of conditions, not per node */
    EXPECT(probs.n == 1 && strcmp(probs.items[0].pointer, "/boundary/1") == 0);
    EXPECT(probs.n == 1 && strstr(probs.items[0].message, "/boundary/0") != NULL);
    EXPECT(comp[3 * 10 + 2] == 0); /* the earlier condition keeps the component */
    vl_problems_free(&probs);
    vl_scene_free(s);
}

TEST(two_fixed_agree_and_whole_edges_keep_their_rule)
{
    struct vl_scene *s = parse("[{\"edge\": \"right\", \"type\": \"displace\", \"value\": [0.1, 0, 0]},"
                               " {\"edge\": \"bottom\", \"type\": \"fixed\"},"
                               " {\"point\": [1.0, 0.0], \"type\": \"fixed\", \"components\": [\"z\"]}]",
                               "[]");
    int16_t comp[75];
    struct vl_problems probs;
    resolve(s, comp, &probs);
    EXPECT(probs.n == 0);
    EXPECT(comp[3 * 4] == 1 && comp[3 * 4 + 2] == 2); /* the corner: the later whole edge, then z */
    EXPECT(comp[3 * 9] == 0);
    vl_problems_free(&probs);
    vl_scene_free(s);
}

TEST(points_and_their_misses)
{
    struct vl_scene *s = parse("[{\"point\": [0.5, 0.55], \"type\": \"fixed\", \"tolerance\": 0.06}]",
                               "[{\"type\": \"point\", \"point\": [0.5, 0.5], \"value\": [0, 0, 1]}]");
    s->loads[0].point[0] = s->loads[0].point[1] = 0.375; /* off every node (validation passed) */
    EXPECT(s->loads[0].tolerance == vl_cond_default_tolerance(s));
    EXPECT(vl_cond_default_tolerance(s) == 0.125);
    int16_t comp[75];
    struct vl_problems probs;
    EXPECT(resolve(s, comp, &probs) == 1);
    EXPECT(probs.n == 0 && comp[3 * 12] == 0 && comp[3 * 12 + 2] == 0);
    long node[VL_MAX_LOADS];
    vl_cond_point_loads(s, GX, 25, node, &probs);
    EXPECT(node[0] == -1); /* (0.375, 0.375) is 0.177 m from its four nodes */
    EXPECT(probs.n == 1 && strcmp(probs.items[0].pointer, "/loads/0/point") == 0);
    struct vl_error e = {0};
    EXPECT(vl_cond_result(&probs, &e) == VL_ESPEC);
    struct vl_problems back;
    vl_problems_init(&back);
    vl_cond_problem(&e, &back);
    EXPECT(back.n == 1 && strcmp(back.items[0].pointer, "/loads/0/point") == 0);
    vl_problems_free(&back);
    vl_scene_free(s);
}

TEST(polar_ranges_wrap)
{
    const char *t = "{\"model\": \"membrane\", \"geometry\": {\"shape\": \"disk\", \"radius\": 1.0, "
                    "\"cells\": [2, 8]}, \"material\": {\"law\": \"neo_hookean\", \"shear_modulus\": "
                    "1e5, \"thickness\": 1e-3}, \"boundary\": [{\"edge\": \"outer\", \"type\": "
                    "\"fixed\", \"from\": -30, \"to\": 60}]}";
    struct vl_scene *s = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    EXPECT(vl_scene_parse(t, strlen(t), &s, &probs, &err) == VL_OK);
    int in = 0;
    for (int k = 0; k < 12; k++) { /* every 30 degrees: -30, 0, 30, 60 are in */
        const double a = k * 30.0 * PI / 180.0, X[2] = {cos(a), sin(a)};
        const int want = k == 0 || k == 1 || k == 2 || k == 11;
        EXPECT(vl_cond_in_range(s, &s->bcs[0], X) == want);
        in += vl_cond_in_range(s, &s->bcs[0], X);
    }
    EXPECT(in == 4);
    vl_problems_free(&probs);
    vl_scene_free(s);
}

int main(void)
{
    grid();
    RUN(rollers_share_a_corner);
    RUN(range_ends_are_inside);
    RUN(fixed_over_displaced_conflicts);
    RUN(two_fixed_agree_and_whole_edges_keep_their_rule);
    RUN(points_and_their_misses);
    RUN(polar_ranges_wrap);
    UNIT_END();
}
