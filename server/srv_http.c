/* SPDX-License-Identifier: MIT */
/* srv_http.c: request handling of the REST API (see srv_http.h and docs/api.md).
 *
 * Life of a request: the first handler call creates `struct srv_req` (route matched in the
 * route table of srv_router.h, upload refusals decided from the headers), body calls append
 * into it up to the limit (and drain past it), the final call dispatches to the route's
 * handler (server/srv_h_*.c), which queues exactly one response, and on_completed() records
 * metrics and frees the struct. The helpers the handlers share (srv_handler.h) are here. */
#include "srv_http.h"

#include <arpa/inet.h>
#include <errno.h>
#include <jansson.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>

#include "sha256.h"
#include "srv_auth.h"
#include "srv_handler.h"
#include "srv_hdr.h"
#include "srv_log.h"
#include "srv_router.h"
#include "srv_util.h"
#include "velum/common.h"
#include "velum/scene.h"
#include "velum/scene_limits.h"

#define DRAIN_CEILING (64ull << 20) /* past the limit, discard at most this much, then drop */
/* libmicrohttpd's memory per connection: the request line, headers and read buffer, and the
 * answer's headers. It zeroes all of it when each request ends (and half of it as the read
 * buffer), so its size is a per-request cost: 16 KiB holds any request line and headers a
 * client sends here (a longer one is refused with 414 or 431), and a body streams through the
 * read buffer in pieces whatever its size. */
#define CONN_MEMORY (16u * 1024u)

/* ---- response helpers ---- */

static void common_headers(struct MHD_Response *resp)
{
    MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff");
}

