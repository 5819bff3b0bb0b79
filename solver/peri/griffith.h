/* SPDX-License-Identifier: MIT */
/* peri/griffith.h (private to solver/peri): the griffith reference of a peridynamic run
 * (physics.md P4): its fit check at validation, and the measurement during the run -- the remote
 * stress at the first time the crack grows past its notch tip -- against the closed form of
 * solver/reference/peri_refs.c. */
#ifndef VELUM_PERI_GRIFFITH_H
#define VELUM_PERI_GRIFFITH_H

#include <jansson.h>
#include <stddef.h>

#include "velum/peri.h"
#include "velum/problems.h"

struct vl_peri_griffith {
    int on;
    /* the reference */
    double g0, a, width, sigma_inf, width_factor, sigma_ref;
    /* the load: remote stress (traction / thickness) at full load, and its ramp (seconds) */
    double sigma_full, ramp;
    /* watched bonds: those that cross the crack line more than one spacing past a tip */
    size_t n_watch;
    size_t *watch;     /* owned: directed bond indices (owner < neighbour) */
    double *ext;       /* owned: how far past the nearer tip each crosses the line (m) */
    /* the measurement */
    int grown;
    long step_grown;
    double t_grown, sigma_grown, ext_grown;
    /* running error per history sample (NaN: the crack has not grown yet) */
    double *err;       /* owned */
    size_t n_err, cap_err;
};

/* Adds a /reference/solution problem when a peridynamic scene does not fit griffith. */
void vl_peri_griffith_validate(const struct vl_scene *s, struct vl_problems *probs);

/* Sets up the measurement (g->on = 0 unless the scene's reference is griffith). */
int vl_peri_griffith_init(struct vl_peri_griffith *g, const struct vl_scene *s,
                          const struct vl_peri_plan *p, struct vl_error *err);
void vl_peri_griffith_free(struct vl_peri_griffith *g);

/* After a step: records the first time a watched bond is broken. Cheap (the watched bonds only,
 * and nothing once the crack has grown). */
void vl_peri_griffith_step(struct vl_peri_griffith *g, const struct vl_peri_state *st, long step);

/* At a history sample: appends the running error (NaN before the crack grows). */
int vl_peri_griffith_sample(struct vl_peri_griffith *g);

/* report.error (contract 4): l2 = linf = the relative error of the critical stress, or null with
 * error.detail when the crack did not grow before the run ended. */
json_t *vl_peri_griffith_error_json(const struct vl_peri_griffith *g, double end_time);

#endif
