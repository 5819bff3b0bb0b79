/* SPDX-License-Identifier: MIT */
/* scene/scene_region.h: reading and checking the `region` shape (scene.c's hooks). */
#ifndef VELUM_SCENE_REGION_H
#define VELUM_SCENE_REGION_H

#include <jansson.h>

#include "velum/scene.h"

/* Fills R from the geometry object g (borrowed). Tolerates what the schema rejects: missing keys
 * read as zeros, extra items past the limits are ignored. */
void vl_scene_region_read(const json_t *g, struct vl_region *R);

/* The checks of a region scene that a schema cannot state: segment names unique, every edge a
 * boundary condition or traction names is a segment of the region (or "all"), one condition per
 * segment, refinements that name segments, the outline's geometry (velum/mesh.h). Sets the
 * segment of every condition and load. Call only for VL_SHAPE_REGION. */
void vl_scene_region_check(struct vl_scene *s, struct vl_problems *p);

/* VL_SHAPE_DISK for a region that is one full circle about the origin, VL_SHAPE_ANNULUS for two
 * (the outline's and one hole's), else VL_SHAPE_REGION. A membrane region of either kind takes
 * the built-in shape's radii and edge names (outer, inner) in vl_scene_region_check. */
enum vl_shape vl_scene_region_axisym(const struct vl_scene *s);

#endif
