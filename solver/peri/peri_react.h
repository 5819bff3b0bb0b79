/* SPDX-License-Identifier: MIT */
/* peri/peri_react.h (private to solver/peri): the reactions of a peridynamic run
 * (velum/reactions.h): the support force of each held node, m a (its prescribed acceleration)
 * minus every other force on it, the loads' resultants and the rate of momentum, at a history
 * sample or a frame. Made only for scenes with prescribed boundaries or loads. */
#ifndef VELUM_PERI_REACT_H
#define VELUM_PERI_REACT_H

#include "velum/peri.h"
#include "velum/reactions.h"

struct vl_peri_react {
    struct vl_react *r;                 /* NULL: the scene has no boundaries and no loads */
    double load_full[VL_MAX_LOADS][3];  /* traction and gravity totals at full load */
    double rate[3];                     /* the last row's rate of momentum (N) */
    double drag[3];                     /* ... and the damping force -zeta sum m v (N) */
    double *part;                       /* scratch: 6 per chunk of VL_PERI_CHUNK nodes, its
                                           free nodes' force and drag sums */
};

/* Sets up pr for plan p of scene s (pr->r stays NULL without boundaries and loads). */
int vl_peri_react_init(struct vl_peri_react *pr, const struct vl_scene *s,
                       const struct vl_peri_plan *p, size_t frames, struct vl_error *err);
void vl_peri_react_free(struct vl_peri_react *pr);

/* The current row at st (synchronised: st->v and st->f at st->t), step `step`. */
void vl_peri_react_eval(struct vl_peri_react *pr, const struct vl_scene *s,
                        const struct vl_peri_plan *p, const struct vl_peri_state *st, long step);

#endif
