/* SPDX-License-Identifier: MIT */
/* velum/material.h: membrane constitutive laws and the relaxed (tension-field) energy
 * (physics.md sections 1.3 and 2).
 *
 * A law is "compiled" once per run into a vl_mat_plan (which layer kernels exist, whether a closed
 * form natural width applies); vl_mat_eval() is then called per cell per step. All quantities are
 * membrane resultants: energy per reference area (J/m^2), Piola stress per reference length (N/m).
 * The deformation gradient F (3x2) is passed as its two columns f1 = x,1 and f2 = x,2. */
#ifndef VELUM_MATERIAL_H
#define VELUM_MATERIAL_H

#include <math.h>

#include "velum/scene.h"

enum vl_cell_state { VL_TAUT = 0, VL_WRINKLED = 1, VL_SLACK = 2 };

struct vl_law_def;

struct vl_mat_plan {
    struct vl_mem_material m; /* copy of the scene's material */
    const struct vl_law_def *law[VL_MAX_LAYERS]; /* each layer's registered law (velum/law.h) */
    int wrinkling;
    int closed_form_width;    /* 1 when every layer has a closed-form natural width and n_layers==1 */
    double h_total;           /* sum of layer thicknesses */
    double rho_h;             /* mass per reference area, sum rho_k h_k */
    double modulus_h;         /* small-strain in-plane stiffness resultant, sum of E_k h_k/(1-nu_k^2)
                                 (N/m), used to scale residuals and masses */
};

/* Principal-stretch energy of the (unrelaxed) laminate at temperature theta:
 * W(l1,l2), its first derivatives W1 = dW/dl1, W2 = dW/dl2 and the second derivatives. */
struct vl_mat_w {
    double W, W1, W2, W11, W22, W12;
};

/* Output of one cell evaluation. */
struct vl_mat_eval {
    double W;          /* relaxed energy per reference area */
    double P1[3];      /* P e1: first column of the Piola resultant */
    double P2[3];      /* P e2 */
    int state;         /* enum vl_cell_state */
    double lam[2];     /* principal stretches, larger first */
    double tension[2]; /* principal values of P F^T / J of the relaxed surface (force per current
                          length), larger first: taut J = l1 l2; wrinkled J = l1 w(l1) (the
                          wrinkled sheet's own width; the mean surface's l2 < w is indeterminate)
                          and the smaller value is 0; slack both 0 */
    double stiffness;  /* an upper bound of the tangent |dP/dF| at this state (N/m), including the
                          geometric (tension) part; used for Gerschgorin masses */
    double width;      /* natural width w_theta(l1) (0 when slack) */
    double s_max;      /* largest |eigenvalue| of the second Piola resultant S (N/m): the bound of
                          the geometric (initial-stress) stiffness, the only stiffness a flat
                          sheet has across its plane; 0 when slack */
};

/* Builds the plan; VL_ESPEC-class problems were already caught by validation, so this only fails
 * on an internal inconsistency. */
int vl_mat_plan_init(struct vl_mat_plan *plan, const struct vl_mem_material *m,
                     struct vl_error *err);

/* Thermal stretch of layer k: lambda_theta = 1 + alpha (theta - theta0). */
double vl_mat_thermal_stretch(const struct vl_layer *L, double theta);

/* Unrelaxed laminate energy and derivatives at principal stretches (l1, l2) and temperature. */
void vl_mat_energy(const struct vl_mat_plan *plan, double l1, double l2, double theta,
                   struct vl_mat_w *out);

/* Natural width w_theta(l1): the l2 with dW/dl2(l1, l2) = 0 (closed form where it exists,
 * safeguarded Newton otherwise). *guess is read as a warm start (<= 0: none) and updated. Returns
 * 0 when the strip is slack at l1 (no positive-tension width exists). */
double vl_mat_natural_width(const struct vl_mat_plan *plan, double l1, double theta,
                            double *guess);

/* Slack threshold: the largest l1 at which the laminate carries no uniaxial tension (for a single
 * layer lambda_theta; for laminates the root of the uniaxial tension). */
double vl_mat_slack_stretch(const struct vl_mat_plan *plan, double theta);

