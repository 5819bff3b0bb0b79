/* SPDX-License-Identifier: MIT */
/* scene/scene_limits.c: memory estimate of a scene's run (see velum/scene_limits.h).
 *
 * Every count is computed in double, so no size derived from a spec can overflow here: cells
 * are at most 8192 per direction and a lattice at most VL_MAX_NODES nodes by validation, and a
 * product that large is still exact enough in double for a comparison with a limit. */
#include "velum/scene_limits.h"

#include "velum/model.h"

#include "scene_mesh.h"

double vl_scene_memory_estimate(const struct vl_scene *s, const char **pointer)
{
    const struct vl_model_def *model = vl_model_get(s->model);
    *pointer = model->size_pointer;
    if (s->geom.shape != VL_SHAPE_MESH)
        return VL_RUN_BASE_BYTES + model->bytes_estimate(s);
    double mesh = vl_scene_mesh_bytes(s); /* an imported mesh: its own arrays too */
    double run = model->bytes_estimate(s);
    if (mesh > run)
        *pointer = "/geometry/mesh";
    return VL_RUN_BASE_BYTES + run + mesh;
}
