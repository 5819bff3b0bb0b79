/* SPDX-License-Identifier: MIT */
/* peri/pressure.h (private to solver/peri): the follower pressure of a peridynamic sheet
 * (physics.md 5.1): per node the least-squares deformation gradient over its intact bonds,
 * F = [sum w eta (x) xi][sum w xi (x) xi]^-1 (w = beta A_j), and the force p (F e1 x F e2) A_i.
 * Runs of eight nodes whose families are one pattern shifted (the lattice interior, rows cut by
 * an edge) sum their bonds in vector lanes, the arithmetic of the per-node loop in its order. */
#ifndef VELUM_PERI_PRESSURE_H
#define VELUM_PERI_PRESSURE_H

#include "velum/peri.h"

struct vl_peri_pressure; /* the reference coordinates by component and the runs */

/* Builds the pressure data of a plan (*out = NULL without a pressure load); VL_ENOMEM. */
int vl_peri_pressure_new(const struct vl_peri_plan *p, struct vl_peri_pressure **out);
void vl_peri_pressure_free(struct vl_peri_pressure *pr); /* NULL allowed */
size_t vl_peri_pressure_bytes(const struct vl_peri_pressure *pr);

/* Adds the follower pressure `pressure` (Pa) at the state's positions to st->f and to fe
 * (n x 3, the external force). The kernels have run: their structure-of-arrays copy of the
 * positions is read where the plan has one. */
void vl_peri_pressure_add(const struct vl_peri_plan *p, const struct vl_peri_pressure *pr,
                          struct vl_peri_state *st, double pressure, double *fe);

#endif