enum MHD_Result srv_respond(struct srv_req *r, struct MHD_Connection *c, unsigned status,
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

struct MHD_Response *srv_text_response(const char *text, size_t len, const char *ctype)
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
struct MHD_Response *srv_json_response(json_t *body, const char *ctype)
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

enum MHD_Result srv_send_json(struct srv_req *r, struct MHD_Connection *c, unsigned status,
                                 json_t *body)
{
    if (body == NULL) /* a builder ran out of memory: never an answer without one of its keys */
        return srv_server_error(r, c, "response body", NULL);
    struct MHD_Response *resp = srv_json_response(body, NULL);
    if (resp != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return srv_respond(r, c, status, resp);
}

/* The RFC 9457 problem object with extra's members merged in (extra stolen, NULL for none);
 * NULL when out of memory. */
static json_t *problem_json(unsigned status, const char *type, const char *title,
                            json_t *extra, const char *detail)
{
    char t[128];
    snprintf(t, sizeof t, SRV_PROBLEM_BASE "%s", type);
    json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", t, "title", title, "status",
                          (int)status, "detail", detail);
    if (o != NULL && extra != NULL && json_object_update(o, extra) != 0) {
        json_decref(o);
        o = NULL;
    }
    json_decref(extra);
    return o;
}

/* The problem response; NULL when out of memory. */
static struct MHD_Response *problem_response(unsigned status, const char *type,
                                             const char *title, json_t *extra,
                                             const char *fmt, va_list ap)
{
    char detail[1024];
    vsnprintf(detail, sizeof detail, fmt, ap);
    json_t *o = problem_json(status, type, title, extra, detail);
    if (o == NULL)
        return NULL;
    struct MHD_Response *resp = srv_json_response(o, "application/problem+json");
    if (resp != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return resp;
}

enum MHD_Result srv_problem_f(struct srv_req *r, struct MHD_Connection *c, unsigned status,
                              const char *type, const char *title, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    struct MHD_Response *resp = problem_response(status, type, title, NULL, fmt, ap);
    va_end(ap);
    return srv_respond(r, c, status, resp);
}

enum MHD_Result srv_problem_x(struct srv_req *r, struct MHD_Connection *c, unsigned status,
                                 const char *type, const char *title, json_t *extra,
                                 const char *fmt, ...)
{
    if (extra == NULL) /* its members could not be made: never a problem without them */
        return srv_server_error(r, c, "problem members", NULL);
    va_list ap;
    va_start(ap, fmt);
    struct MHD_Response *resp = problem_response(status, type, title, extra, fmt, ap);
    va_end(ap);
    if (resp == NULL)
        return srv_server_error(r, c, "problem response", NULL);
    return srv_respond(r, c, status, resp);
}


enum MHD_Result srv_problem_retry_status(struct srv_req *r, struct MHD_Connection *c,
                                            unsigned status, const char *type,
                                            const char *title, json_t *extra,
                                            const char *detail)
{
    char ra[16];
    snprintf(ra, sizeof ra, "%d", r->h->app->cfg->retry_after);
    struct MHD_Response *resp = NULL;
    json_t *o = problem_json(status, type, title, extra, detail);
    if (o != NULL)
        resp = srv_json_response(o, "application/problem+json");
    if (resp != NULL) {
        MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, ra);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    }
    return srv_respond(r, c, status, resp);
}

enum MHD_Result srv_problem_retry(struct srv_req *r, struct MHD_Connection *c, const char *type,
                                     const char *title, json_t *extra, const char *detail)
{
    return srv_problem_retry_status(r, c, 503, type, title, extra, detail);
}

enum MHD_Result srv_server_error(struct srv_req *r, struct MHD_Connection *c, const char *what,
                                    const struct vl_error *err)
{
    char trace[256] = "";
    if (err != NULL)
        vl_error_trace(err, trace, sizeof trace);
    srv_error("internal_error", "route=%s what=\"%s\" msg=\"%s\" trace=\"%s\"",
              srv_route_name(r->m.route), what, err ? err->msg : "", trace);
    return srv_problem(r, c, 500, "internal-error", "Internal server error",
                       "%s failed; see the daemon log", what);
}

/* ---- tokens and roles ---- */

/* Finds the caller's token (r->tok). Returns 0 when authentication is needed and failed. */
static int authorized(struct srv_req *r, struct MHD_Connection *c)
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

/* 403 forbidden: the token is known but lacks the right. */
enum MHD_Result srv_forbidden(struct srv_req *r, struct MHD_Connection *c, const char *why)
{
    const struct srv_token *t = &r->h->app->cfg->tokens[r->tok];
    return srv_problem_x(r, c, 403, "forbidden", "Forbidden",
                         json_pack("{s:s, s:s}", "token", t->name, "role", srv_role_name(t->role)),
                         "token %s (role %s) may not %s", t->name, srv_role_name(t->role), why);
}

/* 1 when the caller's role allows the request at all; else queues 403. */
static int role_ok(struct srv_req *r, struct MHD_Connection *c, const char *method,
                   enum MHD_Result *ret)
{
    if (r->tok < 0)
        return 1;
    const struct srv_token *t = &r->h->app->cfg->tokens[r->tok];
    enum srv_right need = r->m.route->right;
    if (srv_role_allows(t->role, need))
        return 1;
    static const char *what[] = {"read", "submit", "cancel", "admin"};
    char why[96];
    snprintf(why, sizeof why, "%s here (needs the %s right)", method, what[need]);
    *ret = srv_forbidden(r, c, why);
    return 0;
}

/* The caller's token name, NULL without authentication. */
const char *srv_caller(const struct srv_req *r)
{
    return r->tok >= 0 ? r->h->app->cfg->tokens[r->tok].name : NULL;
}

/* 1 when the caller may act on something submitted by owner: admin always, submit only on
 * its own. */
int srv_owns(const struct srv_req *r, const char *owner)
{
    if (r->tok < 0)
        return 1;
    const struct srv_token *t = &r->h->app->cfg->tokens[r->tok];
    if (t->role == SRV_ROLE_ADMIN)
        return 1;
    return owner != NULL && strcmp(owner, t->name) == 0;
}

const char *srv_query(struct MHD_Connection *c, const char *k)
{
    return MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, k);
}

json_t *srv_time_or_null(int64_t ms)
{
    if (ms <= 0)
        return json_null();
    char t[SRV_RFC3339_LEN];
    srv_rfc3339(ms, t);
    return json_string(t);
}

uint64_t srv_path_hash(const char *s)
{
    uint64_t x = 1469598103934665603ull;
    for (; *s; s++)
        x = (x ^ (unsigned char)*s) * 1099511628211ull;
    return x;
}

/* Looks the job up; on failure queues 404 / 500 and returns NULL with *ret set. */
struct srv_job *srv_find_job(struct srv_req *r, struct MHD_Connection *c, enum MHD_Result *ret)
{
    struct srv_job *j = NULL;
    if (!srv_id_valid(r->m.id)) {
        *ret = srv_problem(r, c, 404, "not-found", "Not found", "no job with this id");
        return NULL;
    }
    struct vl_error err = {0};
    int rc = srv_queue_get(r->h->app->q, r->m.id, &j, &err);
    if (rc == SRV_Q_NOTFOUND) {
        *ret = srv_problem(r, c, 404, "not-found", "Not found", "no job with this id");
        return NULL;
    }
    if (rc != VL_OK) {
        *ret = srv_server_error(r, c, "job look-up", &err);
        return NULL;
    }
    return j;
}

