/* SPDX-License-Identifier: MIT */
/* peri/bending_pair.h: the bond pair's stiffness and far node, shared by the bending forces
 * (bending.c) and the clamps' stable-step stiffness (bending_clamp.c), so both read one
 * formula; and the one body of their free functions. */
#ifndef VELUM_PERI_BENDING_PAIR_H
#define VELUM_PERI_BENDING_PAIR_H

#include <stddef.h>
#include <stdlib.h>

#include "velum/peri.h"
#include "velum/peri_bending.h"

/* Pair stiffness k_p = C A_i (A_j + A_k)/2 beta / |xi| (joules). */
static inline double pair_k(const struct vl_peri_plan *p, size_t centre, size_t e1, size_t e2,
                            size_t bond)
{
    return p->bend->C * p->area[centre] * 0.5 * (p->area[e1] + p->area[e2]) *
           vl_peri_bond_beta(p, bond) * vl_peri_bond_inv_len(p, bond);
}

/* The far node q of bond k = n->m's end role (X_q = 2 X_m - X_n; b->far[k] >= 0): the other end
 * of m's bond m->n's pair. */
static inline size_t pair_far_node(const struct vl_peri_plan *p, size_t k)
{
    return (size_t)p->nbr[p->bend->partner[p->bend->far[k]]];
}

/* Frees the n arrays of a bending block (NULL entries allowed), then the block itself. */
static inline void bend_block_free(void *block, void *const *arrays, size_t n)
{
    for (size_t i = 0; i < n; i++)
        free(arrays[i]);
    free(block);
}

#endif
