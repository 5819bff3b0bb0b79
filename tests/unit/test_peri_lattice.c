/* SPDX-License-Identifier: MIT */
/* test_peri_lattice.c: lattice, bond families (cell list against brute force), partial-area
 * factors, notches, edge sets and the stable-step bound of the peridynamic plan. */
#include "unit.h"

#include <stdlib.h>

#include "velum/peri.h"
#include "peri_fixture.h"

static struct vl_scene *scene_rect(double W, double H, double dx, double m)
{
    return peri_scene_rect(W, H, dx, m);
}

/* Independent segment-crossing test (parametric), used to check the notch filter. */
static int seg_cross(const double a[2], const double b[2], const double c[2], const double d[2])
{
    double r0 = b[0] - a[0], r1 = b[1] - a[1], s0 = d[0] - c[0], s1 = d[1] - c[1];
    double den = r0 * s1 - r1 * s0;
    if (den == 0.0)
        return 0;
    double t = ((c[0] - a[0]) * s1 - (c[1] - a[1]) * s0) / den;
    double u = ((c[0] - a[0]) * r1 - (c[1] - a[1]) * r0) / den;
    return t > 0.0 && t < 1.0 && u >= 0.0 && u <= 1.0;
}

/* Every CSR family equals the brute-force family (same members, lengths, factors), sorted. */
static void check_against_brute(const struct vl_peri_plan *p, const struct vl_scene *s)
{
    size_t bad = 0, total = 0;
    for (size_t i = 0; i < p->n; i++) {
        size_t k = p->off[i];
        for (size_t j = 0; j < p->n; j++) {
            if (j == i)
                continue;
            double ex = p->X[2 * j] - p->X[2 * i], ey = p->X[2 * j + 1] - p->X[2 * i + 1];
            double len = sqrt(ex * ex + ey * ey);
            if (len >= p->horizon + 0.5 * p->spacing)
                continue;
            int cut = 0;
            for (int q = 0; q < s->geom.n_notches; q++)
                cut |= seg_cross(&p->X[2 * i], &p->X[2 * j], s->geom.notches[q].from,
                                 s->geom.notches[q].to);
            if (cut)
                continue;
            total++;
            if (k >= p->off[i + 1] || (size_t)p->nbr[k] != j ||
                fabs(vl_peri_bond_inv_len(p, k) * len - 1.0) > 1e-12 ||
                fabs(vl_peri_bond_beta(p, k) - vl_peri_beta(len, p->horizon, p->spacing)) > 1e-6)
                bad++;
            else
                k++;
        }
        if (k != p->off[i + 1])
            bad++;
    }
    EXPECT(bad == 0);
    EXPECT(total == p->nb);
}

TEST(rectangle_lattice)
{
    struct vl_scene *s = scene_rect(0.02, 0.01, 0.001, 3.015);
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    EXPECT(p->n == 200);
    double A = 0.0;
    for (size_t i = 0; i < p->n; i++)
        A += p->area[i];
    EXPECT_REL(A, 0.02 * 0.01, 1e-12);
    long nb_int;
    double sl, si;
    vl_peri_lattice_sums(3.015, &nb_int, &sl, &si);
    EXPECT(nb_int == 36); /* 28 full bonds + 8 partial (|xi| = sqrt(10) dx) */
    /* an interior node (10, 5) has the full family */
    size_t i = 5 * 20 + 10;
    EXPECT(p->off[i + 1] - p->off[i] == 36);
    check_against_brute(p, s);
    /* edge rows */
    uint8_t *mask = calloc(p->n, 1);
    EXPECT(vl_peri_edge_mask(p, VL_EDGE_LEFT, 0.0, mask) == 10);
    memset(mask, 0, p->n);
    EXPECT(vl_peri_edge_mask(p, VL_EDGE_LEFT, 0.003, mask) == 30);
    memset(mask, 0, p->n);
    EXPECT(vl_peri_edge_mask(p, VL_EDGE_ALL, 0.0, mask) == 2 * 20 + 2 * 10 - 4);
    free(mask);
    vl_peri_plan_free(p);
    free(s);
}

TEST(disk_and_annulus_families)
{
    struct vl_scene *s = scene_rect(0, 0, 0.001, 3.015);
    s->geom.shape = VL_SHAPE_DISK;
    s->geom.radius = 0.0105;
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    /* nodes (i, j) dx with i^2 + j^2 < 10.5^2: symmetric and about pi R^2 / dx^2 */
    size_t count = 0;
    for (int j = -11; j <= 11; j++)
        for (int i = -11; i <= 11; i++)
            count += (i * i + j * j) < 10.5 * 10.5;
    EXPECT(p->n == count);
    check_against_brute(p, s);
    vl_peri_plan_free(p);
    s->geom.shape = VL_SHAPE_ANNULUS;
    s->geom.inner_radius = 0.004;
    s->geom.outer_radius = 0.0105;
    s->pmat.horizon = 4.015 * 0.001;
    p = NULL;
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    for (size_t i = 0; i < p->n; i++) {
        double r = hypot(p->X[2 * i], p->X[2 * i + 1]);
        EXPECT(r >= 0.004 && r < 0.0105);
    }
    check_against_brute(p, s);
    uint8_t *mask = calloc(p->n, 1);
    size_t inner = vl_peri_edge_mask(p, VL_EDGE_INNER, 0.0, mask);
    EXPECT(inner > 0);
    for (size_t i = 0; i < p->n; i++) {
        if (mask[i])
            EXPECT(hypot(p->X[2 * i], p->X[2 * i + 1]) < 0.005);
    }
    free(mask);
    vl_peri_plan_free(p);
    free(s);
}

