/* SPDX-License-Identifier: MIT */
/* velum/scene_limits.h: the memory a validated scene's run will need, for a service that runs
 * jobs under a memory limit (velumd's memory_limit, the RLIMIT_AS of its workers) and must
 * refuse with 422 at submission what could only fail later as out_of_memory.
 *
 * The estimate is the model's own (its registry entry's bytes_estimate, velum/model.h, which its
 * validation also checks against fixed ceilings), plus VL_RUN_BASE_BYTES for the
 * program itself
 * (code, HDF5, OpenMP thread stacks and heap arenas: address space, not resident memory). */
#ifndef VELUM_SCENE_LIMITS_H
#define VELUM_SCENE_LIMITS_H

#include "velum/scene.h"

#define VL_RUN_BASE_BYTES (512.0 * 1024 * 1024)

/* Estimated bytes of address space a run of s needs (base included). s is borrowed and must
 * have passed vl_scene_parse. Sets *pointer to the JSON Pointer of the spec member that sizes
 * the run ("/geometry/cells" or "/geometry/spacing"; static storage). */
double vl_scene_memory_estimate(const struct vl_scene *s, const char **pointer);

#endif
