/* SPDX-License-Identifier: MIT */
/* api/velum.c: the public interface of velum.h over the internal modules: a velum_spec holds
 * the parsed scene (velum/scene.h) or its problems, velum_run runs it with velum/job.h as
 * velum-solve does and writes report.json, and a velum_status keeps the outcome. */
#include "velum.h"

#include <jansson.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "velum/job.h"
#include "velum/model.h"
#include "velum/output.h"
#include "velum/scene.h"
#include "velum/scene_limits.h"
#include "velum/version.h"

/* velum.h's codes are the library's own */
_Static_assert((int)VELUM_OK == (int)VL_OK && (int)VELUM_ESPEC == (int)VL_ESPEC &&
                   (int)VELUM_ENUMERIC == (int)VL_ENUMERIC && (int)VELUM_EIO == (int)VL_EIO &&
                   (int)VELUM_ECANCELED == (int)VL_ECANCELED &&
                   (int)VELUM_ENOMEM == (int)VL_ENOMEM && (int)VELUM_EINTERNAL == (int)VL_EINTERNAL,
               "velum.h status codes");

#define DUMP_FLAGS (JSON_INDENT(2) | JSON_REAL_PRECISION(17))

struct velum_spec {
    int code;
    struct vl_scene *scene; /* owned; NULL unless code == VELUM_OK */
    struct vl_problems probs;
    char *normalized;       /* owned JSON text of the normalized spec */
    char error[VL_ERRMSG_MAX];
};

struct velum_status {
    int code;
    char termination[64];
    char message[VL_ERRMSG_MAX];
    char *report; /* owned JSON text */
};

velum_spec *velum_spec_parse(const char *text, size_t len)
{
    velum_spec *h = calloc(1, sizeof *h);
    if (h == NULL)
        return NULL;
    vl_problems_init(&h->probs);
    struct vl_error err = {0};
    h->code = vl_scene_parse(text, len, &h->scene, &h->probs, &err);
    if (h->code == VL_OK) {
        h->normalized = json_dumps(h->scene->spec, DUMP_FLAGS);
        if (h->normalized == NULL) {
            h->code = VL_ENOMEM;
            snprintf(h->error, sizeof h->error, "out of memory");
        }
    } else if (h->code != VL_ESPEC) {
        snprintf(h->error, sizeof h->error, "%s", err.msg);
    }
    return h;
}

int velum_spec_code(const velum_spec *spec)
{
    return spec->code;
}

const char *velum_spec_error(const velum_spec *spec)
{
    return spec->error;
}

void velum_spec_free(velum_spec *spec)
{
    if (spec == NULL)
        return;
    vl_scene_free(spec->scene);
    vl_problems_free(&spec->probs);
    free(spec->normalized);
    free(spec);
}

size_t velum_spec_problem_count(const velum_spec *spec)
{
    return spec->probs.n;
}

const char *velum_spec_problem_pointer(const velum_spec *spec, size_t i)
{
    return i < spec->probs.n ? spec->probs.items[i].pointer : NULL;
}

const char *velum_spec_problem_message(const velum_spec *spec, size_t i)
{
    return i < spec->probs.n ? spec->probs.items[i].message : NULL;
}

/* the scene of a valid spec, else NULL */
static const struct vl_scene *valid_scene(const velum_spec *spec)
{
    return spec->code == VL_OK ? spec->scene : NULL;
}

const char *velum_spec_model(const velum_spec *spec)
{
    const struct vl_scene *s = valid_scene(spec);
    const struct vl_model_def *m = s != NULL ? vl_model_get(s->model) : NULL;
    return m != NULL ? m->name : NULL;
}

const char *velum_spec_name(const velum_spec *spec)
{
    const struct vl_scene *s = valid_scene(spec);
    return s != NULL ? s->name : NULL;
}

const char *velum_spec_normalized(const velum_spec *spec)
{
    return valid_scene(spec) != NULL ? spec->normalized : NULL;
}

double velum_spec_memory_estimate(const velum_spec *spec, const char **pointer)
{
    const struct vl_scene *s = valid_scene(spec);
    const char *p = NULL;
    double bytes = s != NULL ? vl_scene_memory_estimate(s, &p) : 0.0;
    if (pointer != NULL)
        *pointer = p;
    return bytes;
}

/* The outcome: code, the report's termination reason and its JSON text. */
static void fill_status(velum_status *st, int rc, const json_t *report)
{
    st->code = rc;
    const char *reason =
        json_string_value(json_object_get(json_object_get(report, "termination"), "reason"));
    snprintf(st->termination, sizeof st->termination, "%s", reason != NULL ? reason : "");
    st->report = json_dumps(report, DUMP_FLAGS);
    if (st->report == NULL && st->code == VL_OK) {
        st->code = VL_ENOMEM;
        snprintf(st->message, sizeof st->message, "out of memory");
    }
}

velum_status *velum_run(const velum_spec *spec, const char *out_dir,
                        const struct velum_run_options *opts)
{
    velum_status *st = calloc(1, sizeof *st);
    if (st == NULL)
        return NULL;
    const struct vl_scene *s = valid_scene(spec);
    if (s == NULL || out_dir == NULL) {
        st->code = s == NULL ? VL_ESPEC : VL_EIO;
        snprintf(st->message, sizeof st->message, "%s",
                 s == NULL ? "the spec is not valid" : "no output folder");
        return st;
    }
    static const struct velum_run_options defaults = {.progress_fd = -1};
    const struct velum_run_options *o = opts != NULL ? opts : &defaults;
    volatile sig_atomic_t never = 0;
    int threads = o->threads > 0 ? o->threads : s->solver.threads > 0 ? s->solver.threads : 1;
    struct vl_job_opts jo = {.out_dir = out_dir, .job_id = "", .progress_fd = o->progress_fd,
                             .threads = threads, .quiet = o->quiet, .resume = 0,
                             .t0 = vl_wall_seconds(),
                             .cancel = o->cancel != NULL ? o->cancel : &never};
    json_t *report = json_object();
    struct vl_error err = {0};
    int rc = report != NULL ? vl_job_run(s, &jo, report, &err)
                            : VL_FAIL(&err, VL_ENOMEM, "out of memory");
    if (rc != VL_OK && rc != VL_ENUMERIC && rc != VL_ECANCELED)
        snprintf(st->message, sizeof st->message, "%s", err.msg);
    struct vl_error werr = {0};
    if (report != NULL && access(out_dir, W_OK) == 0 &&
        vl_json_write_atomic(out_dir, "report.json", report, &werr) != VL_OK && rc == VL_OK) {
        rc = VL_EIO;
        snprintf(st->message, sizeof st->message, "%s", werr.msg);
    }
    fill_status(st, rc, report);
    json_decref(report);
    return st;
}

int velum_status_code(const velum_status *st)
{
    return st->code;
}

const char *velum_status_termination(const velum_status *st)
{
    return st->termination;
}

const char *velum_status_message(const velum_status *st)
{
    return st->message;
}

const char *velum_status_report(const velum_status *st)
{
    return st->report != NULL ? st->report : "{}";
}

void velum_status_free(velum_status *st)
{
    if (st == NULL)
        return;
    free(st->report);
    free(st);
}

const char *velum_version(void)
{
    return VL_VERSION;
}
