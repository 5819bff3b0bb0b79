/* SPDX-License-Identifier: MIT */
/* membrane/mem_cond_validate.h: a membrane's conditions on an imported mesh or a region,
 * checked at validation without the run's grid (mem_cond_validate.c). */
#ifndef VELUM_MEM_COND_VALIDATE_H
#define VELUM_MEM_COND_VALIDATE_H

#include "velum/problems.h"
#include "velum/scene.h"

/* An imported mesh's point conditions and point loads against the nodes of its finest level,
 * then (when they all hit) the components two conditions fight over on the finest level's
 * boundary nodes and the points' nodes, as the run resolves them (mem_state.c); problems with
 * the run's pointers and messages. */
void mem_validate_mesh_conditions(const struct vl_scene *s, struct vl_problems *probs);

/* A region's point conditions and point loads outside the sheet beyond their tolerance, then
 * the components two conditions fight over at the nodes every mesh of the region has (chain
 * vertices, the points' nodes) and along parts of a segment that two conditions share. */
void mem_validate_region_conditions(const struct vl_scene *s, struct vl_problems *probs);

#endif
