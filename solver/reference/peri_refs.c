/* SPDX-License-Identifier: MIT */
/* reference/peri_refs.c: closed-form peridynamic references (physics.md 6).
 *
 * griffith P4: mode-I Griffith criterion for a centre crack of length 2a under remote tension
 *          sigma perpendicular to it, plane stress: the crack grows when the energy release
 *          rate G = K^2 / E reaches G0, K = sigma sqrt(pi a) in an infinite plate (Griffith
 *          1921, Phil. Trans. R. Soc. A 221:163; Irwin 1957), so sigma_c = sqrt(E G0 / (pi a)).
 *          A strip of width W raises K by sqrt(sec(pi a / W)) (Feddersen 1966, ASTM STP 410,
 *          p. 77; Tada, Paris & Irwin, The Stress Analysis of Cracks Handbook, 3rd ed. 2000,
 *          p. 39: within 0.3% for 2a/W <= 0.7, from memory). G0 of the bond-based model with
 *          critical stretch s0: G0 = 9 E s0^2 delta / (4 pi) (physics.md 5.2, after Ha & Bobaru
 *          2010, Int. J. Fract. 162:229).
 * The wave_speed reference (P3) is in solver/peri/peri_run.c. */
#include "velum/peri_refs.h"

#include <math.h>

#define PI 3.14159265358979323846

const char vl_ref_griffith_source[] =
    "Griffith 1921 / Irwin 1957, plane stress: sigma_c = sqrt(E G0 / (pi a)) for a centre crack "
    "2a, times 1/sqrt(sec(pi a / W)) for the strip width W (Feddersen 1966; Tada, Paris & Irwin "
    "2000); G0 = 9 E s0^2 delta / (4 pi) from a critical stretch (physics.md 5.2, P4)";

double vl_ref_griffith_g0(double young, double s0, double horizon)
{
    return 9.0 * young * s0 * s0 * horizon / (4.0 * PI);
}

double vl_ref_griffith_stress_infinite(double young, double g0, double a)
{
    return sqrt(young * g0 / (PI * a));
}

double vl_ref_griffith_width_factor(double a, double width)
{
    return sqrt(cos(PI * a / width)); /* 1 / sqrt(sec) */
}

double vl_ref_griffith_stress(double young, double g0, double a, double width)
{
    return vl_ref_griffith_stress_infinite(young, g0, a) * vl_ref_griffith_width_factor(a, width);
}
