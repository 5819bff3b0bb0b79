/* SPDX-License-Identifier: MIT */
/* peri_fixture.h: the small elastic rectangle the peridynamic unit tests build their plans from
 * (E 1 GPa, rho 1000, h 1 mm, horizon m spacings, dt auto at safety 0.8). Caller frees. */
#ifndef VELUM_PERI_FIXTURE_H
#define VELUM_PERI_FIXTURE_H

#include <stdlib.h>

#include "velum/scene.h"

static inline struct vl_scene *peri_scene_rect(double W, double H, double dx, double m)
{
    struct vl_scene *s = calloc(1, sizeof *s);
    s->model = VL_MODEL_PERIDYNAMIC;
    s->geom.shape = VL_SHAPE_RECTANGLE;
    s->geom.width = W;
    s->geom.height = H;
    s->geom.spacing = dx;
    s->pmat.young = 1e9;
    s->pmat.density = 1000;
    s->pmat.thickness = 1e-3;
    s->pmat.horizon = m * dx;
    s->pmat.horizon_factor = m;
    s->initial.stretch[0] = 1.0;
    s->initial.stretch[1] = 1.0;
    s->solver.end_time = 1e-5;
    s->solver.dt_auto = 1;
    s->solver.safety = 0.8;
    return s;
}

#endif
