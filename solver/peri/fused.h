/* SPDX-License-Identifier: MIT */
/* peri/fused.h: a step's drift and bond kernel in one parallel region (bonds.c). The kernel of a
 * chunk waits only for the drifts of the chunks its nodes' bonds reach (ready flags), not for a
 * barrier after every drift: a thread that a foreign process slowed holds up the chunks next to
 * its own, not the whole team. Each chunk's arithmetic and the chunk sums in chunk order are
 * those of the drift region followed by the kernel (vl_peri_kernel), so the same bits. */
#ifndef VL_PERI_FUSED_H
#define VL_PERI_FUSED_H

#include "velum/peri.h"

struct vl_peri_fused;

/* The drift of chunk c (its nodes' velocities and positions, and their structure-of-arrays copy
 * that the kernel reads), with its own chunk sums. */
typedef void (*vl_peri_chunk_pre)(void *ctx, size_t c);

/* The plan's fused pass, or NULL where its kernel is not one of the bond laws' chunk kernels
 * (the generic kernel, a kernel of a test) or its law reads the previous positions: *out NULL
 * and VL_OK then. VL_ENOMEM when out of memory. */
int vl_peri_fused_new(const struct vl_peri_plan *p, struct vl_peri_fused **out);
void vl_peri_fused_free(struct vl_peri_fused *fz);
/* Is fz (not NULL) made for the plan's kernel as it is now? */
int vl_peri_fused_fits(const struct vl_peri_plan *p, const struct vl_peri_fused *fz);

/* pre on every chunk, then p->kernel's chunk function on every chunk: the kernel's result (the
 * dissipation) returned and, energy not NULL, the stored bond energy after it to *energy,
 * bitwise what p->kernel(p, st, dt, energy) returns after a drift that wrote st->work. */
double vl_peri_fused_pass(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                          double *energy, vl_peri_chunk_pre pre, void *ctx,
                          struct vl_peri_fused *fz);

#endif