/* A thin annulus: its lattice's bounding box is much larger than the sheet (here 160,000 lattice
 * points for about 5,000 nodes), so the families come from the cell list instead of a lattice
 * map; they must be the same exact families, sorted, with notches too. */
TEST(thin_annulus_families_from_cells)
{
    struct vl_scene *s = scene_rect(0, 0, 0.0005, 3.015);
    s->geom.shape = VL_SHAPE_ANNULUS;
    s->geom.inner_radius = 0.098;
    s->geom.outer_radius = 0.1;
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    EXPECT(p->n > 4000 && p->n < 6000);
    check_against_brute(p, s);
    vl_peri_plan_free(p);
    s->geom.n_notches = 1;
    s->geom.notches[0].from[0] = 0.097;
    s->geom.notches[0].from[1] = 0.0002;
    s->geom.notches[0].to[0] = 0.1005;
    s->geom.notches[0].to[1] = 0.0002;
    p = NULL;
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    EXPECT(p->removed_by_notches > 0);
    check_against_brute(p, s);
    vl_peri_plan_free(p);
    free(s);
}

TEST(notches_remove_crossing_bonds)
{
    struct vl_scene *s = scene_rect(0.03, 0.02, 0.001, 3.015);
    /* notch ends placed off the lattice's symmetry points: no bond passes exactly through one */
    s->geom.n_notches = 2;
    s->geom.notches[0] = (struct vl_notch){{0.0, 0.01}, {0.0081, 0.01}};
    s->geom.notches[1] = (struct vl_notch){{0.02031, 0.00413}, {0.02617, 0.01571}};
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    EXPECT(p->removed_by_notches > 0);
    check_against_brute(p, s);
    /* symmetric: j in family(i) iff i in family(j) */
    size_t asym = 0;
    for (size_t i = 0; i < p->n; i++) {
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            size_t j = (size_t)p->nbr[k];
            int found = 0;
            for (size_t q = p->off[j]; q < p->off[j + 1]; q++)
                found |= (size_t)p->nbr[q] == i;
            asym += !found;
        }
    }
    EXPECT(asym == 0);
    vl_peri_plan_free(p);
    free(s);
}

TEST(partial_area_factor)
{
    EXPECT_NEAR(vl_peri_beta(2.0, 3.015, 1.0), 1.0, 0.0);
    EXPECT_NEAR(vl_peri_beta(3.015, 3.015, 1.0), 0.5, 1e-15);
    EXPECT_NEAR(vl_peri_beta(3.515, 3.015, 1.0), 0.0, 0.0);
    EXPECT_NEAR(vl_peri_beta(sqrt(10.0), 3.015, 1.0), 3.515 - sqrt(10.0), 1e-15);
    /* the lattice sum of beta |xi| approaches 2 pi m^3 / 3 as m grows (P1) */
    double e3, e6;
    long nb;
    vl_peri_lattice_sums(3.015, &nb, &e3, NULL);
    vl_peri_lattice_sums(6.015, &nb, &e6, NULL);
    double r3 = e3 / (2.0 * M_PI * pow(3.015, 3) / 3.0);
    double r6 = e6 / (2.0 * M_PI * pow(6.015, 3) / 3.0);
    EXPECT(fabs(r3 - 1.0) < 0.025);
    EXPECT(fabs(r6 - 1.0) < fabs(r3 - 1.0));
}

TEST(stable_step)
{
    struct vl_scene *s = scene_rect(0.02, 0.02, 0.001, 3.015);
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    double dt = vl_peri_dt_stable(p);
    /* the plan stores beta as float (relative rounding 6e-8): the bounds agree to that */
    EXPECT_REL(dt, vl_peri_dt_stable_estimate(s), 1e-7);
    /* physics.md 5.5: dt = sqrt(2 rho / (h c sum A beta/|xi|)) of an interior node */
    double si;
    vl_peri_lattice_sums(3.015, NULL, NULL, &si);
    double c = 9.0 * 1e9 / (M_PI * 1e-3 * pow(3.015e-3, 3));
    EXPECT_REL(dt, sqrt(2.0 * 1000 / (1e-3 * c * 1e-6 * si / 1e-3)), 1e-7);
    vl_peri_plan_free(p);
    free(s);
}

int main(void)
{
    RUN(rectangle_lattice);
    RUN(disk_and_annulus_families);
    RUN(thin_annulus_families_from_cells);
    RUN(notches_remove_crossing_bonds);
    RUN(partial_area_factor);
    RUN(stable_step);
    UNIT_END();
}
