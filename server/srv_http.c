/* SPDX-License-Identifier: MIT */
/* srv_http.c: request handling of the REST API (see srv_http.h and docs/api.md).
 *
 * Life of a request: the first handler call creates `struct req` (route matched, upload
 * refusals decided from the headers), body calls append into it up to the limit (and drain
 * past it), the final call dispatches to one handler that queues exactly one response, and
 * on_completed() records metrics and frees the struct. */
#include "srv_http.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sha256.h"
#include "srv_auth.h"
#include "srv_hdr.h"
#include "srv_log.h"
#include "srv_retention.h"
#include "srv_router.h"
#include "srv_static.h"
#include "srv_sweep.h"
#include "srv_util.h"
#include "srv_webhook.h"
#include "velum-internal/check.h"
#include "velum/scene.h"
#include "velum/scene_limits.h"

#define DRAIN_CEILING (64ull << 20) /* past the limit, discard at most this much, then drop */
#define PAGE_DEFAULT 50
#define PAGE_MAX 500
#define IDEM_KEY_MAX 255
#define SHA_CACHE 1024
#define CONN_MEMORY (64u * 1024u)
#define PROBLEM_BASE "urn:velum:problem:"
#define JOB_CACHE 4096
#define JOB_CACHE_MAX_BODY (64u * 1024u)

struct jc_entry {
    char id[SRV_ID_LEN + 1];
    uint64_t epoch;
    char *body; /* NULL = empty */
    size_t len;
    char etag[64];
};

struct sha_entry {
    char path[SRV_PATH_BYTES];
    uint64_t ino, size;
    int64_t mtime_ns;
    char hex[65];
};

struct srv_http {
    struct srv_app *app;
    struct MHD_Daemon *d;
    char jobs_dir[SRV_PATH_BYTES];
    char trash_dir[SRV_PATH_BYTES];
    const char *schema;
    size_t schema_len;
    char schema_etag[80];
    pthread_mutex_t sha_mu;
    struct sha_entry *sha; /* SHA_CACHE entries, direct-mapped by path hash */
    pthread_mutex_t jc_mu;
    struct jc_entry *jc;   /* JOB_CACHE entries, direct-mapped by id hash */
    atomic_int suspended;  /* connections suspended until their submission is committed */
};

struct req {
    struct srv_http *h;
    double t0;
    struct srv_match m;
    int upload;      /* a route that takes a JSON body */
    char *body;
    size_t len, cap;
    int too_big;
    uint64_t seen;
    unsigned status;
    int tok;         /* index of the caller's token in cfg->tokens; -1 = no authentication */
    /* a submission waiting (suspended) for the writer's group commit */
    struct MHD_Connection *conn;
    struct srv_queue_ticket *ticket;
    struct vl_scene *sc;
    char *key;
    char id[SRV_ID_LEN + 1];
    char sha[65]; /* the body's SHA-256: the writer reads it after h_submit has returned */
    char dir[SRV_PATH_BYTES];
};

/* ---- response helpers ---- */

static void common_headers(struct MHD_Response *resp)
{
    MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff");
}

static enum MHD_Result queue(struct req *r, struct MHD_Connection *c, unsigned status,
                             struct MHD_Response *resp)
{
    if (resp == NULL)
        return MHD_NO;
    common_headers(resp);
    r->status = status;
    enum MHD_Result ret = MHD_queue_response(c, status, resp);
    MHD_destroy_response(resp);
    return ret;
}

static struct MHD_Response *text_response(const char *text, size_t len, const char *ctype)
{
    char *copy = malloc(len + 1);
    if (copy == NULL)
        return NULL;
    memcpy(copy, text, len);
    copy[len] = '\0';
    struct MHD_Response *resp =
        MHD_create_response_from_buffer(len, copy, MHD_RESPMEM_MUST_FREE);
    if (resp == NULL) {
        free(copy);
        return NULL;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
    return resp;
}

/* Steals body. */
static struct MHD_Response *json_response(json_t *body, const char *ctype)
{
    char *s = json_dumps(body, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(body);
    if (s == NULL)
        return NULL;
    struct MHD_Response *resp =
        MHD_create_response_from_buffer(strlen(s), s, MHD_RESPMEM_MUST_FREE);
    if (resp == NULL) {
        free(s);
        return NULL;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE,
                            ctype ? ctype : "application/json");
    return resp;
}

static enum MHD_Result send_json(struct req *r, struct MHD_Connection *c, unsigned status,
                                 json_t *body)
{
    struct MHD_Response *resp = json_response(body, NULL);
    if (resp != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return queue(r, c, status, resp);
}

/* RFC 9457 problem. extra (stolen, may be NULL) is merged into the object. */
static struct MHD_Response *problem_response(unsigned status, const char *type,
                                             const char *title, json_t *extra,
                                             const char *fmt, va_list ap)
{
    char detail[1024];
    vsnprintf(detail, sizeof detail, fmt, ap);
    char t[128];
    snprintf(t, sizeof t, PROBLEM_BASE "%s", type);
    json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", t, "title", title, "status",
                          (int)status, "detail", detail);
    if (o != NULL && extra != NULL)
        json_object_update(o, extra);
    json_decref(extra);
    if (o == NULL)
        return NULL;
    struct MHD_Response *resp = json_response(o, "application/problem+json");
    if (resp != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return resp;
}

static enum MHD_Result problem_x(struct req *r, struct MHD_Connection *c, unsigned status,
                                 const char *type, const char *title, json_t *extra,
                                 const char *fmt, ...) __attribute__((format(printf, 7, 8)));
static enum MHD_Result problem_x(struct req *r, struct MHD_Connection *c, unsigned status,
                                 const char *type, const char *title, json_t *extra,
                                 const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    struct MHD_Response *resp = problem_response(status, type, title, extra, fmt, ap);
    va_end(ap);
    return queue(r, c, status, resp);
}

#define problem(r, c, status, type, title, ...) \
    problem_x((r), (c), (status), (type), (title), NULL, __VA_ARGS__)

static enum MHD_Result problem_retry_status(struct req *r, struct MHD_Connection *c,
                                            unsigned status, const char *type,
                                            const char *title, json_t *extra,
                                            const char *detail)
{
    char ra[16], t[128];
    snprintf(ra, sizeof ra, "%d", r->h->app->cfg->retry_after);
    snprintf(t, sizeof t, PROBLEM_BASE "%s", type);
    struct MHD_Response *resp = NULL;
    json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", t, "title", title, "status",
                          (int)status, "detail", detail);
    if (o != NULL && extra != NULL)
        json_object_update(o, extra);
    json_decref(extra);
    if (o != NULL)
        resp = json_response(o, "application/problem+json");
    if (resp != NULL) {
        MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, ra);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    }
    return queue(r, c, status, resp);
}

static enum MHD_Result problem_retry(struct req *r, struct MHD_Connection *c, const char *type,
                                     const char *title, json_t *extra, const char *detail)
{
    return problem_retry_status(r, c, 503, type, title, extra, detail);
}

static enum MHD_Result server_error(struct req *r, struct MHD_Connection *c, const char *what,
                                    const struct vl_error *err)
{
    srv_error("internal_error", "route=%s what=\"%s\" msg=\"%s\"", srv_route_name(r->m.route),
              what, err ? err->msg : "");
    return problem(r, c, 500, "internal-error", "Internal server error",
                   "%s failed; see the daemon log", what);
}

/* ---- tokens and roles ---- */

/* Finds the caller's token (r->tok). Returns 0 when authentication is needed and failed. */
static int authorized(struct req *r, struct MHD_Connection *c)
{
    const struct srv_config *cfg = r->h->app->cfg;
    r->tok = -1;
    if (cfg->n_tokens == 0 || !r->m.v1)
        return 1;
    const char *auth = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Authorization");
    const char *t;
    size_t n;
    if (!srv_bearer(auth, &t, &n))
        return 0;
    r->tok = srv_auth_find(cfg->tokens, cfg->n_tokens, t, n);
    return r->tok >= 0;
}

/* The right a request needs, from its route and method. */
static enum srv_right route_right(const struct srv_match *m, const char *method)
{
    if (strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0)
        return SRV_RIGHT_READ;
    if (strcmp(method, "POST") == 0) {
        if (m->route == SRV_R_JOBS || m->route == SRV_R_VALIDATE || m->route == SRV_R_SWEEPS)
            return SRV_RIGHT_SUBMIT;
        if (m->route == SRV_R_CANCEL || m->route == SRV_R_SWEEP_CANCEL)
            return SRV_RIGHT_CANCEL;
    }
    return SRV_RIGHT_ADMIN;
}

/* 403 forbidden: the token is known but lacks the right. */
static enum MHD_Result forbidden(struct req *r, struct MHD_Connection *c, const char *why)
{
    const struct srv_token *t = &r->h->app->cfg->tokens[r->tok];
    return problem_x(r, c, 403, "forbidden", "Forbidden",
                     json_pack("{s:s, s:s}", "token", t->name, "role", srv_role_name(t->role)),
                     "token %s (role %s) may not %s", t->name, srv_role_name(t->role), why);
}

/* 1 when the caller's role allows the request at all; else queues 403. */
static int role_ok(struct req *r, struct MHD_Connection *c, const char *method,
                   enum MHD_Result *ret)
{
    if (r->tok < 0)
        return 1;
    const struct srv_token *t = &r->h->app->cfg->tokens[r->tok];
    enum srv_right need = route_right(&r->m, method);
    if (srv_role_allows(t->role, need))
        return 1;
    static const char *what[] = {"read", "submit", "cancel", "admin"};
    char why[96];
    snprintf(why, sizeof why, "%s here (needs the %s right)", method, what[need]);
    *ret = forbidden(r, c, why);
    return 0;
}

/* The caller's token name, NULL without authentication. */
static const char *caller(const struct req *r)
{
    return r->tok >= 0 ? r->h->app->cfg->tokens[r->tok].name : NULL;
}

/* 1 when the caller may act on something submitted by owner: admin always, submit only on
 * its own. */
static int owns(const struct req *r, const char *owner)
{
    if (r->tok < 0)
        return 1;
    const struct srv_token *t = &r->h->app->cfg->tokens[r->tok];
    if (t->role == SRV_ROLE_ADMIN)
        return 1;
    return owner != NULL && strcmp(owner, t->name) == 0;
}

/* ---- the job resource ---- */

static json_t *time_or_null(int64_t ms)
{
    if (ms <= 0)
        return json_null();
    char t[SRV_RFC3339_LEN];
    srv_rfc3339(ms, t);
    return json_string(t);
}

static json_t *links(const char *id)
{
    char b[6][96];
    snprintf(b[0], sizeof b[0], "/v1/jobs/%s", id);
    snprintf(b[1], sizeof b[1], "/v1/jobs/%s/cancel", id);
    snprintf(b[2], sizeof b[2], "/v1/jobs/%s/files", id);
    snprintf(b[3], sizeof b[3], "/v1/jobs/%s/result", id);
    snprintf(b[4], sizeof b[4], "/v1/jobs/%s/report", id);
    snprintf(b[5], sizeof b[5], "/v1/jobs/%s/log", id);
    return json_pack("{s:s, s:s, s:s, s:s, s:s, s:s}", "self", b[0], "cancel", b[1], "files",
                     b[2], "result", b[3], "report", b[4], "log", b[5]);
}

static json_t *progress_json(const struct srv_job *j, int full)
{
    json_t *p = json_object();
    double f = j->has_progress ? j->fraction : (j->state == SRV_SUCCEEDED ? 1.0 : 0.0);
    json_object_set_new(p, "fraction", json_real(f));
    if (!full)
        return p;
    json_object_set_new(p, "step", json_integer(j->has_progress ? j->step : 0));
    const char *msg = j->message;
    if (msg == NULL)
        msg = j->state == SRV_QUEUED ? "queued" : "";
    json_object_set_new(p, "message", json_string(msg));
    json_object_set_new(p, "updated_at",
                        time_or_null(j->progress_ms > 0 ? j->progress_ms : j->created_ms));
    /* ETA as of updated_at, from the rate so far: elapsed * (1 - f) / f. It depends on the
     * stored row only, so it changes exactly when the ETag does. */
    json_t *eta = json_null();
    if ((j->state == SRV_RUNNING || j->state == SRV_CANCELING) && j->has_progress &&
        f > 0.001 && f < 1 && j->started_ms > 0 && j->progress_ms > j->started_ms) {
        double elapsed = (double)(j->progress_ms - j->started_ms) / 1000.0;
        eta = json_real(elapsed * (1 - f) / f);
    }
    json_object_set_new(p, "eta_seconds", eta);
    return p;
}

static json_t *failure_json(const struct srv_job *j)
{
    if (j->failure_kind == NULL)
        return json_null();
    return json_pack("{s:s, s:s}", "kind", j->failure_kind, "detail",
                     j->failure_detail ? j->failure_detail : "");
}

/* Full resource (full = 1) or list summary. */
static json_t *job_json(const struct srv_job *j, int full)
{
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(j->id));
    json_object_set_new(o, "name", json_string(j->name ? j->name : ""));
    json_object_set_new(o, "state", json_string(srv_state_name(j->state)));
    json_object_set_new(o, "terminal", json_boolean(srv_state_terminal(j->state)));
    json_object_set_new(o, "attempt", json_integer(j->attempt));
    json_object_set_new(o, "created_at", time_or_null(j->created_ms));
    json_object_set_new(o, "started_at", time_or_null(j->started_ms));
    json_object_set_new(o, "finished_at", time_or_null(j->finished_ms));
    json_object_set_new(o, "progress", progress_json(j, full));
    json_object_set_new(o, "failure", failure_json(j));
    json_object_set_new(o, "priority", json_integer(j->priority));
    json_object_set_new(o, "token_name",
                        j->token_name ? json_string(j->token_name) : json_null());
    json_object_set_new(o, "sweep_id", j->sweep_id ? json_string(j->sweep_id) : json_null());
    if (full && j->callback_url != NULL) {
        json_error_t je;
        json_t *log = j->deliveries_json ? json_loads(j->deliveries_json, 0, &je) : NULL;
        json_t *events = json_array();
        if (j->callback_started)
            json_array_append_new(events, json_string("started"));
        json_array_append_new(events, json_string("finished"));
        json_object_set_new(o, "callback",
                            json_pack("{s:s, s:o}", "url", j->callback_url, "events", events));
        json_object_set_new(o, "deliveries", log ? log : json_array());
    }
    if (j->sweep_id != NULL)
        json_object_set_new(o, "sweep_index", json_integer(j->sweep_index));
    if (full) {
        json_object_set_new(o, "max_attempts", json_integer(j->max_attempts));
        json_error_t je;
        json_object_set_new(o, "spec_sha256", json_string(j->spec_sha256));
        json_t *sum = j->summary_json ? json_loads(j->summary_json, 0, &je) : NULL;
        json_object_set_new(o, "summary", sum ? sum : json_null());
        json_t *ex = json_null();
        if (j->has_exit) {
            ex = json_object();
            json_object_set_new(ex, "code", j->exit_code >= 0 ? json_integer(j->exit_code)
                                                              : json_null());
            json_object_set_new(ex, "signal", j->exit_signal > 0 ? json_integer(j->exit_signal)
                                                                 : json_null());
        }
        json_object_set_new(o, "exit", ex);
    }
    if (j->backend_job_id != NULL) /* executor slurm: the Slurm job id */
        json_object_set_new(o, "slurm_job_id", json_string(j->backend_job_id));
    json_object_set_new(o, "links", links(j->id));
    return o;
}

