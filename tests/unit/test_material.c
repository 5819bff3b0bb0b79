/* SPDX-License-Identifier: MIT */
/* test_material.c: unit tests of the membrane constitutive module (solver/material).
 *
 * Derivatives against finite differences, the closed forms B1-B3 and the state map B4 of
 * physics.md section 6, continuity across the state boundaries, frame invariance, thermal
 * behaviour (zero stress at the thermal stretch, entropic modulus, laminate alpha*, Gough-Joule
 * inversion) and finite outputs for extreme inputs. */

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "unit.h"
#include "velum/material.h"

#define T0 293.15

/* ---- material builders ---- */

static struct vl_layer layer_nh(double mu, double h, double alpha, double theta0)
{
    struct vl_layer L;
    memset(&L, 0, sizeof L);
    L.law = VL_LAW_NEO_HOOKEAN;
    L.shear_modulus = mu;
    L.thickness = h;
    L.density = 1000.0;
    L.expansion = alpha;
    L.reference_temperature = theta0;
    return L;
}

static struct vl_layer layer_ent(double mu0, double h, double alpha, double theta0)
{
    struct vl_layer L = layer_nh(mu0, h, alpha, theta0);
    L.law = VL_LAW_ENTROPIC;
    L.density = 930.0;
    return L;
}

static struct vl_layer layer_mr(double c1, double c2, double h, double alpha, double theta0)
{
    struct vl_layer L = layer_nh(0.0, h, alpha, theta0);
    L.law = VL_LAW_MOONEY_RIVLIN;
    L.c1 = c1;
    L.c2 = c2;
    return L;
}

static struct vl_layer layer_svk(double E, double nu, double h, double alpha, double theta0,
                                 double rho)
{
    struct vl_layer L = layer_nh(0.0, h, alpha, theta0);
    L.law = VL_LAW_SVK;
    L.young = E;
    L.poisson = nu;
    L.density = rho;
    return L;
}

static struct vl_mem_material single(struct vl_layer L)
{
    struct vl_mem_material m;
    memset(&m, 0, sizeof m);
    m.law = L.law;
    m.wrinkling = 1;
    m.n_layers = 1;
    m.layers[0] = L;
    return m;
}

static struct vl_mem_material laminate2(struct vl_layer a, struct vl_layer b)
{
    struct vl_mem_material m;
    memset(&m, 0, sizeof m);
    m.law = VL_LAW_LAMINATE;
    m.wrinkling = 1;
    m.n_layers = 2;
    m.layers[0] = a;
    m.layers[1] = b;
    return m;
}

/* Mylar 2.5 um + Al 0.1 um (physics.md 1.3d) */
static struct vl_mem_material mylar_al(void)
{
    return laminate2(layer_svk(4.8e9, 0.38, 2.5e-6, 1.7e-5, T0, 1390.0),
                     layer_svk(70e9, 0.33, 0.1e-6, 2.3e-5, T0, 2700.0));
}

/* 1e4 stiffness contrast: soft neo-Hookean rubber and a stiff SVK film with other alpha, theta0 */
static struct vl_mem_material contrast_svk(void)
{
    return laminate2(layer_nh(4e5, 1e-4, 2.2e-4, T0),                     /* 4 mu h = 160 N/m */
                     layer_svk(1.0e9, 0.35, 1.4e-3, 2.0e-5, 300.0, 1400)); /* ~1.6e6 N/m */
}

/* 1e4 contrast between two incompressible layers (neo-Hookean, Mooney-Rivlin) */
static struct vl_mem_material contrast_mr(void)
{
    return laminate2(layer_nh(1e5, 1e-4, 3e-4, 280.0),
                     layer_mr(3e8, 0.5e8, 1.4e-4, 1e-5, T0)); /* 8 (c1+c2) h / (4 mu h) = 1e4 */
}

struct mcase {
    const char *name;
    struct vl_mem_material m;
    double theta[2]; /* a reference and a non-reference temperature */
};

static int make_cases(struct mcase *c)
{
    int n = 0;
    c[n++] = (struct mcase){"neo_hookean", single(layer_nh(4e5, 1e-4, 2e-4, T0)), {T0, 393.15}};
    c[n++] = (struct mcase){"mooney_rivlin", single(layer_mr(1.6e5, 0.4e5, 1e-4, 2e-4, T0)),
                            {T0, 393.15}};
    c[n++] = (struct mcase){"svk", single(layer_svk(4.8e9, 0.38, 2.5e-6, 1.7e-5, T0, 1390)),
                            {T0, 493.15}};
    c[n++] = (struct mcase){"entropic", single(layer_ent(5e5, 1e-3, 2.2e-4, 293.0)),
                            {293.0, 400.0}};
    c[n++] = (struct mcase){"mylar_al", mylar_al(), {T0, 493.15}};
    c[n++] = (struct mcase){"contrast_svk", contrast_svk(), {T0, 360.0}};
    c[n++] = (struct mcase){"contrast_mr", contrast_mr(), {T0, 360.0}};
    return n;
}

#define MAX_CASES 8

static struct vl_mat_plan plan_of(const struct vl_mem_material *m)
{
    struct vl_mat_plan p;
    struct vl_error err;
    memset(&err, 0, sizeof err);
    int rc = vl_mat_plan_init(&p, m, &err);
    if (rc != VL_OK)
        fprintf(stderr, "plan_init: %s\n", err.msg);
    return p;
}

/* ---- kinematics helpers ---- */

/* 3-D rotation from axis (normalised here) and angle */
static void rotation(const double ax[3], double ang, double R[3][3])
{
    double n = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    double x = ax[0] / n;
    double y = ax[1] / n;
    double z = ax[2] / n;
    double c = cos(ang);
    double s = sin(ang);
    double t = 1.0 - c;
    R[0][0] = c + x * x * t;
    R[0][1] = x * y * t - z * s;
    R[0][2] = x * z * t + y * s;
    R[1][0] = y * x * t + z * s;
    R[1][1] = c + y * y * t;
    R[1][2] = y * z * t - x * s;
    R[2][0] = z * x * t - y * s;
    R[2][1] = z * y * t + x * s;
    R[2][2] = c + z * z * t;
}

static void matvec(double R[3][3], const double v[3], double out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2];
}

/* F = Q [l1 e1 (x) v1 + l2 e2 (x) v2], v1 = (cos phi, sin phi): principal stretches l1, l2 along
 * reference direction phi, then a 3-D rotation about axis ax by ang. */
