/* SPDX-License-Identifier: MIT */
/* srv_queue.c: SQLite job store with a single group-committing writer thread (see
 * srv_queue.h for the design and every contract). Every statement goes through srv_sql.h;
 * every function returns a vl_status with its trace, and the queue's outcomes (SRV_Q_*) travel
 * apart from it (struct op) until a public function returns one of them. */
#include "srv_queue.h"
#include "srv_log.h"
#include "srv_sql.h"
#include "srv_walbuf.h"

#include <errno.h>
#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BUSY_TIMEOUT_MS 5000
#define MAX_BATCH 512
#define POOL_MAX 64
#define APP_ID 0x56454c4d /* "VELM" */

static const char *state_names[SRV_NSTATES] = {"queued",    "running", "canceling",
                                               "succeeded", "failed",  "canceled"};

const char *srv_state_name(enum srv_state s)
{
    if ((int)s < 0 || s >= SRV_NSTATES)
        return "unknown";
    return state_names[s];
}

int srv_state_from_name(const char *name)
{
    for (int i = 0; name != NULL && i < SRV_NSTATES; i++) {
        if (strcmp(name, state_names[i]) == 0)
            return i;
    }
    return -1;
}

int srv_state_terminal(enum srv_state s)
{
    return s == SRV_SUCCEEDED || s == SRV_FAILED || s == SRV_CANCELED;
}

/* Now in ms since the epoch, in SQL (the same clock as srv_now_ms). */
#define NOW_MS "CAST((julianday('now')-2440587.5)*86400000.0 AS INTEGER)"

/* Migrations: index v-1 brings a database from version v-1 to v. Never edit a released one;
 * append a new one. */
static const char *migrations[] = {
    /* 1: the jobs table. */
    "CREATE TABLE jobs("
    " seq INTEGER PRIMARY KEY,"
    " id TEXT NOT NULL UNIQUE,"
    " name TEXT NOT NULL DEFAULT '',"
    " state TEXT NOT NULL CHECK (state IN"
    "  ('queued','running','canceling','succeeded','failed','canceled')),"
    " spec_json TEXT NOT NULL,"
    " spec_sha256 TEXT NOT NULL,"
    " idem_key TEXT UNIQUE,"
    " attempt INTEGER NOT NULL DEFAULT 1,"
    " max_attempts INTEGER NOT NULL,"
    " worker_pid INTEGER,"
    " worker_start_ticks INTEGER,"
    " cancel_requested INTEGER NOT NULL DEFAULT 0,"
    " progress_fraction REAL, progress_step INTEGER, progress_message TEXT, progress_ms INTEGER,"
    " exit_code INTEGER, exit_signal INTEGER,"
    " failure_kind TEXT CHECK (failure_kind IS NULL OR failure_kind IN"
    "  ('diverged','not_converged','timeout','out_of_memory','crashed','lost','system_error')),"
    " failure_detail TEXT,"
    " summary_json TEXT,"
    " row_version INTEGER NOT NULL DEFAULT 1,"
    " created_ms INTEGER NOT NULL, started_ms INTEGER, finished_ms INTEGER"
    ") STRICT;"
    "CREATE INDEX jobs_state_seq ON jobs(state, seq);",
    /* 2: facts about the database itself (who created it, when). */
    "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL) STRICT;"
    "INSERT INTO meta(key, value) VALUES ('created_by', 'velumd " VL_VERSION "');",
    /* 3: the id of the job in an external scheduler (the Slurm job id of executor = slurm),
     * so that a restarted daemon re-attaches instead of running the job twice. */
    "ALTER TABLE jobs ADD COLUMN backend_job_id TEXT;",
    /* 4: a priority per job; claims take the highest first, FIFO within one priority. Jobs
     * of older databases get priority 0, which keeps their FIFO order. */
    "ALTER TABLE jobs ADD COLUMN priority INTEGER NOT NULL DEFAULT 0"
    " CHECK (priority BETWEEN -1000 AND 1000);"
    "CREATE INDEX jobs_claim ON jobs(state, priority DESC, seq);",
    /* 5: the name of the token that submitted a job (roles and per-token caps). */
    "ALTER TABLE jobs ADD COLUMN token_name TEXT;"
    "CREATE INDEX jobs_token ON jobs(token_name, state) WHERE token_name IS NOT NULL;",
    /* 6: parameter sweeps; a sweep's jobs are ordinary jobs that name it. */
    "CREATE TABLE sweeps("
    " seq INTEGER PRIMARY KEY,"
    " id TEXT NOT NULL UNIQUE,"
    " name TEXT NOT NULL DEFAULT '',"
    " mode TEXT NOT NULL CHECK (mode IN ('product','zip')),"
    " parameters_json TEXT NOT NULL,"
    " n_jobs INTEGER NOT NULL,"
    " priority INTEGER NOT NULL DEFAULT 0,"
    " token_name TEXT,"
    " created_ms INTEGER NOT NULL"
    ") STRICT;"
    "ALTER TABLE jobs ADD COLUMN sweep_id TEXT;"
    "ALTER TABLE jobs ADD COLUMN sweep_index INTEGER;"
    "ALTER TABLE jobs ADD COLUMN sweep_values TEXT;"
    "CREATE INDEX jobs_sweep ON jobs(sweep_id, sweep_index) WHERE sweep_id IS NOT NULL;",
    /* 7: webhooks. A job may name a callback URL; a delivery row is queued by a trigger in
     * the same transaction as the change of state it reports, so no event is lost by a crash
     * and no code path (finish, cancel, sweep cancel, recovery) can forget one. */
    "ALTER TABLE jobs ADD COLUMN callback_url TEXT;"
    "ALTER TABLE jobs ADD COLUMN callback_started INTEGER NOT NULL DEFAULT 0;"
    "CREATE TABLE deliveries("
    " seq INTEGER PRIMARY KEY AUTOINCREMENT,"
    " job_id TEXT NOT NULL,"
    " event TEXT NOT NULL,"
    " url TEXT NOT NULL,"
    " body TEXT NOT NULL,"
    " state TEXT NOT NULL DEFAULT 'pending' CHECK (state IN ('pending','delivered','failed')),"
    " attempts INTEGER NOT NULL DEFAULT 0,"
    " created_ms INTEGER NOT NULL,"
    " next_ms INTEGER NOT NULL,"
    " last_ms INTEGER, last_status INTEGER, last_error TEXT"
    ") STRICT;"
    "CREATE INDEX deliveries_due ON deliveries(next_ms) WHERE state='pending';"
    "CREATE INDEX deliveries_job ON deliveries(job_id);"
    "CREATE TRIGGER jobs_event_finished AFTER UPDATE OF state ON jobs"
    " WHEN NEW.callback_url IS NOT NULL"
    "  AND NEW.state IN ('succeeded','failed','canceled')"
    "  AND OLD.state NOT IN ('succeeded','failed','canceled') BEGIN"
    " INSERT INTO deliveries(job_id, event, url, body, created_ms, next_ms)"
    "  VALUES (NEW.id, 'job.' || NEW.state, NEW.callback_url,"
    "   json_object('event', 'job.' || NEW.state, 'job_id', NEW.id, 'state', NEW.state,"
    "    'attempt', NEW.attempt, 'failure_kind', NEW.failure_kind, 'sweep_id', NEW.sweep_id,"
    "    'time', strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), 'job', '/v1/jobs/' || NEW.id),"
    "   " NOW_MS ", " NOW_MS ");"
    " END;"
    "CREATE TRIGGER jobs_event_started AFTER UPDATE OF state ON jobs"
    " WHEN NEW.callback_url IS NOT NULL AND NEW.callback_started = 1"
    "  AND NEW.state = 'running' AND OLD.state = 'queued' BEGIN"
    " INSERT INTO deliveries(job_id, event, url, body, created_ms, next_ms)"
    "  VALUES (NEW.id, 'job.started', NEW.callback_url,"
    "   json_object('event', 'job.started', 'job_id', NEW.id, 'state', NEW.state,"
    "    'attempt', NEW.attempt, 'failure_kind', NULL, 'sweep_id', NEW.sweep_id,"
    "    'time', strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), 'job', '/v1/jobs/' || NEW.id),"
    "   " NOW_MS ", " NOW_MS ");"
    " END;"
    /* a removed job takes its finished deliveries along; pending ones are still sent */
    "CREATE TRIGGER jobs_removed AFTER DELETE ON jobs BEGIN"
    " DELETE FROM deliveries WHERE job_id = OLD.id AND state <> 'pending';"
    " END;",
};
#define N_MIGRATIONS ((int)(sizeof migrations / sizeof migrations[0]))

int srv_queue_schema_version(void)
{
    return N_MIGRATIONS;
}

const char *srv_queue_migration_sql(int v)
{
    if (v < 1 || v > N_MIGRATIONS)
        return NULL;
    return migrations[v - 1];
}
/* ---- writer operations ---- */

/* An operation for the writer thread. fn returns a vl_status: VL_OK, or a failure (message and
 * trace in err), which rolls the operation back; what it found, when that is not a failure
 * (no such job, the queue is full, a replay...), goes to outcome as an srv_q_result. The two
 * ranges are disjoint, and the public functions return the failure, else the outcome, else
 * VL_OK. */
struct op {
    int (*fn)(struct srv_queue *q, struct op *op);
    void *arg;
    int rc;      /* vl_status of fn, of the commit or of the wait for the write lock */
    int outcome; /* 0 or an srv_q_result */
    struct vl_error err;
    long dq; /* change of the queued count when committed */
    char changed[SRV_ID_LEN + 1]; /* the job this operation may have changed ("" = none) */
    int changed_all;
    int patient; /* 1: retried while another process holds the write lock; 0: SRV_Q_BUSY */
    int done;
    struct op *next;
    /* Asynchronous operations (srv_queue_submit_begin): notify(ctx) runs on the writer thread
     * once done is set; the op is not freed before released is set after it returned. */
    void (*notify)(void *ctx);
    void *ctx;
    int released;
    struct op *anext;
};

_Static_assert((int)SRV_Q_NOTFOUND > (int)VL_EINTERNAL, "queue outcomes must not share a value with a "
                                              "vl_status");

enum wstmt { W_INSERT, W_IDEM, W_IDEM_CLEAR, W_CLAIM, W_WORKER, W_PROGRESS, W_FINISH,
             W_STATE, W_CANCEL_Q, W_CANCEL_R, W_DELETE, W_REQUEUE, W_BACKEND, W_TOKEN_COUNT,
             W_RETRY, W_BEGIN, W_SAVEPOINT, W_ROLLBACK_TO, W_RELEASE, W_COMMIT, W_ROLLBACK,
             W_NSTMT };

struct rconn {
    sqlite3 *db;
    sqlite3_stmt *get, *idem, *counts;
    struct rconn *next;
};

