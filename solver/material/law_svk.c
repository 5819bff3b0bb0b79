/* SPDX-License-Identifier: MIT */
/* material/law_svk.c: the plane-stress Saint-Venant-Kirchhoff layer with thermal Green strain
 * (physics.md 1.3a), registered as "saint_venant_kirchhoff" (velum/law.h):
 * Ee_i = (li^2 - lt^2)/2, W = h [mu (Ee1^2 + Ee2^2) + (lam/2) (Ee1 + Ee2)^2],
 * mu = E/(2(1+nu)), lam = lambda* = E nu/(1-nu^2). Its taut cells take the closed form
 * S = h (2 mu E + lambda* tr E I). */

#include "velum/law.h"
#include "velum/material.h"

static int check(const struct vl_layer *L)
{
    return vl_law_pos(L->young) && isfinite(L->poisson) && L->poisson > -1.0 &&
           L->poisson < 1.0;
}

static void energy(const struct vl_layer *L, double l1, double l2, double theta,
                   struct vl_mat_w *acc)
{
    double lt = vl_law_lt(L, theta);
    double E = L->young;
    double nu = L->poisson;
    double h = L->thickness;
    double mu = E / (2.0 * (1.0 + nu));
    double lam = E * nu / (1.0 - nu * nu);
    double e1 = 0.5 * (l1 * l1 - lt * lt);
    double e2 = 0.5 * (l2 * l2 - lt * lt);
    double s1 = 2.0 * mu * e1 + lam * (e1 + e2); /* second Piola principal values / h */
    double s2 = 2.0 * mu * e2 + lam * (e1 + e2);
    acc->W += h * (mu * (e1 * e1 + e2 * e2) + 0.5 * lam * (e1 + e2) * (e1 + e2));
    acc->W1 += h * s1 * l1;
    acc->W2 += h * s2 * l2;
    acc->W11 += h * ((2.0 * mu + lam) * l1 * l1 + s1);
    acc->W22 += h * ((2.0 * mu + lam) * l2 * l2 + s2);
    acc->W12 += h * lam * l1 * l2;
}

static double modulus_h(const struct vl_layer *L)
{
    return L->young * L->thickness / (1.0 - L->poisson * L->poisson);
}

/* S2 = 0 at w^2 = lt^2 - nu (l1^2 - lt^2); 0 when the lateral stress stays tensile down to
 * l2 = 0 (stretched so far that no positive width exists) */
static double width(const struct vl_layer *L, double l1, double lt)
{
    double w2 = lt * lt - L->poisson * (l1 * l1 - lt * lt);
    return w2 > 0.0 ? sqrt(w2) : 0.0;
}

static int taut(const struct vl_layer *L, double theta, struct vl_mat_taut *t)
{
    double lt = vl_law_lt(L, theta);
    double lt2 = lt * lt;
    double h = L->thickness;
    double nu = L->poisson;
    double mu = L->young / (2.0 * (1.0 + nu));
    double lam = L->young * nu / (1.0 - nu * nu);
    t->law = VL_LAW_SVK;
    /* l2^2 >= w^2 = lt^2 (1 + nu) - nu L1 with l2^2 = tr - L1:
     * L1 < (tr - lt^2 (1 + nu)) / (1 - nu) */
    t->hi_c = lt2 * (1.0 + nu) * (1.0 + VL_MAT_FAST_BAND);
    t->hi_s = 2.0 / (1.0 - nu);
    t->a = h;
    t->b = 2.0 * mu * h;
    t->c = lam * h;
    t->w = 0.0;
    t->ilt2 = 0.0;
    return 1;
}

const struct vl_law_def vl_law_svk = {
    .name = "saint_venant_kirchhoff",
    .id = VL_LAW_SVK,
    .check = check,
    .energy = energy,
    .modulus_h = modulus_h,
    .width = width,
    .taut = taut,
};