static void make_F(double l1, double l2, double phi, const double ax[3], double ang, double f1[3],
                   double f2[3])
{
    double c = cos(phi);
    double s = sin(phi);
    /* F0 = diag(l1, l2) R(-phi): columns F0 e1 = (l1 c, -l2 s, 0), F0 e2 = (l1 s, l2 c, 0) */
    double a1[3] = {l1 * c, -l2 * s, 0.0};
    double a2[3] = {l1 * s, l2 * c, 0.0};
    double R[3][3];
    rotation(ax, ang, R);
    matvec(R, a1, f1);
    matvec(R, a2, f2);
}

static const double AX[3] = {0.3, -0.5, 0.8};

static double maxabs6(const double a[3], const double b[3])
{
    double m = 0.0;
    for (int i = 0; i < 3; i++)
        m = fmax(m, fmax(fabs(a[i]), fabs(b[i])));
    return m;
}

static int all_finite(const struct vl_mat_eval *e)
{
    int ok = isfinite(e->W) && isfinite(e->stiffness) && e->stiffness > 0.0 &&
             isfinite(e->width) && isfinite(e->lam[0]) && isfinite(e->lam[1]) &&
             isfinite(e->tension[0]) && isfinite(e->tension[1]) && e->state >= VL_TAUT &&
             e->state <= VL_SLACK;
    for (int i = 0; i < 3; i++)
        ok = ok && isfinite(e->P1[i]) && isfinite(e->P2[i]);
    return ok;
}

/* ---- 1. law derivatives against finite differences of W ---- */

/* Central differences: step 1e-6 l for first derivatives (truncation ~1e-12, rounding
 * eps |W| / h ~ 1e-10 of the modulus scale); second differences at steps 1e-3 l and 2e-3 l,
 * Richardson-extrapolated (truncation O(h^4) ~ 1e-11, rounding ~2 eps |W| / h^2 ~ 1e-9 of |W|,
 * which at l = 6 is ~300 modulus_h, so ~1e-7 of the modulus). Both are far below the 1e-6 relative tolerance, measured against
 * max(|value|, modulus_h) so that derivatives that vanish (e.g. W1 at the natural state) are
 * compared on the scale of the law's stiffness. */
TEST(law_derivatives_fd)
{
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    const double pts[][2] = {{1.3, 0.9}, {2.5, 1.7}, {0.8, 0.6}, {4.0, 3.0}, {1.05, 1.02},
                             {6.0, 0.5}};
    for (int k = 0; k < n; k++) {
        struct vl_mat_plan p = plan_of(&c[k].m);
        for (int t = 0; t < 2; t++) {
            double th = c[k].theta[t];
            for (size_t q = 0; q < sizeof pts / sizeof pts[0]; q++) {
                double a = pts[q][0];
                double b = pts[q][1];
                struct vl_mat_w w, wp, wm, w2p, w2m, wpp, wpm, wmp, wmm;
                vl_mat_energy(&p, a, b, th, &w);
                double sc = p.modulus_h;
                double h1 = 1e-6 * a;
                double h2 = 1e-6 * b;
                vl_mat_energy(&p, a + h1, b, th, &wp);
                vl_mat_energy(&p, a - h1, b, th, &wm);
                vl_mat_energy(&p, a, b + h2, th, &w2p);
                vl_mat_energy(&p, a, b - h2, th, &w2m);
                double d1 = (wp.W - wm.W) / (2 * h1);
                double d2 = (w2p.W - w2m.W) / (2 * h2);
                EXPECT_NEAR(w.W1, d1, 1e-6 * fmax(fabs(d1), sc));
                EXPECT_NEAR(w.W2, d2, 1e-6 * fmax(fabs(d2), sc));
                /* second derivatives: Richardson-extrapolated second differences */
                double d11 = 0, d22 = 0, d12 = 0;
                for (int r = 1; r <= 2; r++) {
                    h1 = r * 1e-3 * a;
                    h2 = r * 1e-3 * b;
                    vl_mat_energy(&p, a + h1, b, th, &wp);
                    vl_mat_energy(&p, a - h1, b, th, &wm);
                    vl_mat_energy(&p, a, b + h2, th, &w2p);
                    vl_mat_energy(&p, a, b - h2, th, &w2m);
                    vl_mat_energy(&p, a + h1, b + h2, th, &wpp);
                    vl_mat_energy(&p, a + h1, b - h2, th, &wpm);
                    vl_mat_energy(&p, a - h1, b + h2, th, &wmp);
                    vl_mat_energy(&p, a - h1, b - h2, th, &wmm);
                    double cr = r == 1 ? 4.0 / 3.0 : -1.0 / 3.0;
                    d11 += cr * (wp.W - 2 * w.W + wm.W) / (h1 * h1);
                    d22 += cr * (w2p.W - 2 * w.W + w2m.W) / (h2 * h2);
                    d12 += cr * (wpp.W - wpm.W - wmp.W + wmm.W) / (4 * h1 * h2);
                }
                EXPECT_NEAR(w.W11, d11, 1e-6 * fmax(fabs(d11), sc));
                EXPECT_NEAR(w.W22, d22, 1e-6 * fmax(fabs(d22), sc));
                EXPECT_NEAR(w.W12, d12, 1e-6 * fmax(fabs(d12), sc));
                if (unit_cur_failed) {
                    fprintf(stderr, "  case %s theta %g at (%g, %g)\n", c[k].name, th, a, b);
                    return;
                }
            }
        }
    }
}

/* ---- 2. P against the finite-difference gradient of the relaxed energy ---- */

/* Stretches (l1, l2) that put a cell of plan p firmly in the given state at theta. */
static void state_point(const struct vl_mat_plan *p, double th, int state, double scale,
                        double *l1, double *l2)
{
    double ls = vl_mat_slack_stretch(p, th);
    if (state == VL_SLACK) {
        *l1 = 0.9 * ls;
        *l2 = 0.7 * ls;
        return;
    }
    *l1 = ls * scale;
    double w = vl_mat_natural_width(p, *l1, th, NULL);
    if (state == VL_WRINKLED)
        *l2 = 0.6 * w;
    else
        *l2 = w + 0.5 * (*l1 - w);
}

