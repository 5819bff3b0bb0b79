/* SPDX-License-Identifier: MIT */
/* api/job.c: one job run as velum-solve and the public API (velum.h) drive it: a scene through
 * its model's run (the model registry, velum/model.h) into an output folder, or a study's
 * variants one by one with the work-precision table, the extrapolation and the study preview.
 * See velum/job.h. */
#include "velum/job.h"

#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "velum/common.h"
#include "velum/checkpoint.h"
#include "velum/jsonb.h"
#include "velum/model.h"
#include "velum/output.h"
#include "velum/output_extra.h"
#include "velum/preview.h"
#include "velum/run.h"

static int mkdir_p(const char *path, struct vl_error *err)
{
    char buf[4096];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf)
        return VL_FAIL(err, VL_EIO, "output path too long");
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0755) != 0 && errno != EEXIST)
            return VL_FAIL(err, VL_EIO, "cannot create %s: %s", buf, strerror(errno));
        *p = '/';
    }
    if (mkdir(buf, 0755) != 0 && errno != EEXIST)
        return VL_FAIL(err, VL_EIO, "cannot create %s: %s", buf, strerror(errno));
    if (access(buf, W_OK | X_OK) != 0)
        return VL_FAIL(err, VL_EIO, "output folder %s is not writable: %s", buf, strerror(errno));
    return VL_OK;
}

/* A run that failed keeps its frame journal only beside a checkpoint that a later --resume can
 * go on from; without one the journal is a leftover (the frames are replayed only up to a
 * checkpoint's length). */
static void drop_orphan_journal(const char *dir)
{
    char path[4096];
    struct stat st;
    if (snprintf(path, sizeof path, "%s/%s", dir, VL_CKPT_FILE) >= (int)sizeof path)
        return;
    if (stat(path, &st) != 0 && errno == ENOENT)
        vl_h5_journal_remove(dir);
}

/* One model run of sc into o->out_dir, through the model registry; fills report. */
static int run_scene(const struct vl_scene *sc, const struct vl_job_opts *o, json_t *report,
                     struct vl_error *err)
{
    int rc = VL_OK;
    const char *dir = o->out_dir;
    int threads = o->threads;
    struct vl_log *log = NULL;
    VL_CHECK(mkdir_p(dir, err));
    VL_CHECK(vl_log_open(dir, o->quiet ? NULL : stderr, &log, err));
    struct vl_run r = {
        .scene = sc, .out_dir = dir, .job_id = o->job_id, .log = log,
        .progress_fd = o->progress_fd, .progress_tty = !o->quiet && isatty(STDERR_FILENO),
        .threads = threads, .cancel = o->cancel, .t_start = o->t0, .last_progress = 0,
        .report = report, .resume = o->resume,
    };
    const struct vl_model_def *model = vl_model_get(sc->model); /* the model registry */
    if (model == NULL || model->run == NULL)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "model %d has no run in the registry", (int)sc->model);
    omp_set_num_threads(threads);
    vl_log_printf(log, "velum-solve %s: %s job \"%s\", %d thread%s", VL_VERSION, model->name,
                  sc->name, threads, threads == 1 ? "" : "s");
    double c0 = vl_cpu_seconds();
    double w0 = vl_wall_seconds();
    vl_jb_set(&r.jb, report, "velum_version", json_string(VL_VERSION));
    vl_jb_set(&r.jb, report, "model", json_string(model->name));
    rc = model->run(&r, err);
    if (rc != VL_OK && rc != VL_ECANCELED)
        drop_orphan_journal(dir);
    vl_jb_set(&r.jb, report, "wall_seconds", json_real(vl_wall_seconds() - w0));
    vl_jb_set(&r.jb, report, "cpu_seconds", json_real(vl_cpu_seconds() - c0));
    vl_jb_set(&r.jb, report, "threads", json_integer(threads));
    /* a key the run could not set: report.json would lack it, so the run fails as out of memory
     * (unless it failed already) */
    if (r.jb.failed && rc != VL_EIO && rc != VL_ENOMEM && rc != VL_EINTERNAL)
        rc = vl_jb_check(&r.jb, "report.json", err);
    if (rc == VL_ECANCELED && json_object_get(report, "termination") == NULL)
        vl_run_terminate(&r, "canceled", "stopped by a signal");
    if ((rc == VL_EIO || rc == VL_ENOMEM || rc == VL_EINTERNAL) &&
        json_object_get(report, "termination") == NULL) {
        vl_jb_set(&r.jb, report, "termination",
                            json_pack("{s:s, s:s}", "reason", "error", "detail", err->msg));
        char trace[VL_ERR_FRAMES * 48];
        vl_log_printf(log, "error: %s (at %s)", err->msg, vl_error_trace(err, trace, sizeof trace));
    }
    vl_run_progress(&r, 1.0, json_integer_value(json_object_get(report, "steps")),
                    rc == VL_OK ? "finished" : "stopped", 1);
