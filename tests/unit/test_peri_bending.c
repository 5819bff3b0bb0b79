/* SPDX-License-Identifier: MIT */
/* test_peri_bending.c: bond-pair bending (docs/bending.md): forces against the gradient of the
 * bending energy (central differences on a bent, randomly perturbed sheet, with and without
 * fracture), Newton's third law, zero force and energy under rigid motion, the pairs of an
 * interior node (half its bonds), the lattice calibration constant, the stable step shortened by
 * the bending stiffness, and no bending data without the key; the energy a force pass sums
 * (vl_peri_bend_forces_energy) bitwise the separate sum's at any thread count, with the forces
 * unchanged, on plain, fractured, clamped and clamped fractured sheets. */
#include "unit.h"

#include <stdlib.h>
#include <string.h>

#include "velum/problems.h"
#include "velum/scene.h"

#include "velum/peri.h"
#include "velum/peri_bending.h"

static struct vl_scene *scene_rect(double W, double H, double dx, double m, double h)
{
    struct vl_scene *s = calloc(1, sizeof *s);
    s->model = VL_MODEL_PERIDYNAMIC;
    s->geom.shape = VL_SHAPE_RECTANGLE;
    s->geom.width = W;
    s->geom.height = H;
    s->geom.spacing = dx;
    s->pmat.young = 1e9;
    s->pmat.density = 1000;
    s->pmat.thickness = h;
    s->pmat.horizon = m * dx;
    s->pmat.horizon_factor = m;
    s->pmat.bending = 1;
    s->initial.stretch[0] = 1.0;
    s->initial.stretch[1] = 1.0;
    s->solver.end_time = 1e-5;
    s->solver.dt_auto = 1;
    s->solver.safety = 0.8;
    return s;
}

/* Bending force alone: the full force minus the bond force of the same state. */
static void bend_force(const struct vl_peri_plan *p, struct vl_peri_state *st, double *out)
{
    for (size_t i = 0; i < 3 * p->n; i++)
        st->f[i] = 0.0;
    vl_peri_bend_forces(p, st);
    for (size_t i = 0; i < 3 * p->n; i++)
        out[i] = st->f[i];
}

