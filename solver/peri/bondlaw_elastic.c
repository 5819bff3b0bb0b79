/* SPDX-License-Identifier: MIT */
/* peri/bondlaw_elastic.c: the elastic (prototype microelastic brittle) bond, physics.md 5.1:
 * f = c s, psi = c s^2 / 2. No coefficient beyond the micromodulus, no history; its kernels
 * are bonds.c's elastic instances. The default law. */

#include "bond_law.h"

static int setup(struct vl_peri_plan *p, const struct vl_scene *s, const json_t *member,
                 struct vl_error *err)
{
    (void)p;
    (void)s;
    (void)member;
    (void)err;
    return VL_OK;
}

const struct vl_peri_bond_law vl_peri_bondlaw_elastic = {
    .name = "elastic", .term = "bond_elastic", .member = NULL, .feature = 0, .replayable = 1,
    .setup = setup};
