/* SPDX-License-Identifier: MIT */
/* material/law_entropic.c: entropic rubber (physics.md 1.3c), registered as "entropic"
 * (velum/law.h): a neo-Hookean layer whose modulus mu(theta) = mu0 theta/theta0 (theta >= 0)
 * follows the temperature, with mu0 the shear modulus at the reference temperature. */

#include "velum/law.h"
#include "velum/material.h"

static double modulus_at(const struct vl_layer *L, double theta)
{
    double th = theta > 0.0 ? theta : 0.0;
    return L->shear_modulus * th / L->reference_temperature;
}

static int check(const struct vl_layer *L)
{
    return vl_law_pos(L->shear_modulus) && vl_law_pos(L->reference_temperature);
}

static void energy(const struct vl_layer *L, double l1, double l2, double theta,
                   struct vl_mat_w *acc)
{
    vl_law_neo_hookean_add(modulus_at(L, theta), L, l1, l2, theta, acc);
}

static int taut(const struct vl_layer *L, double theta, struct vl_mat_taut *t)
{
    double mu = L->shear_modulus;
    mu *= (theta > 0.0 ? theta : 0.0) / L->reference_temperature;
    vl_law_neo_hookean_taut(mu, L, theta, t);
    return 1;
}

const struct vl_law_def vl_law_entropic = {
    .name = "entropic",
    .id = VL_LAW_ENTROPIC,
    .check = check,
    .energy = energy,
    .modulus_h = vl_law_neo_hookean_modulus_h, /* at the reference temperature: 4 mu0 h */
    .width = vl_law_neo_hookean_width, /* mu scales W, not where dW/dl2 vanishes */
    .taut = taut,
};