static void fd_check_P(const struct vl_mat_plan *p, double th, const double f1[3],
                       const double f2[3], const char *name, int expect_state)
{
    struct vl_mat_eval e;
    vl_mat_eval(p, f1, f2, th, NULL, &e);
    EXPECT(e.state == expect_state);
    double g[6];
    double fm = maxabs6(f1, f2);
    double h = 1e-6 * fm;
    for (int j = 0; j < 6; j++) {
        double a1[3], a2[3], b1[3], b2[3];
        memcpy(a1, f1, sizeof a1);
        memcpy(a2, f2, sizeof a2);
        memcpy(b1, f1, sizeof b1);
        memcpy(b2, f2, sizeof b2);
        if (j < 3) {
            a1[j] += h;
            b1[j] -= h;
        } else {
            a2[j - 3] += h;
            b2[j - 3] -= h;
        }
        struct vl_mat_eval ea, eb;
        vl_mat_eval(p, a1, a2, th, NULL, &ea);
        vl_mat_eval(p, b1, b2, th, NULL, &eb);
        g[j] = (ea.W - eb.W) / (2 * h);
    }
    /* central-difference rounding is ~eps |W| / h ~ 1e-10 of the modulus; tolerance 1e-6 of the
     * stress, floored at 1e-3 of the modulus for (near-)zero stress */
    double tol = 1e-6 * fmax(maxabs6(e.P1, e.P2), 1e-3 * p->modulus_h);
    for (int i = 0; i < 3; i++) {
        EXPECT_NEAR(e.P1[i], g[i], tol);
        EXPECT_NEAR(e.P2[i], g[i + 3], tol);
    }
    if (unit_cur_failed)
        fprintf(stderr, "  case %s theta %g state %d (expected %d)\n", name, th, e.state,
                expect_state);
}

TEST(piola_fd_all_states)
{
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    for (int k = 0; k < n; k++) {
        struct vl_mat_plan p = plan_of(&c[k].m);
        for (int t = 0; t < 2; t++) {
            double th = c[k].theta[t];
            for (int s = 0; s < 3; s++) {
                const double scales[] = {1.3, 2.0};
                for (int q = 0; q < 2; q++) {
                    double l1, l2;
                    state_point(&p, th, s, scales[q], &l1, &l2);
                    if (s != VL_SLACK && vl_mat_natural_width(&p, l1, th, NULL) <= 0.0)
                        continue; /* SVK past its width limit: only taut exists (tested below) */
                    double f1[3], f2[3];
                    make_F(l1, l2, 0.7 + q, AX, 0.9, f1, f2);
                    fd_check_P(&p, th, f1, f2, c[k].name, s);
                    if (unit_cur_failed)
                        return;
                }
            }
            /* plain energy (wrinkling off) everywhere, including compression */
            struct vl_mat_plan pp = p;
            pp.wrinkling = 0;
            const double plain[][2] = {{1.4, 0.6}, {0.9, 0.7}, {1.2, 1.2 - 1e-9}, {1.5, 1.1}};
            for (int q = 0; q < 4; q++) {
                double f1[3], f2[3];
                make_F(plain[q][0], plain[q][1], -0.4, AX, 2.1, f1, f2);
                fd_check_P(&pp, th, f1, f2, c[k].name, VL_TAUT);
                if (unit_cur_failed)
                    return;
            }
        }
    }
}

/* SVK stretched past l1^2 >= lt^2 (1+nu)/nu has no positive natural width: every l2 > 0 is taut
 * (lateral stress tensile), which the stress test W2 > 0 confirms. */
TEST(svk_past_width_limit)
{
    struct vl_mem_material m = single(layer_svk(4.8e9, 0.38, 2.5e-6, 1.7e-5, T0, 1390));
    struct vl_mat_plan p = plan_of(&m);
    double l1 = 2.5;
    EXPECT(vl_mat_natural_width(&p, l1, T0, NULL) == 0.0);
    double f1[3], f2[3];
    make_F(l1, 0.2, 0.3, AX, 0.5, f1, f2);
    struct vl_mat_w w;
    vl_mat_energy(&p, l1, 0.2, T0, &w);
    EXPECT(w.W2 > 0.0);
    fd_check_P(&p, T0, f1, f2, "svk limit", VL_TAUT);
}

/* ---- 3. closed forms B1-B3 (physics.md 6; membrane-anchors 2.1) ---- */

/* Exact formulas evaluated in floating point: 1e-12 relative covers the few roundings of the
 * stretch, root and energy evaluation. */
TEST(closed_forms_b1_b3)
{
    const double mu = 4e5;
    const double h = 1e-4;
    const double c1 = 1.6e5;
    const double c2 = 0.4e5;
    struct vl_mem_material mn = single(layer_nh(mu, h, 0.0, T0));
    struct vl_mem_material mm = single(layer_mr(c1, c2, h, 0.0, T0));
    struct vl_mat_plan pn = plan_of(&mn);
    struct vl_mat_plan pm = plan_of(&mm);
    const double ls[] = {1.1, 2.0, 4.0};
    for (int i = 0; i < 3; i++) {
        double l = ls[i];
        double wn = pow(l, -0.5);
        struct vl_mat_eval e;
        double f1[3] = {l, 0, 0};
        double f2u[3] = {0, wn, 0};
        double f2e[3] = {0, l, 0};
        double f2s[3] = {0, 1, 0};
        /* B1 uniaxial at the natural width: taut (not wrinkled), N = mu h (l - l^-2) */
        EXPECT_REL(vl_mat_natural_width(&pn, l, T0, NULL), wn, 1e-12);
        vl_mat_eval(&pn, f1, f2u, T0, NULL, &e);
        EXPECT(e.state == VL_TAUT);
        EXPECT_REL(e.P1[0], mu * h * (l - pow(l, -2)), 1e-12);
        EXPECT(fabs(e.P2[1]) <= 1e-12 * mu * h);
        EXPECT(fabs(e.tension[1]) <= 1e-12 * mu * h);
        EXPECT_REL(e.tension[0], mu * h * (l - pow(l, -2)) / wn, 1e-12);
        /* B2 equibiaxial: N = mu h (l - l^-5) on both axes */
        vl_mat_eval(&pn, f1, f2e, T0, NULL, &e);
        EXPECT(e.state == VL_TAUT);
        EXPECT_REL(e.P1[0], mu * h * (l - pow(l, -5)), 1e-12);
        EXPECT_REL(e.P2[1], mu * h * (l - pow(l, -5)), 1e-12);
        /* Cauchy membrane stress sigma h = N / l: mu h (l^2 - l^-4)/l ... tension = N / l */
        EXPECT_REL(e.tension[0], mu * h * (l - pow(l, -5)) / l, 1e-12);
        /* B3 pure shear (l2 = 1): N1 = mu h (l - l^-3) */
        vl_mat_eval(&pn, f1, f2s, T0, NULL, &e);
        EXPECT(e.state == VL_TAUT);
        EXPECT_REL(e.P1[0], mu * h * (l - pow(l, -3)), 1e-12);

        /* Mooney-Rivlin (membrane-anchors 2.1) */
        EXPECT_REL(vl_mat_natural_width(&pm, l, T0, NULL), wn, 1e-12);
        vl_mat_eval(&pm, f1, f2u, T0, NULL, &e);
        EXPECT(e.state == VL_TAUT);
        EXPECT_REL(e.P1[0], 2 * h * (l - pow(l, -2)) * (c1 + c2 / l), 1e-12);
        EXPECT(fabs(e.P2[1]) <= 1e-12 * (c1 + c2) * h);
        vl_mat_eval(&pm, f1, f2e, T0, NULL, &e);
        EXPECT_REL(e.P1[0], 2 * h * (l - pow(l, -5)) * (c1 + c2 * l * l), 1e-12);
        EXPECT_REL(e.P2[1], 2 * h * (l - pow(l, -5)) * (c1 + c2 * l * l), 1e-12);
        vl_mat_eval(&pm, f1, f2s, T0, NULL, &e);
        EXPECT_REL(e.P1[0], 2 * h * (l - pow(l, -3)) * (c1 + c2), 1e-12);

        /* the wrinkled strip (l2 below the natural width) carries the same uniaxial N */
        double f2w[3] = {0, 0.5 * wn, 0};
        vl_mat_eval(&pn, f1, f2w, T0, NULL, &e);
        EXPECT(e.state == VL_WRINKLED);
        EXPECT_REL(e.P1[0], mu * h * (l - pow(l, -2)), 1e-12);
        EXPECT_REL(e.W, 0.5 * mu * h * (l * l + 2 / l - 3), 1e-12);
        EXPECT(e.tension[1] == 0.0);
        /* tension of the relaxed surface P F^T / J with J = l1 w: N / w, whatever the mean
         * surface's indeterminate lateral stretch (contract 4; material.h) */
        EXPECT_REL(e.tension[0], mu * h * (l - pow(l, -2)) / wn, 1e-12);
        EXPECT_REL(e.width, wn, 1e-12);
    }
}

