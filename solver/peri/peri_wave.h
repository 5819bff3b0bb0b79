/* SPDX-License-Identifier: MIT */
/* peri/peri_wave.h (private to solver/peri): the wave_speed reference's formula and geometry,
 * shared by its validation (peri_validate.c) and its measurement in the run (peri_run.c). */
#ifndef VELUM_PERI_WAVE_H
#define VELUM_PERI_WAVE_H

#include <math.h>

#include "velum/scene.h"

/* physics.md P3: the plate P-wave speed of the bond-based membrane (nu = 1/3, plane stress),
 * c_p = sqrt(E / (rho (1 - nu^2))) = sqrt(9 E / (8 rho)) (classical plate theory; Graff, Wave
 * Motion in Elastic Solids, 1975, section 8.1). Written from the formula, not from the bond code:
 * the run measures the front speed of a step wave from a piston and compares. */
static inline double wave_speed_reference(const struct vl_peri_material *m)
{
    return sqrt(9.0 * m->young / (8.0 * m->density));
}

/* Depth of the piston (the nodes a boundary condition moves): max(depth, spacing). */
static inline double piston_depth(const struct vl_scene *s)
{
    return fmax(s->bcs[0].depth, s->geom.spacing);
}

#define WAVE_FORM 3.0    /* horizons the front travels from the piston before it is tracked */
#define WAVE_SAMPLES 3   /* tracked front positions needed for a speed */

#endif