/* ---- spec validation shared by submit, validate and sweeps ---- */

/* Validates a spec text as a submission does: the solver's parser, then the workers' memory
 * limit. Returns VL_OK with *out, or VL_ESPEC with the problems in probs (or another error). */
int srv_check_spec(struct srv_http *h, const char *text, size_t len, struct vl_scene **out,
                      struct vl_problems *probs, struct vl_error *err)
{
    struct vl_scene *sc = NULL;
    int rc = srv_meshes_parse_spec(h, text, len, &sc, probs, err); /* srv_h_meshes.c */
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

struct vl_scene *srv_parse_spec(struct srv_req *r, struct MHD_Connection *c, enum MHD_Result *ret)
{
    struct vl_scene *sc = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    int rc = srv_check_spec(r->h, r->body ? r->body : "", r->len, &sc, &probs, &err);
    if (rc == VL_OK) {
        vl_problems_free(&probs);
        return sc;
    }
    atomic_fetch_add(&r->h->app->m->rejected_invalid, 1);
    if (rc == VL_ESPEC && probs.syntax) {
        *ret = srv_problem(r, c, 400, "invalid-json", "Request body is not valid JSON", "%s",
                           probs.n > 0 ? probs.items[0].message : err.msg);
    } else if (rc == VL_ESPEC) {
        struct srv_problems errors;
        srv_problems_init(&errors);
        for (size_t i = 0; i < probs.n; i++)
            srv_problem_add(&errors, "pointer", probs.items[i].pointer, "%s",
                            probs.items[i].message);
        *ret = srv_problem_x(r, c, 422, "invalid-job-spec", "Job spec failed validation",
                             srv_problems_take(&errors), "%zu problem%s", probs.n,
                             probs.n == 1 ? "" : "s");
    } else {
        *ret = srv_server_error(r, c, "validation", &err);
    }
    vl_problems_free(&probs);
    return NULL;
}

/* ---- dispatch ---- */

static enum MHD_Result unauthorized(struct srv_req *r, struct MHD_Connection *c)
{
    json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", SRV_PROBLEM_BASE "unauthorized", "title",
                          "Unauthorized", "status", 401, "detail",
                          "this service needs Authorization: Bearer TOKEN");
    struct MHD_Response *resp = srv_json_response(o, "application/problem+json");
    if (resp != NULL)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer realm=\"velum\"");
    return srv_respond(r, c, 401, resp);
}

/* The largest body a route reads: max_mesh for an uploaded mesh, else max_body. */
static uint64_t body_limit(const struct srv_req *r)
{
    const struct srv_route *rt = r->m.route;
    return rt != NULL && (rt->flags & SRV_ROUTE_RAW) ? r->h->app->cfg->max_mesh
                                                      : r->h->app->cfg->max_body;
}

static enum MHD_Result dispatch(struct srv_req *r, struct MHD_Connection *c, const char *method)
{
    const struct srv_match *m = &r->m;
    if (m->route == NULL)
        return srv_problem(r, c, 404, "not-found", "Not found", "no such resource");
    if (!authorized(r, c))
        return unauthorized(r, c);
    if (!m->method_ok) {
        char detail[128];
        snprintf(detail, sizeof detail, "%s is not allowed here; allowed: %s", method, m->allow);
        json_t *o = json_pack("{s:s, s:s, s:i, s:s}", "type", SRV_PROBLEM_BASE "method-not-allowed",
                              "title", "Method not allowed", "status", 405, "detail", detail);
        struct MHD_Response *resp = srv_json_response(o, "application/problem+json");
        if (resp != NULL)
            MHD_add_response_header(resp, MHD_HTTP_HEADER_ALLOW, m->allow);
        return srv_respond(r, c, 405, resp);
    }
    enum MHD_Result denied;
    if (!role_ok(r, c, method, &denied))
        return denied;
    if (r->upload && r->too_big)
        return srv_problem(r, c, 413, "payload-too-large", "Request body too large",
                           "the body is over the limit of %llu bytes",
                           (unsigned long long)body_limit(r));
    return m->route->handler(r, c);
}