static void job_etag(const struct srv_job *j, char *out, size_t cap)
{
    snprintf(out, cap, "W/\"%lld\"", (long long)j->row_version);
}

/* The job resource as JSON text (malloc'd, *len bytes) and its ETag. The spec is served byte
 * for byte as submitted (it was validated as JSON), spliced in as the last member so that
 * numbers keep their submitted spelling. Returns NULL when out of memory. */
static char *job_body(const struct srv_job *j, size_t *len, char etag[64])
{
    job_etag(j, etag, 64);
    json_t *o = job_json(j, 1);
    char *head = json_dumps(o, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(o);
    const char *spec = j->spec_json ? j->spec_json : "null";
    size_t hl = head ? strlen(head) : 0;
    size_t sl = strlen(spec);
    char *body = (head && hl >= 2) ? malloc(hl + sl + 16) : NULL;
    if (body == NULL) {
        free(head);
        return NULL;
    }
    memcpy(body, head, hl - 1);
    memcpy(body + hl - 1, ",\"spec\":", 8);
    memcpy(body + hl + 7, spec, sl);
    body[hl + 7 + sl] = '}';
    *len = hl + sl + 8;
    free(head);
    return body;
}

/* Queues status with a job body (stolen) and its ETag; Location when id is given. */
static enum MHD_Result send_body(struct req *r, struct MHD_Connection *c, unsigned status,
                                 char *body, size_t len, const char *etag, const char *id,
                                 int replayed)
{
    char loc[96];
    struct MHD_Response *resp = MHD_create_response_from_buffer(len, body, MHD_RESPMEM_MUST_FREE);
    if (resp == NULL) {
        free(body);
        return MHD_NO;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    if (id != NULL) {
        snprintf(loc, sizeof loc, "/v1/jobs/%s", id);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_LOCATION, loc);
    }
    if (replayed)
        MHD_add_response_header(resp, "Idempotent-Replayed", "true");
    return queue(r, c, status, resp);
}

/* 200/202 with the job resource, ETag, and Location when asked. */
static enum MHD_Result send_job(struct req *r, struct MHD_Connection *c, unsigned status,
                                const struct srv_job *j, int location, int replayed)
{
    char etag[64];
    size_t len = 0;
    char *body = job_body(j, &len, etag);
    if (body == NULL)
        return MHD_NO;
    return send_body(r, c, status, body, len, etag, location ? j->id : NULL, replayed);
}

/* ---- the job-resource cache ----
 * GET /v1/jobs/{id} is the polling hot path. Serialized resources are kept by id; the queue's
 * writer invalidates an id right after committing a change to it (srv_queue_set_listener), and
 * a slot's epoch makes sure a reader that raced with such a change never stores what it read
 * before the change. */

static uint64_t path_hash(const char *s);

static unsigned jc_slot(const char *id)
{
    return (unsigned)(path_hash(id) % JOB_CACHE);
}

static void jc_invalidate(const char *id, void *ctx)
{
    struct srv_http *h = ctx;
    pthread_mutex_lock(&h->jc_mu);
    if (id == NULL) {
        for (unsigned i = 0; i < JOB_CACHE; i++) {
            h->jc[i].epoch++;
            free(h->jc[i].body);
            h->jc[i].body = NULL;
        }
    } else {
        struct jc_entry *e = &h->jc[jc_slot(id)];
        e->epoch++;
        free(e->body);
        e->body = NULL;
    }
    pthread_mutex_unlock(&h->jc_mu);
}

/* A copy of the cached body of id (caller frees) or NULL; *epoch gets the slot's epoch for a
 * later jc_store. */
static char *jc_get(struct srv_http *h, const char *id, size_t *len, char etag[64],
                    uint64_t *epoch)
{
    char *out = NULL;
    struct jc_entry *e = &h->jc[jc_slot(id)];
    pthread_mutex_lock(&h->jc_mu);
    *epoch = e->epoch;
    if (e->body != NULL && strcmp(e->id, id) == 0) {
        out = malloc(e->len);
        if (out != NULL) {
            memcpy(out, e->body, e->len);
            *len = e->len;
            memcpy(etag, e->etag, 64);
        }
    }
    pthread_mutex_unlock(&h->jc_mu);
    return out;
}

static void jc_store(struct srv_http *h, const char *id, const char *body, size_t len,
                     const char *etag, uint64_t epoch)
{
    if (len > JOB_CACHE_MAX_BODY)
        return;
    char *copy = malloc(len);
    if (copy == NULL)
        return;
    memcpy(copy, body, len);
    struct jc_entry *e = &h->jc[jc_slot(id)];
    pthread_mutex_lock(&h->jc_mu);
    if (e->epoch == epoch) {
        free(e->body);
        e->body = copy;
        copy = NULL;
        e->len = len;
        snprintf(e->id, sizeof e->id, "%.26s", id);
        snprintf(e->etag, sizeof e->etag, "%s", etag);
    }
    pthread_mutex_unlock(&h->jc_mu);
    free(copy);
}

/* Looks the job up; on failure queues 404 / 500 and returns NULL with *ret set. */
static struct srv_job *find_job(struct req *r, struct MHD_Connection *c, enum MHD_Result *ret)
{
    struct srv_job *j = NULL;
    if (!srv_id_valid(r->m.id)) {
        *ret = problem(r, c, 404, "not-found", "Not found", "no job with this id");
        return NULL;
    }
    struct vl_error err = {0};
    int rc = srv_queue_get(r->h->app->q, r->m.id, &j, &err);
    if (rc == SRV_Q_NOTFOUND) {
        *ret = problem(r, c, 404, "not-found", "Not found", "no job with this id");
        return NULL;
    }
    if (rc != VL_OK) {
        *ret = server_error(r, c, "job look-up", &err);
        return NULL;
    }
    return j;
}

/* ---- spec validation shared by submit and validate ---- */

/* Parses r->body. On success returns the scene; otherwise queues 400/422 and returns NULL. */
/* Validates a spec text as a submission does: the solver's parser, then the workers' memory
 * limit. Returns VL_OK with *out, or VL_ESPEC with the problems in probs (or another error). */
static int check_spec(struct srv_http *h, const char *text, size_t len, struct vl_scene **out,
                      struct vl_problems *probs, struct vl_error *err)
{
    struct vl_scene *sc = NULL;
    int rc = vl_scene_parse(text, len, &sc, probs, err);
    uint64_t limit = h->app->cfg->memory_limit;
    if (rc == VL_OK && limit > 0) {
        /* a run that cannot fit the workers' memory limit is refused now, not queued to fail
         * later as out_of_memory */
        const char *ptr = "";
        double need = vl_scene_memory_estimate(sc, &ptr);
        if (!(need <= (double)limit)) {
            vl_problems_add(probs, ptr, "the run needs about %.3g MiB of memory; this service "
                            "runs jobs within %.3g MiB (memory_limit)", need / 1048576.0,
                            (double)limit / 1048576.0);
            vl_scene_free(sc);
            sc = NULL;
            rc = VL_ESPEC;
        }
    }
    *out = sc;
    return rc;
}

static struct vl_scene *parse_spec(struct req *r, struct MHD_Connection *c, enum MHD_Result *ret)
{
    struct vl_scene *sc = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    int rc = check_spec(r->h, r->body ? r->body : "", r->len, &sc, &probs, &err);
    if (rc == VL_OK) {
        vl_problems_free(&probs);
        return sc;
    }
    atomic_fetch_add(&r->h->app->m->rejected_invalid, 1);
    if (rc == VL_ESPEC && probs.syntax) {
        *ret = problem(r, c, 400, "invalid-json", "Request body is not valid JSON", "%s",
                       probs.n > 0 ? probs.items[0].message : err.msg);
    } else if (rc == VL_ESPEC) {
        json_t *errors = json_array();
        for (size_t i = 0; i < probs.n; i++) {
            json_array_append_new(errors, json_pack("{s:s, s:s}", "pointer",
                                                    probs.items[i].pointer, "message",
                                                    probs.items[i].message));
        }
        json_t *extra = json_pack("{s:o}", "errors", errors);
        *ret = problem_x(r, c, 422, "invalid-job-spec", "Job spec failed validation", extra,
                         "%zu problem%s", probs.n, probs.n == 1 ? "" : "s");
    } else {
        *ret = server_error(r, c, "validation", &err);
    }
    vl_problems_free(&probs);
    return NULL;
}

/* ---- submission options (query parameters of POST /v1/jobs) ---- */

/* What a submission asks of the service besides its spec. */
struct sub_opts {
    int priority;
    const char *callback_url; /* borrowed from the request's query; NULL = none */
    int callback_started;
};

/* Parses a priority; 0 when it is an integer in bounds, else -1. */
static int parse_priority(const char *v, int *out)
{
    char *end = NULL;
    errno = 0;
    long x = strtol(v, &end, 10);
    if (errno != 0 || end == v || *end != '\0' || x < SRV_PRIORITY_MIN || x > SRV_PRIORITY_MAX)
        return -1;
    *out = (int)x;
    return 0;
}

/* Reads the submission's query parameters into o. Returns 1 when they are sound; otherwise
 * queues 422 invalid-job-option naming every bad parameter and returns 0. */
static int submit_options(struct req *r, struct MHD_Connection *c, struct sub_opts *o,
                          enum MHD_Result *ret)
{
    memset(o, 0, sizeof *o);
    json_t *errs = json_array();
    const char *p = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "priority");
    if (p != NULL && parse_priority(p, &o->priority) != 0)
        srv_problem_add(errs, "parameter", "priority",
                        "priority must be an integer from %d to %d (got \"%.40s\")",
                        SRV_PRIORITY_MIN, SRV_PRIORITY_MAX, p);
    char why[512];
    o->callback_url = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "callback_url");
    if (o->callback_url != NULL &&
        !srv_webhook_allowed(r->h->app->cfg, o->callback_url, why, sizeof why))
        srv_problem_add(errs, "parameter", "callback_url", "%s", why);
    const char *ev = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "callback_events");
    if (ev != NULL && strcmp(ev, "started") != 0 && strcmp(ev, "finished") != 0 &&
        strcmp(ev, "started,finished") != 0 && strcmp(ev, "finished,started") != 0)
        srv_problem_add(errs, "parameter", "callback_events",
                        "callback_events is started and/or finished "
                        "(finished is always sent), comma-separated");
    o->callback_started = ev != NULL && strstr(ev, "started") != NULL;
    if (ev != NULL && o->callback_url == NULL)
        srv_problem_add(errs, "parameter", "callback_events",
                        "callback_events needs a callback_url");
    size_t n = json_array_size(errs);
    if (n == 0) {
        json_decref(errs);
        return 1;
    }
    atomic_fetch_add(&r->h->app->m->rejected_invalid, 1);
    *ret = problem_x(r, c, 422, "invalid-job-option", "Bad submission option",
                     json_pack("{s:o}", "errors", errs), "%zu problem%s", n, n == 1 ? "" : "s");
    return 0;
}

