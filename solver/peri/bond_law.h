/* SPDX-License-Identifier: MIT */
/* peri/bond_law.h (private to solver/peri): the bond law registry (physics.md 5.1-5.4). Each law
 * is one file solver/peri/bondlaw_NAME.c defining
 *     const struct vl_peri_bond_law vl_peri_bondlaw_NAME = { ... };
 * on one line that begins so; the Makefile collects those lines into the registry's table
 * (build/gen/bondlaw_table.h, read by bond_law.c), so a new law is one new file plus its
 * /material member in the schema and a line in the docs.
 *
 * A law either has kernels of its own (elastic, viscoelastic, plastic: the regular-lattice
 * blocks in vector lanes, one compiled instance per law, fracture, thermal stretch and
 * instruction set), or gives its force and energy per bond, which the generic kernel of bonds.c
 * calls in its node loop (with fracture and the thermal stretch as for every law).
 *
 * A law with kernels of its own writes its bond update once, in its file, in two sections that
 * bonds.c includes (the Makefile lists the files with a line `#elif defined(VL_BONDS_LANES)` in
 * build/gen/bondlaw_fast_files.h and their names as VL_BOND_LAWS_FAST(X, ...) in
 * build/gen/bondlaw_fast.h); the file's `#else` part is its entry, compiled alone:
 *
 *   #if defined(VL_BONDS_SCALAR)   (once, before the node loop; NAME is the file's)
 *     enum { NAME_feature (its enum vl_peri_feature bit, 0 for the default law),
 *            NAME_lazy_break (bonds break only in the node loop: the lanes track the largest
 *            stretch and hand a block that may break to it; else they break bonds themselves),
 *            NAME_linear_phase (its blocks may run as elastic, block_linear), NAME_prev_positions
 *            (the kernels keep the last step's positions in st->y_prev), NAME_press (its kernels
 *            make the follower pressure's normal too) };
 *     NAME_coef(p, dt, cf)              its coefficients of one kernel call into struct coef
 *     NAME_arrays(st, &h0, &h1, &q)     its history arrays and per-node data
 *     NAME_node_bond(cf, b, h0, h1, q, frac, therm, en, &di, &ei, &broke)
 *         one bond of the node loop (struct sbond b): returns f(s), adds its dissipation to di
 *         and with en its stored energy SB_EW(b) psi to ei; where it breaks (frac, s > s0)
 *         sets broke and adds its stored energy to di
 *     NAME_psi(cf, h0, h, s)            its stored energy density psi
 *   #elif defined(VL_BONDS_LANES)  (once per instruction set, in bonds_simd.h: ISA(NAME_hook))
 *     block_begin(L, ls)                a block's values, read once (struct lanes_law)
 *     block_bond(L, ls, k, d, ex, ey, ez, r2, frac, therm, pel, en, a)
 *         bond k of the VB lanes of a block (eta, |eta|^2): force, dissipation, energy into the
 *         sums a (struct lacc), its history and breaking (bond_stretch, bond_breaks, bond_fast,
 *         and for a law with history hist_bond_begin and lacc_add, are the template's building
 *         blocks; its node_lanes has node_rows, node_rows_eta, lacc_add and node_lanes_end)
 *     block_end(L, a, frac, therm, pel) 0 the block stands, 1 nothing written (pel: run it again
 *                                       past the linear phase), 2 the node loop redoes it
 *     block_linear(b)                   whether the block is in its linear phase
 *     block_psi(b, k, r2, tt, therm, &ei)  bond k's stored energy terms (the energy pass)
 *     node_lanes(p, st, cf, fs, i, frac, forces, en, press, &e, &flag)
 *         a single node's bonds VB at a time in the lanes: its dissipation; flag: lazy_break,
 *         the forces were written (else the node loop decides); otherwise, a bond broke
 *   #else
 *     the entry (below)
 *   #endif
 *
 * The loops of bonds.c and bonds_simd.h call them through LAW_CALL / LAW_DO / LAW_PROP with the
 * constant law of each kernel, so each compiled kernel holds its law's code alone. */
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
    unsigned feature;   /* its enum vl_peri_feature bit (a law with kernels of its own) or 0 */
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

/* The kernel (bonds.c) of law l with kernels of its own for the plan's features, its name to
 * *name; NULL for a law of the generic kernel. */
vl_peri_kernel vl_peri_law_kernel(const struct vl_peri_bond_law *l, unsigned features,
                                  const char **name);

/* The generic kernel (bonds.c) of a plan whose law gives its force (p->law->force). */
double vl_peri_generic_kernel(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                              double *energy);

#endif
