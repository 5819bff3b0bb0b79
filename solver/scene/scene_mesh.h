/* SPDX-License-Identifier: MIT */
/* scene/scene_mesh.h: reading and checking the `mesh` shape (scene.c's hooks). */
#ifndef VELUM_SCENE_MESH_H
#define VELUM_SCENE_MESH_H

#include <jansson.h>

#include "velum/scene.h"

/* Reads the mesh that s->spec's geometry.mesh names (from src, borrowed, NULL: inline only),
 * checks it (velum/mesh_msh.h) and sets s->geom.mesh. A mesh that cannot be had or is not one
 * sheet is a problem in p at the pointer of its source (/geometry/mesh/file, msh, msh_base64 or
 * sha256) and leaves s->geom.mesh NULL. VL_ENOMEM through err; VL_OK otherwise. */
int vl_scene_mesh_load(struct vl_scene *s, const struct vl_mesh_source *src,
                       struct vl_problems *p, struct vl_error *err);
/* Frees s->geom.mesh (NULL allowed) and sets it NULL. */
void vl_scene_mesh_free(struct vl_scene *s);

/* The checks of a mesh scene that a schema cannot state: every edge a boundary condition or a
 * traction names is a physical curve group of the mesh (or "all"), one condition per group.
 * Sets the segment (1 + group, 0 = all) of every condition and load. Call only for
 * VL_SHAPE_MESH, after vl_scene_mesh_load. */
void vl_scene_mesh_check(struct vl_scene *s, struct vl_problems *p);

/* Name of the group boundary condition b holds ("all" for all). Scene storage. */
const char *vl_scene_mesh_bc_name(const struct vl_scene *s, int b);

/* The side of the mean cell of a membrane mesh's finest level, sqrt(area / cells), m (0
 * without a mesh): the mesh split `splits` times, once more first when it has triangles. */
double vl_scene_mesh_cell_side(const struct vl_scene *s);

/* Whether group g (0-based) of the scene's mesh is one open chain of lines, which from/to
 * measure along (1; 0 when it is closed, branched or in pieces; -1 without a mesh or such a
 * group), with its length in *length (m). */
int vl_scene_mesh_group_part(const struct vl_scene *s, int g, double *length);
/* The arc length along group g from its chain's start to the foot of X on it, m
 * (velum/mesh_shape.h's vl_mesh_shape_parameter; NAN when it is not one chain). */
double vl_scene_mesh_parameter(const struct vl_scene *s, int g, const double X[2]);

/* Bytes the imported mesh holds in a run (0 without one). */
double vl_scene_mesh_bytes(const struct vl_scene *s);

#endif