/* ---- handlers ---- */

static void submit_committed(void *ctx);

/* A submission whose Idempotency-Key names an existing job: the job again (202, a replay) when
 * the body is the same, else 422 idempotency-key-reused. *j holds the job fetched, if any. */
static enum MHD_Result answer_existing(struct req *r, struct MHD_Connection *c,
                                       const char *existing, int conflict, struct srv_job **j)
{
    struct srv_app *app = r->h->app;
    struct vl_error err = {0};
    if (conflict)
        return problem_x(r, c, 422, "idempotency-key-reused", "Idempotency-Key reused",
                         json_pack("{s:s}", "job_id", existing),
                         "this Idempotency-Key was used for another request body (job %s)",
                         existing);
    atomic_fetch_add(&app->m->replayed, 1);
    if (srv_queue_get(app->q, existing, j, &err) != VL_OK)
        return server_error(r, c, "job look-up", &err);
    return send_job(r, c, 202, *j, 1, 1);
}

static enum MHD_Result h_submit(struct req *r, struct MHD_Connection *c)
{
    struct srv_app *app = r->h->app;
    enum MHD_Result ret = MHD_NO;
    struct vl_scene *sc = NULL;
    struct srv_job *j = NULL;
    char dir[SRV_PATH_BYTES];
    int made_dir = 0;
    if (atomic_load(&app->draining)) {
        atomic_fetch_add(&app->m->rejected_draining, 1);
        return problem_retry(r, c, "draining", "The service is shutting down", NULL,
                             "velumd is draining and takes no new jobs; retry later");
    }
    const char *key = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Idempotency-Key");
    if (key != NULL) {
        size_t kl = strlen(key);
        int ok = kl > 0 && kl <= IDEM_KEY_MAX;
        for (size_t i = 0; ok && i < kl; i++)
            ok = key[i] >= 0x21 && key[i] <= 0x7e;
        if (!ok)
            return problem(r, c, 400, "invalid-idempotency-key", "Bad Idempotency-Key",
                           "Idempotency-Key must be 1 to %d visible ASCII characters",
                           IDEM_KEY_MAX);
    }
    char *sha = r->sha;
    srv_sha256_hex_of(r->body ? r->body : "", r->len, sha);
    struct vl_error err = {0};
    char existing[SRV_ID_LEN + 1] = "";
    if (key != NULL) {
        char esha[65];
        int rc = srv_queue_idem_lookup(app->q, key, existing, esha, &err);
        if (rc == VL_OK && strcmp(esha, sha) != 0)
            goto conflict;
        if (rc == VL_OK)
            goto replay;
        if (rc != SRV_Q_NOTFOUND)
            return server_error(r, c, "idempotency look-up", &err);
    }
    struct sub_opts so;
    if (!submit_options(r, c, &so, &ret))
        return ret;
    sc = parse_spec(r, c, &ret);
    if (sc == NULL)
        return ret;
    char id[SRV_ID_LEN + 1];
    if (srv_id_new(id) != 0) {
        ret = server_error(r, c, "id generation", NULL);
        goto done;
    }
    if (srv_fmt(dir, sizeof dir, "%s/%s", r->h->jobs_dir, id) != 0 || mkdir(dir, 0755) != 0) {
        ret = server_error(r, c, "job folder", NULL);
        goto done;
    }
    made_dir = 1;
    if (srv_write_file(dir, "spec.json", r->body, r->len, 0) != 0) {
        ret = server_error(r, c, "spec.json", NULL);
        goto done;
    }
    /* Hand the insert to the writer and suspend the connection instead of parking this
     * HTTP thread: every submission in flight joins the same group commit, and the thread
     * serves other connections meanwhile. submit_committed() resumes it; MHD then calls
     * on_request again, which answers in h_submit_end(). */
    snprintf(r->id, sizeof r->id, "%s", id);
    snprintf(r->dir, sizeof r->dir, "%s", dir);
    if (key != NULL && (r->key = strdup(key)) == NULL) {
        ret = server_error(r, c, "submit", NULL);
        goto done;
    }
    long cap = r->tok >= 0 ? app->cfg->tokens[r->tok].max_queued : 0;
    struct srv_submit s = {r->id,  sc->name,    r->body,   r->len, sha,
                           r->key, so.priority, caller(r), cap,    so.callback_url,
                           so.callback_started};
    r->conn = c;
    r->sc = sc;
    atomic_fetch_add(&r->h->suspended, 1);
    MHD_suspend_connection(c);
    r->ticket = srv_queue_submit_begin(app->q, &s, &submit_committed, r, &err);
    if (r->ticket != NULL)
        return MHD_YES;
    MHD_resume_connection(c);
    atomic_fetch_sub(&r->h->suspended, 1);
    r->sc = NULL;
    ret = server_error(r, c, "submit", &err);
    goto done;
done:
    if (made_dir)
        srv_rmtree(dir);
    srv_job_free(j);
    vl_scene_free(sc);
    return ret;
replay:
    ret = answer_existing(r, c, existing, 0, &j);
    goto done;
conflict:
    ret = answer_existing(r, c, existing, 1, &j);
    goto done;
}

/* Writer thread: the submission of r is committed or failed. */
static void submit_committed(void *ctx)
{
    struct req *r = ctx;
    struct srv_http *h = r->h;
    MHD_resume_connection(r->conn);
    atomic_fetch_sub(&h->suspended, 1);
}

/* The resumed call of a submission: answers it from the writer's result. */
static enum MHD_Result h_submit_end(struct req *r, struct MHD_Connection *c)
{
    struct srv_app *app = r->h->app;
    enum MHD_Result ret = MHD_NO;
    struct srv_job *j = NULL;
    struct vl_error err = {0};
    char existing[SRV_ID_LEN + 1] = "";
    const char *id = r->id;
    int made_dir = 1;
    int rc = srv_queue_submit_end(app->q, r->ticket, existing, &err);
    r->ticket = NULL;
    vl_scene_free(r->sc);
    r->sc = NULL;
    if (rc == SRV_Q_REPLAY)
        goto replay;
    if (rc == SRV_Q_CONFLICT)
        goto conflict;
    if (rc == SRV_Q_BUSY) {
        ret = problem_retry(r, c, "database-busy", "The job database is busy", NULL,
                            "another process holds the job database's write lock; nothing was "
                            "stored; retry later");
        goto done;
    }
    if (rc == SRV_Q_TOKEN_FULL) {
        atomic_fetch_add(&app->m->rejected_full, 1);
        const struct srv_token *t = &app->cfg->tokens[r->tok];
        char d[200];
        snprintf(d, sizeof d, "token %s has %ld jobs queued, its limit; retry later", t->name,
                 t->max_queued);
        ret = problem_retry_status(r, c, 429, "token-queue-full", "Too many queued jobs",
                                   json_pack("{s:s, s:I}", "token", t->name, "max_queued",
                                             (json_int_t)t->max_queued),
                                   d);
        goto done;
    }
    if (rc == SRV_Q_FULL) {
        atomic_fetch_add(&app->m->rejected_full, 1);
        char d[160];
        snprintf(d, sizeof d, "%ld jobs are queued, the limit; retry later",
                 app->cfg->max_queued);
        ret = problem_retry(r, c, "queue-full", "The queue is full",
                            json_pack("{s:I}", "queue_depth", (json_int_t)app->cfg->max_queued),
                            d);
        goto done;
    }
    if (rc != VL_OK) {
        ret = server_error(r, c, "submit", &err);
        goto done;
    }
    made_dir = 0;
    atomic_fetch_add(&app->m->submitted, 1);
    srv_supervisor_wake(app->sup);
    rc = srv_queue_get(app->q, id, &j, &err);
    if (rc != VL_OK) {
        ret = server_error(r, c, "job look-up", &err);
        goto done;
    }
    srv_debug("job_submitted", "id=%s bytes=%zu", id, r->len);
    ret = send_job(r, c, 202, j, 1, 0);
    goto done;
replay:
    ret = answer_existing(r, c, existing, 0, &j);
    goto done;
conflict:
    ret = answer_existing(r, c, existing, 1, &j);
done:
    if (made_dir)
        srv_rmtree(r->dir);
    srv_job_free(j);
    return ret;
}

static enum MHD_Result h_validate(struct req *r, struct MHD_Connection *c)
{
    enum MHD_Result ret = MHD_NO;
    struct vl_scene *sc = parse_spec(r, c, &ret);
    if (sc == NULL)
        return ret;
    json_t *spec = json_incref(sc->spec);
    vl_scene_free(sc);
    return send_json(r, c, 200, spec);
}

static const char *query(struct MHD_Connection *c, const char *k)
{
    return MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, k);
}