cleanup:
    vl_log_close(log);
    return rc;
}

static double row_h(const json_t *row)
{
    double dof = json_number_value(json_object_get(row, "dof"));
    return dof > 0 ? 1.0 / sqrt(dof) : 0;
}

/* The grid spacing of a row for extrapolation: when the row's value is a pair of cell counts (a
 * study over geometry.cells), h = (n1 n2)^-1/2, so [n, 4n] -> [2n, 8n] halves h exactly; else
 * row_h's 1/sqrt(dof). The dof count of a clamped disk is not proportional to its cell count (the
 * centre node, the fixed ring): [32,128] -> [64,256] gives a dof ratio of 2.012^2, which through
 * 1/(r^2 - 1) moves a correction of 1.1e-5 (relative) by 1.8e-7, three times the second level's
 * error there. */
static double row_h_grid(const json_t *row)
{
    const json_t *v = json_object_get(row, "value");
    if (json_is_array(v) && json_array_size(v) == 2 && json_is_integer(json_array_get(v, 0)) &&
        json_is_integer(json_array_get(v, 1))) {
        double n1 = (double)json_integer_value(json_array_get(v, 0));
        double n2 = (double)json_integer_value(json_array_get(v, 1));
        if (n1 > 0 && n2 > 0)
            return 1.0 / sqrt(n1 * n2);
    }
    return row_h(row);
}

/* how far apart (relative) the refinement ratios of the rows the second level uses may be */
#define STUDY_RATIO_TOL 0.03
/* the band in which an order observed over three first-level values is used as q */
#define STUDY_Q_MIN 3.0
#define STUDY_Q_MAX 5.0

/* The last m rows' quantities Q, spacings h and ratios r = h_k / h_k+1 for romberg(); 1 when
 * all m carry a quantity and their ratios exceed 1 and agree within STUDY_RATIO_TOL, else 0. */
static int romberg_rows(const json_t *rows, size_t m, double Q[4], double h[4], double r[3])
{
    size_t n = json_array_size(rows);
    for (size_t k = 0; k < m; k++) {
        const json_t *row = json_array_get(rows, n - m + k);
        const json_t *qv = json_object_get(row, "quantity_value");
        h[k] = row_h_grid(row);
        if (!json_is_number(qv) || !(h[k] > 0))
            return 0;
        Q[k] = json_number_value(qv);
    }
    for (size_t k = 0; k + 1 < m; k++) {
        r[k] = h[k] / h[k + 1];
        if (!(r[k] > 1))
            return 0;
    }
    for (size_t k = 0; k + 1 < m; k++) {
        if (fabs(r[k] / r[m - 2] - 1) > STUDY_RATIO_TOL)
            return 0;
    }
    return 1;
}

