/* SPDX-License-Identifier: MIT */
/* velum/law.h: the membrane law registry (docs/dev/changes.md "Add a membrane law").
 *
 * A law is one file solver/material/law_NAME.c that defines one `const struct vl_law_def
 * vl_law_NAME = {...};` at the start of a line: the build collects every such definition into the
 * registry's table (build/gen/law_table.h), in the way LAMMPS collects its styles, so adding a law
 * touches that file, the schema's law lists and its rows in docs/job-spec.md and
 * docs/materials.md, and nothing else (tests/unit/test_law_registry.c then tests it).
 *
 * A law is written in principal stretches (l1, l2) of one layer at temperature theta; the
 * material module (velum/material.h) sums the layers of a laminate, finds the natural width and
 * relaxes the energy. Every function here is pure: no allocation, no failure, no state. */
#ifndef VELUM_LAW_H
#define VELUM_LAW_H

#include <math.h>

#include "velum/scene.h"

struct vl_mat_w;    /* velum/material.h: W and its principal derivatives */
struct vl_mat_taut; /* velum/material.h: constants of the closed-form taut kernel */

/* Smallest stretch fed to a law: incompressible laws diverge as l -> 0 (W ~ l^-2), so a fully
 * collapsed cell (J = 0) is evaluated at this stretch, which gives huge but finite restoring
 * stresses. Also the floor of a thermal stretch (only reached for alpha (theta - theta0) <= -1). */
#define VL_MAT_MIN_STRETCH 1e-6

struct vl_law_def {
    const char *name; /* the spec's "law" value (the schema lists the same names) */
    /* The id scene.h names the law by (VL_LAW_SVK, ...) when another module must recognise it
     * (an exact reference, a test); VL_LAW_NONE for any other law, which the registry then
     * numbers after VL_LAW_LAMINATE. */
    enum vl_law id;
    /* 1 when the law's own parameters of L are admissible (finite, in range); the thickness,
     * density and thermal data every layer has are checked by the caller. */
    int (*check)(const struct vl_layer *L);
    /* Adds h W(l1, l2; theta) and its first and second principal derivatives to acc. */
    void (*energy)(const struct vl_layer *L, double l1, double l2, double theta,
                   struct vl_mat_w *acc);
    /* Small-strain plane-stress modulus resultant E h / (1 - nu^2) (N/m): the modulus bound that
     * scales residuals and fictitious masses. */
    double (*modulus_h)(const struct vl_layer *L);
    /* Closed-form natural width w(l1) at l1 > lt (the l2 with dW/dl2 = 0; 0 when none is
     * positive), or NULL when the width must be solved for. has_width, when not NULL, says
     * whether the closed form holds for L's parameters. */
    double (*width)(const struct vl_layer *L, double l1, double lt);
    int (*has_width)(const struct vl_layer *L);
    /* The fast path, or NULL: fills t's law constants (every field but wrinkling) for the
     * inlined closed-form taut kernel of velum/material.h at finite theta and returns 1. */
    int (*taut)(const struct vl_layer *L, double theta, struct vl_mat_taut *t);
};

/* The registered law with this id (the ids of scene.h and those numbered after VL_LAW_LAMINATE),
 * or NULL (VL_LAW_LAMINATE, or no such law). Static storage. */
const struct vl_law_def *vl_law_get(enum vl_law id);

/* The number of registered laws and the k-th of them (0 <= k < count), in the table's order. */
int vl_law_count(void);
const struct vl_law_def *vl_law_at(int k);

/* The id of the k-th registered law: its own, or the number it is given after VL_LAW_LAMINATE. */
enum vl_law vl_law_id_at(int k);

/* Thermal stretch of a layer used by the laws: 1 + alpha (theta - theta0) (physics.md 1.3),
 * floored at VL_MAT_MIN_STRETCH so a layer never reaches zero natural size. */
static inline double vl_law_lt(const struct vl_layer *L, double theta)
{
    double lt = 1.0 + L->expansion * (theta - L->reference_temperature);
    return lt > VL_MAT_MIN_STRETCH ? lt : VL_MAT_MIN_STRETCH;
}

/* The neo-Hookean layer at shear modulus mu, for the laws built on it (entropic): its energy
 * (physics.md 1.3b) and its fast-path constants (solver/material/law_neo_hookean.c). */
void vl_law_neo_hookean_add(double mu, const struct vl_layer *L, double l1, double l2,
                            double theta, struct vl_mat_w *acc);
void vl_law_neo_hookean_taut(double mu, const struct vl_layer *L, double theta,
                             struct vl_mat_taut *t);
/* Its modulus_h at the layer's shear modulus (4 mu h) and its closed-form natural width, which
 * a law whose modulus only scales W (entropic) shares. */
double vl_law_neo_hookean_modulus_h(const struct vl_layer *L);
double vl_law_neo_hookean_width(const struct vl_layer *L, double l1, double lt);

/* Finite and positive. */
static inline int vl_law_pos(double x)
{
    return isfinite(x) && x > 0.0;
}

#endif