static enum MHD_Result h_list(struct req *r, struct MHD_Connection *c)
{
    unsigned mask = 0;
    int limit = PAGE_DEFAULT;
    int64_t before = 0;
    const char *st = query(c, "state");
    if (st != NULL && st[0] != '\0') {
        char buf[256];
        if (srv_fmt(buf, sizeof buf, "%s", st) != 0)
            return problem(r, c, 400, "invalid-parameter", "Bad query parameter",
                           "state is too long");
        char *save = NULL;
        for (char *t = strtok_r(buf, ",", &save); t != NULL; t = strtok_r(NULL, ",", &save)) {
            int k = srv_state_from_name(t);
            if (k < 0)
                return problem(r, c, 400, "invalid-parameter", "Bad query parameter",
                               "unknown state \"%s\" (queued, running, canceling, succeeded, "
                               "failed, canceled)",
                               t);
            mask |= 1u << k;
        }
    }
    const char *ls = query(c, "limit");
    if (ls != NULL) {
        char *end = NULL;
        long v = strtol(ls, &end, 10);
        if (end == ls || *end != '\0' || v < 1 || v > PAGE_MAX)
            return problem(r, c, 400, "invalid-parameter", "Bad query parameter",
                           "limit must be an integer from 1 to %d", PAGE_MAX);
        limit = (int)v;
    }
    const char *tok = query(c, "page_token");
    if (tok != NULL && tok[0] != '\0') {
        char raw[64];
        int n = srv_b64url_decode(tok, strlen(tok), raw, sizeof raw - 1);
        long long seq = 0;
        unsigned tmask = 0;
        int used = 0;
        if (n > 0)
            raw[n] = '\0';
        if (n <= 0 || sscanf(raw, "v1.%lld.%u%n", &seq, &tmask, &used) != 2 || raw[used] != '\0' ||
            seq <= 0)
            return problem(r, c, 400, "invalid-parameter", "Bad query parameter",
                           "page_token is not one this service issued");
        if (tmask != mask)
            return problem(r, c, 400, "invalid-parameter", "Bad query parameter",
                           "page_token belongs to a listing with another state filter");
        before = seq;
    }
    struct srv_job **jobs = NULL;
    int n = 0, more = 0;
    struct vl_error err = {0};
    const char *sweep = query(c, "sweep");
    if (sweep != NULL && !srv_id_valid(sweep))
        return problem(r, c, 400, "invalid-parameter", "Bad query parameter",
                       "sweep must be a sweep id (26 lowercase base32 characters)");
    if (srv_queue_list_sweep(r->h->app->q, sweep, before, mask, limit, &jobs, &n, &more, &err) !=
        VL_OK)
        return server_error(r, c, "list", &err);
    json_t *arr = json_array();
    for (int i = 0; i < n; i++)
        json_array_append_new(arr, job_json(jobs[i], 0));
    char next[96] = "";
    if (more && n > 0) {
        char raw[64];
        snprintf(raw, sizeof raw, "v1.%lld.%u", (long long)jobs[n - 1]->seq, mask);
        srv_b64url_encode(raw, strlen(raw), next, sizeof next);
    }
    srv_jobs_free(jobs, n);
    return send_json(r, c, 200, json_pack("{s:o, s:s}", "jobs", arr, "next_page_token", next));
}

static enum MHD_Result h_job_delete(struct req *r, struct MHD_Connection *c)
{
    enum MHD_Result ret = MHD_NO;
    struct srv_job *j = find_job(r, c, &ret);
    if (j == NULL)
        return ret;
    struct vl_error err = {0};
    int rc = srv_job_remove(r->h->app->q, r->h->app->m, r->h->app->cfg->data_dir, j->id,
                            SRV_REMOVED_DELETE, &err);
    if (rc == SRV_Q_BUSY) {
        ret = problem_retry(r, c, "database-busy", "The job database is busy", NULL,
                            "another process holds the job database's write lock; retry later");
    } else if (rc == SRV_Q_NOTFOUND) {
        ret = problem(r, c, 404, "not-found", "Not found", "no job with this id");
    } else if (rc == SRV_Q_STATE) {
        ret = problem(r, c, 409, "job-not-finished", "Job not finished",
                      "job %s is %s; cancel it first", j->id, srv_state_name(j->state));
    } else if (rc != VL_OK) {
        ret = server_error(r, c, "delete", &err);
    } else {
        struct MHD_Response *resp =
            MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
        ret = queue(r, c, 204, resp);
    }
    srv_job_free(j);
    return ret;
}

/* GET|HEAD /v1/jobs/{id}: from the cache, else from the database (and then cached). */
static enum MHD_Result h_job_get(struct req *r, struct MHD_Connection *c)
{
    enum MHD_Result ret = MHD_NO;
    char etag[64];
    size_t len = 0;
    uint64_t epoch = 0;
    if (!srv_id_valid(r->m.id))
        return problem(r, c, 404, "not-found", "Not found", "no job with this id");
    char *body = jc_get(r->h, r->m.id, &len, etag, &epoch);
    if (body == NULL) {
        struct srv_job *j = find_job(r, c, &ret);
        if (j == NULL)
            return ret;
        body = job_body(j, &len, etag);
        srv_job_free(j);
        if (body == NULL)
            return MHD_NO;
        jc_store(r->h, r->m.id, body, len, etag, epoch);
    }
    const char *inm = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "If-None-Match");
    if (srv_etag_match_weak(inm, etag)) {
        free(body);
        struct MHD_Response *resp =
            MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
        if (resp != NULL) {
            MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
            MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
        }
        return queue(r, c, 304, resp);
    }
    return send_body(r, c, 200, body, len, etag, NULL, 0);
}

static enum MHD_Result h_cancel(struct req *r, struct MHD_Connection *c)
{
    enum MHD_Result ret = MHD_NO;
    struct srv_job *j = find_job(r, c, &ret);
    if (j == NULL)
        return ret;
    if (!owns(r, j->token_name)) {
        srv_job_free(j);
        return forbidden(r, c, "cancel a job another token submitted");
    }
    struct vl_error err = {0};
    int rc = srv_queue_cancel(r->h->app->q, j->id, &err);
    srv_job_free(j);
    j = NULL;
    if (rc == SRV_Q_BUSY)
        return problem_retry(r, c, "database-busy", "The job database is busy", NULL,
                             "another process holds the job database's write lock; retry later");
    if (rc == SRV_Q_NOTFOUND)
        return problem(r, c, 404, "not-found", "Not found", "no job with this id");
    if (rc == SRV_Q_STATE)
        return problem(r, c, 409, "job-finished", "Job already finished",
                       "the job is already finished and cannot be canceled");
    if (rc != SRV_Q_CANCELED && rc != SRV_Q_CANCELING)
        return server_error(r, c, "cancel", &err);
    if (rc == SRV_Q_CANCELING)
        srv_supervisor_cancel(r->h->app->sup, r->m.id);
    else
        srv_metrics_finished(r->h->app->m, 2, NULL, -1);
    srv_info("job_cancel", "id=%s result=%s", r->m.id,
             rc == SRV_Q_CANCELED ? "canceled" : "canceling");
    if (srv_queue_get(r->h->app->q, r->m.id, &j, &err) != VL_OK)
        return server_error(r, c, "job look-up", &err);
    ret = send_job(r, c, rc == SRV_Q_CANCELED ? 200 : 202, j, 0, 0);
    srv_job_free(j);
    return ret;
}

/* ---- files ---- */

struct file_kind {
    const char *name;
    const char *ctype;
};

static const struct file_kind file_kinds[] = {
    {"spec.json", "application/json"},
    {"log.txt", "text/plain; charset=utf-8"},
    {"stderr.txt", "text/plain; charset=utf-8"},
    {"report.json", "application/json"},
    {"result.h5", "application/x-hdf5"},
    {"result.xdmf", "application/xml"},
    {"preview.svg", "image/svg+xml"},
    {"history.csv", "text/csv; charset=utf-8"},
};
#define N_FILE_KINDS (sizeof file_kinds / sizeof file_kinds[0])

static const struct file_kind *file_kind(const char *name)
{
    for (size_t i = 0; i < N_FILE_KINDS; i++) {
        if (strcmp(file_kinds[i].name, name) == 0)
            return &file_kinds[i];
    }
    return NULL;
}

/* Opens dir/name as a regular file without following links. Returns the fd or -1. */
static int open_job_file(struct srv_http *h, const char *id, const char *name, struct stat *st)
{
    char p[SRV_PATH_BYTES + 64];
    if (srv_fmt(p, sizeof p, "%s/%s/%s", h->jobs_dir, id, name) != 0) {
        errno = ENAMETOOLONG;
        return -1;
    }
    int fd = open(p, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0)
        return -1;
    if (fstat(fd, st) != 0 || !S_ISREG(st->st_mode)) {
        close(fd);
        errno = ENOENT;
        return -1;
    }
    return fd;
}

static uint64_t path_hash(const char *s)
{
    uint64_t x = 1469598103934665603ull;
    for (; *s; s++)
        x = (x ^ (unsigned char)*s) * 1099511628211ull;
    return x;
}

static int64_t mtime_ns(const struct stat *st)
{
    return (int64_t)st->st_mtim.tv_sec * 1000000000LL + st->st_mtim.tv_nsec;
}

/* SHA-256 of an open file, cached by (path, inode, size, mtime). */
static int file_sha(struct srv_http *h, const char *id, const char *name, int fd,
                    const struct stat *st, char hex[65])
{
    char key[SRV_PATH_BYTES];
    if (srv_fmt(key, sizeof key, "%s/%s", id, name) != 0)
        return -1;
    struct sha_entry *e = &h->sha[path_hash(key) % SHA_CACHE];
    pthread_mutex_lock(&h->sha_mu);
    int hit = strcmp(e->path, key) == 0 && e->ino == (uint64_t)st->st_ino &&
              e->size == (uint64_t)st->st_size && e->mtime_ns == mtime_ns(st);
    if (hit)
        memcpy(hex, e->hex, 65);
    pthread_mutex_unlock(&h->sha_mu);
    if (hit)
        return 0;
    if (srv_sha256_fd(fd, (uint64_t)st->st_size, hex) != 0)
        return -1;
    pthread_mutex_lock(&h->sha_mu);
    snprintf(e->path, sizeof e->path, "%s", key);
    e->ino = (uint64_t)st->st_ino;
    e->size = (uint64_t)st->st_size;
    e->mtime_ns = mtime_ns(st);
    memcpy(e->hex, hex, 65);
    pthread_mutex_unlock(&h->sha_mu);
    return 0;
}

static enum MHD_Result h_files(struct req *r, struct MHD_Connection *c)
{
    enum MHD_Result ret = MHD_NO;
    struct srv_job *j = find_job(r, c, &ret);
    if (j == NULL)
        return ret;
    json_t *arr = json_array();
    for (size_t i = 0; i < N_FILE_KINDS; i++) {
        struct stat st;
        int fd = open_job_file(r->h, j->id, file_kinds[i].name, &st);
        if (fd < 0)
            continue;
        char hex[65];
        int ok = file_sha(r->h, j->id, file_kinds[i].name, fd, &st, hex) == 0;
        close(fd);
        if (!ok)
            continue; /* a file that shrank while hashed (a log being rewritten) */
        json_array_append_new(arr, json_pack("{s:s, s:I, s:s, s:s}", "name", file_kinds[i].name,
                                             "size", (json_int_t)st.st_size, "sha256", hex,
                                             "content_type", file_kinds[i].ctype));
    }
    srv_job_free(j);
    return send_json(r, c, 200, json_pack("{s:o}", "files", arr));
}