/* The reported stiffness bounds the tangent: |P(F + d) - P(F - d)| <= 2 K |d| for directions d in
 * the 6 entries of F (central difference, |d| = 1e-7 |F|: its error, O(|d|^2), is far below the
 * 1e-6 relative slack allowed). In the slack state K is the small-strain floor modulus_h. */
static unsigned long lcg_state = 12345;
static double urand(void)
{
    lcg_state = lcg_state * 6364136223846793005UL + 1442695040888963407UL;
    return (double)(lcg_state >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

TEST(stiffness_bounds_tangent)
{
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    for (int k = 0; k < n; k++) {
        struct vl_mat_plan p = plan_of(&c[k].m);
        for (int t = 0; t < 2; t++) {
            double th = c[k].theta[t];
            for (int s = 0; s < 4; s++) {
                double l1, l2;
                if (s < 3) {
                    state_point(&p, th, s, 1.6, &l1, &l2);
                    if (s != VL_SLACK && vl_mat_natural_width(&p, l1, th, NULL) <= 0.0)
                        continue;
                } else {
                    l1 = 1.4 * vl_mat_slack_stretch(&p, th); /* near-equibiaxial taut */
                    l2 = l1 * (1 - 1e-8);
                }
                double f1[3], f2[3];
                make_F(l1, l2, 0.9, AX, 1.7, f1, f2);
                struct vl_mat_eval e;
                vl_mat_eval(&p, f1, f2, th, NULL, &e);
                EXPECT(e.stiffness >= p.modulus_h);
                if (s == VL_SLACK)
                    EXPECT(e.stiffness == p.modulus_h);
                double ratio_max = 0.0;
                for (int q = 0; q < 40; q++) {
                    double d[6];
                    double nd = 0.0;
                    for (int j = 0; j < 6; j++) {
                        d[j] = urand();
                        nd += d[j] * d[j];
                    }
                    nd = sqrt(nd);
                    double hstep = 1e-7 * maxabs6(f1, f2) / nd;
                    double a1[3], a2[3], b1[3], b2[3];
                    for (int j = 0; j < 3; j++) {
                        a1[j] = f1[j] + hstep * d[j];
                        b1[j] = f1[j] - hstep * d[j];
                        a2[j] = f2[j] + hstep * d[j + 3];
                        b2[j] = f2[j] - hstep * d[j + 3];
                    }
                    struct vl_mat_eval ea, eb;
                    vl_mat_eval(&p, a1, a2, th, NULL, &ea);
                    vl_mat_eval(&p, b1, b2, th, NULL, &eb);
                    double dp = 0.0;
                    for (int j = 0; j < 3; j++) {
                        dp += (ea.P1[j] - eb.P1[j]) * (ea.P1[j] - eb.P1[j]);
                        dp += (ea.P2[j] - eb.P2[j]) * (ea.P2[j] - eb.P2[j]);
                    }
                    ratio_max = fmax(ratio_max, sqrt(dp) / (2 * hstep * nd));
                }
                EXPECT(ratio_max <= e.stiffness * (1 + 1e-6));
                if (unit_cur_failed) {
                    fprintf(stderr, "  case %s theta %g state %d: |dP/dF| %g > K %g\n",
                            c[k].name, th, s, ratio_max, e.stiffness);
                    return;
                }
            }
        }
    }
}

/* The Newton width of laminates against exact widths: layers of incompressible laws sharing one
 * thermal stretch all have w = lt^3/2 l1^-1/2 (for Mooney-Rivlin dW/dl2 carries the factor
 * (b - a^-2 b^-3)), and an SVK laminate has the exact width of physics.md 1.3d. Converged to
 * rounding: 1e-12 relative. */
TEST(newton_width_exact)
{
    struct vl_mem_material m = laminate2(layer_nh(1e5, 1e-4, 2e-4, T0),
                                         layer_mr(3e8, 0.5e8, 1.4e-4, 2e-4, T0));
    struct vl_mat_plan p = plan_of(&m);
    EXPECT(p.closed_form_width == 0);
    const double th[] = {T0, 400.0, 150.0};
    const double ls[] = {1.1, 2.0, 4.0, 6.0, 6.5};
    for (int t = 0; t < 3; t++) {
        double lt = 1 + 2e-4 * (th[t] - T0);
        EXPECT_REL(vl_mat_slack_stretch(&p, th[t]), lt, 1e-14);
        for (int i = 0; i < 5; i++) {
            double l1 = ls[i] * lt;
            double guesses[] = {-1.0, 1e-9, l1 * 0.999999, 0.3};
            for (int g = 0; g < 4; g++) {
                double guess = guesses[g];
                double w = vl_mat_natural_width(&p, l1, th[t], &guess);
                EXPECT_REL(w, lt * sqrt(lt / l1), 1e-12);
                EXPECT_REL(guess, w, 0.0);
            }
        }
    }
    /* single-layer Mooney-Rivlin with c2 < 0 uses Newton too; same exact width */
    struct vl_mem_material mneg = single(layer_mr(2e5, -0.2e5, 1e-4, 0.0, T0));
    struct vl_mat_plan pneg = plan_of(&mneg);
    EXPECT(pneg.closed_form_width == 0);
    EXPECT_REL(vl_mat_natural_width(&pneg, 2.0, T0, NULL), pow(2.0, -0.5), 1e-12);

    /* Mylar/Al: w^2 = (1 + 2e*) - nubar (l1^2 - 1 - 2e*) */
    struct vl_mem_material ma = mylar_al();
    struct vl_mat_plan pa = plan_of(&ma);
    double mub = 0, lamb = 0, qs = 0, qe = 0;
    double theta = T0 + 80.0;
    for (int k = 0; k < 2; k++) {
        const struct vl_layer *L = &ma.layers[k];
        double mu = L->young / (2 * (1 + L->poisson));
        double lam = L->young * L->poisson / (1 - L->poisson * L->poisson);
        double lt = 1 + L->expansion * (theta - T0);
        double q = L->young * L->thickness / (1 - L->poisson);
        mub += L->thickness * mu;
        lamb += L->thickness * lam;
        qs += q;
        qe += q * 0.5 * (lt * lt - 1);
    }
    double estar = qe / qs;
    double nub = lamb / (lamb + 2 * mub);
    EXPECT_REL(mub, 6979.0, 1e-3); /* physics.md 1.3d numbers (4 digits) */
    EXPECT_REL(lamb, 7922.0, 1e-3);
    EXPECT_NEAR(nub, 0.362, 5e-4);
    EXPECT_REL(vl_mat_slack_stretch(&pa, theta), sqrt(1 + 2 * estar), 1e-14);
    const double l1s[] = {1.001, 1.01, 1.1, 1.3};
    for (int i = 0; i < 4; i++) {
        double l1 = l1s[i] * sqrt(1 + 2 * estar);
        double w2 = (1 + 2 * estar) - nub * (l1 * l1 - 1 - 2 * estar);
        EXPECT_REL(vl_mat_natural_width(&pa, l1, theta, NULL), sqrt(w2), 1e-12);
    }
}

/* ---- 4. state map B4 and continuity across the state boundaries ---- */

TEST(state_map_b4)
{
    struct vl_mem_material m = single(layer_nh(4e5, 1e-4, 0.0, T0));
    struct vl_mat_plan p = plan_of(&m);
    int counts[3] = {0, 0, 0};
    for (int i = 0; i <= 60; i++) {
        double l1 = 0.5 + 2.5 * i / 60.0;
        for (int j = 1; j <= 60; j++) {
            double l2 = l1 * j / 60.0;
            double w = pow(l1, -0.5);
            if (fabs(l1 - 1) < 1e-9 || fabs(l2 - w) < 1e-9 * w)
                continue;
            int expect = l1 <= 1 ? VL_SLACK : (l2 <= w ? VL_WRINKLED : VL_TAUT);
            double f1[3], f2[3];
            make_F(l1, l2, 0.1 * i, AX, 0.05 * j, f1, f2);
            struct vl_mat_eval e;
            vl_mat_eval(&p, f1, f2, T0, NULL, &e);
            EXPECT(e.state == expect);
            counts[expect]++;
        }
    }
    EXPECT(counts[0] > 100 && counts[1] > 100 && counts[2] > 100);

    /* laminates and thermal cases against the stress-based tests (physics.md 2.1): slack iff
     * l1 <= slack stretch; wrinkled iff the unrelaxed lateral stress W2(l1, l2) < 0 */
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    for (int k = 0; k < n; k++) {
        struct vl_mat_plan q = plan_of(&c[k].m);
        double th = c[k].theta[1];
        double ls = vl_mat_slack_stretch(&q, th);
        double wcache = 0.0;
        for (int i = 0; i <= 30; i++) {
            double l1 = ls * (0.7 + 1.6 * i / 30.0);
            for (int j = 1; j <= 30; j++) {
                double l2 = l1 * j / 30.0;
                if (fabs(l1 - ls) < 1e-9 * ls)
                    continue;
                struct vl_mat_w w;
                vl_mat_energy(&q, l1, l2, th, &w);
                if (fabs(w.W2) < 1e-9 * q.modulus_h)
                    continue;
                int expect = l1 <= ls ? VL_SLACK : (w.W2 < 0 ? VL_WRINKLED : VL_TAUT);
                double f1[3], f2[3];
                make_F(l1, l2, 0.3, AX, 0.2, f1, f2);
                struct vl_mat_eval e;
                vl_mat_eval(&q, f1, f2, th, &wcache, &e);
                EXPECT(e.state == expect);
            }
        }
        if (unit_cur_failed) {
            fprintf(stderr, "  case %s\n", c[k].name);
            return;
        }
    }
}

/* Either side of a boundary at distance eps in F: |dP| <= 2 K |dF| with K the reported tangent
 * bound (P is Lipschitz with constant K; factor 2 because K is taken on one side only), and
 * |dW| <= (|P| + K |dF|) |dF|, factor 2 likewise. */
static void boundary_pair(const struct vl_mat_plan *p, double th, double la1, double la2,
                          double lb1, double lb2, int sa, int sb, const char *name)
{
    double fa1[3], fa2[3], fb1[3], fb2[3];
    make_F(la1, la2, 0.4, AX, 1.3, fa1, fa2);
    make_F(lb1, lb2, 0.4, AX, 1.3, fb1, fb2);
    struct vl_mat_eval a, b;
    vl_mat_eval(p, fa1, fa2, th, NULL, &a);
    vl_mat_eval(p, fb1, fb2, th, NULL, &b);
    EXPECT(a.state == sa);
    EXPECT(b.state == sb);
    double dF = 0.0;
    double dP = 0.0;
    for (int i = 0; i < 3; i++) {
        dF = fmax(dF, fmax(fabs(fa1[i] - fb1[i]), fabs(fa2[i] - fb2[i])));
        dP = fmax(dP, fmax(fabs(a.P1[i] - b.P1[i]), fabs(a.P2[i] - b.P2[i])));
    }
    double K = fmax(a.stiffness, b.stiffness);
    dF *= 2.0; /* max-norm to a bound of the 2-norm of the 6-vector (sqrt 6 < 2.5, generous) */
    EXPECT(dP <= 2.0 * K * dF);
    EXPECT(fabs(a.W - b.W) <= 2.0 * (maxabs6(a.P1, a.P2) * 6 + K * dF) * dF);
    if (unit_cur_failed)
        fprintf(stderr, "  case %s theta %g: states %d %d dP %g K dF %g\n", name, th, a.state,
                b.state, dP, K * dF);
}

TEST(continuity_across_boundaries)
{
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    const double eps = 1e-7;
    for (int k = 0; k < n; k++) {
        struct vl_mat_plan p = plan_of(&c[k].m);
        for (int t = 0; t < 2; t++) {
            double th = c[k].theta[t];
            double ls = vl_mat_slack_stretch(&p, th);
            const double sc[] = {1.05, 1.5, 3.0};
            for (int i = 0; i < 3; i++) {
                double l1 = ls * sc[i];
                double w = vl_mat_natural_width(&p, l1, th, NULL);
                if (w <= 0.0)
                    continue;
                boundary_pair(&p, th, l1, w * (1 + eps), l1, w * (1 - eps), VL_TAUT, VL_WRINKLED,
                              c[k].name);
            }
            /* wrinkled / slack at l1 = ls */
            boundary_pair(&p, th, ls * (1 + eps), 0.6 * ls, ls * (1 - eps), 0.6 * ls, VL_WRINKLED,
                          VL_SLACK, c[k].name);
            if (unit_cur_failed)
                return;
        }
    }
    /* the stress just inside the wrinkled region vanishes linearly: |P| = O(eps) modulus */
    struct vl_mem_material m = single(layer_nh(4e5, 1e-4, 0.0, T0));
    struct vl_mat_plan p = plan_of(&m);
    double f1[3] = {1 + eps, 0, 0};
    double f2[3] = {0, 0.5, 0};
    struct vl_mat_eval e;
    vl_mat_eval(&p, f1, f2, T0, NULL, &e);
    EXPECT(e.state == VL_WRINKLED);
    EXPECT_REL(e.P1[0], 4e5 * 1e-4 * ((1 + eps) - pow(1 + eps, -2)), 1e-6);
    EXPECT(e.P1[0] <= 4.0 * eps * p.modulus_h);
}

/* ---- 5. frame invariance ---- */

/* P, W, state and tension are computed from C and F in closed form: rotating F changes them only
 * by rounding, 1e-12 of the stress / energy scale. */
TEST(frame_invariance)
{
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    const double ax2[3] = {-0.7, 0.2, 0.4};
    double R[3][3];
    rotation(ax2, 2.3, R);
    for (int k = 0; k < n; k++) {
        struct vl_mat_plan p = plan_of(&c[k].m);
        double th = c[k].theta[1];
        for (int s = 0; s < 3; s++) {
            double l1, l2;
            state_point(&p, th, s, 1.7, &l1, &l2);
            double f1[3], f2[3], g1[3], g2[3];
            make_F(l1, l2, 1.1, AX, 0.6, f1, f2);
            matvec(R, f1, g1);
            matvec(R, f2, g2);
            struct vl_mat_eval a, b;
            vl_mat_eval(&p, f1, f2, th, NULL, &a);
            vl_mat_eval(&p, g1, g2, th, NULL, &b);
            EXPECT(a.state == s);
            EXPECT(a.state == b.state);
            double sc = p.modulus_h;
            EXPECT_NEAR(a.W, b.W, 1e-12 * fmax(fabs(a.W), sc));
            EXPECT_NEAR(a.tension[0], b.tension[0], 1e-12 * fmax(fabs(a.tension[0]), sc));
            EXPECT_NEAR(a.tension[1], b.tension[1], 1e-12 * fmax(fabs(a.tension[0]), sc));
            EXPECT_NEAR(a.lam[0], b.lam[0], 1e-14);
            EXPECT_NEAR(a.lam[1], b.lam[1], 1e-14);
            double r1[3], r2[3];
            matvec(R, a.P1, r1);
            matvec(R, a.P2, r2);
            for (int i = 0; i < 3; i++) {
                EXPECT_NEAR(b.P1[i], r1[i], 1e-12 * fmax(maxabs6(a.P1, a.P2), sc));
                EXPECT_NEAR(b.P2[i], r2[i], 1e-12 * fmax(maxabs6(a.P1, a.P2), sc));
            }
        }
        if (unit_cur_failed) {
            fprintf(stderr, "  case %s\n", c[k].name);
            return;
        }
    }
}

/* ---- 6. thermal behaviour ---- */

TEST(thermal_zero_stress)
{
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    for (int k = 0; k < n; k++) {
        if (c[k].m.n_layers != 1)
            continue;
        struct vl_mat_plan p = plan_of(&c[k].m);
        double th = c[k].theta[1];
        double lt = vl_mat_thermal_stretch(&c[k].m.layers[0], th);
        EXPECT(lt != 1.0);
        EXPECT_REL(vl_mat_slack_stretch(&p, th), lt, 0.0);
        double f1[3], f2[3];
        make_F(lt, lt, 0.2, AX, 0.7, f1, f2);
        struct vl_mat_eval e;
        vl_mat_eval(&p, f1, f2, th, NULL, &e);
        EXPECT(e.state == VL_SLACK);
        struct vl_mat_plan pp = p;
        pp.wrinkling = 0;
        vl_mat_eval(&pp, f1, f2, th, NULL, &e);
        EXPECT(e.state == VL_TAUT);
        /* zero up to the rounding of lt in F: 1e-12 of the modulus */
        EXPECT(maxabs6(e.P1, e.P2) <= 1e-12 * p.modulus_h);
        EXPECT(fabs(e.W) <= 1e-12 * p.modulus_h);
        if (unit_cur_failed) {
            fprintf(stderr, "  case %s\n", c[k].name);
            return;
        }
    }
}

TEST(entropic_modulus_proportional_to_theta)
{
    struct vl_mem_material m = single(layer_ent(5e5, 1e-3, 0.0, 293.0));
    struct vl_mat_plan p = plan_of(&m);
    double f1[3], f2[3];
    make_F(2.0, 0.9, 0.3, AX, 0.4, f1, f2);
    struct vl_mat_eval e0;
    vl_mat_eval(&p, f1, f2, 293.0, NULL, &e0);
    EXPECT(e0.state == VL_TAUT);
    const double th[] = {5.0, 150.0, 600.0};
    for (int i = 0; i < 3; i++) {
        struct vl_mat_eval e;
        vl_mat_eval(&p, f1, f2, th[i], NULL, &e);
        EXPECT_REL(e.W, e0.W * th[i] / 293.0, 1e-13);
        for (int j = 0; j < 3; j++) {
            EXPECT_NEAR(e.P1[j], e0.P1[j] * th[i] / 293.0, 1e-13 * maxabs6(e0.P1, e0.P2));
            EXPECT_NEAR(e.P2[j], e0.P2[j] * th[i] / 293.0, 1e-13 * maxabs6(e0.P1, e0.P2));
        }
    }
    /* plan modulus at theta0: E = 3 mu, nu = 1/2 */
    EXPECT_REL(p.modulus_h, 4 * 5e5 * 1e-3, 1e-15);
}

/* alpha* of the Mylar/Al laminate (physics.md 1.3d, B9): the equibiaxial slack stretch is
 * sqrt(sum Q lt^2 / sum Q), Q = E h/(1-nu); (ls - 1)/dtheta -> alpha* = 1.91e-5 (3 digits, so
 * 3e-3 relative; the O(alpha dtheta) = 2e-5 nonlinearity is far smaller). */
TEST(laminate_alpha_star)
{
    struct vl_mem_material m = mylar_al();
    struct vl_mat_plan p = plan_of(&m);
    double dth = 1.0;
    double ls = vl_mat_slack_stretch(&p, T0 + dth);
    EXPECT_REL((ls - 1.0) / dth, 1.91e-5, 3e-3);
    EXPECT_REL(vl_mat_slack_stretch(&p, T0), 1.0, 1e-15);
    /* larger heating: the uniaxial tension W1(l1, w(l1)) vanishes at ls and is positive above */
    double th = T0 + 100.0;
    ls = vl_mat_slack_stretch(&p, th);
    struct vl_mat_w w;
    vl_mat_energy(&p, ls, ls, th, &w);
    EXPECT(fabs(w.W1) <= 1e-12 * p.modulus_h);
    EXPECT(fabs(w.W2) <= 1e-12 * p.modulus_h);
    double l1 = ls * (1 + 1e-6);
    double wd = vl_mat_natural_width(&p, l1, th, NULL);
    EXPECT_REL(wd, ls, 1e-6);
    vl_mat_energy(&p, l1, wd, th, &w);
    EXPECT(w.W1 > 0.0);
    EXPECT(w.W1 < 1e-5 * p.modulus_h);
    EXPECT(vl_mat_natural_width(&p, ls * (1 - 1e-9), th, NULL) == 0.0);
    /* B9: clamped at equibiaxial pre-stretch lp, N -> 0 at dtheta_c ~ (lp - 1)/alpha* */
    double lp = 1.0 + 1e-3;
    double f1[3] = {lp, 0, 0};
    double f2[3] = {0, lp, 0};
    struct vl_mat_eval e;
    vl_mat_eval(&p, f1, f2, T0 + 0.9 * 1e-3 / 1.91e-5, NULL, &e);
    EXPECT(e.state == VL_TAUT);
    EXPECT(e.P1[0] > 0.0);
    vl_mat_eval(&p, f1, f2, T0 + 1.1 * 1e-3 / 1.91e-5, NULL, &e);
    EXPECT(e.state == VL_SLACK);
    EXPECT(e.P1[0] == 0.0);
    /* single-layer SVK B9 formula N = h E (lp^2 - lt^2) lp / (2 (1 - nu)) */
    struct vl_mem_material ms = single(layer_svk(4.8e9, 0.38, 2.5e-6, 1.7e-5, T0, 1390));
    struct vl_mat_plan ps = plan_of(&ms);
    double lt = 1 + 1.7e-5 * 30.0;
    vl_mat_eval(&ps, f1, f2, T0 + 30.0, NULL, &e);
    EXPECT_REL(e.P1[0], 2.5e-6 * 4.8e9 * (lp * lp - lt * lt) * lp / (2 * (1 - 0.38)), 1e-12);
}

/* Uniaxial tension of the entropic strip at its natural width (physics.md 1.3c, B11). */
static double gj_N(const struct vl_mat_plan *p, double l, double th)
{
    double w = vl_mat_natural_width(p, l, th, NULL);
    double f1[3] = {l, 0, 0};
    double f2[3] = {0, w, 0};
    struct vl_mat_eval e;
    vl_mat_eval(p, f1, f2, th, NULL, &e);
    return e.P1[0];
}

TEST(gough_joule)
{
    const double mu0 = 5e5, h = 1e-3, alpha = 2.2e-4, th0 = 293.0;
    struct vl_mem_material m = single(layer_ent(mu0, h, alpha, th0));
    struct vl_mat_plan p = plan_of(&m);
    const double ls[] = {1.05, 1.5, 3.0};
    const double ths[] = {250.0, 293.0, 350.0};
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double l = ls[i];
            double th = ths[j];
            double lt = 1 + alpha * (th - th0);
            double le = l / lt;
            double w = vl_mat_natural_width(&p, l, th, NULL);
            double f1[3] = {l, 0, 0};
            double f2[3] = {0, w, 0};
            struct vl_mat_eval e;
            vl_mat_eval(&p, f1, f2, th, NULL, &e);
            EXPECT(e.state == VL_TAUT); /* at exactly the natural width: not wrinkled */
            EXPECT_REL(e.P1[0], (th / th0) * mu0 * h * lt * lt * (le - 1 / (le * le)), 1e-12);
        }
    }
    /* inversion stretch: dN/dtheta = 0 at theta0, from the energy (central difference in theta
     * with 0.01 K: relative truncation (0.01/293)^2 ~ 1e-9) by bisection in l */
    double dth = 0.01;
    double lo = 1.01, hi = 1.2;
    double dlo = gj_N(&p, lo, th0 + dth) - gj_N(&p, lo, th0 - dth);
    /* below the inversion thermal expansion wins (heating at fixed length lowers N), above it the
     * entropic stiffening wins */
    EXPECT(dlo < 0.0);
    EXPECT(gj_N(&p, hi, th0 + dth) - gj_N(&p, hi, th0 - dth) > 0.0);
    for (int it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        double dm = gj_N(&p, mid, th0 + dth) - gj_N(&p, mid, th0 - dth);
        if ((dm > 0) == (dlo > 0)) {
            lo = mid;
            dlo = dm;
        } else {
            hi = mid;
        }
    }
    double lnum = 0.5 * (lo + hi);
    /* closed-form root of (l - l^-2) = alpha theta0 (4 l^-2 - l) */
    double a = 1.01, b = 1.2;
    for (int it = 0; it < 100; it++) {
        double mid = 0.5 * (a + b);
        double g = (mid - 1 / (mid * mid)) - alpha * th0 * (4 / (mid * mid) - mid);
        if (g < 0)
            a = mid;
        else
            b = mid;
    }
    double lcf = 0.5 * (a + b);
    EXPECT_NEAR(lnum, lcf, 1e-6);
    EXPECT_NEAR(lcf, 1.057, 5e-4);
}