static void check_gradient(int fracture)
{
    struct vl_scene *s = scene_rect(0.012, 0.010, 1e-3, 3.015, 1e-3);
    if (fracture) {
        s->pmat.has_critical_stretch = 1;
        s->pmat.critical_stretch = 0.5;
    }
    struct vl_peri_plan *p = NULL;
    struct vl_peri_state *st = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 2, &p, &err) == VL_OK);
    EXPECT(vl_peri_state_new(p, s, &st, &err) == VL_OK);
    EXPECT(p->bend != NULL && (p->features & VL_PERI_BENDING));
    if (fracture)
        st->alive[3] = 0; /* a broken bond takes its pairs with it */
    srand(11);
    for (size_t i = 0; i < p->n; i++) {
        double x = p->X[2 * i];
        st->y[3 * i + 2] = 30.0 * x * x; /* bent, then perturbed in 3-D */
        for (int c = 0; c < 3; c++)
            st->y[3 * i + c] += 2e-5 * ((double)rand() / RAND_MAX - 0.5);
    }
    double *f0 = malloc(3 * p->n * sizeof *f0);
    bend_force(p, st, f0);
    double sum[3] = {0, 0, 0}, fbig = 0, mom[3] = {0, 0, 0};
    for (size_t i = 0; i < p->n; i++) {
        const double *y = &st->y[3 * i], *f = &f0[3 * i];
        for (int c = 0; c < 3; c++) {
            sum[c] += f[c];
            fbig = fmax(fbig, fabs(f[c]));
        }
        mom[0] += y[1] * f[2] - y[2] * f[1];
        mom[1] += y[2] * f[0] - y[0] * f[2];
        mom[2] += y[0] * f[1] - y[1] * f[0];
    }
    EXPECT(fbig > 0.0);
    for (int c = 0; c < 3; c++) {
        EXPECT(fabs(sum[c]) < 1e-11 * fbig * (double)p->n);
        EXPECT(fabs(mom[c]) < 1e-11 * fbig * 0.012 * (double)p->n);
    }
    double worst = 0.0;
    for (size_t i = 0; i < p->n; i += 7) {
        for (int c = 0; c < 3; c++) {
            double hh = 1e-8;
            double y0 = st->y[3 * i + c];
            st->y[3 * i + c] = y0 + hh;
            double ep = vl_peri_bend_energy(p, st);
            st->y[3 * i + c] = y0 - hh;
            double em = vl_peri_bend_energy(p, st);
            st->y[3 * i + c] = y0;
            worst = fmax(worst, fabs(-(ep - em) / (2 * hh) - f0[3 * i + c]) / fbig);
        }
    }
    /* central differences: O(h^2) truncation and energy rounding over 2h, about 1e-7 */
    EXPECT(worst < 1e-5);
    /* rigid rotation about a tilted axis plus translation: no energy, no force */
    double a = 0.4, ca = cos(a), sa = sin(a);
    for (size_t i = 0; i < p->n; i++) {
        double x = p->X[2 * i], y = p->X[2 * i + 1];
        st->y[3 * i] = ca * x + 0.2;
        st->y[3 * i + 1] = y - 0.1;
        st->y[3 * i + 2] = sa * x + 0.05;
    }
    bend_force(p, st, f0);
    double fr = 0.0;
    for (size_t i = 0; i < 3 * p->n; i++)
        fr = fmax(fr, fabs(f0[i]));
    EXPECT(fr < 1e-9 * fbig);
    EXPECT(vl_peri_bend_energy(p, st) < 1e-20);
    free(f0);
    vl_peri_state_free(st);
    vl_peri_plan_free(p);
    free(s);
}

TEST(forces_are_gradients)
{
    check_gradient(0);
}

TEST(forces_are_gradients_with_fracture)
{
    check_gradient(1);
}

/* An interior node has half as many pairs as bonds; C is 2 D/(dx^3 M4); D = 3 E h^3 / 32. */
TEST(pairs_and_calibration)
{
    struct vl_scene *s = scene_rect(0.02, 0.02, 1e-3, 3.015, 1e-3);
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    size_t centre = 10 * 20 + 10;
    size_t nbonds = p->off[centre + 1] - p->off[centre];
    size_t pairs = 0, ends = 0;
    for (size_t k = p->off[centre]; k < p->off[centre + 1]; k++) {
        pairs += p->bend->partner[k] > (int32_t)k;
        ends += p->bend->far[k] >= 0;
    }
    long full = 0;
    vl_peri_lattice_sums(3.015, &full, NULL, NULL);
    EXPECT(nbonds == (size_t)full);
    EXPECT(pairs == nbonds / 2);
    EXPECT(ends == nbonds);
    double D = 3.0 * 1e9 * 1e-9 / 32.0;
    EXPECT_REL(p->bend->D, D, 1e-14);
    double m4 = 0.0;
    vl_peri_bend_lattice_sums(3.015, &m4, NULL);
    EXPECT_REL(m4, 22.186771404268665, 1e-12);
    EXPECT_REL(p->bend->C, 2.0 * D / (1e-9 * m4), 1e-12);
    /* the stable step includes the bending stiffness: a thick sheet's step is shorter */
    double dt_b = vl_peri_dt_stable(p);
    double est_b = vl_peri_dt_stable_estimate(s);
    vl_peri_plan_free(p);
    s->pmat.bending = 0;
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    EXPECT(p->bend == NULL && !(p->features & VL_PERI_BENDING));
    double dt_m = vl_peri_dt_stable(p);
    EXPECT(dt_b < dt_m);
    EXPECT(est_b < vl_peri_dt_stable_estimate(s));
    EXPECT(est_b <= dt_b * (1.0 + 1e-12)); /* the interior estimate never exceeds the bound */
    vl_peri_plan_free(p);
    free(s);
}