static enum MHD_Result h_file(struct req *r, struct MHD_Connection *c, const char *name)
{
    enum MHD_Result ret = MHD_NO;
    struct srv_job *j = find_job(r, c, &ret);
    if (j == NULL)
        return ret;
    const struct file_kind *k = file_kind(name);
    if (k == NULL) {
        srv_job_free(j);
        return problem(r, c, 404, "not-found", "Not found", "this job has no such file");
    }
    int route = r->m.route;
    if ((route == SRV_R_RESULT || route == SRV_R_REPORT) && j->state != SRV_SUCCEEDED) {
        ret = problem(r, c, 409, "result-not-ready", "Result not ready",
                      "job %s is %s; a result exists only once it succeeded", j->id,
                      srv_state_name(j->state));
        srv_job_free(j);
        return ret;
    }
    struct stat st;
    int fd = open_job_file(r->h, j->id, name, &st);
    if (fd < 0) {
        if (strcmp(name, "log.txt") == 0) {
            /* Nothing written yet: an empty log, not an error. */
            struct MHD_Response *resp = text_response("", 0, k->ctype);
            if (resp != NULL)
                MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
            ret = queue(r, c, 200, resp);
        } else if (!srv_state_terminal(j->state)) {
            ret = problem(r, c, 409, "not-ready", "File not ready",
                          "job %s is %s; %s does not exist yet", j->id,
                          srv_state_name(j->state), name);
        } else {
            ret = problem(r, c, 404, "not-found", "Not found", "this job has no %s", name);
        }
        srv_job_free(j);
        return ret;
    }
    srv_job_free(j);
    uint64_t size = (uint64_t)st.st_size;
    char etag[96], lm[SRV_HTTP_DATE_LEN];
    snprintf(etag, sizeof etag, "\"%llx-%llx-%llx\"", (unsigned long long)st.st_ino,
             (unsigned long long)size, (unsigned long long)mtime_ns(&st));
    srv_http_date(st.st_mtim.tv_sec, lm);
    const char *inm = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "If-None-Match");
    if (srv_etag_match_weak(inm, etag)) {
        close(fd);
        struct MHD_Response *resp =
            MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
        if (resp != NULL) {
            MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
            MHD_add_response_header(resp, MHD_HTTP_HEADER_LAST_MODIFIED, lm);
        }
        return queue(r, c, 304, resp);
    }
    const char *range = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Range");
    const char *ifr = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "If-Range");
    uint64_t a = 0, b = 0;
    enum srv_range_result rr = SRV_RANGE_NONE;
    if (range != NULL && srv_if_range_ok(ifr, etag, st.st_mtim.tv_sec))
        rr = srv_range_parse(range, size, &a, &b);
    struct MHD_Response *resp = NULL;
    unsigned status = 200;
    char cr[96];
    if (rr == SRV_RANGE_UNSATISFIABLE) {
        close(fd);
        json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", PROBLEM_BASE "range-not-satisfiable",
                              "title", "Range not satisfiable", "status", 416, "detail",
                              "the requested range starts past the end of the file");
        resp = json_response(o, "application/problem+json");
        snprintf(cr, sizeof cr, "bytes */%llu", (unsigned long long)size);
        if (resp != NULL) {
            MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_RANGE, cr);
            MHD_add_response_header(resp, MHD_HTTP_HEADER_ACCEPT_RANGES, "bytes");
        }
        return queue(r, c, 416, resp);
    }
    if (size == 0) {
        close(fd);
        resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
    } else if (rr == SRV_RANGE_OK) {
        status = 206;
        resp = MHD_create_response_from_fd_at_offset64(b - a + 1, fd, a);
        snprintf(cr, sizeof cr, "bytes %llu-%llu/%llu", (unsigned long long)a,
                 (unsigned long long)b, (unsigned long long)size);
        if (resp != NULL)
            MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_RANGE, cr);
        else
            close(fd);
    } else {
        resp = MHD_create_response_from_fd64(size, fd);
        if (resp == NULL)
            close(fd);
    }
    if (resp == NULL)
        return MHD_NO;
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, k->ctype);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ACCEPT_RANGES, "bytes");
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, etag);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_LAST_MODIFIED, lm);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    if (strcmp(name, "result.h5") == 0) {
        char cd[192];
        snprintf(cd, sizeof cd, "attachment; filename=\"%s.h5\"", r->m.id);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_DISPOSITION, cd);
    }
    return queue(r, c, status, resp);
}

/* ---- sweeps ---- */

/* The generated jobs of a sweep while it is being submitted. */
struct sweep_build {
    size_t n;
    struct srv_sweep_job *jobs;
    char (*ids)[SRV_ID_LEN + 1];
    char (*shas)[65];
    char **specs, **values;
    size_t made_dirs; /* folders jobs_dir/<ids[0..made_dirs)> exist */
};

static void sweep_build_free(struct srv_http *h, struct sweep_build *b, int remove_dirs)
{
    for (size_t k = 0; remove_dirs && k < b->made_dirs; k++) {
        char dir[SRV_PATH_BYTES];
        if (srv_fmt(dir, sizeof dir, "%s/%s", h->jobs_dir, b->ids[k]) == 0)
            srv_rmtree(dir);
    }
    for (size_t k = 0; k < b->n; k++) {
        if (b->specs != NULL)
            free(b->specs[k]);
        if (b->values != NULL)
            free(b->values[k]);
    }
    free(b->specs);
    free(b->values);
    free(b->ids);
    free(b->shas);
    free(b->jobs);
}

/* Adds the problems of job k's spec to errors, with pointers into the sweep body. */
static void sweep_job_problems(json_t *errors, size_t k, const struct vl_problems *probs)
{
    for (size_t i = 0; i < probs->n; i++) {
        char ptr[1200];
        snprintf(ptr, sizeof ptr, "/base%s", probs->items[i].pointer);
        json_array_append_new(errors, json_pack("{s:s, s:s, s:I}", "pointer", ptr, "message",
                                                probs->items[i].message, "job",
                                                (json_int_t)k));
    }
}

/* Expands the plan into b and validates every spec; problems go to errors. Returns VL_OK
 * (check errors), or VL_ENOMEM. */
static int sweep_expand(struct srv_http *h, const struct srv_sweep_plan *p, struct sweep_build *b,
                        json_t *errors)
{
    size_t n = p->n_jobs;
    b->n = n;
    b->jobs = calloc(n, sizeof *b->jobs);
    b->ids = calloc(n, sizeof *b->ids);
    b->shas = calloc(n, sizeof *b->shas);
    b->specs = calloc(n, sizeof *b->specs);
    b->values = calloc(n, sizeof *b->values);
    if (!b->jobs || !b->ids || !b->shas || !b->specs || !b->values)
        return VL_ENOMEM;
    for (size_t k = 0; k < n; k++) {
        json_t *vals = NULL;
        json_t *spec = srv_sweep_spec(p, k, &vals);
        if (spec == NULL)
            return VL_ENOMEM;
        b->specs[k] = json_dumps(spec, JSON_COMPACT | JSON_REAL_PRECISION(17));
        b->values[k] = json_dumps(vals, JSON_COMPACT | JSON_REAL_PRECISION(17));
        json_decref(spec);
        json_decref(vals);
        if (b->specs[k] == NULL || b->values[k] == NULL || srv_id_new(b->ids[k]) != 0)
            return VL_ENOMEM;
        size_t len = strlen(b->specs[k]);
        struct vl_scene *sc = NULL;
        struct vl_problems probs;
        struct vl_error err = {0};
        vl_problems_init(&probs);
        int rc = check_spec(h, b->specs[k], len, &sc, &probs, &err);
        vl_scene_free(sc);
        if (rc == VL_ESPEC)
            sweep_job_problems(errors, k, &probs);
        else if (rc != VL_OK)
            json_array_append_new(errors, json_pack("{s:s, s:s, s:I}", "pointer", "/base",
                                                    "message", err.msg, "job", (json_int_t)k));
        vl_problems_free(&probs);
        srv_sha256_hex_of(b->specs[k], len, b->shas[k]);
        b->jobs[k] = (struct srv_sweep_job){b->ids[k], b->specs[k], len, b->shas[k], b->values[k]};
    }
    return VL_OK;
}

/* Writes every job folder with its spec.json. Returns 0, or -1 (folders made so far are
 * counted in b->made_dirs for the caller to remove). */
static int sweep_write(struct srv_http *h, struct sweep_build *b)
{
    for (size_t k = 0; k < b->n; k++) {
        char dir[SRV_PATH_BYTES];
        if (srv_fmt(dir, sizeof dir, "%s/%s", h->jobs_dir, b->ids[k]) != 0 || mkdir(dir, 0755) != 0)
            return -1;
        b->made_dirs = k + 1;
        if (srv_write_file(dir, "spec.json", b->specs[k], b->jobs[k].spec_len, 0) != 0)
            return -1;
    }
    return 0;
}

static json_t *sweep_json(const struct srv_sweep_rec *w)
{
    json_error_t je;
    json_t *params = json_loads(w->parameters_json, 0, &je);
    json_t *counts = json_object();
    long stored = 0, done = 0;
    for (int i = 0; i < SRV_NSTATES; i++) {
        json_object_set_new(counts, srv_state_name((enum srv_state)i), json_integer(w->counts[i]));
        stored += w->counts[i];
        if (srv_state_terminal((enum srv_state)i))
            done += w->counts[i];
    }
    char b[4][96];
    snprintf(b[0], sizeof b[0], "/v1/sweeps/%s", w->id);
    snprintf(b[1], sizeof b[1], "/v1/sweeps/%s/table", w->id);
    snprintf(b[2], sizeof b[2], "/v1/sweeps/%s/cancel", w->id);
    snprintf(b[3], sizeof b[3], "/v1/jobs?sweep=%s", w->id);
    json_t *o = json_pack("{s:s, s:s, s:s, s:i, s:o, s:o, s:I, s:o, s:b}", "id", w->id, "name",
                          w->name, "mode", w->mode, "priority", w->priority, "token_name",
                          w->token_name ? json_string(w->token_name) : json_null(),
                          "created_at", time_or_null(w->created_ms), "jobs", (json_int_t)w->n_jobs,
                          "counts", counts, "terminal", done == stored);
    json_object_set_new(o, "parameters", params ? params : json_array());
    json_object_set_new(o, "links", json_pack("{s:s, s:s, s:s, s:s}", "self", b[0], "table",
                                              b[1], "cancel", b[2], "jobs", b[3]));
    return o;
}

/* Looks the sweep up; on failure queues 404 / 500 and returns NULL with *ret set. */
static struct srv_sweep_rec *find_sweep(struct req *r, struct MHD_Connection *c,
                                        enum MHD_Result *ret)
{
    struct srv_sweep_rec *w = NULL;
    struct vl_error err = {0};
    int rc = srv_id_valid(r->m.id) ? srv_queue_sweep_get(r->h->app->q, r->m.id, &w, &err)
                                   : SRV_Q_NOTFOUND;
    if (rc == SRV_Q_NOTFOUND)
        *ret = problem(r, c, 404, "not-found", "Not found", "no sweep with this id");
    else if (rc != VL_OK)
        *ret = server_error(r, c, "sweep look-up", &err);
    return rc == VL_OK ? w : NULL;
}

/* 202 with the sweep resource and its Location. */
static enum MHD_Result send_sweep(struct req *r, struct MHD_Connection *c, unsigned status,
                                  const char *id, int location)
{
    enum MHD_Result ret = MHD_NO;
    struct srv_sweep_rec *w = find_sweep(r, c, &ret);
    if (w == NULL)
        return ret;
    struct MHD_Response *resp = json_response(sweep_json(w), NULL);
    srv_sweep_rec_free(w);
    char loc[96];
    snprintf(loc, sizeof loc, "/v1/sweeps/%s", id);
    if (resp != NULL) {
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
        if (location)
            MHD_add_response_header(resp, MHD_HTTP_HEADER_LOCATION, loc);
    }
    return queue(r, c, status, resp);
}

/* Answers a refused sweep submission (nothing was stored). */
static enum MHD_Result sweep_refused(struct req *r, struct MHD_Connection *c, int rc,
                                     size_t n, struct vl_error *err)
{
    struct srv_app *app = r->h->app;
    char d[200];
    if (rc == SRV_Q_FULL) {
        atomic_fetch_add(&app->m->rejected_full, 1);
        snprintf(d, sizeof d, "the sweep's %zu jobs do not fit: at most %ld jobs may be queued; "
                 "nothing was queued", n, app->cfg->max_queued);
        return problem_retry(r, c, "queue-full", "The queue is full",
                             json_pack("{s:I}", "queue_depth", (json_int_t)app->cfg->max_queued),
                             d);
    }
    if (rc == SRV_Q_TOKEN_FULL) {
        const struct srv_token *t = &app->cfg->tokens[r->tok];
        snprintf(d, sizeof d, "the sweep's %zu jobs exceed token %s's limit of %ld queued jobs; "
                 "nothing was queued", n, t->name, t->max_queued);
        return problem_retry_status(r, c, 429, "token-queue-full", "Too many queued jobs",
                                    json_pack("{s:s, s:I}", "token", t->name, "max_queued",
                                              (json_int_t)t->max_queued),
                                    d);
    }
    if (rc == SRV_Q_BUSY)
        return problem_retry(r, c, "database-busy", "The job database is busy", NULL,
                             "another process holds the job database's write lock; nothing was "
                             "stored; retry later");
    return server_error(r, c, "sweep submit", err);
}

static enum MHD_Result sweep_invalid(struct req *r, struct MHD_Connection *c, json_t *errors,
                                     int syntax)
{
    atomic_fetch_add(&r->h->app->m->rejected_invalid, 1);
    size_t n = json_array_size(errors);
    if (syntax) {
        const char *msg = json_string_value(json_object_get(json_array_get(errors, 0), "message"));
        enum MHD_Result ret = problem(r, c, 400, "invalid-json", "Request body is not valid JSON",
                                      "%s", msg ? msg : "");
        json_decref(errors);
        return ret;
    }
    return problem_x(r, c, 422, "invalid-sweep", "Sweep failed validation",
                     json_pack("{s:o}", "errors", errors), "%zu problem%s; nothing was queued", n,
                     n == 1 ? "" : "s");
}

