/* SPDX-License-Identifier: MIT */
/* velum/peri_refs.h: closed-form peridynamic references (physics.md section 6, P4), written from
 * the fracture-mechanics formulas and not from the bond code (solver/reference/peri_refs.c). */
#ifndef VELUM_PERI_REFS_H
#define VELUM_PERI_REFS_H

/* Source of the griffith reference (report.error.source). */
extern const char vl_ref_griffith_source[];

/* Critical energy release rate of the 2-D plane-stress bond-based model with critical stretch
 * s0 and horizon delta (physics.md 5.2): G0 = 9 E s0^2 delta / (4 pi). */
double vl_ref_griffith_g0(double young, double s0, double horizon);

/* Griffith's critical remote stress of a centre crack of length 2a in an infinite plate, plane
 * stress: sigma_c = sqrt(E G0 / (pi a)). */
double vl_ref_griffith_stress_infinite(double young, double g0, double a);

/* Finite-width factor of a centre crack 2a in a strip of width W under remote tension
 * (Feddersen's secant formula): K = sigma sqrt(pi a) sqrt(sec(pi a / W)), so the critical stress
 * is the infinite-plate one times 1 / sqrt(sec(pi a / W)). Needs 0 < 2a < W. */
double vl_ref_griffith_width_factor(double a, double width);

/* The critical remote stress of the strip: the two above together. */
double vl_ref_griffith_stress(double young, double g0, double a, double width);

#endif
