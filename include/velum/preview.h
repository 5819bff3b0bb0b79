/* SPDX-License-Identifier: MIT */
/* velum/preview.h: preview.svg, the picture a job has to show (contract 1 and 4; issue 9):
 * the membrane state map on the deformed sheet with tension directions, the peridynamic damage
 * map, and for studies the work-precision plot. Plain SVG 1.1 text, no external resources,
 * written atomically to DIR/preview.svg. */
#ifndef VELUM_PREVIEW_H
#define VELUM_PREVIEW_H

#include <stddef.h>
#include <stdint.h>

#include "velum/common.h"

/* A curve panel below a map (the load-displacement curve of a run with reactions): y against
 * x on linear axes, the points joined in order, the axis ends labelled. Non-finite points are
 * skipped. All borrowed. */
struct vl_preview_curve {
    const char *title;          /* e.g. "reaction of boundary 3 (right, displace)" */
    const char *xlabel, *ylabel;
    size_t n;
    const double *x, *y;
};

/* A membrane state map: cells drawn on the deformed sheet seen from +z (x, y of the current
 * positions), coloured by state (taut, wrinkled, slack), with a short segment along the major
 * tension direction in every taut or wrinkled cell (length scaled by the tension), a legend with
 * the area fractions, and a title. All arrays are borrowed. */
struct vl_preview_membrane {
    const char *title;
    size_t n_nodes, n_cells;
    const double *x;       /* n_nodes x 3 current positions */
    const int32_t *cells;  /* n_cells x 4 */
    const int8_t *state;   /* n_cells: 0 taut, 1 wrinkled, 2 slack */
    const double *dir;     /* n_cells x 2: in-plane unit direction of the major tension */
    const double *tension; /* n_cells: the major principal tension (N/m) */
    const struct vl_preview_curve *curve; /* a panel below the map, or NULL */
};
int vl_preview_membrane_write(const char *dir, const struct vl_preview_membrane *p,
                              struct vl_error *err);

/* A peridynamic damage map: one dot per node at its current (x, y), coloured by damage 0..1
 * (a perceptually ordered scale with a colour bar). */
struct vl_preview_damage {
    const char *title;
    size_t n_nodes;
    const double *x;      /* n_nodes x 3 */
    const double *damage; /* n_nodes, or NULL (then the dots show |displacement| from u) */
    const double *u;      /* n_nodes x 3 displacement, used when damage is NULL */
    double spacing;       /* lattice spacing: the dot size */
    const struct vl_preview_curve *curve; /* a panel below the map, or NULL */
};
int vl_preview_damage_write(const char *dir, const struct vl_preview_damage *p,
                            struct vl_error *err);

/* A work-precision plot: error against wall time on log-log axes, one point per study row
 * (labelled with its value), joined in order, with slope guides for orders 1 and 2 in the
 * error-against-dof sense (error ~ dof^(-p/2) ~ work^(-p/2) for linear-cost work). */
struct vl_preview_study {
    const char *title;
    const char *parameter;
    size_t n;
    const double *wall;   /* seconds */
    const double *error;  /* relative errors (> 0; rows with error <= 0 are skipped) */
    const char *const *labels;
};
int vl_preview_study_write(const char *dir, const struct vl_preview_study *p,
                           struct vl_error *err);

#endif