static enum MHD_Result h_sweep_submit(struct req *r, struct MHD_Connection *c)
{
    struct srv_app *app = r->h->app;
    if (atomic_load(&app->draining))
        return problem_retry(r, c, "draining", "The service is shutting down", NULL,
                             "velumd is draining and takes no new jobs; retry later");
    json_t *errors = json_array();
    int syntax = 0;
    struct srv_sweep_plan *p = srv_sweep_parse(r->body ? r->body : "", r->len,
                                               (size_t)app->cfg->max_sweep_jobs, errors, &syntax);
    struct sweep_build b;
    memset(&b, 0, sizeof b);
    enum MHD_Result ret = MHD_NO;
    char why[512];
    if (p != NULL && p->callback_url != NULL &&
        !srv_webhook_allowed(app->cfg, p->callback_url, why, sizeof why))
        json_array_append_new(errors, json_pack("{s:s, s:s}", "pointer", "/callback_url",
                                                "message", why));
    if (p != NULL && json_array_size(errors) == 0 && sweep_expand(r->h, p, &b, errors) != VL_OK) {
        ret = server_error(r, c, "sweep expansion", NULL);
        goto done;
    }
    if (p == NULL || json_array_size(errors) > 0) {
        ret = sweep_invalid(r, c, errors, syntax);
        errors = NULL;
        goto done;
    }
    char id[SRV_ID_LEN + 1];
    struct vl_error err = {0};
    if (srv_id_new(id) != 0 || sweep_write(r->h, &b) != 0) {
        ret = server_error(r, c, "sweep job folders", NULL);
        goto done;
    }
    json_t *pj = srv_sweep_params_json(p);
    char *params = json_dumps(pj, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(pj);
    long cap = r->tok >= 0 ? app->cfg->tokens[r->tok].max_queued : 0;
    struct srv_sweep_submit s = {id,
                                 p->name,
                                 p->mode == SRV_SWEEP_ZIP ? "zip" : "product",
                                 params ? params : "[]",
                                 p->priority,
                                 caller(r),
                                 cap,
                                 p->callback_url,
                                 p->callback_started,
                                 b.n,
                                 b.jobs};
    int rc = params ? srv_queue_submit_sweep(app->q, &s, &err) : VL_ENOMEM;
    free(params);
    if (rc != VL_OK) {
        ret = sweep_refused(r, c, rc, b.n, &err);
        goto done;
    }
    b.made_dirs = 0; /* committed: the folders are the jobs' now */
    atomic_fetch_add(&app->m->submitted, (uint_fast64_t)b.n);
    srv_supervisor_wake(app->sup);
    srv_info("sweep_submitted", "id=%s jobs=%zu", id, b.n);
    snprintf(r->m.id, sizeof r->m.id, "%s", id);
    ret = send_sweep(r, c, 202, id, 1);
done:
    sweep_build_free(r->h, &b, 1);
    srv_sweep_plan_free(p);
    json_decref(errors);
    return ret;
}

static enum MHD_Result h_sweep_get(struct req *r, struct MHD_Connection *c)
{
    return send_sweep(r, c, 200, r->m.id, 0);
}

/* 1 when the request asks for CSV (?format=csv or an Accept naming text/csv). */
static int wants_csv(struct MHD_Connection *c)
{
    const char *f = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format");
    if (f != NULL)
        return strcmp(f, "csv") == 0;
    const char *acc = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Accept");
    return acc != NULL && strstr(acc, "text/csv") != NULL;
}

static enum MHD_Result h_sweep_table(struct req *r, struct MHD_Connection *c)
{
    enum MHD_Result ret = MHD_NO;
    const char *f = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format");
    if (f != NULL && strcmp(f, "csv") != 0 && strcmp(f, "json") != 0)
        return problem(r, c, 400, "invalid-parameter", "Bad query parameter",
                       "format must be csv or json");
    struct srv_sweep_rec *w = find_sweep(r, c, &ret);
    if (w == NULL)
        return ret;
    struct srv_job **jobs = NULL;
    int n = 0;
    struct vl_error err = {0};
    json_error_t je;
    json_t *params = json_loads(w->parameters_json, 0, &je);
    srv_sweep_rec_free(w);
    if (srv_queue_sweep_jobs(r->h->app->q, r->m.id, &jobs, &n, &err) != VL_OK) {
        json_decref(params);
        return server_error(r, c, "sweep jobs", &err);
    }
    json_t *table = srv_sweep_table(jobs, n, params, r->h->jobs_dir);
    srv_jobs_free(jobs, n);
    json_decref(params);
    if (table == NULL)
        return MHD_NO;
    if (!wants_csv(c)) {
        json_object_set_new(table, "sweep_id", json_string(r->m.id));
        return send_json(r, c, 200, table);
    }
    size_t len = 0;
    char *csv = srv_sweep_csv(table, &len);
    json_decref(table);
    struct MHD_Response *resp =
        csv ? MHD_create_response_from_buffer(len, csv, MHD_RESPMEM_MUST_FREE) : NULL;
    if (resp == NULL) {
        free(csv);
        return MHD_NO;
    }
    char cd[64 + SRV_ROUTE_PARAM_MAX];
    snprintf(cd, sizeof cd, "inline; filename=\"sweep-%s.csv\"", r->m.id);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "text/csv; charset=utf-8");
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_DISPOSITION, cd);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return queue(r, c, 200, resp);
}

static enum MHD_Result h_sweep_cancel(struct req *r, struct MHD_Connection *c)
{
    enum MHD_Result ret = MHD_NO;
    struct srv_sweep_rec *w = find_sweep(r, c, &ret);
    if (w == NULL)
        return ret;
    int mine = owns(r, w->token_name);
    srv_sweep_rec_free(w);
    if (!mine)
        return forbidden(r, c, "cancel a sweep another token submitted");
    char *running = NULL;
    int n_running = 0, n_canceled = 0;
    struct vl_error err = {0};
    int rc = srv_queue_sweep_cancel(r->h->app->q, r->m.id, &running, &n_running, &n_canceled,
                                    &err);
    if (rc == SRV_Q_BUSY)
        return problem_retry(r, c, "database-busy", "The job database is busy", NULL,
                             "another process holds the job database's write lock; retry later");
    if (rc == SRV_Q_NOTFOUND)
        return problem(r, c, 404, "not-found", "Not found", "no sweep with this id");
    if (rc != VL_OK)
        return server_error(r, c, "sweep cancel", &err);
    for (int i = 0; i < n_running; i++)
        srv_supervisor_cancel(r->h->app->sup, running + (size_t)i * (SRV_ID_LEN + 1));
    for (int i = 0; i < n_canceled; i++)
        srv_metrics_finished(r->h->app->m, 2, NULL, -1);
    free(running);
    srv_info("sweep_cancel", "id=%s canceled=%d canceling=%d", r->m.id, n_canceled, n_running);
    return send_sweep(r, c, 202, r->m.id, 0);
}

/* GET /v1/jobs/{id}/history?format=csv: the history table the solver wrote as history.csv
 * (docs/results.md, "Reactions"); csv is the only format and the default. */
static enum MHD_Result h_history(struct req *r, struct MHD_Connection *c)
{
    const char *fmt = query(c, "format");
    if (fmt != NULL && strcmp(fmt, "csv") != 0)
        return problem(r, c, 400, "invalid-parameter", "Unsupported format",
                       "format must be csv (the history as a table; report.json has it as JSON)");
    return h_file(r, c, "history.csv");
}

/* ---- service ---- */

static enum MHD_Result h_schema(struct req *r, struct MHD_Connection *c)
{
    const char *inm = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "If-None-Match");
    struct MHD_Response *resp;
    if (srv_etag_match_weak(inm, r->h->schema_etag)) {
        resp = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
        if (resp != NULL)
            MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, r->h->schema_etag);
        return queue(r, c, 304, resp);
    }
    resp = MHD_create_response_from_buffer(r->h->schema_len, (void *)r->h->schema,
                                           MHD_RESPMEM_PERSISTENT);
    if (resp != NULL) {
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/schema+json");
        MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, r->h->schema_etag);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    }
    return queue(r, c, 200, resp);
}

/* GET|HEAD of an embedded document: /v1/openapi.json, the dashboard's page at / and its files
 * at /ui/{file} (ui = 1: only the dashboard's own files, served with its security policy). */
static enum MHD_Result h_static(struct req *r, struct MHD_Connection *c, const char *name, int ui)
{
    const struct srv_static *d = srv_static_get(name);
    if (d == NULL || (ui && (!d->ui || strcmp(name, "index.html") == 0)))
        return problem(r, c, 404, "not-found", "Not found", "no such resource");
    const char *inm = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "If-None-Match");
    int fresh = srv_etag_match_weak(inm, d->etag);
    struct MHD_Response *resp = MHD_create_response_from_buffer(
        fresh ? 0 : d->len, (void *)(fresh ? "" : d->body), MHD_RESPMEM_PERSISTENT);
    if (resp == NULL)
        return MHD_NO;
    MHD_add_response_header(resp, MHD_HTTP_HEADER_ETAG, d->etag);
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    if (!fresh)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, d->ctype);
    if (d->ui) {
        MHD_add_response_header(resp, "Content-Security-Policy", SRV_UI_CSP);
        MHD_add_response_header(resp, "X-Frame-Options", "DENY");
        MHD_add_response_header(resp, "Referrer-Policy", "no-referrer");
    }
    return queue(r, c, fresh ? 304 : 200, resp);
}

static json_t *counts_json(struct srv_app *app, long counts[SRV_NSTATES], int *ok)
{
    struct vl_error err = {0};
    *ok = srv_queue_counts(app->q, counts, &err) == VL_OK;
    json_t *o = json_object();
    for (int i = 0; i < SRV_NSTATES; i++)
        json_object_set_new(o, srv_state_name((enum srv_state)i), json_integer(counts[i]));
    return o;
}

static enum MHD_Result h_service_info(struct req *r, struct MHD_Connection *c)
{
    struct srv_app *app = r->h->app;
    const struct srv_config *cfg = app->cfg;
    long counts[SRV_NSTATES];
    int ok;
    json_t *cj = counts_json(app, counts, &ok);
    if (!ok) {
        json_decref(cj);
        return server_error(r, c, "counts", NULL);
    }
    json_t *limits = json_pack(
        "{s:I, s:I, s:i, s:f, s:f, s:i, s:i, s:i, s:i, s:I, s:I, s:i}", "max_body_bytes",
        (json_int_t)cfg->max_body, "max_queued", (json_int_t)cfg->max_queued, "max_attempts",
        cfg->max_attempts, "job_timeout_seconds", cfg->job_timeout, "cancel_grace_seconds",
        cfg->cancel_grace, "page_limit_default", PAGE_DEFAULT, "page_limit_max", PAGE_MAX,
        "idempotency_key_max", IDEM_KEY_MAX, "idempotency_ttl_seconds", cfg->idem_ttl,
        "memory_limit_bytes", (json_int_t)cfg->memory_limit, "file_size_limit_bytes",
        (json_int_t)cfg->file_size_limit, "connection_limit", cfg->conn_limit);
    char started[SRV_RFC3339_LEN];
    srv_rfc3339(app->started_ms, started);
    json_t *o = json_pack(
        "{s:s, s:s, s:s, s:s, s:s, s:i, s:i, s:i, s:o, s:o, s:s, s:b, s:s, s:s}", "name",
        "velumd", "version", VL_VERSION, "api_version", "v1", "description",
        "Velum thin-sheet simulation service", "executor",
        cfg->executor == SRV_EXEC_LOCAL ? "local" : "slurm", "workers", cfg->workers,
        "workers_busy", srv_supervisor_busy(app->sup), "http_threads", cfg->http_threads,
        "limits", limits, "counts", cj, "schema", "/v1/schemas/job-spec.json", "draining",
        atomic_load(&app->draining) != 0, "auth", cfg->n_tokens > 0 ? "bearer" : "none",
        "started_at", started);
    json_object_set_new(o, "job_states",
                        json_pack("[s,s,s,s,s,s]", "queued", "running", "canceling", "succeeded",
                                  "failed", "canceled"));
    json_object_set_new(o, "failure_kinds",
                        json_pack("[s,s,s,s,s,s,s]", "diverged", "not_converged", "timeout",
                                  "out_of_memory", "crashed", "lost", "system_error"));
    return send_json(r, c, 200, o);
}

