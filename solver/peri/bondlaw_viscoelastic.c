/* SPDX-License-Identifier: MIT */
/* peri/bondlaw_viscoelastic.c: the standard linear solid bond, physics.md 5.3:
 * f = c_inf s + c_1 d with d = s - s_b relaxing with time tau (exact exponential update); the
 * per-bond history d (st->d) and the previous positions (st->y_prev). Its kernels are
 * bonds.c's viscoelastic instances. /material/viscoelastic. */

#include "bond_law.h"

/* f = c_inf s + c_1 d: the relaxed fraction of c for ever, the rest relaxing with tau */
static int setup(struct vl_peri_plan *p, const struct vl_scene *s, const json_t *member,
                 struct vl_error *err)
{
    (void)member;
    (void)err;
    const struct vl_peri_material *m = &s->pmat;
    p->c_inf = m->relaxed_fraction * p->c;
    p->c_1 = (1.0 - m->relaxed_fraction) * p->c;
    p->tau = m->relaxation_time;
    return VL_OK;
}

static int asked(const struct vl_scene *s)
{
    return s->pmat.has_viscoelastic;
}

const struct vl_peri_bond_law vl_peri_bondlaw_viscoelastic = {
    .name = "viscoelastic", .term = "bond_viscoelastic", .member = "viscoelastic",
    .feature = VL_PERI_VISCO, .replayable = 1, .setup = setup, .asked = asked};
