/* velum/material.h: membrane constitutive laws and the relaxed (tension-field) energy
 * (physics.md sections 1.3 and 2).
 *
 * A law is "compiled" once per run into a vl_mat_plan (which layer kernels exist, whether a closed
 * form natural width applies); vl_mat_eval() is then called per cell per step. All quantities are
 * membrane resultants: energy per reference area (J/m^2), Piola stress per reference length (N/m).
 * The deformation gradient F (3x2) is passed as its two columns f1 = x,1 and f2 = x,2. */
#ifndef VELUM_MATERIAL_H
#define VELUM_MATERIAL_H

#include "velum/scene.h"

enum vl_cell_state { VL_TAUT = 0, VL_WRINKLED = 1, VL_SLACK = 2 };

struct vl_mat_plan {
    struct vl_mem_material m; /* copy of the scene's material */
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

#endif