/* ---- 7. plan, extreme inputs ---- */

TEST(plan_init_values)
{
    struct vl_mem_material m = mylar_al();
    struct vl_mat_plan p = plan_of(&m);
    EXPECT_REL(p.h_total, 2.6e-6, 1e-15);
    EXPECT_REL(p.rho_h, 1390 * 2.5e-6 + 2700 * 0.1e-6, 1e-15);
    EXPECT_REL(p.modulus_h, 4.8e9 * 2.5e-6 / (1 - 0.38 * 0.38) + 70e9 * 1e-7 / (1 - 0.33 * 0.33),
               1e-15);
    EXPECT(p.closed_form_width == 0);
    EXPECT(p.wrinkling == 1);
    struct vl_mem_material mm = single(layer_mr(1.6e5, 0.4e5, 1e-4, 0.0, T0));
    struct vl_mat_plan pm = plan_of(&mm);
    EXPECT_REL(pm.modulus_h, 3 * 2 * (1.6e5 + 0.4e5) * 1e-4 / 0.75, 1e-15);
    EXPECT(pm.closed_form_width == 1);
    struct vl_mem_material mn = single(layer_nh(4e5, 1e-4, 0.0, T0));
    mn.wrinkling = 0;
    struct vl_mat_plan pn = plan_of(&mn);
    EXPECT(pn.closed_form_width == 1);
    EXPECT(pn.wrinkling == 0);
    EXPECT_REL(pn.rho_h, 0.1, 1e-15);
    /* internal inconsistencies are refused */
    struct vl_error err;
    memset(&err, 0, sizeof err);
    struct vl_mem_material bad = mn;
    bad.layers[0].thickness = 0.0;
    EXPECT(vl_mat_plan_init(&pn, &bad, &err) == VL_EINTERNAL);
    memset(&err, 0, sizeof err);
    bad = mn;
    bad.n_layers = 0;
    EXPECT(vl_mat_plan_init(&pn, &bad, &err) == VL_EINTERNAL);
    memset(&err, 0, sizeof err);
    bad = m;
    bad.layers[1].law = VL_LAW_LAMINATE;
    EXPECT(vl_mat_plan_init(&pn, &bad, &err) == VL_EINTERNAL);
    EXPECT(strlen(err.msg) > 0);
}

