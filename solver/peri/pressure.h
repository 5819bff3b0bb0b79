/* SPDX-License-Identifier: MIT */
/* peri/pressure.h (private to solver/peri): the follower pressure of a peridynamic sheet
 * (physics.md 5.1): per node the least-squares deformation gradient over its intact bonds,
 * F = [sum w eta (x) xi][sum w xi (x) xi]^-1 (w = beta A_j), and the force p (F e1 x F e2) A_i.
 * The elastic kernels without heat make F e1 x F e2 in their bond pass (vl_peri_kernel_pressure):
 * a regular block's lanes as F e1 = sum w (K^-1 xi)_x eta, F e2 = sum w (K^-1 xi)_y eta with the
 * pattern's coefficients (six multiply-adds a bond on the eta the force uses; the same F, rounded
 * otherwise), any other node with vl_peri_pressure_node; the pressure then only scales and adds.
 * For the other kernels it takes its own pass: runs of eight nodes whose families are one pattern
 * shifted (the lattice interior, rows cut by an edge) sum their bonds in vector lanes, the
 * arithmetic of the per-node loop in its order. */
#ifndef VELUM_PERI_PRESSURE_H
#define VELUM_PERI_PRESSURE_H

#include "velum/peri.h"

struct vl_peri_pressure; /* the reference coordinates by component and the runs */

/* Builds the pressure data of a plan (*out = NULL without a pressure load); VL_ENOMEM. */
int vl_peri_pressure_new(const struct vl_peri_plan *p, struct vl_peri_pressure **out);
void vl_peri_pressure_free(struct vl_peri_pressure *pr); /* NULL allowed */
size_t vl_peri_pressure_bytes(const struct vl_peri_pressure *pr);

/* Whether the plan's bond kernel makes every node's F e1 x F e2 in its pass (bonds.c: the
 * elastic kernels without heat), into the state's press_n; then vl_peri_pressure_add only
 * scales and adds it. */
int vl_peri_kernel_pressure(const struct vl_peri_plan *p);
/* The array the kernel fills (3 n; set as st->press_n), or NULL where it makes none. */
double *vl_peri_pressure_cross(struct vl_peri_pressure *pr);
/* Node i's F e1 x F e2 over its intact bonds, one bond at a time (0 where they do not span the
 * plane): the kernels' value for a node outside their blocks. */
void vl_peri_pressure_node(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                           size_t i, double c[3]);

/* The kernel's last step on node i's F e1 x F e2 c = st->press_n[3 i ..], after it has stored
 * the node's bond force into st->f (st->press_k, set by the force evaluation before the kernel
 * where no pass runs between the kernel and the loads and the pressure is the only load):
 * 0 leaves c; 1 replaces it by the pressure force 0 + p A_i c (p = st->press_p; the dense
 * external force vl_peri_pressure_set would write, bitwise); 2 also adds p A_i c into f (its
 * add, bitwise). */
static inline void vl_peri_pressure_apply(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                          size_t i)
{
    if (st->press_k == 0)
        return;
    double *pn = st->press_n + 3 * i;
    const double sc = st->press_p * p->area[i];
    for (int c = 0; c < 3; c++) {
        const double nx = sc * pn[c];
        if (st->press_k == 2)
            st->f[3 * i + (size_t)c] += nx;
        pn[c] = 0.0 + nx;
    }
}

/* The resultant of the follower pressure `pressure` (Pa) as the last force evaluation put it on
 * the nodes: sum_i pressure A_i (F e1 x F e2)_i from the kernel's st->press_n in node order (so
 * bitwise the sum of the nodal forces vl_peri_pressure_add adds; with press_k 1, 2 the sum of
 * press_n, the forces the kernel made with `pressure`), to out; O(n). Returns 0, out
 * untouched, where the kernel makes no F e1 x F e2. */
int vl_peri_pressure_resultant(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                               double pressure, double out[3]);

/* vl_peri_pressure_resultant where a force evaluation's pressure force may have been replaced,
 * on prescribed nodes, by their reaction (dynamics.c: it keeps those nodes' pressure force). */
int vl_peri_pressure_total(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                           double pressure, double out[3]);

/* Adds the follower pressure `pressure` (Pa) at the state's positions to st->f and to fe
 * (n x 3, the external force). The kernels have run: their structure-of-arrays copy of the
 * positions is read where the plan has one. */
void vl_peri_pressure_add(const struct vl_peri_plan *p, const struct vl_peri_pressure *pr,
                          struct vl_peri_state *st, double pressure, double *fe);

/* vl_peri_pressure_add on an external force that was not cleared: fe = 0 + p A_i c_i for every
 * node (bitwise the clear and the add, in one pass instead of two). Only where the kernel makes
 * F e1 x F e2 (vl_peri_pressure_cross(pr) not NULL), so that every node gets its value. */
void vl_peri_pressure_set(const struct vl_peri_plan *p, const struct vl_peri_pressure *pr,
                          struct vl_peri_state *st, double pressure, double *fe);

#endif