/* The second extrapolation level (Romberg) over the last four rows when all four carry the
 * quantity and their refinement ratios r are equal within STUDY_RATIO_TOL, else over the last three
 * when those qualify.
 * First level at the formal order 2 for each consecutive pair: R_k = Q_k + (Q_k - Q_k-1) /
 * (r^2 - 1); then S = R1 + (R1 - R0) / (r^q - 1) over the last two R. q = 4, the next term of the
 * error expansion C2 h^2 + C4 h^4 + ... of a second-order scheme with a symmetric stencil, or,
 * with four rows, q observed over the three R when it lies in [STUDY_Q_MIN, STUDY_Q_MAX]. q = 4
 * is an assumption about the expansion, not a measurement; `basis` says which q was used. Returns
 * a new object, or NULL when the rows do not qualify. */
static json_t *romberg(const json_t *rows, struct vl_jb *jb)
{
    size_t n = json_array_size(rows);
    if (n < 3)
        return NULL;
    double Q[4], h[4], r[3], R[3];
    size_t m = n >= 4 ? 4 : 3;
    while (m >= 3 && !romberg_rows(rows, m, Q, h, r))
        m--;
    if (m < 3)
        return NULL;
    size_t nr = m - 1; /* first-level values */
    for (size_t k = 0; k < nr; k++)
        R[k] = Q[k + 1] + (Q[k + 1] - Q[k]) / (pow(r[k], 2.0) - 1);
    double q = 4.0;
    double q_obs = NAN;
    const char *basis = "formal order 4 (the next term of a second-order symmetric scheme; assumed)";
    if (nr == 3) {
        double d1 = R[1] - R[0];
        double d2 = R[2] - R[1];
        if (d1 != 0 && d2 != 0 && d1 / d2 > 0)
            q_obs = log(d1 / d2) / log(r[1]);
        if (q_obs >= STUDY_Q_MIN && q_obs <= STUDY_Q_MAX) {
            q = q_obs;
            basis = "order observed over the last three first-level values";
        } else {
            basis = "formal order 4 (assumed: the order observed over the last three first-level "
                    "values is outside [3, 5] or undefined)";
        }
    }
    double S = R[nr - 1] + (R[nr - 1] - R[nr - 2]) / (pow(r[m - 2], q) - 1);
    json_t *first = json_array();
    for (size_t k = 0; k < nr; k++)
        vl_jb_append(jb, first, json_real(R[k]));
    json_t *sec = json_pack("{s:f, s:[f, f], s:s, s:o, s:I}", "value", S, "orders_used", 2.0, q,
                            "basis", basis, "first_level", first, "rows_used", (json_int_t)m);
    vl_jb_set(jb, sec, "order_observed", isfinite(q_obs) ? json_real(q_obs) : json_null());
    const json_t *ref = json_object_get(json_array_get(rows, n - 1), "quantity_reference");
    if (json_is_number(ref) && json_number_value(ref) != 0) {
        double Rf = json_number_value(ref);
        vl_jb_set(jb, sec, "error", json_real(fabs(S - Rf) / fabs(Rf)));
    }
    return sec;
}

/* Richardson extrapolation of the headline quantity over the last two rows of a study that
 * refines a grid: Q = Q1 + (Q1 - Q0) / (r^p - 1), r = h0 / h1 (h from row_h_grid: the cell counts of a geometry.cells study, else dof^-1/2), with p the
 * order observed over the last three rows when it lies in [1, 3], else the scheme's formal
 * order 2. NULL when the rows carry no quantity (a failed setter is recorded in jb). */