static enum MHD_Result h_health(struct req *r, struct MHD_Connection *c)
{
    json_t *o = json_pack("{s:s}", "status", "ok");
    if (atomic_load(&r->h->app->draining))
        json_object_set_new(o, "draining", json_true());
    return send_json(r, c, 200, o);
}

/* Appends to a growing text buffer. */
struct sbuf {
    char *p;
    size_t n, cap;
    int oom;
};

static void sb_add(struct sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_add(struct sbuf *b, const char *fmt, ...)
{
    if (b->oom)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(b->p + b->n, b->cap - b->n, fmt, ap);
        va_end(ap);
        if (k < 0) {
            b->oom = 1;
            return;
        }
        if ((size_t)k < b->cap - b->n) {
            b->n += (size_t)k;
            return;
        }
        size_t nc = b->cap * 2 + (size_t)k + 1;
        char *q = realloc(b->p, nc);
        if (q == NULL) {
            b->oom = 1;
            return;
        }
        b->p = q;
        b->cap = nc;
    }
}

/* The metrics of retention and webhooks. */
static void metrics_extensions(struct sbuf *b, struct srv_metrics *m)
{
    sb_add(b, "# HELP velum_data_bytes Bytes in the job folders (DATA/jobs), as last measured "
               "by the retention pass.\n# TYPE velum_data_bytes gauge\nvelum_data_bytes %llu\n",
           (unsigned long long)atomic_load(&m->data_bytes));
    sb_add(b, "# HELP velum_jobs_removed_total Finished jobs whose data was removed.\n"
               "# TYPE velum_jobs_removed_total counter\n"
               "velum_jobs_removed_total{reason=\"age\"} %llu\n"
               "velum_jobs_removed_total{reason=\"size\"} %llu\n"
               "velum_jobs_removed_total{reason=\"delete\"} %llu\n",
           (unsigned long long)atomic_load(&m->removed[SRV_REMOVED_AGE]),
           (unsigned long long)atomic_load(&m->removed[SRV_REMOVED_SIZE]),
           (unsigned long long)atomic_load(&m->removed[SRV_REMOVED_DELETE]));
    sb_add(b, "# HELP velum_webhook_attempts_total Webhook delivery attempts by outcome.\n"
               "# TYPE velum_webhook_attempts_total counter\n"
               "velum_webhook_attempts_total{result=\"delivered\"} %llu\n"
               "velum_webhook_attempts_total{result=\"retry\"} %llu\n"
               "velum_webhook_attempts_total{result=\"failed\"} %llu\n",
           (unsigned long long)atomic_load(&m->webhooks[SRV_WEBHOOK_DELIVERED]),
           (unsigned long long)atomic_load(&m->webhooks[SRV_WEBHOOK_RETRY]),
           (unsigned long long)atomic_load(&m->webhooks[SRV_WEBHOOK_FAILED]));
}

static enum MHD_Result h_metrics(struct req *r, struct MHD_Connection *c)
{
    struct srv_app *app = r->h->app;
    struct srv_metrics *m = app->m;
    long counts[SRV_NSTATES];
    int ok;
    json_decref(counts_json(app, counts, &ok));
    struct sbuf b = {malloc(8192), 0, 8192, 0};
    if (b.p == NULL)
        return MHD_NO;
    b.p[0] = '\0';
    sb_add(&b, "# HELP velum_build_info Version of this velumd.\n"
               "# TYPE velum_build_info gauge\nvelum_build_info{version=\"%s\"} 1\n",
           VL_VERSION);
    sb_add(&b, "# HELP velum_start_time_seconds When this velumd started (Unix time).\n"
               "# TYPE velum_start_time_seconds gauge\nvelum_start_time_seconds %.3f\n",
           (double)app->started_ms / 1000.0);
    sb_add(&b, "# HELP velum_draining 1 while the daemon drains on SIGTERM.\n"
               "# TYPE velum_draining gauge\nvelum_draining %d\n",
           atomic_load(&app->draining) ? 1 : 0);
    if (ok) {
        sb_add(&b, "# HELP velum_jobs Jobs in the database by state.\n# TYPE velum_jobs gauge\n");
        for (int i = 0; i < SRV_NSTATES; i++)
            sb_add(&b, "velum_jobs{state=\"%s\"} %ld\n", srv_state_name((enum srv_state)i),
                   counts[i]);
    }
    sb_add(&b, "# HELP velum_queue_capacity Most jobs that may be queued.\n"
               "# TYPE velum_queue_capacity gauge\nvelum_queue_capacity %ld\n",
           app->cfg->max_queued);
    sb_add(&b, "# HELP velum_workers Worker slots.\n# TYPE velum_workers gauge\n"
               "velum_workers %d\n", app->cfg->workers);
    sb_add(&b, "# HELP velum_workers_busy Workers running a job now.\n"
               "# TYPE velum_workers_busy gauge\nvelum_workers_busy %d\n",
           atomic_load(&m->workers_busy));
    sb_add(&b, "# HELP velum_jobs_submitted_total Jobs accepted (202, not counting replays).\n"
               "# TYPE velum_jobs_submitted_total counter\nvelum_jobs_submitted_total %llu\n",
           (unsigned long long)atomic_load(&m->submitted));
    sb_add(&b, "# HELP velum_jobs_replayed_total Idempotent replays answered.\n"
               "# TYPE velum_jobs_replayed_total counter\nvelum_jobs_replayed_total %llu\n",
           (unsigned long long)atomic_load(&m->replayed));
    sb_add(&b, "# HELP velum_jobs_rejected_total Submissions refused.\n"
               "# TYPE velum_jobs_rejected_total counter\n"
               "velum_jobs_rejected_total{reason=\"invalid\"} %llu\n"
               "velum_jobs_rejected_total{reason=\"queue_full\"} %llu\n"
               "velum_jobs_rejected_total{reason=\"draining\"} %llu\n",
           (unsigned long long)atomic_load(&m->rejected_invalid),
           (unsigned long long)atomic_load(&m->rejected_full),
           (unsigned long long)atomic_load(&m->rejected_draining));
    sb_add(&b, "# HELP velum_jobs_started_total Worker processes started.\n"
               "# TYPE velum_jobs_started_total counter\nvelum_jobs_started_total %llu\n",
           (unsigned long long)atomic_load(&m->started));
    sb_add(&b, "# HELP velum_jobs_finished_total Jobs finished by state and failure kind.\n"
               "# TYPE velum_jobs_finished_total counter\n");
    static const char *fs[3] = {"succeeded", "failed", "canceled"};
    for (int s = 0; s < 3; s++) {
        for (int k = 0; k < SRV_FAIL_KINDS; k++) {
            unsigned long long v = atomic_load(&m->finished[s][k]);
            if (v == 0 && !(k == 0 && s != 1))
                continue;
            sb_add(&b, "velum_jobs_finished_total{state=\"%s\",kind=\"%s\"} %llu\n", fs[s],
                   srv_fail_kind_names[k], v);
        }
    }
    sb_add(&b, "# HELP velum_job_run_seconds Wall time of finished worker runs.\n"
               "# TYPE velum_job_run_seconds summary\nvelum_job_run_seconds_sum %.6f\n"
               "velum_job_run_seconds_count %llu\n",
           (double)atomic_load(&m->job_seconds_us) / 1e6,
           (unsigned long long)atomic_load(&m->job_count));
    sb_add(&b, "# HELP velum_worker_spawn_failures_total Workers that could not be started.\n"
               "# TYPE velum_worker_spawn_failures_total counter\n"
               "velum_worker_spawn_failures_total %llu\n",
           (unsigned long long)atomic_load(&m->spawn_failures));
    sb_add(&b, "# HELP velum_stray_workers_killed_total Workers of a dead daemon killed at start.\n"
               "# TYPE velum_stray_workers_killed_total counter\n"
               "velum_stray_workers_killed_total %llu\n",
           (unsigned long long)atomic_load(&m->strays_killed));
    metrics_extensions(&b, m);
    struct srv_queue_stats qs;
    srv_queue_stats(app->q, &qs);
    sb_add(&b, "# HELP velum_db_write_transactions_total Write transactions committed.\n"
               "# TYPE velum_db_write_transactions_total counter\n"
               "velum_db_write_transactions_total %llu\n"
               "# HELP velum_db_write_operations_total Write operations (several per group "
               "commit).\n# TYPE velum_db_write_operations_total counter\n"
               "velum_db_write_operations_total %llu\n",
           (unsigned long long)qs.batches, (unsigned long long)qs.ops);
    sb_add(&b, "# HELP velum_http_requests_total HTTP requests answered by status code.\n"
               "# TYPE velum_http_requests_total counter\n");
    for (unsigned code = 100; code < 600; code++) {
        unsigned long long v = atomic_load(&m->http_by_code[code]);
        if (v > 0)
            sb_add(&b, "velum_http_requests_total{code=\"%u\"} %llu\n", code, v);
    }
    sb_add(&b, "# HELP velum_http_request_duration_seconds Time from the request's headers to "
               "its response being queued.\n"
               "# TYPE velum_http_request_duration_seconds histogram\n");
    unsigned long long cum = 0;
    for (int i = 0; i < SRV_HTTP_BUCKETS; i++) {
        cum += atomic_load(&m->http_bucket[i]);
        if (i == SRV_HTTP_BUCKETS - 1)
            sb_add(&b, "velum_http_request_duration_seconds_bucket{le=\"+Inf\"} %llu\n", cum);
        else
            sb_add(&b, "velum_http_request_duration_seconds_bucket{le=\"%g\"} %llu\n",
                   srv_http_bucket_le[i], cum);
    }
    sb_add(&b, "velum_http_request_duration_seconds_sum %.6f\n"
               "velum_http_request_duration_seconds_count %llu\n",
           (double)atomic_load(&m->http_sum_us) / 1e6,
           (unsigned long long)atomic_load(&m->http_count));
    if (b.oom) {
        free(b.p);
        return MHD_NO;
    }
    struct MHD_Response *resp = MHD_create_response_from_buffer(b.n, b.p, MHD_RESPMEM_MUST_FREE);
    if (resp == NULL) {
        free(b.p);
        return MHD_NO;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE,
                            "text/plain; version=0.0.4; charset=utf-8");
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return queue(r, c, 200, resp);
}

/* ---- dispatch ---- */

static enum MHD_Result unauthorized(struct req *r, struct MHD_Connection *c)
{
    json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", PROBLEM_BASE "unauthorized", "title",
                          "Unauthorized", "status", 401, "detail",
                          "this service needs Authorization: Bearer TOKEN");
    struct MHD_Response *resp = json_response(o, "application/problem+json");
    if (resp != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer realm=\"velum\"");
    return queue(r, c, 401, resp);
}

