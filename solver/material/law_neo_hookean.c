/* SPDX-License-Identifier: MIT */
/* material/law_neo_hookean.c: the incompressible neo-Hookean layer with thermal expansion
 * (physics.md 1.3b), registered as "neo_hookean" (velum/law.h).
 *
 * W = lt^3 (mu h / 2) (a^2 + b^2 + (a b)^-2 - 3), a = l1/lt, b = l2/lt. Its natural width is
 * lt^3/2 l1^-1/2 and its taut cells take the closed form S = k lt (I - lt^6 J^-4 adj C). */

#include "velum/law.h"
#include "velum/material.h"

void vl_law_neo_hookean_add(double mu, const struct vl_layer *L, double l1, double l2,
                            double theta, struct vl_mat_w *acc)
{
    double lt = vl_law_lt(L, theta);
    double a = l1 / lt;
    double b = l2 / lt;
    double k = mu * L->thickness;
    double p = 1.0 / (a * a * b * b); /* (a b)^-2 */
    acc->W += lt * lt * lt * 0.5 * k * (a * a + b * b + p - 3.0);
    acc->W1 += lt * lt * k * (a - p / a);
    acc->W2 += lt * lt * k * (b - p / b);
    acc->W11 += lt * k * (1.0 + 3.0 * p / (a * a));
    acc->W22 += lt * k * (1.0 + 3.0 * p / (b * b));
    acc->W12 += lt * k * (2.0 * p / (a * b));
}

void vl_law_neo_hookean_taut(double mu, const struct vl_layer *L, double theta,
                             struct vl_mat_taut *t)
{
    double lt = vl_law_lt(L, theta);
    double lt2 = lt * lt;
    double k = mu * L->thickness;
    t->law = VL_LAW_NEO_HOOKEAN;
    /* w^2 = lt^3 / l1, l2^2 = J^2 / L1: l2^2 >= w^2 <=> J^4 >= lt^6 L1 */
    t->hi_c = 1.0 / (lt2 * lt2 * lt2 * (1.0 + VL_MAT_FAST_BAND));
    t->hi_s = 0.0;
    t->a = k * lt;
    t->b = k * lt * lt2;
    t->c = lt2 * lt2;
    t->w = lt * lt2 * 0.5 * k;
    t->ilt2 = 1.0 / lt2;
}

static int check(const struct vl_layer *L)
{
    return vl_law_pos(L->shear_modulus);
}

static void energy(const struct vl_layer *L, double l1, double l2, double theta,
                   struct vl_mat_w *acc)
{
    vl_law_neo_hookean_add(L->shear_modulus, L, l1, l2, theta, acc);
}

/* incompressible: E = 3 mu, nu = 1/2, so E h / (1 - nu^2) = 4 mu h */
double vl_law_neo_hookean_modulus_h(const struct vl_layer *L)
{
    return 4.0 * L->shear_modulus * L->thickness;
}

/* dW/dl2 = 0 at b = a^-1/2: w = lt^3/2 l1^-1/2 (physics.md 2.2) */
double vl_law_neo_hookean_width(const struct vl_layer *L, double l1, double lt)
{
    (void)L;
    return lt * sqrt(lt / l1);
}

static int taut(const struct vl_layer *L, double theta, struct vl_mat_taut *t)
{
    vl_law_neo_hookean_taut(L->shear_modulus, L, theta, t);
    return 1;
}

const struct vl_law_def vl_law_neo_hookean = {
    .name = "neo_hookean",
    .id = VL_LAW_NEO_HOOKEAN,
    .check = check,
    .energy = energy,
    .modulus_h = vl_law_neo_hookean_modulus_h,
    .width = vl_law_neo_hookean_width,
    .taut = taut,
};
