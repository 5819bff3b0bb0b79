/* SPDX-License-Identifier: MIT */
/* peri/bondlaw_plastic.c: the rate-independent plastic bond with linear isotropic hardening,
 * physics.md 5.4: f = c (s - s_p), yield at f_y0 + H kappa, return mapping; the per-bond history
 * s_p, kappa (st->s_p, st->kappa) and the blocks' yield summary. Its kernels are bonds.c's
 * plastic instances. /material/plastic. */

#include "bond_law.h"

static int setup(struct vl_peri_plan *p, const struct vl_scene *s, const json_t *member,
                 struct vl_error *err)
{
    (void)member;
    (void)err;
    const struct vl_peri_material *m = &s->pmat;
    p->f_y0 = p->c * m->yield_stretch;
    /* hardening is the tangent ratio h_t = E_t/E: post-yield slope c H/(c+H) = c h_t */
    p->H = p->c * m->hardening / (1.0 - m->hardening);
    return VL_OK;
}

static int asked(const struct vl_scene *s)
{
    return s->pmat.has_plastic;
}

/* not replayable: the return map applied again to a bond that just yielded moves its s_p by
 * rounding (a checkpoint resumes from the saved forces) */
const struct vl_peri_bond_law vl_peri_bondlaw_plastic = {
    .name = "plastic", .term = "bond_plastic", .member = "plastic", .feature = VL_PERI_PLASTIC,
    .replayable = 0, .setup = setup, .asked = asked};