static enum MHD_Result dispatch(struct req *r, struct MHD_Connection *c, const char *method)
{
    const struct srv_match *m = &r->m;
    if (m->route == SRV_R_NONE)
        return problem(r, c, 404, "not-found", "Not found", "no such resource");
    if (!authorized(r, c))
        return unauthorized(r, c);
    if (!m->method_ok) {
        char detail[128];
        snprintf(detail, sizeof detail, "%s is not allowed here; allowed: %s", method, m->allow);
        json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", PROBLEM_BASE "method-not-allowed",
                              "title", "Method not allowed", "status", 405, "detail", detail);
        struct MHD_Response *resp = json_response(o, "application/problem+json");
        if (resp != NULL)
            MHD_add_response_header(resp, MHD_HTTP_HEADER_ALLOW, m->allow);
        return queue(r, c, 405, resp);
    }
    enum MHD_Result denied;
    if (!role_ok(r, c, method, &denied))
        return denied;
    if (r->upload && r->too_big)
        return problem(r, c, 413, "payload-too-large", "Request body too large",
                       "the body is over the limit of %llu bytes",
                       (unsigned long long)r->h->app->cfg->max_body);
    switch (m->route) {
    case SRV_R_HEALTH:
        return h_health(r, c);
    case SRV_R_METRICS:
        return h_metrics(r, c);
    case SRV_R_JOBS:
        return strcmp(method, "POST") == 0 ? h_submit(r, c) : h_list(r, c);
    case SRV_R_JOB:
        return strcmp(method, "DELETE") == 0 ? h_job_delete(r, c) : h_job_get(r, c);
    case SRV_R_CANCEL:
        return h_cancel(r, c);
    case SRV_R_FILES:
        return h_files(r, c);
    case SRV_R_FILE:
        return h_file(r, c, m->name);
    case SRV_R_RESULT:
        return h_file(r, c, "result.h5");
    case SRV_R_REPORT:
        return h_file(r, c, "report.json");
    case SRV_R_LOG:
        return h_file(r, c, "log.txt");
    case SRV_R_VALIDATE:
        return h_validate(r, c);
    case SRV_R_SCHEMA:
        return h_schema(r, c);
    case SRV_R_SERVICE_INFO:
        return h_service_info(r, c);
    case SRV_R_SWEEPS:
        return h_sweep_submit(r, c);
    case SRV_R_SWEEP:
        return h_sweep_get(r, c);
    case SRV_R_SWEEP_TABLE:
        return h_sweep_table(r, c);
    case SRV_R_SWEEP_CANCEL:
        return h_sweep_cancel(r, c);
    case SRV_R_OPENAPI:
        return h_static(r, c, "openapi.json", 0);
    case SRV_R_UI:
        return h_static(r, c, "index.html", 0);
    case SRV_R_UI_FILE:
        return h_static(r, c, m->name, 1);
    case SRV_R_HISTORY:
        return h_history(r, c);
    default:
        return problem(r, c, 404, "not-found", "Not found", "no such resource");
    }
}

/* Headers of an upload are checked before the body is read: a refusal now costs nothing and
 * closes the connection (libmicrohttpd discards the unread body). Returns 1 when a response
 * was queued. */
static int early_refusal(struct req *r, struct MHD_Connection *c, const char *method,
                         enum MHD_Result *ret)
{
    if (!authorized(r, c)) {
        *ret = unauthorized(r, c);
        return 1;
    }
    if (!role_ok(r, c, method, ret))
        return 1;
    const char *ct = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type");
    if (!srv_is_json_type(ct)) {
        *ret = problem(r, c, 415, "unsupported-media-type", "Unsupported media type",
                       "send the job spec as Content-Type: application/json (got %s)",
                       ct ? ct : "none");
        return 1;
    }
    const char *cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Length");
    if (cl != NULL) {
        char *end = NULL;
        unsigned long long n = strtoull(cl, &end, 10);
        if (end != cl && n > r->h->app->cfg->max_body) {
            *ret = problem(r, c, 413, "payload-too-large", "Request body too large",
                           "the body is %llu bytes; the limit is %llu bytes", n,
                           (unsigned long long)r->h->app->cfg->max_body);
            return 1;
        }
    }
    return 0;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version,
                                  const char *upload_data, size_t *upload_size, void **ctx)
{
    struct srv_http *h = cls;
    struct req *r = *ctx;
    (void)version;
    if (r == NULL) {
        r = calloc(1, sizeof *r);
        if (r == NULL)
            return MHD_NO;
        r->h = h;
        r->t0 = srv_mono();
        *ctx = r;
        srv_route_match(url, method, &r->m);
        r->upload = r->m.method_ok && strcmp(method, "POST") == 0 &&
                    (r->m.route == SRV_R_JOBS || r->m.route == SRV_R_VALIDATE ||
                     r->m.route == SRV_R_SWEEPS);
        if (r->upload) {
            enum MHD_Result ret;
            if (early_refusal(r, c, method, &ret))
                return ret;
        }
        return MHD_YES;
    }
    if (r->ticket != NULL)
        return h_submit_end(r, c);
    if (*upload_size > 0) {
        size_t n = *upload_size;
        *upload_size = 0;
        r->seen += n;
        if (!r->upload || r->too_big) {
            return r->seen > DRAIN_CEILING ? MHD_NO : MHD_YES;
        }
        if (r->len + n > h->app->cfg->max_body) {
            r->too_big = 1;
            free(r->body);
            r->body = NULL;
            r->len = r->cap = 0;
            return MHD_YES;
        }
        if (r->len + n + 1 > r->cap) {
            size_t nc = r->cap ? r->cap : 4096;
            while (nc < r->len + n + 1)
                nc *= 2;
            char *p = realloc(r->body, nc);
            if (p == NULL)
                return MHD_NO;
            r->body = p;
            r->cap = nc;
        }
        memcpy(r->body + r->len, upload_data, n);
        r->len += n;
        r->body[r->len] = '\0';
        return MHD_YES;
    }
    return dispatch(r, c, method);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **ctx,
                         enum MHD_RequestTerminationCode why)
{
    struct srv_http *h = cls;
    struct req *r = *ctx;
    (void)c;
    (void)why;
    if (r == NULL)
        return;
    if (r->ticket != NULL) {
        /* closed while its submission was in flight (the daemon stopping): wait for the
         * writer; a committed job stays queued, a failed one leaves no folder */
        char existing[SRV_ID_LEN + 1];
        struct vl_error err = {0};
        if (srv_queue_submit_end(h->app->q, r->ticket, existing, &err) != VL_OK)
            srv_rmtree(r->dir);
    }
    vl_scene_free(r->sc);
    free(r->key);
    if (r->status != 0)
        srv_metrics_http(h->app->m, r->status, srv_mono() - r->t0);
    free(r->body);
    free(r);
    *ctx = NULL;
}

/* Percent-decoding of the URL and query values, as libmicrohttpd's own, except that "%00"
 * stays as it is: a NUL must not cut a path short (".../files/spec.json%00" is not
 * "spec.json"; it is a name that does not exist). */
static size_t unescape(void *cls, struct MHD_Connection *c, char *uri)
{
    (void)cls;
    (void)c;
    size_t o = 0;
    for (size_t i = 0; uri[i] != '\0'; i++) {
        char ch = uri[i];
        if (ch == '%' && uri[i + 1] != '\0' && uri[i + 2] != '\0') {
            char hx[3] = {uri[i + 1], uri[i + 2], '\0'};
            char *end = NULL;
            long v = strtol(hx, &end, 16);
            if (end == hx + 2 && v > 0) {
                uri[o++] = (char)v;
                i += 2;
                continue;
            }
        }
        uri[o++] = ch;
    }
    uri[o] = '\0';
    return o;
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    (void)cls;
    char msg[512];
    vsnprintf(msg, sizeof msg, fmt, ap);
    size_t n = strlen(msg);
    while (n > 0 && (msg[n - 1] == '\n' || msg[n - 1] == '\r'))
        msg[--n] = '\0';
    for (size_t i = 0; i < n; i++) {
        if (msg[i] == '"')
            msg[i] = '\'';
    }
    srv_warn("http_library", "msg=\"%s\"", msg);
}

int srv_http_start(struct srv_app *app, struct srv_http **out, int *port, struct vl_error *err)
{
    int rc = VL_OK;
    *out = NULL;
    struct srv_http *h = calloc(1, sizeof *h);
    if (h == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    pthread_mutex_init(&h->sha_mu, NULL);
    h->app = app;
    pthread_mutex_init(&h->jc_mu, NULL);
    h->sha = calloc(SHA_CACHE, sizeof *h->sha);
    h->jc = calloc(JOB_CACHE, sizeof *h->jc);
    if (h->sha == NULL || h->jc == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    if (srv_fmt(h->jobs_dir, sizeof h->jobs_dir, "%s/jobs", app->cfg->data_dir) != 0 ||
        srv_fmt(h->trash_dir, sizeof h->trash_dir, "%s/trash", app->cfg->data_dir) != 0)
        FAIL(err, VL_EIO, "data path too long");
    if (srv_mkdirs(h->jobs_dir) != 0 || srv_mkdirs(h->trash_dir) != 0)
        FAIL(err, VL_EIO, "cannot create %s: %s", h->jobs_dir, strerror(errno));
    srv_queue_set_listener(app->q, jc_invalidate, h);
    h->schema = vl_scene_schema_text();
    h->schema_len = strlen(h->schema);
    {
        char hex[65];
        srv_sha256_hex_of(h->schema, h->schema_len, hex);
        snprintf(h->schema_etag, sizeof h->schema_etag, "\"%.32s\"", hex);
    }

    char host[256];
    int p = 0;
    if (srv_config_listen_split(app->cfg->listen, host, sizeof host, &p) != 0)
        FAIL(err, VL_ESPEC, "bad listen address %s", app->cfg->listen);
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    unsigned flags = MHD_USE_AUTO_INTERNAL_THREAD | MHD_USE_ITC | MHD_USE_ERROR_LOG |
                     MHD_ALLOW_SUSPEND_RESUME;
    struct sockaddr_in *s4 = (struct sockaddr_in *)&ss;
    struct sockaddr_in6 *s6 = (struct sockaddr_in6 *)&ss;
    if (inet_pton(AF_INET, host, &s4->sin_addr) == 1) {
        s4->sin_family = AF_INET;
        s4->sin_port = htons((uint16_t)p);
    } else if (inet_pton(AF_INET6, host, &s6->sin6_addr) == 1) {
        s6->sin6_family = AF_INET6;
        s6->sin6_port = htons((uint16_t)p);
        flags |= MHD_USE_IPv6;
    } else if (strcmp(host, "localhost") == 0) {
        s4->sin_family = AF_INET;
        s4->sin_port = htons((uint16_t)p);
        s4->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    } else {
        FAIL(err, VL_ESPEC, "listen address must be a numeric IPv4 or IPv6 address: %s", host);
    }
    h->d = MHD_start_daemon(
        flags, (uint16_t)p, NULL, NULL, &on_request, h, MHD_OPTION_EXTERNAL_LOGGER, &mhd_log,
        h, MHD_OPTION_UNESCAPE_CALLBACK, &unescape, h, MHD_OPTION_SOCK_ADDR, &ss,
        MHD_OPTION_THREAD_POOL_SIZE, (unsigned)app->cfg->http_threads,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned)app->cfg->conn_limit,
        MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned)app->cfg->per_ip_limit,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)app->cfg->conn_timeout,
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)CONN_MEMORY,
        MHD_OPTION_LISTEN_BACKLOG_SIZE, 1024u, MHD_OPTION_NOTIFY_COMPLETED, &on_completed, h,
        MHD_OPTION_END);
    if (h->d == NULL)
        FAIL(err, VL_EIO, "cannot listen on %s (address in use or not available)",
             app->cfg->listen);
    const union MHD_DaemonInfo *di = MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_BIND_PORT);
    *port = di != NULL ? (int)di->port : p;
    *out = h;
    return VL_OK;
cleanup:
    srv_http_stop(h);
    return rc;
}

void srv_http_quiesce(struct srv_http *h)
{
    if (h == NULL || h->d == NULL)
        return;
    MHD_socket s = MHD_quiesce_daemon(h->d);
    if (s != MHD_INVALID_SOCKET)
        close(s);
}

unsigned srv_http_connections(struct srv_http *h)
{
    if (h == NULL || h->d == NULL)
        return 0;
    const union MHD_DaemonInfo *di =
        MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_CURRENT_CONNECTIONS);
    return di != NULL ? di->num_connections : 0;
}

void srv_http_stop(struct srv_http *h)
{
    if (h == NULL)
        return;
    if (h->d != NULL) {
        /* The writer still runs (the queue closes after us): let it resume every connection
         * suspended on a submission, so that none is closed under its feet. */
        for (int i = 0; i < 3000 && atomic_load(&h->suspended) > 0; i++)
            usleep(10000);
        MHD_stop_daemon(h->d);
    }
    if (h->app != NULL && h->app->q != NULL && h->jc != NULL)
        srv_queue_set_listener(h->app->q, NULL, NULL);
    pthread_mutex_destroy(&h->sha_mu);
    pthread_mutex_destroy(&h->jc_mu);
    if (h->jc != NULL) {
        for (unsigned i = 0; i < JOB_CACHE; i++)
            free(h->jc[i].body);
    }
    free(h->jc);
    free(h->sha);
    free(h);
}