struct srv_queue {
    struct srv_queue_opts o;
    char *path;
    sqlite3 *w;
    sqlite3_stmt *ws[W_NSTMT];
    long n_queued;         /* committed */
    long n_queued_pending; /* inside the current batch */
    pthread_t thread;
    int thread_started;
    pthread_mutex_t mu;
    pthread_cond_t work_cv, done_cv;
    struct op *head, *tail;
    int stop;
    struct rconn *pool;
    int pool_n;
    uint64_t batches, ops, busy;
    void (*listener)(const char *id, void *ctx);
    void *listener_ctx;
};

/* A statement of the writer connection, cached in ws[i]. */
static int wprep(struct srv_queue *q, struct srv_stmt *s, enum wstmt i, const char *sql,
                 const char *what, struct vl_error *err)
{
    return srv_sql_prepare(s, q->w, &q->ws[i], sql, what, err);
}

/* A transaction-control statement of the writer (BEGIN, SAVEPOINT, COMMIT ...), cached in
 * ws[i]: sqlite3_exec would parse its text anew, several times per operation. */
static int wexec(struct srv_queue *q, enum wstmt i, const char *sql, struct vl_error *err)
{
    return srv_sql_exec_cached(q->w, &q->ws[i], sql, err);
}

#define JOB_COLS                                                                             \
    "seq,id,name,state,attempt,max_attempts,created_ms,started_ms,finished_ms,"             \
    "progress_fraction,progress_step,progress_message,progress_ms,%s,spec_sha256,"          \
    "failure_kind,failure_detail,summary_json,row_version,cancel_requested,worker_pid,"      \
    "worker_start_ticks,exit_code,exit_signal,backend_job_id,priority,token_name,sweep_id,"    \
    "sweep_index,sweep_values,callback_url,callback_started"

/* A state column: remembers a failure (through an unknown name) in s. */
static enum srv_state col_state(struct srv_stmt *s, int i)
{
    char name[16];
    srv_sql_need(s, i);
    srv_sql_copy(s, i, name, sizeof name);
    int k = srv_state_from_name(name);
    if (k >= 0)
        return (enum srv_state)k;
    srv_sql_bad(s, i, "not a job state");
    return SRV_FAILED;
}

/* The columns of JOB_COLS after the first 13: the spec, failure, summary and worker. */
static void job_tail_from_row(struct srv_stmt *s, struct srv_job *j)
{
    j->spec_json = srv_sql_dup(s, 13);
    srv_sql_copy(s, 14, j->spec_sha256, sizeof j->spec_sha256);
    j->failure_kind = srv_sql_dup(s, 15);
    j->failure_detail = srv_sql_dup(s, 16);
    j->summary_json = srv_sql_dup(s, 17);
    j->row_version = srv_sql_i64(s, 18);
    j->cancel_requested = srv_sql_int_col(s, 19);
    j->worker_pid = srv_sql_i64(s, 20);
    j->worker_start_ticks = srv_sql_i64(s, 21);
    j->has_exit = !srv_sql_is_null(s, 22) || !srv_sql_is_null(s, 23);
    j->exit_code = srv_sql_int_col(s, 22);
    j->exit_signal = srv_sql_int_col(s, 23);
    j->backend_job_id = srv_sql_dup(s, 24);
    j->priority = srv_sql_int_col(s, 25);
    j->token_name = srv_sql_dup(s, 26);
    j->sweep_id = srv_sql_dup(s, 27);
    j->sweep_index = srv_sql_int_col(s, 28);
    j->sweep_values = srv_sql_dup(s, 29);
    j->callback_url = srv_sql_dup(s, 30);
    j->callback_started = srv_sql_int_col(s, 31);
}

/* Reads a row of JOB_COLS into a new record. */
static int job_from_row(struct srv_stmt *s, struct srv_job **out, struct vl_error *err)
{
    int rc = VL_OK;
    struct srv_job *j = calloc(1, sizeof *j);
    if (j == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "%s: out of memory", s->what);
    j->seq = srv_sql_i64(s, 0);
    srv_sql_need(s, 1);
    srv_sql_copy(s, 1, j->id, sizeof j->id);
    j->name = srv_sql_dup(s, 2);
    j->state = col_state(s, 3);
    j->attempt = srv_sql_int_col(s, 4);
    j->max_attempts = srv_sql_int_col(s, 5);
    j->created_ms = srv_sql_i64(s, 6);
    j->started_ms = srv_sql_i64(s, 7);
    j->finished_ms = srv_sql_i64(s, 8);
    j->has_progress = !srv_sql_is_null(s, 9);
    j->fraction = srv_sql_dbl(s, 9);
    j->step = srv_sql_i64(s, 10);
    j->message = srv_sql_dup(s, 11);
    j->progress_ms = srv_sql_i64(s, 12);
    job_tail_from_row(s, j);
    VL_CHECK(srv_sql_row_ok(s, err));
    *out = j;
    j = NULL;
cleanup:
    srv_job_free(j);
    return rc;
}

void srv_job_free(struct srv_job *j)
{
    if (j == NULL)
        return;
    free(j->name);
    free(j->message);
    free(j->spec_json);
    free(j->failure_kind);
    free(j->failure_detail);
    free(j->backend_job_id);
    free(j->token_name);
    free(j->sweep_id);
    free(j->sweep_values);
    free(j->callback_url);
    free(j->deliveries_json);
    free(j->summary_json);
    free(j);
}

void srv_jobs_free(struct srv_job **jobs, int n)
{
    if (jobs == NULL)
        return;
    for (int i = 0; i < n; i++)
        srv_job_free(jobs[i]);
    free(jobs);
}

