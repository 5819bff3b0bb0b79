/* SPDX-License-Identifier: MIT */
/* output/reactions.c: support reactions and load resultants (velum/reactions.h), their rows per
 * history sample and per frame, and how they are written: /reactions in result.h5, the reaction
 * columns of /history, report.reactions and history.csv.
 *
 * A row is [time, step, balance, then per boundary force xyz, moment xyz, displacement xyz, then
 * per load force xyz]; rows of frames that were never set hold NaN. */

#include "velum/reactions.h"
#include "velum/checkpoint.h"
#include "velum/jsonb.h"
#include "velum/output_extra.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char AXIS[3] = {'x', 'y', 'z'};

#define ROW_HEAD 3            /* time, step, balance */
#define NAME_MAX_LEN 48       /* one column name ("boundary_31_displacement_z") */
#define CSV_LINE_MAX 64       /* bytes of one number in history.csv */

struct vl_react {
    int n_bcs, n_loads;
    enum vl_bc_type type[VL_MAX_BCS];
    int clamped[VL_MAX_BCS];
    char edge[VL_MAX_BCS][VL_REGION_NAME_LEN]; /* the edge's or the region segment's name */
    enum vl_load_type ltype[VL_MAX_LOADS];
    size_t width;         /* doubles per row */
    size_t n_held, cap;
    int32_t *nodes;       /* n_held, grouped by boundary after vl_react_ready */
    int16_t *of;          /* n_held: the boundary of each (while registering) */
    size_t first[VL_MAX_BCS + 1];
    double *force;        /* 3 n_held support forces, filled by the run */
    double *now;          /* the current row */
    size_t frames;
    double *frame_rows;   /* frames x width */
    size_t n_rows, cap_rows;
    double *rows;         /* the samples */
    size_t n_pts, cap_pts;
    double *pts;          /* the load points */
};