/* A 90 x 50 sheet (5 chunks of VL_PERI_CHUNK nodes, so that 3 threads split chunks), bent and
 * perturbed; clamped: its left and right edges clamped; broken: one bond in 97 broken. */
#define ENERGY_SPEC                                                                              \
    "{\"model\": \"peridynamic\", \"geometry\": {\"shape\": \"rectangle\", \"width\": 0.09,"         \
    " \"height\": 0.05, \"spacing\": 0.001}, \"material\": {\"law\": \"bond_based\","                \
    " \"young\": 1e9, \"density\": 1000, \"thickness\": 0.0005, \"bending\": true%s},"               \
    " \"boundary\": [%s], \"solver\": {\"end_time\": 1e-6}}"
#define ENERGY_CLAMPS                                                                            \
    "{\"edge\": \"left\", \"type\": \"clamped\"}, {\"edge\": \"right\", \"type\": \"clamped\"}"

static void check_force_pass_energy(int clamped, int broken)
{
    char text[1024];
    snprintf(text, sizeof text, ENERGY_SPEC, broken ? ", \"critical_stretch\": 0.5" : "",
             clamped ? ENERGY_CLAMPS : "");
    struct vl_scene *s = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    EXPECT(vl_scene_parse(text, strlen(text), &s, &probs, &err) == VL_OK);
    vl_problems_free(&probs);
    double e1 = 0.0;
    for (int threads = 1; threads <= 4; threads++) {
        struct vl_peri_plan *p = NULL;
        struct vl_peri_state *st = NULL;
        EXPECT(vl_peri_plan_new(s, threads, &p, &err) == VL_OK);
        EXPECT(vl_peri_state_new(p, s, &st, &err) == VL_OK);
        EXPECT(p->n > 4 * VL_PERI_CHUNK && (p->bend->clamp != NULL) == clamped);
        if (broken) {
            for (size_t k = 0; k < p->nb; k += 97)
                st->alive[k] = 0;
            vl_peri_alive_changed(p, st);
        }
        srand(5);
        for (size_t i = 0; i < p->n; i++) {
            const double x = p->X[2 * i];
            st->y[3 * i + 2] = 20.0 * x * x;
            for (int c = 0; c < 3; c++)
                st->y[3 * i + c] += 2e-5 * ((double)rand() / RAND_MAX - 0.5);
        }
        double *f0 = malloc(3 * p->n * sizeof *f0);
        bend_force(p, st, f0);
        const double e_sep = vl_peri_bend_energy(p, st);
        memset(st->f, 0, 3 * p->n * sizeof *st->f);
        double e = -1.0;
        vl_peri_bend_forces_energy(p, st, &e);
        EXPECT(e > 0.0 && memcmp(&e, &e_sep, sizeof e) == 0);
        EXPECT(memcmp(f0, st->f, 3 * p->n * sizeof *f0) == 0);
        if (threads == 1)
            e1 = e;
        EXPECT(memcmp(&e, &e1, sizeof e) == 0); /* fixed chunks: no thread-count dependence */
        free(f0);
        vl_peri_state_free(st);
        vl_peri_plan_free(p);
    }
    vl_scene_free(s);
}

TEST(force_pass_energy)
{
    check_force_pass_energy(0, 0);
    check_force_pass_energy(0, 1);
}

TEST(force_pass_energy_clamped)
{
    check_force_pass_energy(1, 0);
    check_force_pass_energy(1, 1);
}

int main(void)
{
    RUN(forces_are_gradients);
    RUN(forces_are_gradients_with_fracture);
    RUN(pairs_and_calibration);
    RUN(force_pass_energy);
    RUN(force_pass_energy_clamped);
    UNIT_END();
}