/* Evaluates the relaxed (or, with wrinkling off, the plain) energy and Piola resultant at
 * F = [f1 f2]. wcache is a per-cell warm start for the Newton width solve (may be NULL). */
void vl_mat_eval(const struct vl_mat_plan *plan, const double f1[3], const double f2[3],
                 double theta, double *wcache, struct vl_mat_eval *out);

/* The force loop's evaluation: the same relaxed energy W, Piola resultant P1, P2, state and
 * principal stretches lam as vl_mat_eval (equal to rounding), without the outputs only reports
 * need (tension and width are 0). stiffness and s_max are computed only when bound != 0
 * (otherwise stiffness = modulus_h and s_max = 0): DR needs them only on steps that update its
 * masses. Taut cells of a single neo-Hookean, entropic or SVK layer take a closed form in
 * C = F^T F (physics.md 1.3: S = k lt (I - lt^6 J^-4 adj C) for neo-Hookean, S = h (2 mu E +
 * lambda tr E I) for SVK) with no principal-direction solve; every other case (wrinkled, slack,
 * near a state boundary, near collapse, other laws, laminates) calls vl_mat_eval. */
void vl_mat_eval_force(const struct vl_mat_plan *plan, const double f1[3], const double f2[3],
                       double theta, double *wcache, int bound, struct vl_mat_eval *out);

/* --- the closed-form taut kernel, inlined into the force loop ---
 *
 * vl_mat_eval_force's closed forms, split so that the force loop can inline them: the constants
 * of one law at one temperature are computed once (vl_mat_taut_init) and each sub-triangle then
 * costs a handful of products, one division (neo-Hookean) and one square root (its larger
 * principal stretch, for the divergence checks), with no call and no out-structure.
 * vl_mat_eval_force calls the same function, so both give the same bits. */

/* Relative band around a state boundary (slack or natural width) inside which the closed forms
 * leave the classification to vl_mat_eval, so both always agree on the state; far wider than the
 * rounding of either test. */
#define VL_MAT_FAST_BAND 1e-9

/* Smallest l2/l1 the closed forms take; below it (near collapse) vl_mat_eval's clamped path. */
#define VL_MAT_FAST_MIN_RATIO 1e-3

/* Constants of the closed-form taut evaluation of a single neo-Hookean, entropic or SVK layer at
 * one temperature (filled by vl_mat_taut_init; plain data, no ownership). */
struct vl_mat_taut {
    int law;       /* VL_LAW_NEO_HOOKEAN (entropic too: its modulus scaled) or VL_LAW_SVK */
    int wrinkling; /* 1: the state tests apply (else every sub-triangle is "taut") */
    double lt2;    /* lt^2, lt the thermal stretch */
    double lo2;    /* 2 lt^2 (1 + band): not slack <=> sqrt D2 > lo2 - tr */
    double hi_c;   /* SVK: lt^2 (1 + nu)(1 + band); neo-Hookean: 1 / (lt^6 (1 + band)) */
    double hi_s;   /* SVK: 2 / (1 - nu) */
    double a, b, c; /* SVK: h, 2 mu h, lambda* h; neo-Hookean: k lt, k lt^3, lt^4 (k = mu h) */
    double w, ilt2; /* neo-Hookean: W = w ((C11 + C22) / lt^2 + p - 3) with w = lt^3 k / 2, 1/lt^2 */
};

/* Fills t for the plan's law at temperature theta and returns 1 when the closed forms apply (a
 * single neo-Hookean, entropic or SVK layer, finite theta), else 0 (t untouched). */
int vl_mat_taut_init(const struct vl_mat_plan *plan, double theta, struct vl_mat_taut *t);

/* The stiffness bounds of a taut sub-triangle taken by vl_mat_taut_eval (L1 and J2 as it
 * returned them), the same bits as vl_mat_eval's: stiffness = max(tangent bound, modulus_h),
 * s_max = the largest |principal value| of S. */
void vl_mat_taut_bounds(const struct vl_mat_plan *plan, double L1, double J2, double theta,
                        double *stiffness, double *s_max);