/* Headers of an upload are checked before the body is read: a refusal now costs nothing and
 * closes the connection (libmicrohttpd discards the unread body). Returns 1 when a response
 * was queued. A declared length over the limit is refused now only when the client waits for
 * 100 Continue (the body is not on its way) or the body is past what is drained anyway;
 * otherwise the body is already being sent, and closing now would reset the connection under
 * it (the client may then never read the 413): it is read and dropped, and dispatch answers. */
static int early_refusal(struct srv_req *r, struct MHD_Connection *c, const char *method,
                         enum MHD_Result *ret)
{
    int raw = (r->m.route->flags & SRV_ROUTE_RAW) != 0;
    if (!authorized(r, c)) {
        *ret = unauthorized(r, c);
        return 1;
    }
    if (!role_ok(r, c, method, ret))
        return 1;
    const char *ct = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type");
    if (!raw && !srv_is_json_type(ct)) {
        *ret = srv_problem(r, c, 415, "unsupported-media-type", "Unsupported media type",
                           "send the job spec as Content-Type: application/json (got %s)",
                           ct ? ct : "none");
        return 1;
    }
    const char *cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Length");
    if (cl != NULL) {
        char *end = NULL;
        unsigned long long n = strtoull(cl, &end, 10);
        const char *ex = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Expect");
        int waits = ex != NULL && strcasecmp(ex, "100-continue") == 0;
        if (end != cl && n > body_limit(r) && (waits || n > DRAIN_CEILING)) {
            *ret = srv_problem(r, c, 413, "payload-too-large", "Request body too large",
                               "the body is %llu bytes; the limit is %llu bytes", n,
                               (unsigned long long)body_limit(r));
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
    struct srv_req *r = *ctx;
    (void)version;
    if (r == NULL) {
        r = calloc(1, sizeof *r);
        if (r == NULL)
            return MHD_NO;
        r->h = h;
        r->t0 = srv_mono();
        *ctx = r;
        srv_route_match(url, method, &r->m);
        r->upload = r->m.method_ok &&
                    (r->m.route->flags & (SRV_ROUTE_BODY | SRV_ROUTE_RAW)) != 0;
        if (r->upload) {
            enum MHD_Result ret;
            if (early_refusal(r, c, method, &ret))
                return ret;
        }
        return MHD_YES;
    }
    if (r->resume != NULL) {
        srv_handler_fn resume = r->resume;
        r->resume = NULL;
        return resume(r, c);
    }
    if (*upload_size > 0) {
        size_t n = *upload_size;
        *upload_size = 0;
        r->seen += n;
        if (!r->upload || r->too_big) {
            return r->seen > DRAIN_CEILING ? MHD_NO : MHD_YES;
        }
        if (r->len + n > body_limit(r)) {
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
    struct srv_req *r = *ctx;
    (void)c;
    (void)why;
    if (r == NULL)
        return;
    if (r->ticket != NULL) {
        /* closed while its submission was in flight (the daemon stopping): wait for the
         * writer; a committed job stays queued (its folder is made at claim) */
        char existing[SRV_ID_LEN + 1];
        struct vl_error err = {0};
        (void)srv_queue_submit_end(h->app->q, r->ticket, existing, NULL, &err);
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
    h->sha = calloc(SRV_SHA_CACHE, sizeof *h->sha);
    h->jc = calloc(SRV_JOB_CACHE, sizeof *h->jc);
    if (h->sha == NULL || h->jc == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    if (srv_fmt(h->jobs_dir, sizeof h->jobs_dir, "%s/jobs", app->cfg->data_dir) != 0 ||
        srv_fmt(h->trash_dir, sizeof h->trash_dir, "%s/trash", app->cfg->data_dir) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "data path too long");
    VL_CHECK(srv_mkdirs(h->jobs_dir, err));
    VL_CHECK(srv_mkdirs(h->trash_dir, err));
    srv_queue_set_listener(app->q, srv_jobs_cache_invalidate, h);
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
        VL_FAIL_GOTO(err, VL_ESPEC, "bad listen address %s", app->cfg->listen);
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
        VL_FAIL_GOTO(err, VL_ESPEC, "listen address must be a numeric IPv4 or IPv6 address: %s", host);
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
        VL_FAIL_GOTO(err, VL_EIO, "cannot listen on %s (address in use or not available)",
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
        for (unsigned i = 0; i < SRV_JOB_CACHE; i++)
            free(h->jc[i].body);
    }
    free(h->jc);
    free(h->sha);
    free(h);
}