TEST(extreme_inputs_finite)
{
    struct mcase c[MAX_CASES];
    int n = make_cases(c);
    const double ths[] = {5.0, 600.0, 293.15};
    for (int k = 0; k < n; k++) {
        for (int wr = 0; wr < 2; wr++) {
            struct vl_mat_plan p = plan_of(&c[k].m);
            p.wrinkling = wr;
            for (int t = 0; t < 3; t++) {
                double th = ths[t];
                double wcache = 0.0;
                const double F[][2] = {{6.0, 5.9}, {6.0, 0.3}, {6.0, 1e-9}, {1.0, 1e-300},
                                       {1e-8, 1e-9}, {7.0, 7.0}, {0.0, 0.0}};
                for (size_t q = 0; q < sizeof F / sizeof F[0]; q++) {
                    double f1[3], f2[3];
                    make_F(F[q][0], F[q][1], 0.5, AX, 0.3, f1, f2);
                    struct vl_mat_eval e;
                    vl_mat_eval(&p, f1, f2, th, &wcache, &e);
                    EXPECT(all_finite(&e));
                    EXPECT(e.width >= 0.0 && e.width <= e.lam[0]);
                    EXPECT(isfinite(wcache));
                }
                /* parallel columns (J = 0), zero, NaN and infinite F */
                double a[3] = {3.0, 1.0, 0.5};
                double z[3] = {0, 0, 0};
                double nanv[3] = {NAN, 1, 0};
                double infv[3] = {INFINITY, 0, 0};
                double big[3] = {1e200, 0, 0};
                struct vl_mat_eval e;
                vl_mat_eval(&p, a, a, th, &wcache, &e);
                EXPECT(all_finite(&e));
                vl_mat_eval(&p, z, z, th, &wcache, &e);
                EXPECT(all_finite(&e));
                vl_mat_eval(&p, nanv, a, th, &wcache, &e);
                EXPECT(all_finite(&e) && e.state == VL_SLACK && e.P1[0] == 0.0);
                vl_mat_eval(&p, a, infv, th, &wcache, &e);
                EXPECT(all_finite(&e) && e.state == VL_SLACK);
                vl_mat_eval(&p, big, a, th, &wcache, &e);
                EXPECT(all_finite(&e));
                vl_mat_eval(&p, a, a, NAN, &wcache, &e);
                EXPECT(all_finite(&e) && e.state == VL_SLACK);
            }
            if (unit_cur_failed) {
                fprintf(stderr, "  case %s wrinkling %d\n", c[k].name, wr);
                return;
            }
        }
    }
}