/* Runs a statement that yields one integer (a count) into *n. */
static int one_int(sqlite3 *db, sqlite3_stmt **slot, const char *sql, const char *what,
                   const char *text_arg, int64_t *n, struct vl_error *err)
{
    struct srv_stmt s;
    int rc = VL_OK, row = 0;
    VL_CHECK(srv_sql_prepare(&s, db, slot, sql, what, err));
    if (text_arg != NULL)
        srv_sql_text(&s, 1, text_arg);
    VL_CHECK(srv_sql_step(&s, &row, err));
    if (!row)
        VL_FAIL_GOTO(err, VL_EIO, "%s: no row", what);
    srv_sql_need(&s, 0);
    *n = srv_sql_i64(&s, 0);
    VL_CHECK(srv_sql_row_ok(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

static int count_queued(struct srv_queue *q, long *n, struct vl_error *err)
{
    int64_t v = 0;
    int rc = VL_OK;
    VL_CHECK(one_int(q->w, NULL, "SELECT count(*) FROM jobs WHERE state='queued'",
                     "count queued", NULL, &v, err));
    *n = (long)v;
cleanup:
    return rc;
}

/* Logs a failure (not an outcome) of the queue function func with its message and trace: the
 * log line every database error leaves, whoever called. Returns rc. */
static int logged(int rc, const struct vl_error *err, const char *func)
{
    if (rc == VL_OK || rc >= (int)SRV_Q_NOTFOUND)
        return rc;
    char trace[512] = "";
    if (err != NULL)
        vl_error_trace(err, trace, sizeof trace);
    srv_error("db_error", "op=%s msg=\"%s\" trace=\"%s\"", func, err ? err->msg : "", trace);
    return rc;
}

/* One warning per busy timeout that the writer had to wait through. */
static void srv_queue_log_busy(struct srv_queue *q, int kept)
{
    srv_warn("db_busy", "msg=\"another process holds the write lock of %s\" retries=%llu "
             "waiting_operations=%d", q->path, (unsigned long long)q->busy, kept);
}

/* Tells the waiters of asynchronous operations that their results are known (called without
 * q->mu), then lets them free the operations. */
static void notify_async(struct srv_queue *q, struct op *alist)
{
    for (struct op *op = alist; op != NULL; op = op->anext)
        op->notify(op->ctx);
    pthread_mutex_lock(&q->mu);
    for (struct op *op = alist, *nx; op != NULL; op = nx) {
        nx = op->anext;
        op->released = 1;
    }
    pthread_cond_broadcast(&q->done_cv);
    pthread_mutex_unlock(&q->mu);
}

/* Marks op done (q->mu held) and puts an asynchronous one on *alist for notify_async. */
static void op_done(struct op *op, struct op **alist)
{
    if (op->notify != NULL) {
        op->anext = *alist;
        *alist = op;
    }
    op->done = 1;
}

/* Takes up to MAX_BATCH operations off the queue into a list (q->mu held, queue not empty). */
static struct op *take_batch(struct srv_queue *q, int *n)
{
    struct op *batch = q->head, *last = batch;
    *n = 1;
    while (last->next != NULL && *n < MAX_BATCH) {
        last = last->next;
        (*n)++;
    }
    q->head = last->next;
    if (q->head == NULL)
        q->tail = NULL;
    last->next = NULL;
    return batch;
}

/* Another process holds the write lock past the busy timeout (a backup, an sqlite3 shell left
 * in a transaction). A client's request (submit, cancel, delete) is answered now with
 * SRV_Q_BUSY (503, retry later); the supervisor's operations (claim, progress, finish,
 * requeue) are kept and retried, since dropping a finish would leave a finished job running
 * forever. Requests that arrived meanwhile join the batch, so none waits more than one more
 * timeout. Returns the operations kept (*n of them). */
static struct op *answer_busy(struct srv_queue *q, struct op *batch, int *n,
                              const struct vl_error *berr)
{
    struct op *alist = NULL, *keep = NULL, **kt = &keep, *last = batch;
    pthread_mutex_lock(&q->mu);
    q->busy++;
    while (last->next != NULL)
        last = last->next;
    last->next = q->head;
    q->head = q->tail = NULL;
    *n = 0;
    for (struct op *op = batch, *nx; op != NULL; op = nx) {
        nx = op->next;
        op->next = NULL;
        if (op->patient && !q->stop) {
            *kt = op;
            kt = &op->next;
            (*n)++;
            continue;
        }
        op->err = *berr;
        if (op->patient)
            op->rc = VL_EIO;
        else
            op->outcome = SRV_Q_BUSY;
        op_done(op, &alist);
    }
    pthread_cond_broadcast(&q->done_cv);
    pthread_mutex_unlock(&q->mu);
    notify_async(q, alist);
    return keep;
}

/* BEGIN IMMEDIATE for a batch, waiting out another process's write lock (answer_busy). Returns
 * the operations that go on (NULL: none is left) and BEGIN's status in *brc and berr. */
static struct op *begin_batch(struct srv_queue *q, struct op *batch, int *n, int *brc,
                              struct vl_error *berr)
{
    *brc = wexec(q, W_BEGIN, "BEGIN IMMEDIATE", berr);
    while (*brc != VL_OK && (sqlite3_extended_errcode(q->w) & 0xff) == SQLITE_BUSY) {
        batch = answer_busy(q, batch, n, berr);
        if (batch == NULL)
            return NULL;
        srv_queue_log_busy(q, *n);
        *berr = (struct vl_error){0};
        *brc = wexec(q, W_BEGIN, "BEGIN IMMEDIATE", berr);
    }
    return batch;
}

/* Runs each operation of an open transaction in its own savepoint, so that one failing
 * operation does not undo the others. Returns VL_OK, or a failure of a savepoint itself, after
 * which the transaction's content is unknown and the batch must be rolled back. */
static int run_batch(struct srv_queue *q, struct op *batch, struct vl_error *err)
{
    int rc = VL_OK;
    q->n_queued_pending = q->n_queued;
    for (struct op *op = batch; op != NULL; op = op->next) {
        op->dq = 0;
        op->outcome = 0;
        op->rc = wexec(q, W_SAVEPOINT, "SAVEPOINT op", &op->err);
        if (op->rc != VL_OK)
            continue;
        op->rc = op->fn(q, op);
        if (op->rc != VL_OK) {
            op->dq = 0;
            VL_CHECK(wexec(q, W_ROLLBACK_TO, "ROLLBACK TO op", err));
        }
        q->n_queued_pending += op->dq;
        VL_CHECK(wexec(q, W_RELEASE, "RELEASE op", err));
    }
cleanup:
    return rc;
}

/* Calls the listener for what the committed batch changed. */
static void tell_listener(struct srv_queue *q, struct op *batch)
{
    for (struct op *op = batch; op != NULL && q->listener != NULL; op = op->next) {
        if (op->rc != VL_OK)
            continue;
        if (op->changed_all)
            q->listener(NULL, q->listener_ctx);
        else if (op->changed[0] != '\0')
            q->listener(op->changed, q->listener_ctx);
    }
}

/* Commits the batch (after run_batch returned rc); on any failure rolls it back and fails
 * every operation with the error. */
static void commit_batch(struct srv_queue *q, struct op *batch, int rc, struct vl_error *err)
{
    if (rc == VL_OK)
        rc = srv_sql_commit(q->w, &q->ws[W_COMMIT], err);
    if (rc == VL_OK) {
        q->n_queued = q->n_queued_pending;
        /* Committed: tell the cache before any waiter sees its answer. */
        tell_listener(q, batch);
        return;
    }
    struct vl_error e = {0};
    if (!sqlite3_get_autocommit(q->w) && wexec(q, W_ROLLBACK, "ROLLBACK", &e) != VL_OK)
        srv_error("db_error", "op=rollback msg=\"%s\"", e.msg);
    for (struct op *op = batch; op != NULL; op = op->next) {
        if (op->rc == VL_OK) {
            op->rc = rc;
            op->err = *err;
        }
    }
    long nq = 0;
    e = (struct vl_error){0};
    if (count_queued(q, &nq, &e) == VL_OK)
        q->n_queued = nq;
    else
        srv_error("db_error", "op=count_queued msg=\"%s\"", e.msg);
}

/* One group commit: BEGIN, the operations, COMMIT, then every waiter is told (q->mu not held
 * on entry or exit). */
static void write_batch(struct srv_queue *q, struct op *batch, int n)
{
    struct vl_error berr = {0};
    struct op *alist = NULL;
    int brc = VL_OK;
    batch = begin_batch(q, batch, &n, &brc, &berr);
    if (batch == NULL)
        return;
    if (brc == VL_OK) {
        int rc = run_batch(q, batch, &berr);
        commit_batch(q, batch, rc, &berr);
    } else {
        for (struct op *op = batch; op != NULL; op = op->next) {
            op->rc = brc;
            op->err = berr;
        }
    }
    pthread_mutex_lock(&q->mu);
    q->batches++;
    q->ops += (uint64_t)n;
    for (struct op *op = batch; op != NULL; op = op->next)
        op_done(op, &alist);
    pthread_cond_broadcast(&q->done_cv);
    pthread_mutex_unlock(&q->mu);
    if (alist != NULL)
        notify_async(q, alist);
}

static void *writer_main(void *arg)
{
    struct srv_queue *q = arg;
    pthread_mutex_lock(&q->mu);
    for (;;) {
        while (q->head == NULL && !q->stop)
            pthread_cond_wait(&q->work_cv, &q->mu);
        if (q->head == NULL && q->stop)
            break;
        int n = 0;
        struct op *batch = take_batch(q, &n);
        pthread_mutex_unlock(&q->mu);
        write_batch(q, batch, n);
        pthread_mutex_lock(&q->mu);
    }
    pthread_mutex_unlock(&q->mu);
    return NULL;
}

/* Hands op to the writer's next batch (q->mu not held). Fails when the queue is closed. */
static int enqueue(struct srv_queue *q, struct op *op, struct vl_error *err)
{
    pthread_mutex_lock(&q->mu);
    if (q->stop) {
        pthread_mutex_unlock(&q->mu);
        return VL_FAIL(err, VL_EIO, "queue is closed");
    }
    if (q->tail != NULL)
        q->tail->next = op;
    else
        q->head = op;
    q->tail = op;
    pthread_cond_signal(&q->work_cv);
    pthread_mutex_unlock(&q->mu);
    return VL_OK;
}

/* The result of a done operation for its caller (func:line): its failure, with the message
 * and trace copied to err and the caller's frame added, else its outcome, else VL_OK. A busy
 * answer also copies the message. */
static int op_result(const struct op *op, struct vl_error *err, const char *func, int line)
{
    if ((op->rc != VL_OK || op->outcome == SRV_Q_BUSY) && err != NULL && err->code == VL_OK)
        *err = op->err;
    if (op->rc != VL_OK)
        return logged(vl_error_frame(err, op->rc, func, line), err, func);
    return op->outcome;
}

/* Runs fn(arg) in the writer's next batch and waits for its commit. A patient operation is
 * retried while another process holds the database's write lock; an impatient one (a client's
 * request) gets SRV_Q_BUSY after one busy timeout. */
static int run_op_at(struct srv_queue *q, int (*fn)(struct srv_queue *, struct op *), void *arg,
                     int patient, struct vl_error *err, const char *func, int line)
{
    struct op op;
    memset(&op, 0, sizeof op);
    op.fn = fn;
    op.arg = arg;
    op.patient = patient;
    int rc = enqueue(q, &op, err);
    if (rc != VL_OK)
        return logged(vl_error_frame(err, rc, func, line), err, func);
    pthread_mutex_lock(&q->mu);
    while (!op.done)
        pthread_cond_wait(&q->done_cv, &q->mu);
    pthread_mutex_unlock(&q->mu);
    return op_result(&op, err, func, line);
}

/* The supervisor's operations wait out a locked database; a client's get SRV_Q_BUSY. */
#define RUN_OP(q, fn, arg, err) run_op_at((q), (fn), (arg), 1, (err), __func__, __LINE__)
#define RUN_OP_CLIENT(q, fn, arg, err) run_op_at((q), (fn), (arg), 0, (err), __func__, __LINE__)

/* ---- open, migrate, close ---- */

static int conn_open(const char *path, int readonly, sqlite3 **out, struct vl_error *err)
{
    int rc = VL_OK;
    sqlite3 *db = NULL;
    int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX;
    if (!readonly)
        flags |= SQLITE_OPEN_CREATE;
    /* the writer's WAL frames go out in one write per commit (srv_walbuf.h) */
    if (sqlite3_open_v2(path, &db, flags, readonly ? NULL : srv_walbuf_vfs()) != SQLITE_OK)
        VL_FAIL_GOTO(err, VL_EIO, "cannot open %s: %s", path,
                     db ? sqlite3_errmsg(db) : "out of memory");
    if (sqlite3_busy_timeout(db, BUSY_TIMEOUT_MS) != SQLITE_OK ||
        sqlite3_extended_result_codes(db, 1) != SQLITE_OK)
        VL_FAIL_GOTO(err, VL_EIO, "cannot set up %s: %s", path, sqlite3_errmsg(db));
    VL_CHECK(srv_sql_exec(db, "PRAGMA foreign_keys=ON", err));
    if (readonly)
        VL_CHECK(srv_sql_exec(db, "PRAGMA query_only=ON", err));
    *out = db;
    db = NULL;
cleanup:
    sqlite3_close(db);
    return rc;
}

/* The database's schema version (PRAGMA user_version). */
static int user_version(sqlite3 *db, int *v, struct vl_error *err)
{
    int64_t x = 0;
    int rc = VL_OK;
    VL_CHECK(one_int(db, NULL, "PRAGMA user_version", "user_version", NULL, &x, err));
    *v = (int)x;
cleanup:
    return rc;
}

static int migrate(sqlite3 *db, struct vl_error *err)
{
    int rc = VL_OK, v = 0;
    VL_CHECK(srv_sql_exec(db, "BEGIN IMMEDIATE", err));
    VL_CHECK(user_version(db, &v, err));
    if (v > N_MIGRATIONS)
        VL_FAIL_GOTO(err, VL_EIO,
                     "database schema version %d is newer than this velumd (%d): refusing to "
                     "open it",
                     v, N_MIGRATIONS);
    for (int i = v; i < N_MIGRATIONS; i++)
        VL_CHECK(srv_sql_exec(db, migrations[i], err));
    if (v < N_MIGRATIONS) {
        char sql[64];
        snprintf(sql, sizeof sql, "PRAGMA user_version=%d", N_MIGRATIONS);
        VL_CHECK(srv_sql_exec(db, sql, err));
    }
    VL_CHECK(srv_sql_commit(db, NULL, err));
cleanup:
    if (rc != VL_OK && !sqlite3_get_autocommit(db))
        srv_sql_exec(db, "ROLLBACK", NULL); /* the first failure is what err reports */
    return rc;
}

int srv_queue_open(const struct srv_queue_opts *o, struct srv_queue **out, struct vl_error *err)
{
    int rc = VL_OK;
    *out = NULL;
    struct srv_queue *q = calloc(1, sizeof *q);
    if (q == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    q->o = *o;
    q->path = strdup(o->db_path);
    pthread_mutex_init(&q->mu, NULL);
    pthread_cond_init(&q->work_cv, NULL);
    pthread_cond_init(&q->done_cv, NULL);
    if (q->path == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    VL_CHECK(conn_open(q->path, 0, &q->w, err));
    /* journal_mode=WAL persists in the file; synchronous=FULL makes every COMMIT durable. */
    VL_CHECK(srv_sql_exec(q->w, "PRAGMA journal_mode=WAL", err));
    VL_CHECK(srv_sql_exec(q->w, "PRAGMA synchronous=FULL", err));
    {
        char sql[64];
        snprintf(sql, sizeof sql, "PRAGMA application_id=%d", APP_ID);
        VL_CHECK(srv_sql_exec(q->w, sql, err));
    }
    VL_CHECK(migrate(q->w, err));
    VL_CHECK(count_queued(q, &q->n_queued, err));
    if (pthread_create(&q->thread, NULL, writer_main, q) != 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot start the database writer thread");
    q->thread_started = 1;
    *out = q;
    return VL_OK;
cleanup:
    srv_queue_close(q);
    return logged(rc, err, __func__);
}

static void rconn_free(struct rconn *r)
{
    sqlite3_finalize(r->get);
    sqlite3_finalize(r->idem);
    sqlite3_finalize(r->counts);
    sqlite3_close(r->db);
    free(r);
}

void srv_queue_close(struct srv_queue *q)
{
    if (q == NULL)
        return;
    if (q->thread_started) {
        pthread_mutex_lock(&q->mu);
        q->stop = 1;
        pthread_cond_broadcast(&q->work_cv);
        pthread_mutex_unlock(&q->mu);
        pthread_join(q->thread, NULL);
    }
    for (int i = 0; i < W_NSTMT; i++)
        sqlite3_finalize(q->ws[i]);
    while (q->pool != NULL) {
        struct rconn *r = q->pool;
        q->pool = r->next;
        rconn_free(r);
    }
    if (q->w != NULL) {
        /* A clean checkpoint keeps the WAL small between runs; a failed one only leaves the
         * WAL for the next open to replay. */
        struct vl_error e = {0};
        if (srv_sql_exec(q->w, "PRAGMA wal_checkpoint(TRUNCATE)", &e) != VL_OK)
            srv_warn("db_checkpoint", "msg=\"%s\"", e.msg);
        sqlite3_close(q->w);
    }
    pthread_cond_destroy(&q->work_cv);
    pthread_cond_destroy(&q->done_cv);
    pthread_mutex_destroy(&q->mu);
    free(q->path);
    free(q);
}

/* ---- read connections ---- */

static int rget(struct srv_queue *q, struct rconn **out, struct vl_error *err)
{
    int rc = VL_OK;
    pthread_mutex_lock(&q->mu);
    struct rconn *r = q->pool;
    if (r != NULL) {
        q->pool = r->next;
        q->pool_n--;
    }
    pthread_mutex_unlock(&q->mu);
    if (r == NULL) {
        r = calloc(1, sizeof *r);
        if (r == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
        VL_CHECK(conn_open(q->path, 1, &r->db, err));
    }
    *out = r;
    r = NULL;
cleanup:
    free(r);
    return rc;
}

static void rput(struct srv_queue *q, struct rconn *r)
{
    if (r == NULL)
        return;
    pthread_mutex_lock(&q->mu);
    if (q->pool_n < POOL_MAX) {
        r->next = q->pool;
        q->pool = r;
        q->pool_n++;
        r = NULL;
    }
    pthread_mutex_unlock(&q->mu);
    if (r != NULL)
        rconn_free(r);
}

/* The delivery log of j as a JSON array (j->deliveries_json), built by SQLite's JSON1. */
static int deliveries_of(sqlite3 *db, struct srv_job *j, struct vl_error *err)
{
    struct srv_stmt s;
    int rc = VL_OK, row = 0;
#define MS_TIME(c) "CASE WHEN " c " IS NULL THEN NULL ELSE " \
                   "strftime('%Y-%m-%dT%H:%M:%fZ', " c " / 1000.0, 'unixepoch') END"
    VL_CHECK(srv_sql_prepare(&s, db, NULL,
                             "SELECT json_group_array(json_object('id', seq, 'event', event, "
                             "'state', state, 'attempts', attempts, 'created_at', "
                             MS_TIME("created_ms") ", 'last_attempt_at', " MS_TIME("last_ms")
                             ", 'next_attempt_at', CASE WHEN state = 'pending' THEN "
                             MS_TIME("next_ms") " ELSE NULL END, 'last_status', last_status, "
                             "'last_error', last_error)) FROM (SELECT * FROM deliveries "
                             "WHERE job_id = ?1 ORDER BY seq)",
                             "deliveries", err));
#undef MS_TIME
    srv_sql_text(&s, 1, j->id);
    VL_CHECK(srv_sql_step(&s, &row, err));
    if (!row)
        VL_FAIL_GOTO(err, VL_EIO, "deliveries: no row");
    srv_sql_need(&s, 0);
    j->deliveries_json = srv_sql_dup(&s, 0);
    VL_CHECK(srv_sql_row_ok(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

int srv_queue_get(struct srv_queue *q, const char *id, struct srv_job **out,
                  struct vl_error *err)
{
    int rc = VL_OK, row = 0;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    struct srv_job *j = NULL;
    *out = NULL;
    char sql[1024];
    snprintf(sql, sizeof sql, "SELECT " JOB_COLS " FROM jobs WHERE id=?1", "spec_json");
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, &r->get, sql, "get job", err));
    srv_sql_text(&s, 1, id);
    VL_CHECK(srv_sql_step(&s, &row, err));
    if (!row) {
        rc = SRV_Q_NOTFOUND;
        goto cleanup;
    }
    VL_CHECK(job_from_row(&s, &j, err));
    if (j->callback_url != NULL)
        VL_CHECK(deliveries_of(r->db, j, err));
    *out = j;
    j = NULL;
cleanup:
    srv_job_free(j);
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

int srv_queue_idem_lookup(struct srv_queue *q, const char *key, char id[SRV_ID_LEN + 1],
                          char sha[65], struct vl_error *err)
{
    int rc = VL_OK, row = 0;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, &r->idem,
                             "SELECT id, spec_sha256 FROM jobs WHERE idem_key=?1 AND "
                             "created_ms>=?2",
                             "idempotency look-up", err));
    srv_sql_text(&s, 1, key);
    srv_sql_int(&s, 2, srv_now_ms() - (int64_t)q->o.idem_ttl * 1000);
    VL_CHECK(srv_sql_step(&s, &row, err));
    if (!row) {
        rc = SRV_Q_NOTFOUND;
        goto cleanup;
    }
    srv_sql_need(&s, 0);
    srv_sql_need(&s, 1);
    srv_sql_copy(&s, 0, id, SRV_ID_LEN + 1);
    srv_sql_copy(&s, 1, sha, 65);
    VL_CHECK(srv_sql_row_ok(&s, err));
cleanup:
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

int srv_queue_list(struct srv_queue *q, int64_t before, unsigned mask, int limit,
                   struct srv_job ***out, int *n, int *more, struct vl_error *err)
{
    return srv_queue_list_sweep(q, NULL, before, mask, limit, out, n, more, err);
}

/* The WHERE clause after "seq<?1" of a listing: the state mask and the sweep (?3). */
static void list_where(unsigned mask, int sweep, char *where, size_t cap)
{
    size_t wl = 0;
    where[0] = '\0';
    if (mask != 0) {
        wl += (size_t)snprintf(where + wl, cap - wl, " AND state IN (");
        int first = 1;
        for (int i = 0; i < SRV_NSTATES; i++) {
            if (!(mask & (1u << i)))
                continue;
            wl += (size_t)snprintf(where + wl, cap - wl, "%s'%s'", first ? "" : ",",
                                   state_names[i]);
            first = 0;
        }
        wl += (size_t)snprintf(where + wl, cap - wl, ")");
    }
    if (sweep)
        snprintf(where + wl, cap - wl, " AND sweep_id=?3");
}

/* Reads the rows of a prepared job listing into a growing array: at most max rows (*more set
 * when another follows; max < 0: no limit). */
static int read_jobs(struct srv_stmt *s, int max, struct srv_job ***out, int *n, int *more,
                     struct vl_error *err)
{
    int rc = VL_OK, row = 1, cnt = 0, cap = 0;
    struct srv_job **jobs = NULL;
    for (;;) {
        VL_CHECK(srv_sql_step(s, &row, err));
        if (!row)
            break;
        if (cnt == max) {
            *more = 1;
            break;
        }
        if (cnt == cap) {
            int nc = cap ? cap * 2 : 64;
            struct srv_job **nj = realloc(jobs, (size_t)nc * sizeof *nj);
            if (nj == NULL)
                VL_FAIL_GOTO(err, VL_ENOMEM, "%s: out of memory", s->what);
            jobs = nj;
            cap = nc;
        }
        VL_CHECK(job_from_row(s, &jobs[cnt], err));
        cnt++;
    }
    *out = jobs;
    *n = cnt;
    jobs = NULL;
cleanup:
    srv_jobs_free(jobs, cnt);
    return rc;
}

int srv_queue_list_sweep(struct srv_queue *q, const char *sweep, int64_t before, unsigned mask,
                         int limit, struct srv_job ***out, int *n, int *more,
                         struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    *out = NULL;
    *n = 0;
    *more = 0;
    char where[256], cols[1024], sql[2048];
    list_where(mask, sweep != NULL, where, sizeof where);
    snprintf(cols, sizeof cols, JOB_COLS, "NULL");
    snprintf(sql, sizeof sql, "SELECT %s FROM jobs WHERE seq<?1%s ORDER BY seq DESC LIMIT ?2",
             cols, where);
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, NULL, sql, "list", err));
    srv_sql_int(&s, 1, before > 0 ? before : INT64_MAX);
    srv_sql_int(&s, 2, (int64_t)limit + 1);
    if (sweep != NULL)
        srv_sql_text(&s, 3, sweep);
    VL_CHECK(read_jobs(&s, limit, out, n, more, err));
cleanup:
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

/* Reads rows of (state, count) into counts. */
static int read_counts(struct srv_stmt *s, long counts[SRV_NSTATES], struct vl_error *err)
{
    int rc = VL_OK, row = 1;
    for (;;) {
        VL_CHECK(srv_sql_step(s, &row, err));
        if (!row)
            break;
        enum srv_state k = col_state(s, 0);
        long c = (long)srv_sql_i64(s, 1);
        VL_CHECK(srv_sql_row_ok(s, err));
        counts[k] = c;
    }
cleanup:
    return rc;
}

int srv_queue_counts(struct srv_queue *q, long counts[SRV_NSTATES], struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    for (int i = 0; i < SRV_NSTATES; i++)
        counts[i] = 0;
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, &r->counts,
                             "SELECT state, count(*) FROM jobs GROUP BY state", "counts", err));
    VL_CHECK(read_counts(&s, counts, err));
cleanup:
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

/* ---- write operations (run on the writer thread) ---- */

struct submit_arg {
    const struct srv_submit *s;
    char *existing;
    int64_t created_ms; /* set by op_submit when it inserts */
};

/* Jobs of a token queued now, inside the writer's transaction (so earlier operations of the
 * same batch count). */
static int token_queued(struct srv_queue *q, const char *token, int64_t *n, struct vl_error *err)
{
    int rc = VL_OK;
    VL_CHECK(one_int(q->w, &q->ws[W_TOKEN_COUNT],
                     "SELECT count(*) FROM jobs WHERE token_name=?1 AND state='queued'",
                     "token count", token, n, err));
cleanup:
    return rc;
}

/* The job that holds the submission's idempotency key: SRV_Q_REPLAY or SRV_Q_CONFLICT in
 * op->outcome (a->existing set) while the key is live; an expired key is taken off its job. */
static int idem_check(struct srv_queue *q, struct op *op, int64_t now)
{
    struct submit_arg *a = op->arg;
    struct vl_error *err = &op->err;
    struct srv_stmt s = {0};
    int rc = VL_OK, row = 0;
    VL_CHECK(wprep(q, &s, W_IDEM, "SELECT seq, id, spec_sha256, created_ms FROM jobs "
                                  "WHERE idem_key=?1", "idempotency", err));
    srv_sql_text(&s, 1, a->s->idem_key);
    VL_CHECK(srv_sql_step(&s, &row, err));
    if (!row)
        goto cleanup;
    char sha[65];
    int64_t seq = srv_sql_i64(&s, 0);
    int64_t created = srv_sql_i64(&s, 3);
    srv_sql_need(&s, 1);
    srv_sql_need(&s, 2);
    srv_sql_copy(&s, 1, a->existing, SRV_ID_LEN + 1);
    srv_sql_copy(&s, 2, sha, sizeof sha);
    VL_CHECK(srv_sql_row_ok(&s, err));
    srv_sql_close(&s);
    if (created >= now - (int64_t)q->o.idem_ttl * 1000) {
        op->outcome = strcmp(sha, a->s->spec_sha256) == 0 ? SRV_Q_REPLAY : SRV_Q_CONFLICT;
        goto cleanup;
    }
    a->existing[0] = '\0';
    /* The key expired: forget it on the old job and accept the new one. */
    VL_CHECK(wprep(q, &s, W_IDEM_CLEAR, "UPDATE jobs SET idem_key=NULL WHERE seq=?1",
                   "idempotency", err));
    srv_sql_int(&s, 1, seq);
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

static int insert_job(struct srv_queue *q, const struct srv_submit *j, int64_t now,
                      struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK;
    VL_CHECK(wprep(q, &s, W_INSERT,
                   "INSERT INTO jobs(id, name, state, spec_json, spec_sha256, idem_key, attempt, "
                   "max_attempts, created_ms, priority, token_name, callback_url, "
                   "callback_started) VALUES (?1, ?2, 'queued', ?3, ?4, ?5, 1, ?6, ?7, ?8, ?9, "
                   "?10, ?11)",
                   "insert", err));
    srv_sql_text(&s, 1, j->id);
    srv_sql_text(&s, 2, j->name ? j->name : "");
    srv_sql_textn(&s, 3, j->spec_json, j->spec_len);
    srv_sql_text(&s, 4, j->spec_sha256);
    srv_sql_text(&s, 5, j->idem_key);
    srv_sql_int(&s, 6, q->o.max_attempts);
    srv_sql_int(&s, 7, now);
    srv_sql_int(&s, 8, j->priority);
    srv_sql_text(&s, 9, j->token_name);
    srv_sql_text(&s, 10, j->callback_url);
    srv_sql_int(&s, 11, j->callback_started);
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

static int op_submit(struct srv_queue *q, struct op *op)
{
    struct submit_arg *a = op->arg;
    const struct srv_submit *s = a->s;
    int rc = VL_OK;
    struct vl_error *err = &op->err;
    int64_t now = srv_now_ms();
    if (s->idem_key != NULL) {
        VL_CHECK(idem_check(q, op, now));
        if (op->outcome != 0)
            goto cleanup;
    }
    if (q->n_queued_pending >= q->o.max_queued) {
        op->outcome = SRV_Q_FULL;
        goto cleanup;
    }
    if (s->token_name != NULL && s->token_cap > 0) {
        int64_t mine = 0;
        VL_CHECK(token_queued(q, s->token_name, &mine, err));
        if (mine >= s->token_cap) {
            op->outcome = SRV_Q_TOKEN_FULL;
            goto cleanup;
        }
    }
    VL_CHECK(insert_job(q, s, now, err));
    a->created_ms = now;
    op->dq = 1;
cleanup:
    return rc;
}

int srv_queue_submit(struct srv_queue *q, const struct srv_submit *s,
                     char existing_id[SRV_ID_LEN + 1], struct vl_error *err)
{
    struct submit_arg a = {s, existing_id, 0};
    existing_id[0] = '\0';
    return RUN_OP_CLIENT(q, op_submit, &a, err);
}

struct srv_queue_ticket {
    struct op op;
    struct srv_submit s;
    struct submit_arg a;
    char existing[SRV_ID_LEN + 1];
};

struct srv_queue_ticket *srv_queue_submit_begin(struct srv_queue *q, const struct srv_submit *s,
                                                void (*notify)(void *ctx), void *ctx,
                                                struct vl_error *err)
{
    struct srv_queue_ticket *t = calloc(1, sizeof *t);
    if (t == NULL) {
        VL_FAIL(err, VL_ENOMEM, "out of memory");
        return NULL;
    }
    t->s = *s;
    t->a.s = &t->s;
    t->a.existing = t->existing;
    t->op.fn = op_submit;
    t->op.arg = &t->a;
    t->op.patient = 0;
    t->op.notify = notify;
    t->op.ctx = ctx;
    if (enqueue(q, &t->op, err) != VL_OK) {
        free(t);
        return NULL;
    }
    return t;
}

int srv_queue_submit_end(struct srv_queue *q, struct srv_queue_ticket *t,
                         char existing_id[SRV_ID_LEN + 1], struct srv_submitted *out,
                         struct vl_error *err)
{
    pthread_mutex_lock(&q->mu);
    while (!t->op.done || !t->op.released)
        pthread_cond_wait(&q->done_cv, &q->mu);
    pthread_mutex_unlock(&q->mu);
    int rc = op_result(&t->op, err, __func__, __LINE__);
    snprintf(existing_id, SRV_ID_LEN + 1, "%s", t->existing);
    if (rc == VL_OK && out != NULL) {
        /* the columns insert_job set besides the submission's own (row_version: its default) */
        out->s = t->s;
        out->created_ms = t->a.created_ms;
        out->max_attempts = q->o.max_attempts;
        out->row_version = 1;
    }
    free(t);
    return rc;
}

/* Reads the state of a job by id into *state; *found = 0 when there is none. */
static int wstate(struct srv_queue *q, const char *id, enum srv_state *state, int *found,
                  struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK;
    VL_CHECK(wprep(q, &s, W_STATE, "SELECT state FROM jobs WHERE id=?1", "state", err));
    srv_sql_text(&s, 1, id);
    VL_CHECK(srv_sql_step(&s, found, err));
    if (*found) {
        *state = col_state(&s, 0);
        VL_CHECK(srv_sql_row_ok(&s, err));
    }
cleanup:
    srv_sql_close(&s);
    return rc;
}

/* Runs a statement that yields no row, keyed by text as ?1 and, when ms >= 0, with ms as ?2:
 * cached in *slot, or prepared for this one use when slot is NULL. */
static int run_keyed(sqlite3 *db, sqlite3_stmt **slot, const char *sql, const char *what,
                     const char *text, int64_t ms, struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK;
    VL_CHECK(srv_sql_prepare(&s, db, slot, sql, what, err));
    srv_sql_text(&s, 1, text);
    if (ms >= 0)
        srv_sql_int(&s, 2, ms);
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

/* Runs the writer's cached statement i (sql) with the job id as ?1 and, when ms >= 0, ms as ?2. */
static int update_id(struct srv_queue *q, enum wstmt i, const char *sql, const char *what,
                     const char *id, int64_t ms, struct vl_error *err)
{
    return run_keyed(q->w, &q->ws[i], sql, what, id, ms, err);
}

static int op_cancel(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    struct vl_error *err = &op->err;
    enum srv_state st = SRV_QUEUED;
    int rc = VL_OK, found = 0;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    VL_CHECK(wstate(q, id, &st, &found, err));
    if (!found)
        op->outcome = SRV_Q_NOTFOUND;
    else if (srv_state_terminal(st))
        op->outcome = SRV_Q_STATE;
    else if (st == SRV_CANCELING)
        op->outcome = SRV_Q_CANCELING;
    if (op->outcome != 0)
        goto cleanup;
    if (st == SRV_QUEUED) {
        VL_CHECK(update_id(q, W_CANCEL_Q,
                           "UPDATE jobs SET state='canceled', finished_ms=?2, cancel_requested=1, "
                           "row_version=row_version+1 WHERE id=?1",
                           "cancel", id, srv_now_ms(), err));
        op->dq = -1;
        op->outcome = SRV_Q_CANCELED;
        goto cleanup;
    }
    VL_CHECK(update_id(q, W_CANCEL_R,
                       "UPDATE jobs SET state='canceling', cancel_requested=1, "
                       "row_version=row_version+1 WHERE id=?1",
                       "cancel", id, -1, err));
    op->outcome = SRV_Q_CANCELING;
cleanup:
    return rc;
}

int srv_queue_cancel(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return RUN_OP_CLIENT(q, op_cancel, (void *)id, err);
}

static int op_delete(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    struct vl_error *err = &op->err;
    enum srv_state st = SRV_QUEUED;
    int rc = VL_OK, found = 0;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    VL_CHECK(wstate(q, id, &st, &found, err));
    if (!found)
        op->outcome = SRV_Q_NOTFOUND;
    else if (!srv_state_terminal(st))
        op->outcome = SRV_Q_STATE;
    else
        VL_CHECK(update_id(q, W_DELETE, "DELETE FROM jobs WHERE id=?1", "delete", id, -1, err));
cleanup:
    return rc;
}

int srv_queue_delete(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return RUN_OP_CLIENT(q, op_delete, (void *)id, err);
}

static int op_claim(struct srv_queue *q, struct op *op)
{
    struct srv_job **out = op->arg;
    struct vl_error *err = &op->err;
    struct srv_stmt s = {0};
    int rc = VL_OK, row = 0;
    char sql[2048], cols[900];
    snprintf(cols, sizeof cols, JOB_COLS, "spec_json");
    snprintf(sql, sizeof sql,
             "UPDATE jobs SET state='running', started_ms=?1, finished_ms=NULL, "
             "progress_fraction=0, progress_step=0, progress_message='started', "
             "progress_ms=?1, worker_pid=NULL, worker_start_ticks=NULL, exit_code=NULL, "
             "exit_signal=NULL, backend_job_id=NULL, row_version=row_version+1 "
             "WHERE seq=(SELECT seq FROM jobs WHERE state='queued' "
             "ORDER BY priority DESC, seq LIMIT 1) "
             "RETURNING %s",
             cols);
    VL_CHECK(wprep(q, &s, W_CLAIM, sql, "claim", err));
    srv_sql_int(&s, 1, srv_now_ms());
    VL_CHECK(srv_sql_step(&s, &row, err));
    if (!row) {
        op->outcome = SRV_Q_NOTFOUND;
        goto cleanup;
    }
    VL_CHECK(job_from_row(&s, out, err));
    /* Step to completion so the UPDATE is finished before RELEASE. */
    VL_CHECK(srv_sql_run(&s, err));
    snprintf(op->changed, sizeof op->changed, "%s", (*out)->id);
    op->dq = -1;
cleanup:
    srv_sql_close(&s);
    return rc;
}

int srv_queue_claim(struct srv_queue *q, struct srv_job **out, struct vl_error *err)
{
    *out = NULL;
    int rc = RUN_OP(q, op_claim, out, err);
    if (rc != VL_OK) {
        srv_job_free(*out);
        *out = NULL;
    }
    return rc;
}

struct worker_arg {
    const char *id;
    int64_t pid, ticks;
};

static int op_worker(struct srv_queue *q, struct op *op)
{
    struct worker_arg *a = op->arg;
    struct vl_error *err = &op->err;
    struct srv_stmt s = {0};
    int rc = VL_OK;
    VL_CHECK(wprep(q, &s, W_WORKER,
                   "UPDATE jobs SET worker_pid=?2, worker_start_ticks=?3 WHERE id=?1", "worker",
                   err));
    srv_sql_text(&s, 1, a->id);
    srv_sql_int(&s, 2, a->pid);
    srv_sql_int(&s, 3, a->ticks);
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

int srv_queue_set_worker(struct srv_queue *q, const char *id, int64_t pid, int64_t start_ticks,
                         struct vl_error *err)
{
    struct worker_arg a = {id, pid, start_ticks};
    return RUN_OP(q, op_worker, &a, err);
}

struct progress_arg {
    const char *id;
    double fraction;
    int64_t step;
    const char *message;
};

static int op_progress(struct srv_queue *q, struct op *op)
{
    struct progress_arg *a = op->arg;
    struct vl_error *err = &op->err;
    struct srv_stmt s = {0};
    int rc = VL_OK;
    snprintf(op->changed, sizeof op->changed, "%s", a->id);
    VL_CHECK(wprep(q, &s, W_PROGRESS,
                   "UPDATE jobs SET progress_fraction=?2, progress_step=?3, "
                   "progress_message=?4, progress_ms=?5, row_version=row_version+1 "
                   "WHERE id=?1 AND state IN ('running','canceling')",
                   "progress", err));
    srv_sql_text(&s, 1, a->id);
    srv_sql_double(&s, 2, a->fraction);
    srv_sql_int(&s, 3, a->step);
    srv_sql_text(&s, 4, a->message);
    srv_sql_int(&s, 5, srv_now_ms());
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

int srv_queue_progress(struct srv_queue *q, const char *id, double fraction, int64_t step,
                       const char *message, struct vl_error *err)
{
    struct progress_arg a = {id, fraction, step, message};
    return RUN_OP(q, op_progress, &a, err);
}

struct finish_arg {
    const char *id;
    const struct srv_finish *f;
};

static int op_finish(struct srv_queue *q, struct op *op)
{
    struct finish_arg *a = op->arg;
    const struct srv_finish *f = a->f;
    struct vl_error *err = &op->err;
    struct srv_stmt s = {0};
    int rc = VL_OK;
    snprintf(op->changed, sizeof op->changed, "%s", a->id);
    VL_CHECK(wprep(q, &s, W_FINISH,
                   "UPDATE jobs SET state=?2, failure_kind=?3, failure_detail=?4, "
                   "summary_json=?5, exit_code=?6, exit_signal=?7, finished_ms=?8, "
                   "worker_pid=NULL, worker_start_ticks=NULL, row_version=row_version+1, "
                   "progress_fraction=CASE WHEN ?2='succeeded' THEN 1.0 "
                   "ELSE progress_fraction END, progress_ms=?8, "
                   "progress_message=CASE WHEN ?2='succeeded' THEN 'finished' "
                   "ELSE progress_message END "
                   "WHERE id=?1 AND state IN ('running','canceling')",
                   "finish", err));
    srv_sql_text(&s, 1, a->id);
    srv_sql_text(&s, 2, srv_state_name(f->state));
    srv_sql_text(&s, 3, f->failure_kind);
    srv_sql_text(&s, 4, f->failure_detail);
    srv_sql_text(&s, 5, f->summary_json);
    if (f->has_exit) {
        srv_sql_int(&s, 6, f->exit_code);
        srv_sql_int(&s, 7, f->exit_signal);
    }
    srv_sql_int(&s, 8, srv_now_ms());
    VL_CHECK(srv_sql_run(&s, err));
    if (sqlite3_changes(q->w) == 0)
        op->outcome = SRV_Q_STATE;
cleanup:
    srv_sql_close(&s);
    return rc;
}

int srv_queue_finish(struct srv_queue *q, const char *id, const struct srv_finish *f,
                     struct vl_error *err)
{
    struct finish_arg a = {id, f};
    return RUN_OP(q, op_finish, &a, err);
}

static int op_requeue(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    struct vl_error *err = &op->err;
    enum srv_state st = SRV_QUEUED;
    int rc = VL_OK, found = 0;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    VL_CHECK(wstate(q, id, &st, &found, err));
    if (!found) {
        op->outcome = SRV_Q_NOTFOUND;
        goto cleanup;
    }
    if (st != SRV_RUNNING && st != SRV_CANCELING) {
        op->outcome = SRV_Q_STATE;
        goto cleanup;
    }
    VL_CHECK(update_id(q, W_REQUEUE,
                       "UPDATE jobs SET state=CASE WHEN state='canceling' THEN 'canceled' "
                       "ELSE 'queued' END, "
                       "started_ms=CASE WHEN state='canceling' THEN started_ms ELSE NULL END, "
                       "finished_ms=CASE WHEN state='canceling' THEN ?2 ELSE NULL END, "
                       "worker_pid=NULL, worker_start_ticks=NULL, backend_job_id=NULL, "
                       "progress_fraction=NULL, "
                       "progress_step=NULL, progress_message=NULL, progress_ms=NULL, "
                       "row_version=row_version+1 WHERE id=?1",
                       "requeue", id, srv_now_ms(), err));
    if (st == SRV_RUNNING)
        op->dq = 1;
cleanup:
    return rc;
}

int srv_queue_requeue(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return RUN_OP(q, op_requeue, (void *)id, err);
}

struct recover_arg {
    void (*stray)(int64_t, int64_t, void *);
    void *ctx;
    int keep_backend;
    int requeued, lost, canceled, attached;
};

/* Scans the jobs a dead daemon left running or canceling: counts what recovery does to them
 * into a and calls the stray callback for each recorded worker. Any error of the scan fails
 * the recovery (nothing is updated with partial counts). */
static int recover_scan(struct srv_queue *q, struct recover_arg *a, struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK, row = 1;
    struct recover_arg n = *a;
    VL_CHECK(srv_sql_prepare(&s, q->w, NULL,
                             "SELECT state, attempt, max_attempts, worker_pid, "
                             "worker_start_ticks, backend_job_id FROM jobs "
                             "WHERE state IN ('running','canceling')",
                             "recovery scan", err));
    for (;;) {
        VL_CHECK(srv_sql_step(&s, &row, err));
        if (!row)
            break;
        enum srv_state st = col_state(&s, 0);
        int attempt = srv_sql_int_col(&s, 1), max = srv_sql_int_col(&s, 2);
        int64_t pid = srv_sql_i64(&s, 3), ticks = srv_sql_i64(&s, 4);
        int held = !srv_sql_is_null(&s, 5);
        VL_CHECK(srv_sql_row_ok(&s, err));
        if (a->keep_backend && held) {
            n.attached++;
            continue;
        }
        if (pid > 0 && a->stray != NULL)
            a->stray(pid, ticks, a->ctx);
        if (st == SRV_CANCELING)
            n.canceled++;
        else if (attempt < max)
            n.requeued++;
        else
            n.lost++;
    }
    *a = n;
cleanup:
    srv_sql_close(&s);
    return rc;
}

static int op_recover(struct srv_queue *q, struct op *op)
{
    struct recover_arg *a = op->arg;
    struct vl_error *err = &op->err;
    int rc = VL_OK;
    op->changed_all = 1;
    VL_CHECK(recover_scan(q, a, err));
    /* With keep_backend, a job an external scheduler holds (backend_job_id set) is left as it
     * is: the executor re-attaches to it. */
    const char *which = a->keep_backend
                            ? "state IN ('running','canceling') AND backend_job_id IS NULL"
                            : "state IN ('running','canceling')";
    char sql[2048];
    snprintf(sql, sizeof sql,
             "UPDATE jobs SET "
             " state=CASE WHEN state='canceling' THEN 'canceled'"
             "  WHEN attempt<max_attempts THEN 'queued' ELSE 'failed' END,"
             " failure_kind=CASE WHEN state='running' AND attempt>=max_attempts THEN 'lost'"
             "  ELSE NULL END,"
             " failure_detail=CASE WHEN state='running' AND attempt>=max_attempts THEN"
             "  'the daemon stopped while the job ran, ' || attempt || ' times' ELSE NULL END,"
             " finished_ms=CASE WHEN state='canceling' OR attempt>=max_attempts"
             "  THEN " NOW_MS " ELSE NULL END,"
             " started_ms=CASE WHEN state='running' AND attempt<max_attempts THEN NULL"
             "  ELSE started_ms END,"
             " attempt=CASE WHEN state='running' AND attempt<max_attempts THEN attempt+1"
             "  ELSE attempt END,"
             " worker_pid=NULL, worker_start_ticks=NULL, backend_job_id=NULL,"
             " row_version=row_version+1 "
             "WHERE %s",
             which);
    struct srv_stmt s = {0};
    VL_CHECK(srv_sql_prepare(&s, q->w, NULL, sql, "recovery", err));
    rc = srv_sql_run(&s, err);
    srv_sql_close(&s);
    VL_CHECK(rc);
    op->dq = a->requeued;
cleanup:
    return rc;
}

int srv_queue_recover(struct srv_queue *q, void (*stray)(int64_t pid, int64_t ticks, void *ctx),
                      void *ctx, int *requeued, int *lost, int *canceled, struct vl_error *err)
{
    int attached = 0;
    return srv_queue_recover_keep(q, 0, stray, ctx, requeued, lost, canceled, &attached, err);
}

int srv_queue_recover_keep(struct srv_queue *q, int keep_backend,
                           void (*stray)(int64_t pid, int64_t ticks, void *ctx), void *ctx,
                           int *requeued, int *lost, int *canceled, int *attached,
                           struct vl_error *err)
{
    struct recover_arg a = {stray, ctx, keep_backend, 0, 0, 0, 0};
    int rc = RUN_OP(q, op_recover, &a, err);
    if (rc != VL_OK)
        a.requeued = a.lost = a.canceled = a.attached = 0; /* nothing was changed */
    *requeued = a.requeued;
    *lost = a.lost;
    *canceled = a.canceled;
    *attached = a.attached;
    return rc;
}

struct backend_arg {
    const char *id;
    const char *backend;
};

static int op_backend(struct srv_queue *q, struct op *op)
{
    struct backend_arg *a = op->arg;
    struct vl_error *err = &op->err;
    struct srv_stmt s = {0};
    int rc = VL_OK;
    snprintf(op->changed, sizeof op->changed, "%s", a->id);
    VL_CHECK(wprep(q, &s, W_BACKEND,
                   "UPDATE jobs SET backend_job_id=?2, row_version=row_version+1 "
                   "WHERE id=?1 AND state IN ('running','canceling')",
                   "backend", err));
    srv_sql_text(&s, 1, a->id);
    srv_sql_text(&s, 2, a->backend);
    VL_CHECK(srv_sql_run(&s, err));
    if (sqlite3_changes(q->w) == 0)
        op->outcome = SRV_Q_STATE;
cleanup:
    srv_sql_close(&s);
    return rc;
}

int srv_queue_set_backend(struct srv_queue *q, const char *id, const char *backend_job_id,
                          struct vl_error *err)
{
    struct backend_arg a = {id, backend_job_id};
    return RUN_OP(q, op_backend, &a, err);
}

void srv_queue_set_listener(struct srv_queue *q, void (*fn)(const char *id, void *ctx),
                            void *ctx)
{
    pthread_mutex_lock(&q->mu);
    q->listener = fn;
    q->listener_ctx = ctx;
    pthread_mutex_unlock(&q->mu);
}

void srv_queue_stats(struct srv_queue *q, struct srv_queue_stats *s)
{
    pthread_mutex_lock(&q->mu);
    s->batches = q->batches;
    s->ops = q->ops;
    s->busy_retries = q->busy;
    pthread_mutex_unlock(&q->mu);
}

/* ---- sweeps ---- */

static int insert_sweep_row(struct srv_queue *q, const struct srv_sweep_submit *w, int64_t now,
                            struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK;
    VL_CHECK(srv_sql_prepare(&s, q->w, NULL,
                             "INSERT INTO sweeps(id, name, mode, parameters_json, n_jobs, "
                             "priority, token_name, created_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, "
                             "?7, ?8)",
                             "insert sweep", err));
    srv_sql_text(&s, 1, w->id);
    srv_sql_text(&s, 2, w->name);
    srv_sql_text(&s, 3, w->mode);
    srv_sql_text(&s, 4, w->parameters_json);
    srv_sql_int(&s, 5, (int64_t)w->n);
    srv_sql_int(&s, 6, w->priority);
    srv_sql_text(&s, 7, w->token_name);
    srv_sql_int(&s, 8, now);
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

/* Binds job k of sweep w to the insert of insert_sweep_jobs. */
static void bind_sweep_job(struct srv_queue *q, struct srv_stmt *s,
                           const struct srv_sweep_submit *w, size_t k, int64_t now)
{
    const struct srv_sweep_job *j = &w->jobs[k];
    char name[300];
    snprintf(name, sizeof name, "%.250s #%zu", w->name, k);
    srv_sql_text(s, 1, j->id);
    srv_sql_text(s, 2, name);
    srv_sql_textn(s, 3, j->spec_json, j->spec_len);
    srv_sql_text(s, 4, j->spec_sha256);
    srv_sql_int(s, 5, q->o.max_attempts);
    srv_sql_int(s, 6, now);
    srv_sql_int(s, 7, w->priority);
    srv_sql_text(s, 8, w->token_name);
    srv_sql_text(s, 9, w->id);
    srv_sql_int(s, 10, (int64_t)k);
    srv_sql_text(s, 11, j->values_json);
    srv_sql_text(s, 12, w->callback_url);
    srv_sql_int(s, 13, w->callback_started);
}

static int insert_sweep_jobs(struct srv_queue *q, const struct srv_sweep_submit *w, int64_t now,
                             struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK;
    /* one statement, cached for the sweep (slot) and reset for each job */
    sqlite3_stmt *slot = NULL;
    for (size_t k = 0; k < w->n; k++) {
        VL_CHECK(srv_sql_prepare(&s, q->w, &slot,
                                 "INSERT INTO jobs(id, name, state, spec_json, spec_sha256, "
                                 "attempt, max_attempts, created_ms, priority, token_name, "
                                 "sweep_id, sweep_index, sweep_values, callback_url, "
                                 "callback_started) VALUES (?1, ?2, 'queued', ?3, ?4, 1, ?5, ?6, "
                                 "?7, ?8, ?9, ?10, ?11, ?12, ?13)",
                                 "insert sweep job", err));
        bind_sweep_job(q, &s, w, k, now);
        VL_CHECK(srv_sql_run(&s, err));
    }
cleanup:
    srv_sql_close(&s);
    sqlite3_finalize(slot);
    return rc;
}

static int op_submit_sweep(struct srv_queue *q, struct op *op)
{
    const struct srv_sweep_submit *w = op->arg;
    struct vl_error *err = &op->err;
    int64_t now = srv_now_ms();
    int rc = VL_OK;
    op->changed_all = 1;
    if (q->n_queued_pending + (long)w->n > q->o.max_queued) {
        op->outcome = SRV_Q_FULL;
        goto cleanup;
    }
    if (w->token_name != NULL && w->token_cap > 0) {
        int64_t mine = 0;
        VL_CHECK(token_queued(q, w->token_name, &mine, err));
        if (mine + (int64_t)w->n > w->token_cap) {
            op->outcome = SRV_Q_TOKEN_FULL;
            goto cleanup;
        }
    }
    /* any failure below fails the operation, and the writer rolls all of it back */
    VL_CHECK(insert_sweep_row(q, w, now, err));
    VL_CHECK(insert_sweep_jobs(q, w, now, err));
    op->dq = (long)w->n;
cleanup:
    return rc;
}

int srv_queue_submit_sweep(struct srv_queue *q, const struct srv_sweep_submit *s,
                           struct vl_error *err)
{
    return RUN_OP_CLIENT(q, op_submit_sweep, (void *)s, err);
}

void srv_sweep_rec_free(struct srv_sweep_rec *s)
{
    if (s == NULL)
        return;
    free(s->name);
    free(s->mode);
    free(s->parameters_json);
    free(s->token_name);
    free(s);
}

static int sweep_counts(sqlite3 *db, const char *id, long counts[SRV_NSTATES],
                        struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK;
    VL_CHECK(srv_sql_prepare(&s, db, NULL,
                             "SELECT state, count(*) FROM jobs WHERE sweep_id=?1 GROUP BY state",
                             "sweep counts", err));
    srv_sql_text(&s, 1, id);
    VL_CHECK(read_counts(&s, counts, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

/* Reads the sweep row of srv_queue_sweep_get into a new record. */
static int sweep_from_row(struct srv_stmt *s, struct srv_sweep_rec **out, struct vl_error *err)
{
    int rc = VL_OK;
    struct srv_sweep_rec *w = calloc(1, sizeof *w);
    if (w == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "sweep: out of memory");
    for (int i = 0; i < 4; i++)
        srv_sql_need(s, i);
    srv_sql_copy(s, 0, w->id, sizeof w->id);
    w->name = srv_sql_dup(s, 1);
    w->mode = srv_sql_dup(s, 2);
    w->parameters_json = srv_sql_dup(s, 3);
    w->n_jobs = (long)srv_sql_i64(s, 4);
    w->priority = srv_sql_int_col(s, 5);
    w->token_name = srv_sql_dup(s, 6);
    w->created_ms = srv_sql_i64(s, 7);
    VL_CHECK(srv_sql_row_ok(s, err));
    *out = w;
    w = NULL;
cleanup:
    srv_sweep_rec_free(w);
    return rc;
}

int srv_queue_sweep_get(struct srv_queue *q, const char *id, struct srv_sweep_rec **out,
                        struct vl_error *err)
{
    int rc = VL_OK, row = 0;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    struct srv_sweep_rec *w = NULL;
    *out = NULL;
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, NULL,
                             "SELECT id, name, mode, parameters_json, n_jobs, priority, "
                             "token_name, created_ms FROM sweeps WHERE id=?1",
                             "sweep", err));
    srv_sql_text(&s, 1, id);
    VL_CHECK(srv_sql_step(&s, &row, err));
    if (!row) {
        rc = SRV_Q_NOTFOUND;
        goto cleanup;
    }
    VL_CHECK(sweep_from_row(&s, &w, err));
    VL_CHECK(sweep_counts(r->db, id, w->counts, err));
    *out = w;
    w = NULL;
cleanup:
    srv_sweep_rec_free(w);
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

int srv_queue_sweep_jobs(struct srv_queue *q, const char *id, struct srv_job ***out, int *n,
                         struct vl_error *err)
{
    int rc = VL_OK, more = 0;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    *out = NULL;
    *n = 0;
    char cols[1024], sql[1400];
    snprintf(cols, sizeof cols, JOB_COLS, "NULL");
    snprintf(sql, sizeof sql, "SELECT %s FROM jobs WHERE sweep_id=?1 ORDER BY sweep_index", cols);
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, NULL, sql, "sweep jobs", err));
    srv_sql_text(&s, 1, id);
    VL_CHECK(read_jobs(&s, -1, out, n, &more, err));
cleanup:
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

struct sweep_cancel_arg {
    const char *id;
    char *running;
    int n_running, n_canceled;
};

/* Appends a running job's id to a->running. */
static int add_running(struct sweep_cancel_arg *a, int *cap, const char *id,
                       struct vl_error *err)
{
    if (a->n_running == *cap) {
        int nc = *cap ? *cap * 2 : 16;
        char *nr = realloc(a->running, (size_t)nc * (SRV_ID_LEN + 1));
        if (nr == NULL)
            return VL_FAIL(err, VL_ENOMEM, "sweep cancel: out of memory");
        a->running = nr;
        *cap = nc;
    }
    snprintf(a->running + (size_t)a->n_running * (SRV_ID_LEN + 1), SRV_ID_LEN + 1, "%s", id);
    a->n_running++;
    return VL_OK;
}

/* The ids of the sweep's running jobs into a->running. */
static int sweep_running(struct srv_queue *q, struct sweep_cancel_arg *a, struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK, row = 1, cap = 0;
    VL_CHECK(srv_sql_prepare(&s, q->w, NULL,
                             "SELECT id FROM jobs WHERE sweep_id=?1 AND state='running'",
                             "sweep cancel", err));
    srv_sql_text(&s, 1, a->id);
    for (;;) {
        VL_CHECK(srv_sql_step(&s, &row, err));
        if (!row)
            break;
        char id[SRV_ID_LEN + 1];
        srv_sql_need(&s, 0);
        srv_sql_copy(&s, 0, id, sizeof id);
        VL_CHECK(srv_sql_row_ok(&s, err));
        VL_CHECK(add_running(a, &cap, id, err));
    }
cleanup:
    srv_sql_close(&s);
    return rc;
}

/* Runs a one-off statement with the sweep id as ?1 and, when ms >= 0, ms as ?2. */
static int sweep_update(struct srv_queue *q, const char *sql, const char *id, int64_t ms,
                        struct vl_error *err)
{
    return run_keyed(q->w, NULL, sql, "sweep cancel", id, ms, err);
}

static int op_sweep_cancel(struct srv_queue *q, struct op *op)
{
    struct sweep_cancel_arg *a = op->arg;
    struct vl_error *err = &op->err;
    int rc = VL_OK;
    int64_t found = 0;
    op->changed_all = 1;
    VL_CHECK(one_int(q->w, NULL, "SELECT count(*) FROM sweeps WHERE id=?1", "sweep cancel",
                     a->id, &found, err));
    if (found == 0) {
        op->outcome = SRV_Q_NOTFOUND;
        goto cleanup;
    }
    VL_CHECK(sweep_running(q, a, err));
    VL_CHECK(sweep_update(q, "UPDATE jobs SET state='canceled', finished_ms=?2, "
                          "cancel_requested=1, row_version=row_version+1 "
                          "WHERE sweep_id=?1 AND state='queued'",
                          a->id, srv_now_ms(), err));
    a->n_canceled = sqlite3_changes(q->w);
    op->dq = -(long)a->n_canceled;
    VL_CHECK(sweep_update(q, "UPDATE jobs SET state='canceling', cancel_requested=1, "
                          "row_version=row_version+1 WHERE sweep_id=?1 AND state='running'",
                          a->id, -1, err));
cleanup:
    return rc;
}

int srv_queue_sweep_cancel(struct srv_queue *q, const char *id, char **running, int *n_running,
                           int *n_canceled, struct vl_error *err)
{
    struct sweep_cancel_arg a = {id, NULL, 0, 0};
    int rc = RUN_OP_CLIENT(q, op_sweep_cancel, &a, err);
    if (rc != VL_OK) {
        free(a.running);
        a.running = NULL;
        a.n_running = a.n_canceled = 0;
    }
    *running = a.running;
    *n_running = a.n_running;
    *n_canceled = a.n_canceled;
    return rc;
}

/* ---- retention ---- */

/* Reads up to limit rows of s into a new array of elem-byte records (*out, *n), each filled by
 * from_row. On failure *out still holds the *n records begun (the last maybe half-read) for
 * the caller to free. */
static int read_rows(struct srv_stmt *s, size_t elem, int limit,
                     int (*from_row)(struct srv_stmt *s, void *rec, struct vl_error *err),
                     void **out, int *n, struct vl_error *err)
{
    int rc = VL_OK, row = 1;
    *n = 0;
    char *a = calloc(limit > 0 ? (size_t)limit : 1, elem);
    *out = a;
    if (a == NULL)
        return VL_FAIL(err, VL_ENOMEM, "%s: out of memory", s->what);
    while (*n < limit) {
        VL_CHECK(srv_sql_step(s, &row, err));
        if (!row)
            break;
        (*n)++; /* counted first: a half-read record is freed with the others */
        VL_CHECK(from_row(s, a + (size_t)(*n - 1) * elem, err));
    }
cleanup:
    return rc;
}

static int finished_from_row(struct srv_stmt *s, void *rec, struct vl_error *err)
{
    struct srv_finished_ref *f = rec;
    srv_sql_need(s, 0);
    srv_sql_copy(s, 0, f->id, sizeof f->id);
    f->finished_ms = srv_sql_i64(s, 1);
    f->seq = srv_sql_i64(s, 2);
    return srv_sql_row_ok(s, err);
}

int srv_queue_finished(struct srv_queue *q, const struct srv_finished_ref *after, int64_t before,
                       int limit, struct srv_finished_ref **out, int *n, struct vl_error *err)
{
    int rc = VL_OK, cnt = 0;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    void *f = NULL;
    *out = NULL;
    *n = 0;
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, NULL,
                             "SELECT id, finished_ms, seq FROM jobs WHERE state IN "
                             "('succeeded','failed','canceled') AND finished_ms < ?1 AND "
                             "(finished_ms, seq) > (?2, ?3) ORDER BY finished_ms, seq LIMIT ?4",
                             "finished", err));
    srv_sql_int(&s, 1, before);
    srv_sql_int(&s, 2, after->finished_ms);
    srv_sql_int(&s, 3, after->seq);
    srv_sql_int(&s, 4, limit);
    VL_CHECK(read_rows(&s, sizeof(struct srv_finished_ref), limit, finished_from_row, &f, &cnt,
                       err));
    *out = f;
    *n = cnt;
    f = NULL;
cleanup:
    free(f);
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

/* ---- webhook deliveries ---- */

void srv_deliveries_free(struct srv_delivery *d, int n)
{
    if (d == NULL)
        return;
    for (int i = 0; i < n; i++) {
        free(d[i].event);
        free(d[i].url);
        free(d[i].body);
    }
    free(d);
}

static int delivery_from_row(struct srv_stmt *s, void *rec, struct vl_error *err)
{
    struct srv_delivery *x = rec;
    for (int i = 0; i < 5; i++)
        srv_sql_need(s, i);
    x->seq = srv_sql_i64(s, 0);
    srv_sql_copy(s, 1, x->job_id, sizeof x->job_id);
    x->event = srv_sql_dup(s, 2);
    x->url = srv_sql_dup(s, 3);
    x->body = srv_sql_dup(s, 4);
    x->attempts = srv_sql_int_col(s, 5);
    return srv_sql_row_ok(s, err);
}

int srv_queue_deliveries_due(struct srv_queue *q, int64_t now_ms, int limit,
                             struct srv_delivery **out, int *n, struct vl_error *err)
{
    int rc = VL_OK, cnt = 0;
    struct rconn *r = NULL;
    struct srv_stmt s = {0};
    void *d = NULL;
    *out = NULL;
    *n = 0;
    VL_CHECK(rget(q, &r, err));
    VL_CHECK(srv_sql_prepare(&s, r->db, NULL,
                             "SELECT seq, job_id, event, url, body, attempts FROM deliveries "
                             "WHERE state = 'pending' AND next_ms <= ?1 ORDER BY next_ms, seq "
                             "LIMIT ?2",
                             "deliveries", err));
    srv_sql_int(&s, 1, now_ms);
    srv_sql_int(&s, 2, limit);
    VL_CHECK(read_rows(&s, sizeof(struct srv_delivery), limit, delivery_from_row, &d, &cnt, err));
    *out = d;
    *n = cnt;
    d = NULL;
cleanup:
    srv_deliveries_free(d, cnt);
    srv_sql_close(&s);
    rput(q, r);
    return logged(rc, err, __func__);
}

struct delivery_arg {
    const struct srv_delivery *d;
    const char *state;
    int status;
    const char *error;
    int64_t next_ms;
};

static int delivery_update(struct srv_queue *q, const struct delivery_arg *a,
                           struct vl_error *err)
{
    struct srv_stmt s = {0};
    int rc = VL_OK;
    VL_CHECK(srv_sql_prepare(&s, q->w, NULL,
                             "UPDATE deliveries SET state = ?2, attempts = attempts + 1, "
                             "last_ms = ?3, last_status = ?4, last_error = ?5, next_ms = ?6 "
                             "WHERE seq = ?1 AND state = 'pending'",
                             "delivery", err));
    srv_sql_int(&s, 1, a->d->seq);
    srv_sql_text(&s, 2, a->state);
    srv_sql_int(&s, 3, srv_now_ms());
    if (a->status > 0)
        srv_sql_int(&s, 4, a->status);
    else
        srv_sql_null(&s, 4);
    srv_sql_text(&s, 5, a->error);
    srv_sql_int(&s, 6, a->next_ms);
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

static int op_delivery(struct srv_queue *q, struct op *op)
{
    struct delivery_arg *a = op->arg;
    struct vl_error *err = &op->err;
    struct srv_stmt s = {0};
    int rc = VL_OK;
    snprintf(op->changed, sizeof op->changed, "%s", a->d->job_id);
    VL_CHECK(delivery_update(q, a, err));
    /* the job's resource shows the log: a new version; a removed job's finished delivery
     * goes with it */
    VL_CHECK(run_keyed(q->w, NULL, "UPDATE jobs SET row_version = row_version + 1 WHERE id = ?1",
                       "delivery", a->d->job_id, -1, err));
    VL_CHECK(srv_sql_prepare(&s, q->w, NULL,
                             "DELETE FROM deliveries WHERE seq = ?1 AND state <> 'pending' AND "
                             "NOT EXISTS (SELECT 1 FROM jobs WHERE id = ?2)",
                             "delivery", err));
    srv_sql_int(&s, 1, a->d->seq);
    srv_sql_text(&s, 2, a->d->job_id);
    VL_CHECK(srv_sql_run(&s, err));
cleanup:
    srv_sql_close(&s);
    return rc;
}

int srv_queue_delivery_result(struct srv_queue *q, const struct srv_delivery *d,
                              const char *state, int status, const char *error, int64_t next_ms,
                              struct vl_error *err)
{
    struct delivery_arg a = {d, state, status, error, next_ms};
    return RUN_OP(q, op_delivery, &a, err);
}

/* A running job whose worker died alone goes back to queued with attempt + 1 while attempts
 * remain (the next attempt resumes from its checkpoint). */
static int op_retry(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    struct vl_error *err = &op->err;
    int rc = VL_OK;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    VL_CHECK(update_id(q, W_RETRY,
                       "UPDATE jobs SET state='queued', attempt=attempt+1, started_ms=NULL, "
                       "finished_ms=NULL, worker_pid=NULL, worker_start_ticks=NULL, "
                       "backend_job_id=NULL, progress_fraction=NULL, progress_step=NULL, "
                       "progress_message=NULL, progress_ms=NULL, row_version=row_version+1 "
                       "WHERE id=?1 AND state='running' AND attempt<max_attempts",
                       "retry", id, -1, err));
    if (sqlite3_changes(q->w) == 0)
        op->outcome = SRV_Q_STATE;
    else
        op->dq = 1;
cleanup:
    return rc;
}

int srv_queue_retry(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return RUN_OP(q, op_retry, (void *)id, err);
}
