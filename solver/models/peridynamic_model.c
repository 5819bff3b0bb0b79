/* SPDX-License-Identifier: MIT */
/* models/peridynamic_model.c: the peridynamic model's registry entry (velum/model.h): a
 * bond-based membrane with fracture, viscoelastic and plastic bonds, bending and explicit
 * dynamics (docs/peridynamics.md). Its validation, estimate and run live in solver/peri/. */

#include "velum/model.h"
#include "velum/peri_bending.h"
#include "velum/run.h"
#include "velum/thermal.h"

/* the peridynamic checks, then a conduction field solved once on the sheet */
static void validate(const struct vl_scene *s, struct vl_problems *probs)
{
    vl_peri_validate(s, probs);
    if (probs->n == 0 && s->temp.type == VL_TEMP_CONDUCTION)
        vl_thermal_validate(s, probs);
}

/* velocity always; damage with a fracture criterion; the plastic stretch with plastic bonds */
static unsigned fields(const struct vl_scene *s)
{
    unsigned f = VL_FIELD_VELOCITY;
    if (s->pmat.has_critical_stretch || s->pmat.has_fracture_energy)
        f |= VL_FIELD_DAMAGE;
    if (s->pmat.has_plastic)
        f |= VL_FIELD_PLASTIC_STRETCH;
    return f;
}

static double clamp_min_depth(const struct vl_scene *s)
{
    return vl_peri_bend_clamp_min_depth(s->pmat.horizon, s->geom.spacing);
}

const struct vl_model_def vl_model_peridynamic = {
    .name = "peridynamic",
    .id = VL_MODEL_PERIDYNAMIC,
    .validate = validate,
    .bytes_estimate = vl_peri_bytes_estimate,
    .size_pointer = "/geometry/spacing",
    .fields = fields,
    .clamp_min_depth = clamp_min_depth,
    .clamp_default_depth = vl_peri_bend_clamp_default_depth,
    .run = VL_MODEL_RUN(vl_peri_run),
};
