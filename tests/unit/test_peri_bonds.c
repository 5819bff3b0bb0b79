/* SPDX-License-Identifier: MIT */
/* test_peri_bonds.c: the bond laws and kernels of the peridynamic membrane: SLS and return-mapping
 * updates against their closed forms (physics.md P6, P7), kernel forces against the gradient of
 * the kernel's own energy, Newton's third law, rigid-motion invariance, irreversible fracture. */
#include "unit.h"

#include <stdlib.h>

#include "velum/peri.h"
#include "peri_fixture.h"

static struct vl_scene *scene_rect(double W, double H, double dx, double m)
{
    return peri_scene_rect(W, H, dx, m);
}

/* SLS exact update: a step held (relaxation) and a constant-rate ramp, any step size. */
TEST(sls_closed_forms)
{
    double tau = 2e-3, s0 = 1e-3;
    /* relaxation after a step: d(t) = s0 e^{-t/tau} */
    double d = vl_peri_sls_update(0.0, 0.0, s0, 0.0, tau);
    EXPECT_NEAR(d, s0, 1e-18);
    double t = 0.0;
    const double steps[3] = {1e-5, 3e-4, 1.5e-3};
    for (int q = 0; q < 3; q++) {
        for (int k = 0; k < 7; k++) {
            d = vl_peri_sls_update(d, s0, s0, steps[q], tau);
            t += steps[q];
        }
    }
    EXPECT_REL(d, s0 * exp(-t / tau), 1e-13);
    /* ramp s = r t from rest: d(t) = r tau (1 - e^{-t/tau}), exact for linear s */
    double r = 0.5;
    d = 0.0;
    double s = 0.0;
    t = 0.0;
    for (int k = 0; k < 50; k++) {
        double dt = (k % 3 + 1) * 1e-4;
        double sn = r * (t + dt);
        d = vl_peri_sls_update(d, s, sn, dt, tau);
        s = sn;
        t += dt;
    }
    EXPECT_REL(d, r * tau * (1.0 - exp(-t / tau)), 1e-12);
}

/* Return mapping: bilinear loading (slope c, then c H/(c+H)), elastic unloading, reverse yield
 * at the hardened yield force (isotropic hardening). */
TEST(plastic_closed_forms)
{
    double c = 2.0, sy = 1e-3, ht = 0.2;
    double H = c * ht / (1.0 - ht);
    double fy0 = c * sy;
    double sp = 0.0, kap = 0.0;
    double smax = 5e-3;
    for (int k = 0; k <= 100; k++) {
        double s = smax * k / 100.0;
        double f = vl_peri_plastic_update(s, c, fy0, H, &sp, &kap);
        double ref = s <= sy ? c * s : c * sy + c * H / (c + H) * (s - sy);
        EXPECT_REL(f, ref, 1e-12);
        EXPECT_REL(c * H / (c + H), c * ht, 1e-15);
    }
    double f_top = c * sy + c * ht * (smax - sy);
    /* unload elastically with slope c */
    double s1 = smax - 0.5 * f_top / c;
    EXPECT_REL(vl_peri_plastic_update(s1, c, fy0, H, &sp, &kap), 0.5 * f_top, 1e-12);
    /* reverse loading yields at -(f_y0 + H kappa) = -f_top */
    double s2 = smax - 2.5 * f_top / c;
    double f2 = vl_peri_plastic_update(s2, c, fy0, H, &sp, &kap);
    EXPECT(f2 < -f_top * (1.0 - 1e-12));
    EXPECT(f2 > -1.5 * f_top);
}

/* A perturbed lattice: forces equal minus the gradient of the stored energy (central finite
 * differences, error O(h^2) ~ 1e-8 relative), sum to zero, and vanish under rigid motion. */
