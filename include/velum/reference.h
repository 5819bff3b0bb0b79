/* SPDX-License-Identifier: MIT */
/* velum/reference.h: independent analytic reference solutions used to measure a job's true
 * error (physics.md section 6; docs/job-spec.md "reference").
 *
 * These are written from the closed forms and ODEs of the literature, not from the solver's
 * material or force code, so that comparing with them measures the discretisation and the
 * iteration, not a copy of themselves. */
#ifndef VELUM_REFERENCE_H
#define VELUM_REFERENCE_H

#include "velum/common.h"
#include "velum/scene.h"

enum vl_ref_field {
    VL_REF_FIELD_TENSION,      /* principal Cauchy membrane tensions (N/m) per cell */
    VL_REF_FIELD_DISPLACEMENT, /* nodal displacement (m) */
    VL_REF_FIELD_SCALAR        /* a single number (wave speed, Griffith stress) */
};

struct vl_ref {
    enum vl_reference kind;
    enum vl_ref_field field;
    /* problem data resolved from the scene */
    double p[16];
    /* tabulated solutions (hencky: F(rho), F'(rho), w(rho) on n points of [0, 1]) */
    int n;
    double *tab;
    double scalar; /* VL_REF_FIELD_SCALAR value, and the headline quantity otherwise */
    const char *quantity; /* name of the headline quantity in error.quantities, or NULL */
    const char *source;   /* the source of the formula */
    double tolerance;     /* hencky_svk, inflated_disk: relative change of the centre deflection
                             between the n- and 2n-step solves (0 for closed forms) */
    const char *branch;   /* inflated_disk: which branch of the pressure curve is taken */
};

/* Builds the reference for a scene whose reference fits (checked at validation). */
int vl_ref_init(struct vl_ref *ref, const struct vl_scene *s, struct vl_error *err);
void vl_ref_free(struct vl_ref *ref);

/* Tension reference at reference point X: principal tensions, larger first. */
void vl_ref_tension(const struct vl_ref *ref, const double X[2], double t[2]);
/* Displacement reference at reference point X. */
void vl_ref_displacement(const struct vl_ref *ref, const double X[2], double u[3]);

/* Hencky (Foeppl-Hencky) clamped disk by shooting, at Poisson ratio nu: returns C_w with
 * w0 = C_w a q^(1/3), q = p a/(E h), and (optionally) the centre stress coefficient. */
double vl_ref_hencky_cw(double nu, double *c_sigma);

/* Exact axisymmetric clamped disks (reference/axisym_refs.c): hencky_svk (finite-strain SVK,
 * follower pressure or dead load) and inflated_disk (incompressible neo-Hookean or Mooney-Rivlin,
 * follower pressure), by shooting. vl_ref_init calls the init; tension and displacement are the
 * reference fields at reference point X. */
int vl_ref_axisym_init(struct vl_ref *ref, const struct vl_scene *s, struct vl_error *err);
void vl_ref_axisym_displacement(const struct vl_ref *ref, const double X[2], double u[3]);
void vl_ref_axisym_tension(const struct vl_ref *ref, const double X[2], double t[2]);
/* The reference profile at n_points radii R = a k / (n_points - 1) (radius, radial displacement,
 * deflection, meridional and hoop Cauchy tensions, centre stretch, tolerance, and for
 * inflated_disk the branch and the first pressure maximum) for report.json; NULL for the other
 * references, and for these when it ran out of memory. The caller owns the result. */
json_t *vl_ref_profile_json(const struct vl_ref *ref, int n_points);

/* inflated_disk: mu h of the layer (Mooney-Rivlin: mu = 2 (c1 + c2)); and whether the follower
 * pressure q = p a / (mu h) has an equilibrium on the inflation path (1) or lies past the limit
 * point (0). q_max, lam_max: the first pressure maximum and its centre stretch, NaN where the
 * curve has none up to a centre stretch of 8. */
double vl_ref_inflated_modulus(const struct vl_layer *L);
int vl_ref_inflated_reachable(const struct vl_layer *L, double q, double *q_max, double *lam_max);

#endif
