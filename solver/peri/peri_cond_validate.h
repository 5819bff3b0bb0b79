/* SPDX-License-Identifier: MIT */
/* peri/peri_cond_validate.h: partial conditions on a lattice too large to build at validation
 * (peri_cond_validate.c). */
#ifndef VELUM_PERI_COND_VALIDATE_H
#define VELUM_PERI_COND_VALIDATE_H

#include "velum/problems.h"
#include "velum/scene.h"

/* The components two conditions of s fight over, resolved as the run resolves them
 * (velum/conditions.h) on the lattice nodes of the conditions' bands and the points' nodes,
 * which it lists without building the lattice: the run's problems, at the run's pointers and
 * nodes. Call only when every point hits a node (vl_cond_check_points found nothing). A scene
 * whose bands would list more than 2^22 cells, or whose point search decided nothing, is left
 * to the run. */
void vl_peri_validate_large_conditions(const struct vl_scene *s, struct vl_problems *probs);

#endif