/* The laminate width solve with a 1e4 contrast over the whole stretch range and temperatures:
 * the residual W2(l1, w) vanishes to rounding (1e-9 of the modulus scale: the terms of W2 are up
 * to ~l1^3 modulus_h and cancel), w in (0, l1), warm start or not. */
TEST(contrast_width_robust)
{
    struct vl_mem_material ms[2] = {contrast_svk(), contrast_mr()};
    const double ths[] = {5.0, 293.15, 600.0};
    for (int k = 0; k < 2; k++) {
        struct vl_mat_plan p = plan_of(&ms[k]);
        for (int t = 0; t < 3; t++) {
            double th = ths[t];
            double ls = vl_mat_slack_stretch(&p, th);
            EXPECT(isfinite(ls) && ls > 0);
            double cache = 0.0;
            for (int i = 1; i <= 80; i++) {
                double l1 = ls * (1 + 1e-6) + (6.5 - ls) * i / 80.0 * (i % 2 ? 1 : 0.5);
                double w = vl_mat_natural_width(&p, l1, th, &cache);
                double wc = vl_mat_natural_width(&p, l1, th, NULL);
                EXPECT(isfinite(w) && w > 0 && w < l1);
                EXPECT_REL(w, wc, 1e-12);
                struct vl_mat_w e;
                vl_mat_energy(&p, l1, w, th, &e);
                EXPECT(fabs(e.W2) <= 1e-9 * p.modulus_h * l1 * l1 * l1);
                EXPECT(e.W1 > 0.0);
            }
            EXPECT(vl_mat_natural_width(&p, ls * 0.999, th, NULL) == 0.0);
        }
    }
}

int main(void)
{
    RUN(law_derivatives_fd);
    RUN(piola_fd_all_states);
    RUN(svk_past_width_limit);
    RUN(closed_forms_b1_b3);
    RUN(stiffness_bounds_tangent);
    RUN(newton_width_exact);
    RUN(state_map_b4);
    RUN(continuity_across_boundaries);
    RUN(frame_invariance);
    RUN(thermal_zero_stress);
    RUN(entropic_modulus_proportional_to_theta);
    RUN(laminate_alpha_star);
    RUN(gough_joule);
    RUN(plan_init_values);
    RUN(extreme_inputs_finite);
    RUN(contrast_width_robust);
    UNIT_END();
}
