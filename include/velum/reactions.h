/* SPDX-License-Identifier: MIT */
/* velum/reactions.h: support reactions of the prescribed boundaries and resultants of the loads
 * (docs/results.md, "Reactions"), for both models.
 *
 * A run that has prescribed boundaries or loads makes one vl_react (a scene without either makes
 * none: nothing of this runs in its loop). It registers the nodes each boundary holds once; at
 * each history sample and frame it fills the force the support exerts on each held node (the
 * model knows it: minus the residual of a membrane, m a minus the other forces on a peridynamic
 * node), the total force of each load and, for dynamics, the rate of momentum, and calls
 * vl_react_eval. The module sums per boundary the force, its moment about the held nodes'
 * current centroid and their mean displacement, and keeps one row per sample and per frame for
 * result.h5 (/reactions, the /history columns) and report.json.
 *
 * The balance of a row is |sum of reactions + sum of loads - rate of momentum| over the largest
 * of those forces (0 when all are zero). Everything here is O(held nodes) per call. */
#ifndef VELUM_REACTIONS_H
#define VELUM_REACTIONS_H

#include <jansson.h>
#include <stddef.h>
#include <stdint.h>

#include "velum/common.h"
#include "velum/output.h"
#include "velum/preview.h"
#include "velum/scene.h"

/* Values per boundary in a row: force (3), moment (3), mean displacement (3). */
#define VL_REACT_PER_BC 9

struct vl_react; /* opaque */

/* A new, empty reaction record for scene s with `frames` frames. *out owns it (vl_react_free). */
int vl_react_new(const struct vl_scene *s, size_t frames, struct vl_react **out,
                 struct vl_error *err);
void vl_react_free(struct vl_react *r); /* NULL allowed */

/* Registers node `node` as held by boundary b (0 <= b < s->n_bcs); call once per held node, in
 * any order, before vl_react_ready. */
int vl_react_hold(struct vl_react *r, int b, size_t node, struct vl_error *err);
/* Groups the held nodes by boundary (node order kept within one). */
int vl_react_ready(struct vl_react *r, struct vl_error *err);

/* The held nodes grouped by boundary: *nodes gets n_held node indices, *force the caller's
 * buffer of 3 n_held support forces (N) in the same order, to fill before vl_react_eval;
 * *first (may be NULL) gets n_bcs + 1 offsets into them. Returns n_held. */
size_t vl_react_held(struct vl_react *r, const int32_t **nodes, double **force,
                     const size_t **first);

/* The current row: per boundary the sum of the support forces, their moment about the held
 * nodes' centroid at positions x (3 per node) and the mean displacement x - (X, 0) (X: 2 per
 * node); loads: n_loads x 3 total forces; rate: the rate of momentum (NULL: 0, statics).
 * `t` is the time or load factor, `step` the step. */
void vl_react_eval(struct vl_react *r, double t, double step, const double *x, const double *X,
                   const double *loads, const double *rate);

/* Appends the current row to the sample series (the /history columns). */
int vl_react_sample(struct vl_react *r, struct vl_error *err);
/* Keeps samples 0, 2, 4, ... (the membrane's history thinning). */
void vl_react_thin(struct vl_react *r);
/* Copies the current row into frame f (rows of frames never set read as NaN). */
void vl_react_frame(struct vl_react *r, size_t f);
/* The last sample into every frame from f on (a run that stopped early). */
void vl_react_fill_frames(struct vl_react *r, size_t f);

/* Appends the current row to the load points (a membrane's converged load steps: the curve of
 * preview.svg is drawn through them rather than through the relaxation's samples). */
int vl_react_point(struct vl_react *r, struct vl_error *err);

/* The load-displacement curve of preview.svg: the force component of largest magnitude among
 * the boundaries' reactions (at the last point or sample), against the same component of that
 * boundary's mean displacement when it moves, else against the time or load factor (always
 * against time when against_time). Fills c with n points whose arrays are *buf (2 n doubles;
 * the caller frees it) and whose strings are text (3 x VL_REACT_TEXT). c->n = 0: nothing to draw
 * (no boundary, no rows). */
#define VL_REACT_TEXT 96
int vl_react_curve(const struct vl_react *r, int against_time, struct vl_preview_curve *c,
                   double **buf, char (*text)[VL_REACT_TEXT], struct vl_error *err);

/* The record's rows (samples, load points, frames) into checkpoint c, and back (a resumed run,
 * on a record made for the same scene): VL_ESPEC when c's rows do not fit it. */
struct vl_ckpt;
int vl_react_save(const struct vl_react *r, struct vl_ckpt *c, struct vl_error *err);
int vl_react_load(struct vl_react *r, const struct vl_ckpt *c, struct vl_error *err);

/* Number of samples and the value of sample k: boundary b's component c of the force (what
 * 0), moment (1) or displacement (2); the load l's force component (b = -1 - l); time. */
size_t vl_react_samples(const struct vl_react *r);
double vl_react_value(const struct vl_react *r, size_t k, int b, int what, int c);
double vl_react_time(const struct vl_react *r, size_t k);

/* Writes /reactions/<b>/{force,moment,displacement} (F x 3), /reactions/loads/<l>/force
 * (F x 3) and /reactions/balance (F) to h5. */
int vl_react_write_frames(const struct vl_react *r, struct vl_h5 *h5, struct vl_error *err);
/* Writes /history: the rows and, per sample, the reaction columns (docs/results.md). The rows
 * and the samples must be the same in number. */
int vl_react_write_history(const struct vl_react *r, struct vl_h5 *h5,
                           const struct vl_history_row *rows, size_t n, struct vl_error *err);
/* report.reactions from the last sample (a new object, NULL when out of memory). */
json_t *vl_react_report(const struct vl_react *r);

/* DIR/history.csv (written atomically): a header line of column names, then one line per row:
 * the /history members and the reaction columns (r may be NULL: no reaction columns). Numbers
 * with 17 significant digits; non-finite as empty fields. */
int vl_history_csv_write(const char *dir, const struct vl_history_row *rows, size_t n,
                         const struct vl_react *r, struct vl_error *err);

#endif