int vl_react_new(const struct vl_scene *s, size_t frames, struct vl_react **out,
                 struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_react *r = vl_calloc(1, sizeof *r);
    if (r == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the reactions");
    r->n_bcs = s->n_bcs;
    r->n_loads = s->n_loads;
    for (int b = 0; b < s->n_bcs; b++) {
        r->type[b] = s->bcs[b].type;
        r->clamped[b] = s->bcs[b].clamped;
        snprintf(r->edge[b], sizeof r->edge[b], "%s", vl_scene_bc_edge_name(s, b));
    }
    for (int l = 0; l < s->n_loads; l++)
        r->ltype[l] = s->loads[l].type;
    r->width = ROW_HEAD + VL_REACT_PER_BC * (size_t)r->n_bcs + 3 * (size_t)r->n_loads;
    r->frames = frames;
    r->now = vl_calloc(r->width, sizeof *r->now);
    r->frame_rows = vl_malloc_array(frames * r->width, sizeof *r->frame_rows);
    if (r->now == NULL || (frames > 0 && r->frame_rows == NULL))
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the reactions of %zu frames", frames);
    for (size_t k = 0; k < frames * r->width; k++)
        r->frame_rows[k] = NAN;
    *out = r;
    r = NULL;
cleanup:
    vl_react_free(r);
    return rc;
}

void vl_react_free(struct vl_react *r)
{
    if (r == NULL)
        return;
    free(r->nodes);
    free(r->of);
    free(r->force);
    free(r->now);
    free(r->frame_rows);
    free(r->rows);
    free(r->pts);
    free(r);
}

int vl_react_hold(struct vl_react *r, int b, size_t node, struct vl_error *err)
{
    if (b < 0 || b >= r->n_bcs)
        return VL_FAIL(err, VL_EINTERNAL, "reaction of boundary %d of %d", b, r->n_bcs);
    if (r->n_held == r->cap) {
        size_t cap = r->cap ? 2 * r->cap : 256;
        int32_t *nn = realloc(r->nodes, cap * sizeof *nn);
        if (nn == NULL)
            return VL_FAIL(err, VL_ENOMEM, "out of memory for the held nodes");
        r->nodes = nn;
        int16_t *of = realloc(r->of, cap * sizeof *of);
        if (of == NULL)
            return VL_FAIL(err, VL_ENOMEM, "out of memory for the held nodes");
        r->of = of;
        r->cap = cap;
    }
    r->nodes[r->n_held] = (int32_t)node;
    r->of[r->n_held] = (int16_t)b;
    r->n_held++;
    return VL_OK;
}

int vl_react_ready(struct vl_react *r, struct vl_error *err)
{
    int rc = VL_OK;
    int32_t *sorted = vl_malloc_array(r->n_held > 0 ? r->n_held : 1, sizeof *sorted);
    r->force = vl_calloc(3 * (r->n_held > 0 ? r->n_held : 1), sizeof *r->force);
    if (sorted == NULL || r->force == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu held nodes", r->n_held);
    /* a counting sort by boundary, stable: node order within a boundary */
    size_t count[VL_MAX_BCS + 1] = {0};
    for (size_t k = 0; k < r->n_held; k++)
        count[r->of[k] + 1]++;
    for (int b = 0; b < r->n_bcs; b++)
        count[b + 1] += count[b];
    memcpy(r->first, count, sizeof r->first);
    for (size_t k = 0; k < r->n_held; k++)
        sorted[count[r->of[k]]++] = r->nodes[k];
    free(r->nodes);
    r->nodes = sorted;
    sorted = NULL;
    free(r->of);
    r->of = NULL;
cleanup:
    free(sorted);
    return rc;
}

size_t vl_react_held(struct vl_react *r, const int32_t **nodes, double **force,
                     const size_t **first)
{
    *nodes = r->nodes;
    *force = r->force;
    if (first != NULL)
        *first = r->first;
    return r->n_held;
}

static double norm3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* Boundary b's force, moment about its nodes' centroid and mean displacement into out[9]. */
static void boundary_sums(const struct vl_react *r, int b, const double *x, const double *X,
                          double out[VL_REACT_PER_BC])
{
    const size_t lo = r->first[b], hi = r->first[b + 1];
    double F[3] = {0, 0, 0}, c[3] = {0, 0, 0}, u[3] = {0, 0, 0}, m[3] = {0, 0, 0};
    for (size_t k = lo; k < hi; k++) {
        const size_t i = (size_t)r->nodes[k];
        for (int d = 0; d < 3; d++) {
            F[d] += r->force[3 * k + (size_t)d];
            c[d] += x[3 * i + (size_t)d];
            u[d] += x[3 * i + (size_t)d] - (d < 2 ? X[2 * i + (size_t)d] : 0.0);
        }
    }
    const double n = hi > lo ? (double)(hi - lo) : 1.0;
    for (int d = 0; d < 3; d++) {
        c[d] /= n;
        u[d] /= n;
    }
    for (size_t k = lo; k < hi; k++) {
        const size_t i = (size_t)r->nodes[k];
        const double *f = r->force + 3 * k;
        const double a[3] = {x[3 * i] - c[0], x[3 * i + 1] - c[1], x[3 * i + 2] - c[2]};
        m[0] += a[1] * f[2] - a[2] * f[1];
        m[1] += a[2] * f[0] - a[0] * f[2];
        m[2] += a[0] * f[1] - a[1] * f[0];
    }
    memcpy(out, F, sizeof F);
    memcpy(out + 3, m, sizeof m);
    memcpy(out + 6, u, sizeof u);
}

void vl_react_eval(struct vl_react *r, double t, double step, const double *x, const double *X,
                   const double *loads, const double *rate)
{
    double *row = r->now;
    double sum[3] = {0, 0, 0}, scale = 0;
    row[0] = t;
    row[1] = step;
    for (int b = 0; b < r->n_bcs; b++) {
        double *o = row + ROW_HEAD + VL_REACT_PER_BC * (size_t)b;
        boundary_sums(r, b, x, X, o);
        for (int d = 0; d < 3; d++)
            sum[d] += o[d];
        scale = fmax(scale, norm3(o));
    }
    double *lo = row + ROW_HEAD + VL_REACT_PER_BC * (size_t)r->n_bcs;
    for (int l = 0; l < r->n_loads; l++) {
        for (int d = 0; d < 3; d++) {
            lo[3 * l + d] = loads[3 * l + d];
            sum[d] += loads[3 * l + d];
        }
        scale = fmax(scale, norm3(loads + 3 * l));
    }
    if (rate != NULL) {
        for (int d = 0; d < 3; d++)
            sum[d] -= rate[d];
        scale = fmax(scale, norm3(rate));
    }
    row[2] = scale > 0 ? norm3(sum) / scale : 0.0;
}

/* Appends the current row to a series (rows, n, cap). */
static int series_add(struct vl_react *r, double **rows, size_t *n, size_t *cap,
                      struct vl_error *err)
{
    if (*n == *cap) {
        size_t c = *cap ? 2 * *cap : 64;
        double *nr = realloc(*rows, c * r->width * sizeof *nr);
        if (nr == NULL)
            return VL_FAIL(err, VL_ENOMEM, "out of memory for the reaction history");
        *rows = nr;
        *cap = c;
    }
    memcpy(*rows + *n * r->width, r->now, r->width * sizeof *r->now);
    (*n)++;
    return VL_OK;
}

int vl_react_sample(struct vl_react *r, struct vl_error *err)
{
    return series_add(r, &r->rows, &r->n_rows, &r->cap_rows, err);
}

int vl_react_point(struct vl_react *r, struct vl_error *err)
{
    return series_add(r, &r->pts, &r->n_pts, &r->cap_pts, err);
}

void vl_react_thin(struct vl_react *r)
{
    size_t k = 0;
    for (size_t i = 0; i < r->n_rows; i += 2)
        memmove(r->rows + (k++) * r->width, r->rows + i * r->width, r->width * sizeof *r->rows);
    r->n_rows = k;
}

void vl_react_frame(struct vl_react *r, size_t f)
{
    if (f < r->frames)
        memcpy(r->frame_rows + f * r->width, r->now, r->width * sizeof *r->now);
}

void vl_react_fill_frames(struct vl_react *r, size_t f)
{
    if (r->n_rows == 0)
        return;
    for (; f < r->frames; f++)
        memcpy(r->frame_rows + f * r->width, r->rows + (r->n_rows - 1) * r->width,
               r->width * sizeof *r->rows);
}

size_t vl_react_samples(const struct vl_react *r)
{
    return r->n_rows;
}

static size_t column(const struct vl_react *r, int b, int what, int c)
{
    if (b < 0)
        return ROW_HEAD + VL_REACT_PER_BC * (size_t)r->n_bcs + 3 * (size_t)(-1 - b) + (size_t)c;
    return ROW_HEAD + VL_REACT_PER_BC * (size_t)b + 3 * (size_t)what + (size_t)c;
}

double vl_react_value(const struct vl_react *r, size_t k, int b, int what, int c)
{
    if (k >= r->n_rows || b >= r->n_bcs || -1 - b >= r->n_loads)
        return NAN;
    return r->rows[k * r->width + column(r, b, what, c)];
}

double vl_react_time(const struct vl_react *r, size_t k)
{
    return k < r->n_rows ? r->rows[k * r->width] : NAN;
}

static const char *bc_type_name(const struct vl_react *r, int b)
{
    static const char *const names[] = {"fixed", "displace", "rotate", "stretch", "velocity"};
    if (r->clamped[b])
        return "clamped";
    return names[r->type[b]];
}

int vl_react_curve(const struct vl_react *r, int against_time, struct vl_preview_curve *c,
                   double **buf, char (*text)[VL_REACT_TEXT], struct vl_error *err)
{
    const double *rows = r->n_pts > 0 ? r->pts : r->rows;
    const size_t n = r->n_pts > 0 ? r->n_pts : r->n_rows;
    memset(c, 0, sizeof *c);
    *buf = NULL;
    if (n == 0 || r->n_bcs == 0)
        return VL_OK;
    const double *last = rows + (n - 1) * r->width;
    int bb = 0, dd = 0, moves = 0;
    double best = -1.0;
    /* the largest force component of a moving boundary (its own load-displacement curve), else
     * of any (a support's reaction against the load factor or time); a component that moves
     * without force is one the boundary leaves free (a roller's), not its curve */
    for (int pass = 0; pass < 2 && best < 0.0; pass++) {
        for (int b = 0; b < r->n_bcs; b++) {
            for (int d = 0; d < 3; d++) {
                int mv = 0;
                for (size_t k = 1; k < n && !against_time; k++)
                    mv |= rows[k * r->width + column(r, b, 2, d)] != rows[column(r, b, 2, d)];
                double f = fabs(last[column(r, b, 0, d)]);
                if (((mv && f > 0.0) || pass == 1) && f > best) {
                    best = f;
                    bb = b;
                    dd = d;
                    moves = mv;
                }
            }
        }
    }
    *buf = vl_malloc_array(2 * n, sizeof **buf);
    if (*buf == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory for the reaction curve");
    for (size_t k = 0; k < n; k++) {
        (*buf)[k] = rows[k * r->width + (moves ? column(r, bb, 2, dd) : 0)];
        (*buf)[n + k] = rows[k * r->width + column(r, bb, 0, dd)];
    }
    snprintf(text[0], VL_REACT_TEXT, "reaction of boundary %d (%s, %s)", bb,
             r->edge[bb], bc_type_name(r, bb));
    if (moves)
        snprintf(text[1], VL_REACT_TEXT, "mean displacement %c of boundary %d (m)", AXIS[dd], bb);
    else
        snprintf(text[1], VL_REACT_TEXT, "%s", against_time ? "time (s)" : "load factor");
    snprintf(text[2], VL_REACT_TEXT, "force %c (N)", AXIS[dd]);
    *c = (struct vl_preview_curve){.title = text[0], .xlabel = text[1], .ylabel = text[2],
                                   .n = n, .x = *buf, .y = *buf + n};
    return VL_OK;
}

int vl_react_save(const struct vl_react *r, struct vl_ckpt *c, struct vl_error *err)
{
    int rc = VL_OK;
    const size_t w = r->width * sizeof(double);
    VL_CHECK(vl_ckpt_put(c, "react.rows", r->rows, r->n_rows * w, err));
    VL_CHECK(vl_ckpt_put(c, "react.points", r->pts, r->n_pts * w, err));
    VL_CHECK(vl_ckpt_put(c, "react.frames", r->frame_rows, r->frames * w, err));
cleanup:
    return rc;
}

/* Reads section name into a series of whole rows (rows, n, cap). */
static int series_load(const struct vl_react *r, const struct vl_ckpt *c, const char *name,
                       double **rows, size_t *n, size_t *cap, struct vl_error *err)
{
    const size_t w = r->width * sizeof(double), size = vl_ckpt_size(c, name);
    if (size % w != 0)
        return VL_FAIL(err, VL_ESPEC, "the checkpoint's %s are not rows of this scene", name);
    const size_t k = size / w;
    if (k > *cap) {
        double *nr = realloc(*rows, k * w);
        if (nr == NULL)
            return VL_FAIL(err, VL_ENOMEM, "out of memory for the reaction rows");
        *rows = nr;
        *cap = k;
    }
    *n = k;
    return k > 0 ? vl_ckpt_get(c, name, *rows, size, err) : VL_OK;
}

int vl_react_load(struct vl_react *r, const struct vl_ckpt *c, struct vl_error *err)
{
    int rc = VL_OK;
    VL_CHECK(series_load(r, c, "react.rows", &r->rows, &r->n_rows, &r->cap_rows, err));
    VL_CHECK(series_load(r, c, "react.points", &r->pts, &r->n_pts, &r->cap_pts, err));
    VL_CHECK(vl_ckpt_get(c, "react.frames", r->frame_rows, r->frames * r->width * sizeof(double),
                      err));
cleanup:
    return rc;
}

/* ---- result.h5 ------------------------------------------------------------------------------- */

static const char *const WHAT[3] = {"force", "moment", "displacement"};

/* One F x 3 dataset from columns col .. col + 2 of the frame rows. */
static int write_triplet(const struct vl_react *r, struct vl_h5 *h5, const char *path,
                         size_t col, double *buf, struct vl_error *err)
{
    for (size_t f = 0; f < r->frames; f++) {
        for (int d = 0; d < 3; d++)
            buf[3 * f + (size_t)d] = r->frame_rows[f * r->width + col + (size_t)d];
    }
    size_t dims[2] = {r->frames, 3};
    return vl_h5_write(h5, path, VL_F64, 2, dims, buf, err);
}

int vl_react_write_frames(const struct vl_react *r, struct vl_h5 *h5, struct vl_error *err)
{
    int rc = VL_OK;
    double *buf = vl_malloc_array(3 * (r->frames > 0 ? r->frames : 1), sizeof *buf);
    char path[96];
    if (buf == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    for (int b = 0; b < r->n_bcs; b++) {
        for (int w = 0; w < 3; w++) {
            snprintf(path, sizeof path, "/reactions/%d/%s", b, WHAT[w]);
            VL_CHECK(write_triplet(r, h5, path, column(r, b, w, 0), buf, err));
        }
    }
    for (int l = 0; l < r->n_loads; l++) {
        snprintf(path, sizeof path, "/reactions/loads/%d/force", l);
        VL_CHECK(write_triplet(r, h5, path, column(r, -1 - l, 0, 0), buf, err));
    }
    for (size_t f = 0; f < r->frames; f++)
        buf[f] = r->frame_rows[f * r->width + 2];
    size_t dims[1] = {r->frames};
    VL_CHECK(vl_h5_write(h5, "/reactions/balance", VL_F64, 1, dims, buf, err));
cleanup:
    free(buf);
    return rc;
}

/* The reaction columns' names (n_cols of NAME_MAX_LEN bytes each) and their row offsets. */
static size_t column_names(const struct vl_react *r, char (*names)[NAME_MAX_LEN], size_t *col)
{
    size_t n = 0;
    for (int b = 0; b < r->n_bcs; b++) {
        for (int w = 0; w < 3; w++) {
            for (int d = 0; d < 3; d++) {
                snprintf(names[n], NAME_MAX_LEN, "boundary_%d_%s_%c", b, WHAT[w], AXIS[d]);
                col[n++] = column(r, b, w, d);
            }
        }
    }
    for (int l = 0; l < r->n_loads; l++) {
        for (int d = 0; d < 3; d++) {
            snprintf(names[n], NAME_MAX_LEN, "load_%d_force_%c", l, AXIS[d]);
            col[n++] = column(r, -1 - l, 0, d);
        }
    }
    snprintf(names[n], NAME_MAX_LEN, "balance");
    col[n++] = 2;
    return n;
}

static size_t n_columns(const struct vl_react *r)
{
    return r != NULL ? VL_REACT_PER_BC * (size_t)r->n_bcs + 3 * (size_t)r->n_loads + 1 : 0;
}

int vl_react_write_history(const struct vl_react *r, struct vl_h5 *h5,
                           const struct vl_history_row *rows, size_t n, struct vl_error *err)
{
    int rc = VL_OK;
    const size_t nc = n_columns(r);
    char(*names)[NAME_MAX_LEN] = vl_calloc(nc, sizeof *names);
    const char **ptr = vl_calloc(nc, sizeof *ptr);
    size_t *col = vl_calloc(nc, sizeof *col);
    double *vals = vl_malloc_array(n * nc > 0 ? n * nc : 1, sizeof *vals);
    if (names == NULL || ptr == NULL || col == NULL || vals == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the history columns");
    if (n != r->n_rows)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "history has %zu rows but %zu reaction samples", n, r->n_rows);
    column_names(r, names, col);
    for (size_t j = 0; j < nc; j++)
        ptr[j] = names[j];
    for (size_t k = 0; k < n; k++) {
        for (size_t j = 0; j < nc; j++)
            vals[k * nc + j] = r->rows[k * r->width + col[j]];
    }
    VL_CHECK(vl_h5_history_columns(h5, rows, n, nc, ptr, vals, err));
cleanup:
    free(names);
    free(ptr);
    free(col);
    free(vals);
    return rc;
}

static json_t *vec3(const double *v)
{
    return json_pack("[f, f, f]", isfinite(v[0]) ? v[0] : 0.0, isfinite(v[1]) ? v[1] : 0.0,
                     isfinite(v[2]) ? v[2] : 0.0);
}

json_t *vl_react_report(const struct vl_react *r)
{
    struct vl_jb jb = {0};
    static const char *const lnames[] = {"pressure", "traction", "gravity", "impactor"};
    const double *row = r->n_rows > 0 ? r->rows + (r->n_rows - 1) * r->width : r->now;
    json_t *bcs = json_array(), *loads = json_array();
    for (int b = 0; b < r->n_bcs; b++) {
        const double *o = row + column(r, b, 0, 0);
        vl_jb_append(&jb, bcs, json_pack("{s:i, s:s, s:s, s:I, s:o, s:o, s:o}", "index", b,
                                             "edge", r->edge[b], "type",
                                             bc_type_name(r, b), "nodes",
                                             (json_int_t)(r->first[b + 1] - r->first[b]),
                                             "force", vec3(o), "moment", vec3(o + 3),
                                             "displacement", vec3(o + 6)));
    }
    for (int l = 0; l < r->n_loads; l++)
        vl_jb_append(&jb, loads, json_pack("{s:i, s:s, s:o}", "index", l, "type",
                                               lnames[r->ltype[l]], "force",
                                               vec3(row + column(r, -1 - l, 0, 0))));
    double bal = isfinite(row[2]) ? row[2] : -1.0;
    return vl_jb_take(&jb, json_pack("{s:o, s:o, s:f, s:f, s:f}", "boundaries", bcs, "loads",
                                     loads, "balance_error", bal, "time", row[0], "step", row[1]));
}

/* ---- history.csv ----------------------------------------------------------------------------- */

static void csv_number(char *out, size_t size, double v)
{
    if (isfinite(v))
        snprintf(out, size, ",%.17g", v);
    else
        snprintf(out, size, ",");
}

static const char *const HISTORY_NAMES[8] = {"step",          "time",          "wall_seconds",
                                             "residual",      "kinetic_energy", "strain_energy",
                                             "external_work", "dt"};

int vl_history_csv_write(const char *dir, const struct vl_history_row *rows, size_t n,
                         const struct vl_react *r, struct vl_error *err)
{
    int rc = VL_OK;
    const size_t nc = (r != NULL && r->n_rows == n) ? n_columns(r) : 0;
    char(*names)[NAME_MAX_LEN] = vl_calloc(nc + 1, sizeof *names);
    size_t *col = vl_calloc(nc + 1, sizeof *col);
    const size_t line = (8 + nc) * CSV_LINE_MAX + 2;
    char *text = vl_malloc_array(n + 1, line);
    if (names == NULL || col == NULL || text == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for history.csv");
    if (nc > 0)
        column_names(r, names, col);
    size_t len = 0;
    for (size_t j = 0; j < 8 + nc; j++)
        len += (size_t)snprintf(text + len, line, "%s%s", j ? "," : "",
                                j < 8 ? HISTORY_NAMES[j] : names[j - 8]);
    text[len++] = '\n';
    for (size_t k = 0; k < n; k++) {
        const struct vl_history_row *w = &rows[k];
        const double v[8] = {w->step,           w->time,          w->wall_seconds,
                             w->residual,       w->kinetic_energy, w->strain_energy,
                             w->external_work,  w->dt};
        char num[CSV_LINE_MAX];
        for (size_t j = 0; j < 8 + nc; j++) {
            csv_number(num, sizeof num, j < 8 ? v[j] : r->rows[k * r->width + col[j - 8]]);
            const char *s = j == 0 ? num + 1 : num; /* no comma before the first field */
            size_t m = strlen(s);
            memcpy(text + len, s, m);
            len += m;
        }
        text[len++] = '\n';
    }
    VL_CHECK(vl_file_write_atomic(dir, "history.csv", text, len, err));
cleanup:
    free(names);
    free(col);
    free(text);
    return rc;
}