static json_t *richardson(const json_t *rows, struct vl_jb *jb)
{
    size_t n = json_array_size(rows);
    if (n < 2)
        return NULL;
    const json_t *r0 = json_array_get(rows, n - 2), *r1 = json_array_get(rows, n - 1);
    const json_t *q0 = json_object_get(r0, "quantity_value"), *q1 = json_object_get(r1, "quantity_value");
    double h0 = row_h_grid(r0), h1 = row_h_grid(r1);
    if (!json_is_number(q0) || !json_is_number(q1) || !(h0 > h1 && h1 > 0))
        return NULL;
    double p = 2.0;
    const char *basis = "formal order 2";
    if (n >= 3) {
        const json_t *rm = json_array_get(rows, n - 3);
        const json_t *qm = json_object_get(rm, "quantity_value");
        double hm = row_h_grid(rm);
        if (json_is_number(qm) && hm > h0) {
            double d1 = json_number_value(q0) - json_number_value(qm);
            double d2 = json_number_value(q1) - json_number_value(q0);
            /* equal refinement ratios assumed for the observed order (the usual study) */
            if (d1 != 0 && d2 != 0 && d1 / d2 > 0) {
                double po = log(d1 / d2) / log(h0 / h1);
                if (po >= 1 && po <= 3) {
                    p = po;
                    basis = "order observed over the last three rows";
                }
            }
        }
    }
    double Q1 = json_number_value(q1), Q0 = json_number_value(q0);
    double Q = Q1 + (Q1 - Q0) / (pow(h0 / h1, p) - 1);
    json_t *ex = json_pack("{s:O, s:f, s:f, s:s}", "quantity", json_object_get(r1, "quantity"),
                           "value", Q, "order_used", p, "basis", basis);
    if (ex == NULL)
        vl_jb_fail(jb, "extrapolated");
    const json_t *ref = json_object_get(r1, "quantity_reference");
    if (json_is_number(ref) && json_number_value(ref) != 0) {
        double R = json_number_value(ref);
        vl_jb_set(jb, ex, "reference", json_real(R));
        vl_jb_set(jb, ex, "error", json_real(fabs(Q - R) / fabs(R)));
    }
    json_t *sec = romberg(rows, jb);
    if (sec != NULL)
        vl_jb_set(jb, ex, "second", sec);
    return ex;
}

/* A study: every value of the swept parameter in DIR/study/NN, the rows in the report, and the
 * last (usually finest) run also as the job's own result in DIR. */
