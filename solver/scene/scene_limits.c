/* SPDX-License-Identifier: MIT */
/* scene/scene_limits.c: memory estimate of a scene's run (see velum/scene_limits.h).
 *
 * Every count is computed in double, so no size derived from a spec can overflow here: cells
 * are at most 8192 per direction and a lattice at most VL_MAX_NODES nodes by validation, and a
 * product that large is still exact enough in double for a comparison with a limit. */
#include "velum/scene_limits.h"

#include "velum/run.h"

double vl_scene_memory_estimate(const struct vl_scene *s, const char **pointer)
{
    if (s->model == VL_MODEL_MEMBRANE) {
        *pointer = "/geometry/cells";
        return VL_RUN_BASE_BYTES + vl_mem_bytes_estimate(&s->geom);
    }
    *pointer = "/geometry/spacing";
    return VL_RUN_BASE_BYTES + vl_peri_bytes_estimate(s);
}
