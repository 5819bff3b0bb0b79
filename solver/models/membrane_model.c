/* SPDX-License-Identifier: MIT */
/* models/membrane_model.c: the membrane model's registry entry (velum/model.h): thermoelastic
 * membranes with wrinkling by the relaxed energy, solved by dynamic relaxation
 * (docs/membrane.md). Its validation, estimate and run live in solver/membrane/. */

#include "velum/model.h"
#include "velum/run.h"
#include "velum/thermal.h"

/* the membrane checks, then a conduction field solved once on the sheet */
static void validate(const struct vl_scene *s, struct vl_problems *probs)
{
    vl_mem_validate(s, probs);
    if (probs->n == 0 && s->temp.type == VL_TEMP_CONDUCTION)
        vl_thermal_validate(s, probs);
}

static double bytes_estimate(const struct vl_scene *s)
{
    return vl_mem_bytes_estimate(&s->geom);
}

/* tension and stretch always; the taut/wrinkled/slack state only with the relaxed energy */
static unsigned fields(const struct vl_scene *s)
{
    unsigned f = VL_FIELD_TENSION | VL_FIELD_STRETCH;
    if (s->mat.wrinkling)
        f |= VL_FIELD_STATE;
    return f;
}

const struct vl_model_def vl_model_membrane = {
    .name = "membrane",
    .id = VL_MODEL_MEMBRANE,
    .validate = validate,
    .bytes_estimate = bytes_estimate,
    .size_pointer = "/geometry/cells",
    .fields = fields,
    .run = VL_MODEL_RUN(vl_mem_run),
};