static void check_kernel(struct vl_scene *s, const char *expect_name)
{
    struct vl_peri_plan *p = NULL;
    struct vl_peri_state *st = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 2, &p, &err) == VL_OK);
    EXPECT(vl_peri_state_new(p, s, &st, &err) == VL_OK);
    EXPECT(strcmp(p->kernel_name, expect_name) == 0);
    srand(7);
    for (size_t i = 0; i < 3 * p->n; i++)
        st->y[i] += 2e-6 * ((double)rand() / RAND_MAX - 0.5);
    vl_peri_forces(p, st, 0.0);
    double sum[3] = {0, 0, 0}, fbig = 0;
    for (size_t i = 0; i < p->n; i++)
        for (int c = 0; c < 3; c++) {
            sum[c] += st->f[3 * i + c];
            fbig = fmax(fbig, fabs(st->f[3 * i + c]));
        }
    for (int c = 0; c < 3; c++)
        EXPECT(fabs(sum[c]) < 1e-10 * fbig * (double)p->n);
    /* gradient check on a few nodes */
    double *f0 = malloc(3 * p->n * sizeof *f0);
    memcpy(f0, st->f, 3 * p->n * sizeof *f0);
    double worst = 0.0;
    for (size_t i = 7; i < p->n; i += p->n / 5) {
        for (int c = 0; c < 3; c++) {
            double h = 1e-9;
            double y0 = st->y[3 * i + c];
            /* a dt = 0 evaluation first moves the viscous history with the instantaneous
             * response, so the stored energy is that of the perturbed state */
            st->y[3 * i + c] = y0 + h;
            vl_peri_forces(p, st, 0.0);
            double ep = vl_peri_strain_energy(p, st);
            st->y[3 * i + c] = y0 - h;
            vl_peri_forces(p, st, 0.0);
            double em = vl_peri_strain_energy(p, st);
            st->y[3 * i + c] = y0;
            vl_peri_forces(p, st, 0.0);
            double g = -(ep - em) / (2 * h);
            worst = fmax(worst, fabs(g - f0[3 * i + c]) / fbig);
        }
    }
    /* rounding of the energy sums over 2h limits the check to about 1e-7..1e-6 of the force */
    EXPECT(worst < 1e-5);
    free(f0);
    /* rigid rotation about an axis in 3-D plus translation: zero force */
    double a = 0.3, ca = cos(a), sa = sin(a);
    for (size_t i = 0; i < p->n; i++) {
        double x = p->X[2 * i], y = p->X[2 * i + 1];
        st->y[3 * i] = ca * x + 0.1;
        st->y[3 * i + 1] = y - 0.2;
        st->y[3 * i + 2] = sa * x + 0.3;
    }
    vl_peri_forces(p, st, 0.0);
    double fr = 0.0;
    for (size_t i = 0; i < 3 * p->n; i++)
        fr = fmax(fr, fabs(st->f[i]));
    EXPECT(fr < 1e-9 * fbig);
    vl_peri_state_free(st);
    vl_peri_plan_free(p);
}

TEST(kernels_are_gradients)
{
    struct vl_scene *s = scene_rect(0.012, 0.009, 0.001, 3.015);
    check_kernel(s, "elastic");
    s->pmat.has_critical_stretch = 1;
    s->pmat.critical_stretch = 0.5;
    check_kernel(s, "elastic+fracture");
    s->pmat.has_viscoelastic = 1;
    s->pmat.relaxed_fraction = 0.4;
    s->pmat.relaxation_time = 1e-3;
    check_kernel(s, "viscoelastic+fracture");
    s->pmat.has_critical_stretch = 0;
    check_kernel(s, "viscoelastic");
    s->pmat.has_viscoelastic = 0;
    s->pmat.has_plastic = 1;
    s->pmat.yield_stretch = 0.5; /* not reached: elastic branch of the plastic kernel */
    s->pmat.hardening = 0.1;
    check_kernel(s, "plastic");
    free(s);
}

/* Fracture is irreversible and dissipates the bond's energy at breaking. */
TEST(fracture_irreversible)
{
    struct vl_scene *s = scene_rect(0.002, 0.001, 0.001, 3.015); /* two nodes, one bond pair */
    s->pmat.has_critical_stretch = 1;
    s->pmat.critical_stretch = 0.01;
    struct vl_peri_plan *p = NULL;
    struct vl_peri_state *st = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    EXPECT(p->n == 2 && p->nb == 2);
    EXPECT(vl_peri_state_new(p, s, &st, &err) == VL_OK);
    st->y[3] = p->X[2] + 0.009e-3; /* s = 0.009: intact */
    vl_peri_forces(p, st, 0.0);
    EXPECT(st->alive[0] && st->alive[1]);
    double e_before = vl_peri_strain_energy(p, st);
    EXPECT(e_before > 0.0);
    st->y[3] = p->X[2] + 0.011e-3; /* s = 0.011: breaks */
    double e_at = vl_peri_strain_energy(p, st);
    double diss = vl_peri_forces(p, st, 0.0);
    EXPECT(!st->alive[0] && !st->alive[1]);
    EXPECT_REL(diss, e_at, 1e-12);
    st->y[3] = p->X[2] + 0.005e-3; /* back to s = 0.005: stays broken, no force */
    vl_peri_forces(p, st, 0.0);
    EXPECT(!st->alive[0] && st->f[0] == 0.0 && st->f[3] == 0.0);
    EXPECT_NEAR(vl_peri_strain_energy(p, st), 0.0, 0.0);
    double dmg[2];
    vl_peri_damage(p, st, dmg);
    EXPECT_NEAR(dmg[0], 1.0, 1e-15);
    EXPECT_NEAR(vl_peri_broken_fraction(p, st), 1.0, 0.0);
    vl_peri_state_free(st);
    vl_peri_plan_free(p);
    free(s);
}

int main(void)
{
    RUN(sls_closed_forms);
    RUN(plastic_closed_forms);
    RUN(kernels_are_gradients);
    RUN(fracture_irreversible);
    UNIT_END();
}