static inline double vl_mat_dot3_(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The closed-form taut evaluation of F = [f1 f2] (physics.md 1.3): returns 1 and the relaxed
 * energy W, the Piola columns P1, P2, the larger principal value L1 = l1^2 of C and J2 = det C
 * when the sub-triangle is surely taut (outside VL_MAT_FAST_BAND of either state boundary, not
 * near collapse, every value finite); returns 0 otherwise (outputs undefined): the caller then
 * asks vl_mat_eval_force. The state test compares (L1 - L2)^2 = D2 with a square, so no square
 * root stands before the branch. */
static inline int vl_mat_taut_eval(const struct vl_mat_taut *t, const double f1[3],
                                   const double f2[3], double P1[3], double P2[3], double *W,
                                   double *L1, double *J2)
{
    double C11 = vl_mat_dot3_(f1, f1);
    double C22 = vl_mat_dot3_(f2, f2);
    double C12 = vl_mat_dot3_(f1, f2);
    double n0 = f1[1] * f2[2] - f1[2] * f2[1];
    double n1 = f1[2] * f2[0] - f1[0] * f2[2];
    double n2 = f1[0] * f2[1] - f1[1] * f2[0];
    double j2 = n0 * n0 + n1 * n1 + n2 * n2;
    double d = C11 - C22;
    double tr = C11 + C22;
    double D2 = d * d + 4.0 * C12 * C12; /* (L1 - L2)^2 */
    /* non-finite input, or l2 < 1e-3 l1 (J^2 = L1 L2 > 1e-6 tr^2 >= 1e-6 L1^2 is sufficient) */
    if (!(j2 > VL_MAT_FAST_MIN_RATIO * VL_MAT_FAST_MIN_RATIO * tr * tr) || !(tr < INFINITY) ||
        !(D2 < INFINITY) || !(j2 < INFINITY))
        return 0;
    if (t->wrinkling) {
        /* taut exactly when l1 > lt (not slack) and l2 >= w(l1); both are bounds on
         * L1 = (tr + sqrt D2) / 2 */
        double lo = t->lo2 - tr;
        if (lo >= 0.0 && !(D2 > lo * lo))
            return 0;
        double hi;
        if (t->law == VL_LAW_SVK)
            hi = t->hi_s * (tr - t->hi_c) - tr; /* l2^2 >= w^2 = lt^2 (1 + nu) - nu L1 */
        else
            hi = 2.0 * j2 * j2 * t->hi_c - tr; /* l2^2 >= w^2 = lt^3 / l1 <=> J^4 >= lt^6 L1 */
        if (!(hi > 0.0 && D2 < hi * hi))
            return 0; /* wrinkled, at the width, or (SVK) no positive width */
    }
    double S11, S22, S12, w;
    if (t->law == VL_LAW_SVK) {
        /* S = h (2 mu E + lambda* tr E I), E the thermal Green strain */
        double e11 = 0.5 * (C11 - t->lt2), e22 = 0.5 * (C22 - t->lt2), e12 = 0.5 * C12;
        double tre = e11 + e22;
        S11 = t->b * e11 + t->c * tre;
        S22 = t->b * e22 + t->c * tre;
        S12 = t->b * e12;
        w = 0.5 * t->b * (e11 * e11 + e22 * e22 + 2.0 * e12 * e12) + 0.5 * t->c * tre * tre;
    } else {
        /* p = (a b)^-2 = lt^4 / J^2; S = k lt (I - lt^2 p C^-1), C^-1 = adj C / J^2 */
        double iJ2 = 1.0 / j2;
        double p = t->c * iJ2;
        double q = t->b * p * iJ2;
        S11 = t->a - q * C22;
        S22 = t->a - q * C11;
        S12 = q * C12;
        w = t->w * (tr * t->ilt2 + p - 3.0);
    }
    double s = w;
    for (int i = 0; i < 3; i++) {
        P1[i] = f1[i] * S11 + f2[i] * S12;
        P2[i] = f1[i] * S12 + f2[i] * S22;
        s += P1[i] + P2[i];
    }
    if (!(s - s == 0.0))
        return 0; /* an overflow somewhere: the general path decides */
    *W = w;
    *L1 = 0.5 * (tr + sqrt(D2));
    *J2 = j2;
    return 1;
}

#endif