static int run_study(const struct vl_scene *sc, const struct vl_job_opts *o, json_t *report,
                     struct vl_error *err)
{
    struct vl_jb jb = {0};
    int rc = VL_OK;
    const char *dir = o->out_dir;
    json_t *rows = json_array();
    size_t n = json_array_size(sc->study_values);
    for (size_t i = 0; i < n && rc == VL_OK; i++) {
        const json_t *value = json_array_get(sc->study_values, i);
        json_t *variant = vl_scene_study_variant(sc->spec, sc->study_parameter, value);
        struct vl_problems probs;
        vl_problems_init(&probs);
        struct vl_scene *sub = NULL;
        rc = variant ? vl_scene_variant_parse(sc, variant, &sub, &probs, err)
                     : VL_FAIL(err, VL_EINTERNAL, "study variant %zu failed", i);
        vl_problems_free(&probs);
        json_decref(variant);
        if (rc != VL_OK)
            break;
        char sdir[4096];
        int last = i + 1 == n;
        if (last)
            snprintf(sdir, sizeof sdir, "%s", dir);
        else
            snprintf(sdir, sizeof sdir, "%s/study/%02zu", dir, i);
        json_t *sub_report = last ? json_incref(report) : json_object();
        struct vl_job_opts so = *o;
        so.out_dir = sdir;
        so.resume = 0;
        rc = run_scene(sub, &so, sub_report, err);
        if (!last) {
            struct vl_error werr = {0};
            if (vl_json_write_atomic(sdir, "report.json", sub_report, &werr) != VL_OK && rc == VL_OK)
                rc = VL_FAIL(err, werr.code, "%s", werr.msg);
        }
        const json_t *e = json_object_get(json_object_get(sub_report, "error"), "l2");
        json_t *row = json_pack("{s:O, s:O, s:O, s:O, s:O, s:n}", "value", value,
                                "dof", json_object_get(sub_report, "dof") ? json_object_get(sub_report, "dof") : json_null(),
                                "steps", json_object_get(sub_report, "steps") ? json_object_get(sub_report, "steps") : json_null(),
                                "wall_seconds", json_object_get(sub_report, "wall_seconds"),
                                "error", e ? e : json_null(), "order");
        size_t k = json_array_size(rows);
        if (k > 0 && e != NULL) {
            const json_t *prev = json_array_get(rows, k - 1);
            double e0 = json_number_value(json_object_get(prev, "error"));
            double e1 = json_number_value(e);
            double h0 = row_h(prev), h1 = row_h(row);
            if (e0 > 0 && e1 > 0 && h0 > 0 && h1 > 0 && h0 != h1)
                vl_jb_set(&jb, row, "order", json_real(log(e0 / e1) / log(h0 / h1)));
        }
        /* the reference's headline quantity (error.quantities.NAME_value), for extrapolation */
        const json_t *qs = json_object_get(json_object_get(sub_report, "error"), "quantities");
        const char *qk;
        const json_t *qv;
        json_object_foreach((json_t *)qs, qk, qv) {
            size_t len = strlen(qk);
            if (len > 6 && strcmp(qk + len - 6, "_value") == 0 && json_is_number(qv)) {
                char name[128];
                snprintf(name, sizeof name, "%.*s", (int)(len - 6), qk);
                char refkey[160];
                snprintf(refkey, sizeof refkey, "%s_reference", name);
                vl_jb_set(&jb, row, "quantity", json_string(name));
                vl_jb_set(&jb, row, "quantity_value", json_real(json_number_value(qv)));
                const json_t *rv = json_object_get(qs, refkey);
                if (json_is_number(rv))
                    vl_jb_set(&jb, row, "quantity_reference", json_real(json_number_value(rv)));
                break;
            }
        }
        vl_jb_append(&jb, rows, row);
        json_decref(sub_report);
        vl_scene_free(sub);
    }
    json_t *study = json_pack("{s:s, s:O}", "parameter", sc->study_parameter, "rows", rows);
    json_t *ex = richardson(rows, &jb);
    if (ex != NULL)
        vl_jb_set(&jb, study, "extrapolated", ex);
    vl_jb_set(&jb, report, "study", study);
    if (rc == VL_OK)
        rc = vl_jb_check(&jb, "report.json's study", err);
    if (rc == VL_OK) {
        /* preview.svg of a study: the work-precision plot (error against wall time) */
        size_t nr = json_array_size(rows);
        double *wall = calloc(nr + 1, sizeof *wall), *error = calloc(nr + 1, sizeof *error);
        char **labels = calloc(nr + 1, sizeof *labels);
        if (wall == NULL || error == NULL || labels == NULL) {
            rc = VL_FAIL(err, VL_ENOMEM, "out of memory");
        } else {
            for (size_t i = 0; i < nr; i++) {
                const json_t *row = json_array_get(rows, i);
                wall[i] = json_number_value(json_object_get(row, "wall_seconds"));
                const json_t *e = json_object_get(row, "error");
                error[i] = json_is_number(e) ? json_number_value(e) : -1;
                labels[i] = json_dumps(json_object_get(row, "value"), JSON_ENCODE_ANY | JSON_COMPACT);
            }
            char title[320];
            snprintf(title, sizeof title, "%s: error against run time", sc->name[0] ? sc->name : "study");
            struct vl_preview_study p = {.title = title, .parameter = sc->study_parameter, .n = nr,
                                         .wall = wall, .error = error,
                                         .labels = (const char *const *)labels};
            rc = vl_preview_study_write(dir, &p, err);
            for (size_t i = 0; i < nr; i++)
                free(labels[i]);
        }
        free(wall);
        free(error);
        free(labels);
    }
    json_decref(rows);
    return rc;
}

int vl_job_run(const struct vl_scene *sc, const struct vl_job_opts *o, json_t *report,
               struct vl_error *err)
{
    if (sc->has_study)
        return run_study(sc, o, report, err);
    return run_scene(sc, o, report, err);
}
