/* SPDX-License-Identifier: MIT */
/* peri/bond_law.h (private to solver/peri): the bond law registry (physics.md 5.1-5.4). Each law
 * is one file solver/peri/bondlaw_NAME.c defining
 *     const struct vl_peri_bond_law vl_peri_bondlaw_NAME = { ... };
 * on one line that begins so; the Makefile collects those lines into the registry's table
 * (build/gen/bondlaw_table.h, read by bond_law.c), so a new law is one new file plus its
 * /material member in the schema and a line in the docs.
 *
 * A law either names the specialised kernels of bonds.c by its feature bit (elastic,
 * viscoelastic, plastic: the regular-lattice blocks in vector lanes, one instance per law,
 * fracture, thermal stretch and instruction set), or gives its force and energy per bond, which
 * the generic kernel of bonds.c calls in its node loop (with fracture and the thermal stretch
 * as for every law). */
#ifndef VELUM_PERI_BOND_LAW_H
#define VELUM_PERI_BOND_LAW_H

#include <jansson.h>

#include "velum/peri.h"
#include "velum/scene.h"

#define VL_PERI_LAW_COEFS 4 /* coefficients a law of the generic kernel keeps in the plan */

struct vl_peri_bond_law {
    const char *name;   /* the kernel's name begins with it ("plastic+fracture") */
    const char *term;   /* its force term in report.json's plan.terms */
    const char *member; /* the /material member that asks for it and holds its parameters; NULL
                           for the default law (elastic), which a material without one has */
    /* does the scene ask for it? NULL: when the material has its member (the laws of a feature
     * bit read the scene's own flags, which the unit tests' scenes set without a spec) */
    int (*asked)(const struct vl_scene *s);
    unsigned feature;   /* its enum vl_peri_feature bit: the specialised kernels; 0 otherwise */
    /* a force evaluation with no time advanced leaves the state as it is, so that evaluating
     * again checks a restored checkpoint (elastic; viscoelastic: d unchanged at dt = 0); not
     * plastic, whose return map moves a bond that just yielded by rounding */
    int replayable;
    int history; /* generic kernel: doubles of history per bond (st->h, nb x history) */
    /* its coefficients into the plan (p->c, the micromodulus, is set; generic laws write
     * p->law_coef) from the scene and its member (NULL for the default law) */
    int (*setup)(struct vl_peri_plan *p, const struct vl_scene *s, const json_t *member,
                 struct vl_error *err);
    /* generic kernel (NULL for the laws of a feature bit): the force density f(s) of a bond at
     * stretch s with history h (history doubles: read, and advanced over dt; dt = 0 evaluates
     * without advancing), adding the energy density it dissipates to *diss; and the stored
     * energy density psi(s, h). The bond's force is w f(s) along it, its energy 0.5 w |xi| psi
     * per direction (w = h^2 A_i A_j beta). */
    double (*force)(const struct vl_peri_plan *p, double s, double dt, double *h, double *diss);
    double (*energy)(const struct vl_peri_plan *p, double s, const double *h);
};

/* The law the scene's material asks for (its member present), or the default law; VL_ESPEC
 * when it asks for two (the validation says so first). */
int vl_peri_bond_law_select(const struct vl_scene *s, const struct vl_peri_bond_law **out,
                            struct vl_error *err);
/* The registered laws (for tests and the validation): *n of them. */
const struct vl_peri_bond_law *const *vl_peri_bond_laws(size_t *n);

/* The generic kernel (bonds.c) of a plan whose law gives its force (p->law->force). */
double vl_peri_generic_kernel(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                              double *energy);

#endif
