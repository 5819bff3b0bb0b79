/* SPDX-License-Identifier: MIT */
/* peri/peri_record.h (private to solver/peri): the external force record of a state's last
 * force evaluation (dynamics.c), which the next step's external work integral starts from: the
 * body force of fused gravity, then the external force on every node (where a load acts on every
 * node) or on the few nodes of prescribed edges and tractions. A checkpoint saves it, so that a
 * resumed run need not evaluate the forces again (peri_ckpt.c). */
#ifndef VELUM_PERI_RECORD_H
#define VELUM_PERI_RECORD_H

#include <stddef.h>

#include "velum/peri.h"

/* Doubles in the record of st. */
size_t vl_peri_record_len(const struct vl_peri_plan *p, const struct vl_peri_state *st);
/* Copies the record out (vl_peri_record_len doubles), or back in. */
void vl_peri_record_get(const struct vl_peri_plan *p, const struct vl_peri_state *st, double *out);
void vl_peri_record_set(const struct vl_peri_plan *p, struct vl_peri_state *st, const double *in);

#endif
