/* SPDX-License-Identifier: MIT */
/* material/law_mooney_rivlin.c: the incompressible Mooney-Rivlin layer (membrane-anchors 2.1)
 * with the thermal split of physics.md 1.3, registered as "mooney_rivlin" (velum/law.h):
 * W = lt^3 h [c1 (I1 - 3) + c2 (I2 - 3)], I1 = a^2 + b^2 + (ab)^-2, I2 = a^-2 + b^-2 + (ab)^2,
 * a = l1/lt, b = l2/lt. No fast path: its taut cells take the general evaluation. */

#include "velum/law.h"
#include "velum/material.h"

static int check(const struct vl_layer *L)
{
    return isfinite(L->c1) && isfinite(L->c2) && L->c1 + L->c2 > 0.0;
}

static void energy(const struct vl_layer *L, double l1, double l2, double theta,
                   struct vl_mat_w *acc)
{
    double lt = vl_law_lt(L, theta);
    double a = l1 / lt;
    double b = l2 / lt;
    double h = L->thickness;
    double c1 = L->c1;
    double c2 = L->c2;
    double p = 1.0 / (a * a * b * b);
    double q = a * a * b * b;
    double I1 = a * a + b * b + p;
    double I2 = 1.0 / (a * a) + 1.0 / (b * b) + q;
    /* dI/da, dI/db, d2I/da2, d2I/db2, d2I/dadb */
    double I1a = 2.0 * (a - p / a);
    double I1b = 2.0 * (b - p / b);
    double I2a = 2.0 * (q / a - 1.0 / (a * a * a));
    double I2b = 2.0 * (q / b - 1.0 / (b * b * b));
    double I1aa = 2.0 + 6.0 * p / (a * a);
    double I1bb = 2.0 + 6.0 * p / (b * b);
    double I1ab = 4.0 * p / (a * b);
    double I2aa = 6.0 / (a * a * a * a) + 2.0 * b * b;
    double I2bb = 6.0 / (b * b * b * b) + 2.0 * a * a;
    double I2ab = 4.0 * a * b;
    acc->W += lt * lt * lt * h * (c1 * (I1 - 3.0) + c2 * (I2 - 3.0));
    acc->W1 += lt * lt * h * (c1 * I1a + c2 * I2a);
    acc->W2 += lt * lt * h * (c1 * I1b + c2 * I2b);
    acc->W11 += lt * h * (c1 * I1aa + c2 * I2aa);
    acc->W22 += lt * h * (c1 * I1bb + c2 * I2bb);
    acc->W12 += lt * h * (c1 * I1ab + c2 * I2ab);
}

/* incompressible with mu = 2 (c1 + c2): 4 mu h */
static double modulus_h(const struct vl_layer *L)
{
    return 8.0 * (L->c1 + L->c2) * L->thickness;
}

/* dW/dl2 = 2 lt^2 h (b - a^-2 b^-3)(c1 + c2 a^2), so the neo-Hookean width lt^3/2 l1^-1/2
 * whenever c1 + c2 a^2 > 0 for all a, i.e. c1, c2 >= 0 (not both 0) */
static int has_width(const struct vl_layer *L)
{
    return L->c1 >= 0.0 && L->c2 >= 0.0 && L->c1 + L->c2 > 0.0;
}

static double width(const struct vl_layer *L, double l1, double lt)
{
    (void)L;
    return lt * sqrt(lt / l1);
}

const struct vl_law_def vl_law_mooney_rivlin = {
    .name = "mooney_rivlin",
    .id = VL_LAW_MOONEY_RIVLIN,
    .check = check,
    .energy = energy,
    .modulus_h = modulus_h,
    .width = width,
    .has_width = has_width,
};
