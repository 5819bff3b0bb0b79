/* SPDX-License-Identifier: MIT */
/* srv_queue.c: SQLite job store with a single group-committing writer thread (see
 * srv_queue.h for the design and every contract). */
#include "srv_queue.h"
#include "srv_log.h"
#include "velum-internal/check.h"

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
    for (int i = 0; i < SRV_NSTATES; i++) {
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

struct srv_queue;
struct op {
    int (*fn)(struct srv_queue *q, struct op *op);
    void *arg;
    int rc;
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

enum wstmt { W_INSERT, W_IDEM, W_IDEM_CLEAR, W_CLAIM, W_WORKER, W_PROGRESS, W_FINISH,
             W_STATE, W_CANCEL_Q, W_CANCEL_R, W_DELETE, W_REQUEUE, W_BACKEND, W_TOKEN_COUNT, W_NSTMT };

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

static int db_fail(sqlite3 *db, struct vl_error *err, const char *what)
{
    return VL_FAIL(err, VL_EIO, "%s: %s", what, sqlite3_errmsg(db));
}

static int exec(sqlite3 *db, const char *sql, struct vl_error *err)
{
    char *msg = NULL;
    if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK) {
        int rc = VL_FAIL(err, VL_EIO, "%s: %.200s", msg ? msg : "sqlite error", sql);
        sqlite3_free(msg);
        return rc;
    }
    return VL_OK;
}

static int wprep(struct srv_queue *q, enum wstmt i, const char *sql, sqlite3_stmt **out,
                 struct vl_error *err)
{
    if (q->ws[i] == NULL) {
        if (sqlite3_prepare_v3(q->w, sql, -1, SQLITE_PREPARE_PERSISTENT, &q->ws[i], NULL) !=
            SQLITE_OK)
            return db_fail(q->w, err, "prepare");
    }
    sqlite3_reset(q->ws[i]);
    sqlite3_clear_bindings(q->ws[i]);
    *out = q->ws[i];
    return VL_OK;
}

/* Binds s (NULL binds NULL). Returns sqlite3's result (SQLITE_OK = 0, so results of several
 * binds may be or-ed together and checked once). */
static int bind_text(sqlite3_stmt *st, int i, const char *s)
{
    if (s == NULL)
        return sqlite3_bind_null(st, i);
    return sqlite3_bind_text(st, i, s, -1, SQLITE_TRANSIENT);
}

/* Column i as text, "" when NULL (a NOT NULL column read under memory pressure). */
static const char *col_text(sqlite3_stmt *st, int i)
{
    const unsigned char *t = sqlite3_column_text(st, i);
    return t ? (const char *)t : "";
}

static char *col_dup(sqlite3_stmt *st, int i)
{
    if (sqlite3_column_type(st, i) == SQLITE_NULL)
        return NULL;
    const unsigned char *t = sqlite3_column_text(st, i);
    if (t == NULL)
        return NULL;
    return strdup((const char *)t);
}

static int64_t col_i64(sqlite3_stmt *st, int i)
{
    if (sqlite3_column_type(st, i) == SQLITE_NULL)
        return 0;
    return sqlite3_column_int64(st, i);
}

#define JOB_COLS                                                                             \
    "seq,id,name,state,attempt,max_attempts,created_ms,started_ms,finished_ms,"             \
    "progress_fraction,progress_step,progress_message,progress_ms,%s,spec_sha256,"          \
    "failure_kind,failure_detail,summary_json,row_version,cancel_requested,worker_pid,"      \
    "worker_start_ticks,exit_code,exit_signal,backend_job_id,priority,token_name,sweep_id,"    \
    "sweep_index,sweep_values,callback_url,callback_started"

/* Reads a row of JOB_COLS. */
static struct srv_job *job_from_row(sqlite3_stmt *st)
{
    struct srv_job *j = calloc(1, sizeof *j);
    if (j == NULL)
        return NULL;
    j->seq = sqlite3_column_int64(st, 0);
    const unsigned char *id = sqlite3_column_text(st, 1);
    snprintf(j->id, sizeof j->id, "%s", id ? (const char *)id : "");
    j->name = col_dup(st, 2);
    const unsigned char *state = sqlite3_column_text(st, 3);
    int s = state ? srv_state_from_name((const char *)state) : -1;
    j->state = s < 0 ? SRV_FAILED : (enum srv_state)s;
    j->attempt = sqlite3_column_int(st, 4);
    j->max_attempts = sqlite3_column_int(st, 5);
    j->created_ms = col_i64(st, 6);
    j->started_ms = col_i64(st, 7);
    j->finished_ms = col_i64(st, 8);
    j->has_progress = sqlite3_column_type(st, 9) != SQLITE_NULL;
    j->fraction = sqlite3_column_double(st, 9);
    j->step = col_i64(st, 10);
    j->message = col_dup(st, 11);
    j->progress_ms = col_i64(st, 12);
    j->spec_json = col_dup(st, 13);
    const unsigned char *sha = sqlite3_column_text(st, 14);
    snprintf(j->spec_sha256, sizeof j->spec_sha256, "%s", sha ? (const char *)sha : "");
    j->failure_kind = col_dup(st, 15);
    j->failure_detail = col_dup(st, 16);
    j->summary_json = col_dup(st, 17);
    j->row_version = col_i64(st, 18);
    j->cancel_requested = sqlite3_column_int(st, 19);
    j->worker_pid = col_i64(st, 20);
    j->worker_start_ticks = col_i64(st, 21);
    j->has_exit = sqlite3_column_type(st, 22) != SQLITE_NULL ||
                  sqlite3_column_type(st, 23) != SQLITE_NULL;
    j->exit_code = sqlite3_column_int(st, 22);
    j->exit_signal = sqlite3_column_int(st, 23);
    j->backend_job_id = col_dup(st, 24);
    j->priority = sqlite3_column_int(st, 25);
    j->token_name = col_dup(st, 26);
    j->sweep_id = col_dup(st, 27);
    j->sweep_index = sqlite3_column_int(st, 28);
    j->sweep_values = col_dup(st, 29);
    j->callback_url = col_dup(st, 30);
    j->callback_started = sqlite3_column_int(st, 31);
    return j;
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

static int count_queued(struct srv_queue *q, long *n, struct vl_error *err)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(q->w, "SELECT count(*) FROM jobs WHERE state='queued'", -1, &st,
                           NULL) != SQLITE_OK)
        return db_fail(q->w, err, "count");
    int rc = VL_OK;
    if (sqlite3_step(st) == SQLITE_ROW)
        *n = (long)sqlite3_column_int64(st, 0);
    else
        rc = db_fail(q->w, err, "count");
    sqlite3_finalize(st);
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

static void *writer_main(void *arg)
{
    struct srv_queue *q = arg;
    pthread_mutex_lock(&q->mu);
    for (;;) {
        while (q->head == NULL && !q->stop)
            pthread_cond_wait(&q->work_cv, &q->mu);
        if (q->head == NULL && q->stop)
            break;
        struct op *batch = q->head;
        struct op *last = batch;
        int n = 1;
        while (last->next != NULL && n < MAX_BATCH) {
            last = last->next;
            n++;
        }
        q->head = last->next;
        if (q->head == NULL)
            q->tail = NULL;
        last->next = NULL;
        pthread_mutex_unlock(&q->mu);

        struct vl_error berr = {0};
        struct op *alist = NULL;
        int brc = exec(q->w, "BEGIN IMMEDIATE", &berr);
        while (brc != VL_OK && (sqlite3_errcode(q->w) & 0xff) == SQLITE_BUSY) {
            /* Another process holds the write lock past the busy timeout (a backup, an
             * sqlite3 shell left in a transaction). A client's request (submit, cancel,
             * delete) is answered now with SRV_Q_BUSY (503, retry later); the supervisor's
             * operations (claim, progress, finish, requeue) are kept and retried, since
             * dropping a finish would leave a finished job running forever. Requests that
             * arrived meanwhile join the batch, so none waits more than one more timeout. */
            pthread_mutex_lock(&q->mu);
            q->busy++;
            last->next = q->head;
            q->head = q->tail = NULL;
            struct op *keep = NULL, **kt = &keep;
            n = 0;
            for (struct op *op = batch, *nx; op != NULL; op = nx) {
                nx = op->next;
                op->next = NULL;
                if (op->patient && !q->stop) {
                    *kt = op;
                    kt = &op->next;
                    n++;
                } else {
                    op->rc = op->patient ? VL_EIO : SRV_Q_BUSY;
                    op->err = berr;
                    if (op->notify != NULL) {
                        op->anext = alist;
                        alist = op;
                    }
                    op->done = 1;
                }
            }
            pthread_cond_broadcast(&q->done_cv);
            pthread_mutex_unlock(&q->mu);
            notify_async(q, alist);
            alist = NULL;
            batch = keep;
            if (batch == NULL)
                break;
            for (last = batch; last->next != NULL; last = last->next)
                ;
            srv_queue_log_busy(q, n);
            berr.code = VL_OK;
            brc = exec(q->w, "BEGIN IMMEDIATE", &berr);
        }
        if (batch == NULL) {
            pthread_mutex_lock(&q->mu);
            continue;
        }
        q->n_queued_pending = q->n_queued;
        for (struct op *op = batch; op != NULL; op = op->next) {
            if (brc != VL_OK) {
                op->rc = VL_EIO;
                op->err = berr;
                continue;
            }
            struct vl_error e = {0};
            if (exec(q->w, "SAVEPOINT op", &e) != VL_OK) {
                op->rc = VL_EIO;
                op->err = e;
                continue;
            }
            op->dq = 0;
            op->rc = op->fn(q, op);
            if (op->rc == VL_EIO || op->rc == VL_ENOMEM) {
                exec(q->w, "ROLLBACK TO op", &e);
                op->dq = 0;
            }
            q->n_queued_pending += op->dq;
            exec(q->w, "RELEASE op", &e);
        }
        if (brc == VL_OK) {
            if (exec(q->w, "COMMIT", &berr) != VL_OK) {
                exec(q->w, "ROLLBACK", &berr);
                for (struct op *op = batch; op != NULL; op = op->next) {
                    op->rc = VL_EIO;
                    op->err = berr;
                }
                long nq = 0;
                struct vl_error e = {0};
                if (count_queued(q, &nq, &e) == VL_OK)
                    q->n_queued = nq;
            } else {
                q->n_queued = q->n_queued_pending;
                /* Committed: tell the cache before any waiter sees its answer. */
                for (struct op *op = batch; op != NULL && q->listener != NULL; op = op->next) {
                    if (op->changed_all)
                        q->listener(NULL, q->listener_ctx);
                    else if (op->changed[0] != '\0')
                        q->listener(op->changed, q->listener_ctx);
                }
            }
        }
        pthread_mutex_lock(&q->mu);
        q->batches++;
        q->ops += (uint64_t)n;
        for (struct op *op = batch; op != NULL; op = op->next) {
            if (op->notify != NULL) {
                op->anext = alist;
                alist = op;
            }
            op->done = 1;
        }
        pthread_cond_broadcast(&q->done_cv);
        if (alist != NULL) {
            pthread_mutex_unlock(&q->mu);
            notify_async(q, alist);
            pthread_mutex_lock(&q->mu);
        }
    }
    pthread_mutex_unlock(&q->mu);
    return NULL;
}

/* Runs fn(arg) in the writer's next batch and waits for its commit. A patient operation is
 * retried while another process holds the database's write lock; an impatient one (a client's
 * request) gets SRV_Q_BUSY after one busy timeout. */
static int run_op_x(struct srv_queue *q, int (*fn)(struct srv_queue *, struct op *), void *arg,
                    struct vl_error *err, int patient)
{
    struct op op;
    memset(&op, 0, sizeof op);
    op.fn = fn;
    op.arg = arg;
    op.patient = patient;
    pthread_mutex_lock(&q->mu);
    if (q->stop) {
        pthread_mutex_unlock(&q->mu);
        return VL_FAIL(err, VL_EIO, "queue is closed");
    }
    if (q->tail != NULL)
        q->tail->next = &op;
    else
        q->head = &op;
    q->tail = &op;
    pthread_cond_signal(&q->work_cv);
    while (!op.done)
        pthread_cond_wait(&q->done_cv, &q->mu);
    pthread_mutex_unlock(&q->mu);
    if (op.rc == VL_EIO || op.rc == VL_ENOMEM || op.rc == SRV_Q_BUSY) {
        if (err != NULL && err->code == VL_OK)
            *err = op.err;
    }
    return op.rc;
}

static int run_op(struct srv_queue *q, int (*fn)(struct srv_queue *, struct op *), void *arg,
                  struct vl_error *err)
{
    return run_op_x(q, fn, arg, err, 1);
}

/* ---- open, migrate, close ---- */

static int conn_open(const char *path, int readonly, sqlite3 **out, struct vl_error *err)
{
    sqlite3 *db = NULL;
    int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX;
    if (!readonly)
        flags |= SQLITE_OPEN_CREATE;
    if (sqlite3_open_v2(path, &db, flags, NULL) != SQLITE_OK) {
        int rc = VL_FAIL(err, VL_EIO, "cannot open %s: %s", path,
                         db ? sqlite3_errmsg(db) : "out of memory");
        sqlite3_close(db);
        return rc;
    }
    sqlite3_busy_timeout(db, BUSY_TIMEOUT_MS);
    sqlite3_extended_result_codes(db, 1);
    int rc = exec(db, "PRAGMA foreign_keys=ON", err);
    if (rc == VL_OK && readonly)
        rc = exec(db, "PRAGMA query_only=ON", err);
    if (rc != VL_OK) {
        sqlite3_close(db);
        return rc;
    }
    *out = db;
    return VL_OK;
}

static int migrate(sqlite3 *db, struct vl_error *err)
{
    int rc = VL_OK;
    sqlite3_stmt *st = NULL;
    CHECK(exec(db, "BEGIN IMMEDIATE", err));
    if (sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &st, NULL) != SQLITE_OK ||
        sqlite3_step(st) != SQLITE_ROW) {
        rc = db_fail(db, err, "user_version");
        goto rollback;
    }
    int v = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
    st = NULL;
    if (v > N_MIGRATIONS) {
        rc = VL_FAIL(err, VL_EIO,
                     "database schema version %d is newer than this velumd (%d): refusing to "
                     "open it",
                     v, N_MIGRATIONS);
        goto rollback;
    }
    for (int i = v; i < N_MIGRATIONS; i++) {
        rc = exec(db, migrations[i], err);
        if (rc != VL_OK)
            goto rollback;
    }
    if (v < N_MIGRATIONS) {
        char sql[64];
        snprintf(sql, sizeof sql, "PRAGMA user_version=%d", N_MIGRATIONS);
        rc = exec(db, sql, err);
        if (rc != VL_OK)
            goto rollback;
    }
    CHECK(exec(db, "COMMIT", err));
    return VL_OK;
rollback:
    exec(db, "ROLLBACK", NULL);
cleanup:
    sqlite3_finalize(st);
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
        FAIL(err, VL_ENOMEM, "out of memory");
    CHECK(conn_open(q->path, 0, &q->w, err));
    /* journal_mode=WAL persists in the file; synchronous=FULL makes every COMMIT durable. */
    CHECK(exec(q->w, "PRAGMA journal_mode=WAL", err));
    CHECK(exec(q->w, "PRAGMA synchronous=FULL", err));
    {
        char sql[64];
        snprintf(sql, sizeof sql, "PRAGMA application_id=%d", APP_ID);
        CHECK(exec(q->w, sql, err));
    }
    CHECK(migrate(q->w, err));
    CHECK(count_queued(q, &q->n_queued, err));
    if (pthread_create(&q->thread, NULL, writer_main, q) != 0)
        FAIL(err, VL_EIO, "cannot start the database writer thread");
    q->thread_started = 1;
    *out = q;
    return VL_OK;
cleanup:
    srv_queue_close(q);
    return rc;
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
        sqlite3_finalize(r->get);
        sqlite3_finalize(r->idem);
        sqlite3_finalize(r->counts);
        sqlite3_close(r->db);
        free(r);
    }
    if (q->w != NULL) {
        /* A clean checkpoint keeps the WAL small between runs. */
        sqlite3_exec(q->w, "PRAGMA wal_checkpoint(TRUNCATE)", NULL, NULL, NULL);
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
            return VL_FAIL(err, VL_ENOMEM, "out of memory");
        int rc = conn_open(q->path, 1, &r->db, err);
        if (rc != VL_OK) {
            free(r);
            return rc;
        }
    }
    *out = r;
    return VL_OK;
}

static void rput(struct srv_queue *q, struct rconn *r)
{
    pthread_mutex_lock(&q->mu);
    if (q->pool_n < POOL_MAX) {
        r->next = q->pool;
        q->pool = r;
        q->pool_n++;
        r = NULL;
    }
    pthread_mutex_unlock(&q->mu);
    if (r != NULL) {
        sqlite3_finalize(r->get);
        sqlite3_finalize(r->idem);
        sqlite3_finalize(r->counts);
        sqlite3_close(r->db);
        free(r);
    }
}

static int rprep(struct rconn *r, sqlite3_stmt **slot, const char *sql, struct vl_error *err)
{
    if (*slot == NULL) {
        if (sqlite3_prepare_v3(r->db, sql, -1, SQLITE_PREPARE_PERSISTENT, slot, NULL) !=
            SQLITE_OK)
            return db_fail(r->db, err, "prepare");
    }
    sqlite3_reset(*slot);
    sqlite3_clear_bindings(*slot);
    return VL_OK;
}

/* The delivery log of j as a JSON array (j->deliveries_json), built by SQLite's JSON1. */
static int deliveries_of(sqlite3 *db, struct srv_job *j, struct vl_error *err)
{
    sqlite3_stmt *st = NULL;
#define MS_TIME(c) "CASE WHEN " c " IS NULL THEN NULL ELSE " \
                   "strftime('%Y-%m-%dT%H:%M:%fZ', " c " / 1000.0, 'unixepoch') END"
    if (sqlite3_prepare_v2(db,
                           "SELECT json_group_array(json_object('id', seq, 'event', event, "
                           "'state', state, 'attempts', attempts, 'created_at', "
                           MS_TIME("created_ms") ", 'last_attempt_at', " MS_TIME("last_ms")
                           ", 'next_attempt_at', CASE WHEN state = 'pending' THEN "
                           MS_TIME("next_ms") " ELSE NULL END, 'last_status', last_status, "
                           "'last_error', last_error)) FROM (SELECT * FROM deliveries "
                           "WHERE job_id = ?1 ORDER BY seq)",
                           -1, &st, NULL) != SQLITE_OK)
        return db_fail(db, err, "deliveries");
#undef MS_TIME
    int rc = VL_OK;
    if (bind_text(st, 1, j->id) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW) {
        j->deliveries_json = col_dup(st, 0);
        if (j->deliveries_json == NULL)
            rc = VL_FAIL(err, VL_ENOMEM, "out of memory");
    } else {
        rc = db_fail(db, err, "deliveries");
    }
    sqlite3_finalize(st);
    return rc;
}

int srv_queue_get(struct srv_queue *q, const char *id, struct srv_job **out,
                  struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    *out = NULL;
    char sql[1024];
    snprintf(sql, sizeof sql, "SELECT " JOB_COLS " FROM jobs WHERE id=?1", "spec_json");
    CHECK(rget(q, &r, err));
    CHECK(rprep(r, &r->get, sql, err));
    bind_text(r->get, 1, id);
    int s = sqlite3_step(r->get);
    if (s == SQLITE_ROW) {
        *out = job_from_row(r->get);
        if (*out == NULL)
            rc = VL_FAIL(err, VL_ENOMEM, "out of memory");
        else if ((*out)->callback_url != NULL)
            rc = deliveries_of(r->db, *out, err);
    } else if (s == SQLITE_DONE) {
        rc = SRV_Q_NOTFOUND;
    } else {
        rc = db_fail(r->db, err, "get");
    }
    sqlite3_reset(r->get);
cleanup:
    if (r != NULL)
        rput(q, r);
    return rc;
}

int srv_queue_idem_lookup(struct srv_queue *q, const char *key, char id[SRV_ID_LEN + 1],
                          char sha[65], struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    CHECK(rget(q, &r, err));
    CHECK(rprep(r, &r->idem,
                "SELECT id, spec_sha256 FROM jobs WHERE idem_key=?1 AND created_ms>=?2", err));
    bind_text(r->idem, 1, key);
    sqlite3_bind_int64(r->idem, 2, srv_now_ms() - (int64_t)q->o.idem_ttl * 1000);
    int s = sqlite3_step(r->idem);
    if (s == SQLITE_ROW) {
        snprintf(id, SRV_ID_LEN + 1, "%s", (const char *)sqlite3_column_text(r->idem, 0));
        snprintf(sha, 65, "%s", (const char *)sqlite3_column_text(r->idem, 1));
    } else if (s == SQLITE_DONE) {
        rc = SRV_Q_NOTFOUND;
    } else {
        rc = db_fail(r->db, err, "idempotency look-up");
    }
    sqlite3_reset(r->idem);
cleanup:
    if (r != NULL)
        rput(q, r);
    return rc;
}

int srv_queue_list(struct srv_queue *q, int64_t before, unsigned mask, int limit,
                   struct srv_job ***out, int *n, int *more, struct vl_error *err)
{
    return srv_queue_list_sweep(q, NULL, before, mask, limit, out, n, more, err);
}

int srv_queue_list_sweep(struct srv_queue *q, const char *sweep, int64_t before, unsigned mask,
                         int limit, struct srv_job ***out, int *n, int *more,
                         struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    sqlite3_stmt *st = NULL;
    struct srv_job **jobs = NULL;
    int cnt = 0;
    *out = NULL;
    *n = 0;
    *more = 0;
    char where[256] = "";
    size_t wl = 0;
    if (mask != 0) {
        wl += (size_t)snprintf(where + wl, sizeof where - wl, " AND state IN (");
        int first = 1;
        for (int i = 0; i < SRV_NSTATES; i++) {
            if (!(mask & (1u << i)))
                continue;
            wl += (size_t)snprintf(where + wl, sizeof where - wl, "%s'%s'", first ? "" : ",",
                                   state_names[i]);
            first = 0;
        }
        wl += (size_t)snprintf(where + wl, sizeof where - wl, ")");
    }
    if (sweep != NULL)
        snprintf(where + wl, sizeof where - wl, " AND sweep_id=?3");
    char cols[1024], sql[2048];
    snprintf(cols, sizeof cols, JOB_COLS, "NULL");
    snprintf(sql, sizeof sql, "SELECT %s FROM jobs WHERE seq<?1%s ORDER BY seq DESC LIMIT ?2",
             cols, where);
    CHECK(rget(q, &r, err));
    if (sqlite3_prepare_v2(r->db, sql, -1, &st, NULL) != SQLITE_OK)
        FAIL(err, VL_EIO, "list: %s", sqlite3_errmsg(r->db));
    int b = sqlite3_bind_int64(st, 1, before > 0 ? before : INT64_MAX);
    b |= sqlite3_bind_int(st, 2, limit + 1);
    if (sweep != NULL)
        b |= bind_text(st, 3, sweep);
    if (b != SQLITE_OK)
        FAIL(err, VL_EIO, "list: %s", sqlite3_errmsg(r->db));
    jobs = calloc((size_t)limit + 1, sizeof *jobs);
    if (jobs == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    int s;
    while ((s = sqlite3_step(st)) == SQLITE_ROW) {
        if (cnt == limit) {
            *more = 1;
            break;
        }
        jobs[cnt] = job_from_row(st);
        if (jobs[cnt] == NULL)
            FAIL(err, VL_ENOMEM, "out of memory");
        cnt++;
    }
    if (s != SQLITE_ROW && s != SQLITE_DONE)
        FAIL(err, VL_EIO, "list: %s", sqlite3_errmsg(r->db));
    *out = jobs;
    *n = cnt;
    jobs = NULL;
cleanup:
    srv_jobs_free(jobs, cnt);
    sqlite3_finalize(st);
    if (r != NULL)
        rput(q, r);
    return rc;
}

int srv_queue_counts(struct srv_queue *q, long counts[SRV_NSTATES], struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    for (int i = 0; i < SRV_NSTATES; i++)
        counts[i] = 0;
    CHECK(rget(q, &r, err));
    CHECK(rprep(r, &r->counts, "SELECT state, count(*) FROM jobs GROUP BY state", err));
    int s;
    while ((s = sqlite3_step(r->counts)) == SQLITE_ROW) {
        int k = srv_state_from_name((const char *)sqlite3_column_text(r->counts, 0));
        if (k >= 0)
            counts[k] = (long)sqlite3_column_int64(r->counts, 1);
    }
    if (s != SQLITE_DONE)
        rc = db_fail(r->db, err, "counts");
    sqlite3_reset(r->counts);
cleanup:
    if (r != NULL)
        rput(q, r);
    return rc;
}

/* ---- write operations (run on the writer thread) ---- */

struct submit_arg {
    const struct srv_submit *s;
    char *existing;
};

/* Jobs of a token queued now, inside the writer's transaction (so earlier operations of the
 * same batch count). */
static int token_queued(struct srv_queue *q, const char *token, int64_t *n, struct vl_error *err)
{
    sqlite3_stmt *st = NULL;
    int rc = wprep(q, W_TOKEN_COUNT,
                   "SELECT count(*) FROM jobs WHERE token_name=?1 AND state='queued'", &st, err);
    if (rc != VL_OK)
        return rc;
    if (bind_text(st, 1, token) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
        *n = sqlite3_column_int64(st, 0);
    else
        rc = db_fail(q->w, err, "token count");
    sqlite3_reset(st);
    return rc;
}

static int op_submit(struct srv_queue *q, struct op *op)
{
    struct submit_arg *a = op->arg;
    const struct srv_submit *s = a->s;
    sqlite3_stmt *st = NULL;
    int rc = VL_OK;
    struct vl_error *err = &op->err; /* CHECK adds its frames here */
    int64_t now = srv_now_ms();
    if (s->idem_key != NULL) {
        CHECK(wprep(q, W_IDEM, "SELECT seq, id, spec_sha256, created_ms FROM jobs "
                               "WHERE idem_key=?1", &st, &op->err));
        bind_text(st, 1, s->idem_key);
        int r = sqlite3_step(st);
        if (r == SQLITE_ROW) {
            int64_t seq = sqlite3_column_int64(st, 0);
            int64_t created = sqlite3_column_int64(st, 3);
            if (created >= now - (int64_t)q->o.idem_ttl * 1000) {
                snprintf(a->existing, SRV_ID_LEN + 1, "%s",
                         (const char *)sqlite3_column_text(st, 1));
                int same = strcmp((const char *)sqlite3_column_text(st, 2), s->spec_sha256) == 0;
                sqlite3_reset(st);
                return same ? SRV_Q_REPLAY : SRV_Q_CONFLICT;
            }
            sqlite3_reset(st);
            /* The key expired: forget it on the old job and accept the new one. */
            CHECK(wprep(q, W_IDEM_CLEAR, "UPDATE jobs SET idem_key=NULL WHERE seq=?1", &st,
                        &op->err));
            sqlite3_bind_int64(st, 1, seq);
            if (sqlite3_step(st) != SQLITE_DONE)
                FAIL(&op->err, VL_EIO, "idempotency: %s", sqlite3_errmsg(q->w));
        } else if (r != SQLITE_DONE) {
            FAIL(&op->err, VL_EIO, "idempotency: %s", sqlite3_errmsg(q->w));
        }
    }
    if (q->n_queued_pending >= q->o.max_queued)
        return SRV_Q_FULL;
    if (s->token_name != NULL && s->token_cap > 0) {
        int64_t mine = 0;
        CHECK(token_queued(q, s->token_name, &mine, &op->err));
        if (mine >= s->token_cap)
            return SRV_Q_TOKEN_FULL;
    }
    CHECK(wprep(q, W_INSERT,
                "INSERT INTO jobs(id, name, state, spec_json, spec_sha256, idem_key, attempt, "
                "max_attempts, created_ms, priority, token_name, callback_url, "
                "callback_started) VALUES (?1, ?2, 'queued', ?3, ?4, ?5, 1, ?6, ?7, ?8, ?9, "
                "?10, ?11)",
                &st, &op->err));
    bind_text(st, 1, s->id);
    bind_text(st, 2, s->name ? s->name : "");
    sqlite3_bind_text(st, 3, s->spec_json, (int)s->spec_len, SQLITE_TRANSIENT);
    bind_text(st, 4, s->spec_sha256);
    bind_text(st, 5, s->idem_key);
    sqlite3_bind_int(st, 6, q->o.max_attempts);
    sqlite3_bind_int64(st, 7, now);
    int b = sqlite3_bind_int(st, 8, s->priority);
    b |= bind_text(st, 9, s->token_name);
    b |= bind_text(st, 10, s->callback_url);
    b |= sqlite3_bind_int(st, 11, s->callback_started);
    if (b != SQLITE_OK || sqlite3_step(st) != SQLITE_DONE)
        FAIL(&op->err, VL_EIO, "insert: %s", sqlite3_errmsg(q->w));
    op->dq = 1;
cleanup:
    if (st != NULL)
        sqlite3_reset(st);
    return rc;
}

int srv_queue_submit(struct srv_queue *q, const struct srv_submit *s,
                     char existing_id[SRV_ID_LEN + 1], struct vl_error *err)
{
    struct submit_arg a = {s, existing_id};
    existing_id[0] = '\0';
    return run_op_x(q, op_submit, &a, err, 0);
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
    pthread_mutex_lock(&q->mu);
    if (q->stop) {
        pthread_mutex_unlock(&q->mu);
        free(t);
        VL_FAIL(err, VL_EIO, "queue is closed");
        return NULL;
    }
    if (q->tail != NULL)
        q->tail->next = &t->op;
    else
        q->head = &t->op;
    q->tail = &t->op;
    pthread_cond_signal(&q->work_cv);
    pthread_mutex_unlock(&q->mu);
    return t;
}

int srv_queue_submit_end(struct srv_queue *q, struct srv_queue_ticket *t,
                         char existing_id[SRV_ID_LEN + 1], struct vl_error *err)
{
    pthread_mutex_lock(&q->mu);
    while (!t->op.done || !t->op.released)
        pthread_cond_wait(&q->done_cv, &q->mu);
    pthread_mutex_unlock(&q->mu);
    int rc = t->op.rc;
    if (rc == VL_EIO || rc == VL_ENOMEM || rc == SRV_Q_BUSY) {
        if (err != NULL && err->code == VL_OK)
            *err = t->op.err;
    }
    snprintf(existing_id, SRV_ID_LEN + 1, "%s", t->existing);
    free(t);
    return rc;
}

/* Reads the state of a job by id into *state; SRV_Q_NOTFOUND when absent. */
static int wstate(struct srv_queue *q, const char *id, enum srv_state *state,
                  struct vl_error *err)
{
    sqlite3_stmt *st = NULL;
    int rc = wprep(q, W_STATE, "SELECT state FROM jobs WHERE id=?1", &st, err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, id);
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) {
        int k = srv_state_from_name((const char *)sqlite3_column_text(st, 0));
        *state = k < 0 ? SRV_FAILED : (enum srv_state)k;
    } else if (r == SQLITE_DONE) {
        rc = SRV_Q_NOTFOUND;
    } else {
        rc = db_fail(q->w, err, "state");
    }
    sqlite3_reset(st);
    return rc;
}

static int step_done(struct srv_queue *q, sqlite3_stmt *st, struct vl_error *err,
                     const char *what)
{
    int r = sqlite3_step(st);
    sqlite3_reset(st);
    if (r != SQLITE_DONE && r != SQLITE_ROW)
        return db_fail(q->w, err, what);
    return VL_OK;
}

static int op_cancel(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    enum srv_state s;
    sqlite3_stmt *st = NULL;
    int rc = wstate(q, id, &s, &op->err);
    if (rc != VL_OK)
        return rc;
    if (srv_state_terminal(s))
        return SRV_Q_STATE;
    if (s == SRV_CANCELING)
        return SRV_Q_CANCELING;
    if (s == SRV_QUEUED) {
        rc = wprep(q, W_CANCEL_Q,
                   "UPDATE jobs SET state='canceled', finished_ms=?2, cancel_requested=1, "
                   "row_version=row_version+1 WHERE id=?1",
                   &st, &op->err);
        if (rc != VL_OK)
            return rc;
        bind_text(st, 1, id);
        sqlite3_bind_int64(st, 2, srv_now_ms());
        rc = step_done(q, st, &op->err, "cancel");
        if (rc == VL_OK) {
            op->dq = -1;
            rc = SRV_Q_CANCELED;
        }
        return rc;
    }
    rc = wprep(q, W_CANCEL_R,
               "UPDATE jobs SET state='canceling', cancel_requested=1, "
               "row_version=row_version+1 WHERE id=?1",
               &st, &op->err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, id);
    rc = step_done(q, st, &op->err, "cancel");
    return rc == VL_OK ? SRV_Q_CANCELING : rc;
}

int srv_queue_cancel(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return run_op_x(q, op_cancel, (void *)id, err, 0);
}

static int op_delete(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    enum srv_state s;
    sqlite3_stmt *st = NULL;
    int rc = wstate(q, id, &s, &op->err);
    if (rc != VL_OK)
        return rc;
    if (!srv_state_terminal(s))
        return SRV_Q_STATE;
    rc = wprep(q, W_DELETE, "DELETE FROM jobs WHERE id=?1", &st, &op->err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, id);
    return step_done(q, st, &op->err, "delete");
}

int srv_queue_delete(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return run_op_x(q, op_delete, (void *)id, err, 0);
}

static int op_claim(struct srv_queue *q, struct op *op)
{
    struct srv_job **out = op->arg;
    sqlite3_stmt *st = NULL;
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
    int rc = wprep(q, W_CLAIM, sql, &st, &op->err);
    if (rc != VL_OK)
        return rc;
    sqlite3_bind_int64(st, 1, srv_now_ms());
    int r = sqlite3_step(st);
    if (r == SQLITE_ROW) {
        *out = job_from_row(st);
        /* Step to completion so the UPDATE is finished before RELEASE. */
        while (sqlite3_step(st) == SQLITE_ROW) {
        }
        sqlite3_reset(st);
        if (*out == NULL)
            return VL_FAIL(&op->err, VL_ENOMEM, "out of memory");
        snprintf(op->changed, sizeof op->changed, "%s", (*out)->id);
        op->dq = -1;
        return VL_OK;
    }
    sqlite3_reset(st);
    if (r == SQLITE_DONE)
        return SRV_Q_NOTFOUND;
    return db_fail(q->w, &op->err, "claim");
}

int srv_queue_claim(struct srv_queue *q, struct srv_job **out, struct vl_error *err)
{
    *out = NULL;
    int rc = run_op(q, op_claim, out, err);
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
    sqlite3_stmt *st = NULL;
    int rc = wprep(q, W_WORKER,
                   "UPDATE jobs SET worker_pid=?2, worker_start_ticks=?3 WHERE id=?1", &st,
                   &op->err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, a->id);
    sqlite3_bind_int64(st, 2, a->pid);
    sqlite3_bind_int64(st, 3, a->ticks);
    return step_done(q, st, &op->err, "worker");
}

int srv_queue_set_worker(struct srv_queue *q, const char *id, int64_t pid, int64_t start_ticks,
                         struct vl_error *err)
{
    struct worker_arg a = {id, pid, start_ticks};
    return run_op(q, op_worker, &a, err);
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
    snprintf(op->changed, sizeof op->changed, "%s", a->id);
    sqlite3_stmt *st = NULL;
    int rc = wprep(q, W_PROGRESS,
                   "UPDATE jobs SET progress_fraction=?2, progress_step=?3, "
                   "progress_message=?4, progress_ms=?5, row_version=row_version+1 "
                   "WHERE id=?1 AND state IN ('running','canceling')",
                   &st, &op->err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, a->id);
    sqlite3_bind_double(st, 2, a->fraction);
    sqlite3_bind_int64(st, 3, a->step);
    bind_text(st, 4, a->message);
    sqlite3_bind_int64(st, 5, srv_now_ms());
    return step_done(q, st, &op->err, "progress");
}

int srv_queue_progress(struct srv_queue *q, const char *id, double fraction, int64_t step,
                       const char *message, struct vl_error *err)
{
    struct progress_arg a = {id, fraction, step, message};
    return run_op(q, op_progress, &a, err);
}

struct finish_arg {
    const char *id;
    const struct srv_finish *f;
};

static int op_finish(struct srv_queue *q, struct op *op)
{
    struct finish_arg *a = op->arg;
    snprintf(op->changed, sizeof op->changed, "%s", a->id);
    const struct srv_finish *f = a->f;
    sqlite3_stmt *st = NULL;
    int rc = wprep(q, W_FINISH,
                   "UPDATE jobs SET state=?2, failure_kind=?3, failure_detail=?4, "
                   "summary_json=?5, exit_code=?6, exit_signal=?7, finished_ms=?8, "
                   "worker_pid=NULL, worker_start_ticks=NULL, row_version=row_version+1, "
                   "progress_fraction=CASE WHEN ?2='succeeded' THEN 1.0 "
                   "ELSE progress_fraction END, progress_ms=?8, "
                   "progress_message=CASE WHEN ?2='succeeded' THEN 'finished' "
                   "ELSE progress_message END "
                   "WHERE id=?1 AND state IN ('running','canceling')",
                   &st, &op->err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, a->id);
    bind_text(st, 2, srv_state_name(f->state));
    bind_text(st, 3, f->failure_kind);
    bind_text(st, 4, f->failure_detail);
    bind_text(st, 5, f->summary_json);
    if (f->has_exit) {
        sqlite3_bind_int(st, 6, f->exit_code);
        sqlite3_bind_int(st, 7, f->exit_signal);
    }
    sqlite3_bind_int64(st, 8, srv_now_ms());
    rc = step_done(q, st, &op->err, "finish");
    if (rc == VL_OK && sqlite3_changes(q->w) == 0)
        rc = SRV_Q_STATE;
    return rc;
}

int srv_queue_finish(struct srv_queue *q, const char *id, const struct srv_finish *f,
                     struct vl_error *err)
{
    struct finish_arg a = {id, f};
    return run_op(q, op_finish, &a, err);
}

static int op_requeue(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    enum srv_state s;
    sqlite3_stmt *st = NULL;
    int rc = wstate(q, id, &s, &op->err);
    if (rc != VL_OK)
        return rc;
    if (s != SRV_RUNNING && s != SRV_CANCELING)
        return SRV_Q_STATE;
    rc = wprep(q, W_REQUEUE,
               "UPDATE jobs SET state=CASE WHEN state='canceling' THEN 'canceled' "
               "ELSE 'queued' END, "
               "started_ms=CASE WHEN state='canceling' THEN started_ms ELSE NULL END, "
               "finished_ms=CASE WHEN state='canceling' THEN ?2 ELSE NULL END, "
               "worker_pid=NULL, worker_start_ticks=NULL, backend_job_id=NULL, "
               "progress_fraction=NULL, "
               "progress_step=NULL, progress_message=NULL, progress_ms=NULL, "
               "row_version=row_version+1 WHERE id=?1",
               &st, &op->err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, id);
    sqlite3_bind_int64(st, 2, srv_now_ms());
    rc = step_done(q, st, &op->err, "requeue");
    if (rc == VL_OK && s == SRV_RUNNING)
        op->dq = 1;
    return rc;
}

int srv_queue_requeue(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return run_op(q, op_requeue, (void *)id, err);
}

struct recover_arg {
    void (*stray)(int64_t, int64_t, void *);
    void *ctx;
    int keep_backend;
    int requeued, lost, canceled, attached;
};

static int op_recover(struct srv_queue *q, struct op *op)
{
    struct recover_arg *a = op->arg;
    sqlite3_stmt *st = NULL;
    int rc = VL_OK;
    op->changed_all = 1;
    /* With keep_backend, a job an external scheduler holds (backend_job_id set) is left as it
     * is: the executor re-attaches to it. */
    const char *which = a->keep_backend
                            ? "state IN ('running','canceling') AND backend_job_id IS NULL"
                            : "state IN ('running','canceling')";
    char sql[2048];
    snprintf(sql, sizeof sql,
             "SELECT id, state, attempt, max_attempts, worker_pid, worker_start_ticks, "
             "backend_job_id FROM jobs WHERE state IN ('running','canceling')");
    if (sqlite3_prepare_v2(q->w, sql, -1, &st, NULL) != SQLITE_OK)
        return db_fail(q->w, &op->err, "recover");
    while (sqlite3_step(st) == SQLITE_ROW) {
        if (a->keep_backend && sqlite3_column_type(st, 6) != SQLITE_NULL) {
            a->attached++;
            continue;
        }
        int64_t pid = col_i64(st, 4);
        if (pid > 0 && a->stray != NULL)
            a->stray(pid, col_i64(st, 5), a->ctx);
        const char *state = (const char *)sqlite3_column_text(st, 1);
        int attempt = sqlite3_column_int(st, 2);
        int max = sqlite3_column_int(st, 3);
        if (strcmp(state, "canceling") == 0)
            a->canceled++;
        else if (attempt < max)
            a->requeued++;
        else
            a->lost++;
    }
    sqlite3_finalize(st);
    snprintf(sql, sizeof sql,
             "UPDATE jobs SET "
             " state=CASE WHEN state='canceling' THEN 'canceled'"
             "  WHEN attempt<max_attempts THEN 'queued' ELSE 'failed' END,"
             " failure_kind=CASE WHEN state='running' AND attempt>=max_attempts THEN 'lost'"
             "  ELSE NULL END,"
             " failure_detail=CASE WHEN state='running' AND attempt>=max_attempts THEN"
             "  'the daemon stopped while the job ran, ' || attempt || ' times' ELSE NULL END,"
             " finished_ms=CASE WHEN state='canceling' OR attempt>=max_attempts"
             "  THEN CAST((julianday('now')-2440587.5)*86400000.0 AS INTEGER) ELSE NULL END,"
             " started_ms=CASE WHEN state='running' AND attempt<max_attempts THEN NULL"
             "  ELSE started_ms END,"
             " attempt=CASE WHEN state='running' AND attempt<max_attempts THEN attempt+1"
             "  ELSE attempt END,"
             " worker_pid=NULL, worker_start_ticks=NULL, backend_job_id=NULL,"
             " row_version=row_version+1 "
             "WHERE %s",
             which);
    rc = exec(q->w, sql, &op->err);
    if (rc == VL_OK)
        op->dq = a->requeued;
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
    int rc = run_op(q, op_recover, &a, err);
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
    sqlite3_stmt *st = NULL;
    snprintf(op->changed, sizeof op->changed, "%s", a->id);
    int rc = wprep(q, W_BACKEND,
                   "UPDATE jobs SET backend_job_id=?2, row_version=row_version+1 "
                   "WHERE id=?1 AND state IN ('running','canceling')",
                   &st, &op->err);
    if (rc != VL_OK)
        return rc;
    bind_text(st, 1, a->id);
    bind_text(st, 2, a->backend);
    rc = step_done(q, st, &op->err, "backend");
    if (rc == VL_OK && sqlite3_changes(q->w) == 0)
        rc = SRV_Q_STATE;
    return rc;
}

int srv_queue_set_backend(struct srv_queue *q, const char *id, const char *backend_job_id,
                          struct vl_error *err)
{
    struct backend_arg a = {id, backend_job_id};
    return run_op(q, op_backend, &a, err);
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

/* Prepares sql on the writer connection (a one-off statement, finalized by the caller). */
static int wprep_once(struct srv_queue *q, const char *sql, sqlite3_stmt **st,
                      struct vl_error *err)
{
    *st = NULL;
    if (sqlite3_prepare_v2(q->w, sql, -1, st, NULL) != SQLITE_OK)
        return db_fail(q->w, err, "prepare");
    return VL_OK;
}

static int insert_sweep_row(struct srv_queue *q, const struct srv_sweep_submit *s, int64_t now,
                            struct vl_error *err)
{
    sqlite3_stmt *st = NULL;
    int rc = wprep_once(q,
                        "INSERT INTO sweeps(id, name, mode, parameters_json, n_jobs, priority, "
                        "token_name, created_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                        &st, err);
    if (rc != VL_OK)
        return rc;
    int b = bind_text(st, 1, s->id);
    b |= bind_text(st, 2, s->name);
    b |= bind_text(st, 3, s->mode);
    b |= bind_text(st, 4, s->parameters_json);
    b |= sqlite3_bind_int64(st, 5, (sqlite3_int64)s->n);
    b |= sqlite3_bind_int(st, 6, s->priority);
    b |= bind_text(st, 7, s->token_name);
    b |= sqlite3_bind_int64(st, 8, now);
    if (b != SQLITE_OK || sqlite3_step(st) != SQLITE_DONE)
        rc = db_fail(q->w, err, "insert sweep");
    sqlite3_finalize(st);
    return rc;
}

static int insert_sweep_jobs(struct srv_queue *q, const struct srv_sweep_submit *s, int64_t now,
                             struct vl_error *err)
{
    sqlite3_stmt *st = NULL;
    int rc = wprep_once(q,
                        "INSERT INTO jobs(id, name, state, spec_json, spec_sha256, attempt, "
                        "max_attempts, created_ms, priority, token_name, sweep_id, sweep_index, "
                        "sweep_values, callback_url, callback_started) VALUES (?1, ?2, 'queued', "
                        "?3, ?4, 1, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)",
                        &st, err);
    for (size_t k = 0; rc == VL_OK && k < s->n; k++) {
        const struct srv_sweep_job *j = &s->jobs[k];
        char name[300];
        snprintf(name, sizeof name, "%.250s #%zu", s->name, k);
        int b = sqlite3_reset(st); /* the previous step was DONE: SQLITE_OK */
        b |= bind_text(st, 1, j->id);
        b |= bind_text(st, 2, name);
        b |= sqlite3_bind_text(st, 3, j->spec_json, (int)j->spec_len, SQLITE_TRANSIENT);
        b |= bind_text(st, 4, j->spec_sha256);
        b |= sqlite3_bind_int(st, 5, q->o.max_attempts);
        b |= sqlite3_bind_int64(st, 6, now);
        b |= sqlite3_bind_int(st, 7, s->priority);
        b |= bind_text(st, 8, s->token_name);
        b |= bind_text(st, 9, s->id);
        b |= sqlite3_bind_int64(st, 10, (sqlite3_int64)k);
        b |= bind_text(st, 11, j->values_json);
        b |= bind_text(st, 12, s->callback_url);
        b |= sqlite3_bind_int(st, 13, s->callback_started);
        if (b != SQLITE_OK || sqlite3_step(st) != SQLITE_DONE)
            rc = db_fail(q->w, err, "insert sweep job");
    }
    sqlite3_finalize(st);
    return rc;
}

static int op_submit_sweep(struct srv_queue *q, struct op *op)
{
    const struct srv_sweep_submit *s = op->arg;
    int64_t now = srv_now_ms();
    op->changed_all = 1;
    if (q->n_queued_pending + (long)s->n > q->o.max_queued)
        return SRV_Q_FULL;
    if (s->token_name != NULL && s->token_cap > 0) {
        int64_t mine = 0;
        int rc = token_queued(q, s->token_name, &mine, &op->err);
        if (rc != VL_OK)
            return rc;
        if (mine + (int64_t)s->n > s->token_cap)
            return SRV_Q_TOKEN_FULL;
    }
    /* any failure below returns VL_EIO, and the writer rolls the whole operation back */
    int rc = insert_sweep_row(q, s, now, &op->err);
    if (rc == VL_OK)
        rc = insert_sweep_jobs(q, s, now, &op->err);
    if (rc == VL_OK)
        op->dq = (long)s->n;
    return rc;
}

int srv_queue_submit_sweep(struct srv_queue *q, const struct srv_sweep_submit *s,
                           struct vl_error *err)
{
    return run_op_x(q, op_submit_sweep, (void *)s, err, 0);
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
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(db, "SELECT state, count(*) FROM jobs WHERE sweep_id=?1 GROUP BY state",
                           -1, &st, NULL) != SQLITE_OK)
        return db_fail(db, err, "sweep counts");
    int s = bind_text(st, 1, id) == SQLITE_OK ? SQLITE_ROW : SQLITE_ERROR;
    while (s == SQLITE_ROW && (s = sqlite3_step(st)) == SQLITE_ROW) {
        int k = srv_state_from_name(col_text(st, 0));
        if (k >= 0)
            counts[k] = (long)sqlite3_column_int64(st, 1);
    }
    sqlite3_finalize(st);
    return s == SQLITE_DONE ? VL_OK : db_fail(db, err, "sweep counts");
}

int srv_queue_sweep_get(struct srv_queue *q, const char *id, struct srv_sweep_rec **out,
                        struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    sqlite3_stmt *st = NULL;
    struct srv_sweep_rec *w = NULL;
    *out = NULL;
    CHECK(rget(q, &r, err));
    if (sqlite3_prepare_v2(r->db, "SELECT id, name, mode, parameters_json, n_jobs, priority, "
                           "token_name, created_ms FROM sweeps WHERE id=?1", -1, &st,
                           NULL) != SQLITE_OK)
        FAIL(err, VL_EIO, "sweep: %s", sqlite3_errmsg(r->db));
    if (bind_text(st, 1, id) != SQLITE_OK)
        FAIL(err, VL_EIO, "sweep: %s", sqlite3_errmsg(r->db));
    int s = sqlite3_step(st);
    if (s == SQLITE_DONE)
        FAIL(err, SRV_Q_NOTFOUND, "no such sweep");
    if (s != SQLITE_ROW)
        FAIL(err, VL_EIO, "sweep: %s", sqlite3_errmsg(r->db));
    w = calloc(1, sizeof *w);
    if (w == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    snprintf(w->id, sizeof w->id, "%s", col_text(st, 0));
    w->name = col_dup(st, 1);
    w->mode = col_dup(st, 2);
    w->parameters_json = col_dup(st, 3);
    w->n_jobs = (long)sqlite3_column_int64(st, 4);
    w->priority = sqlite3_column_int(st, 5);
    w->token_name = col_dup(st, 6);
    w->created_ms = sqlite3_column_int64(st, 7);
    if (w->name == NULL || w->mode == NULL || w->parameters_json == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    CHECK(sweep_counts(r->db, id, w->counts, err));
    *out = w;
    w = NULL;
cleanup:
    srv_sweep_rec_free(w);
    sqlite3_finalize(st);
    if (r != NULL)
        rput(q, r);
    return rc;
}

int srv_queue_sweep_jobs(struct srv_queue *q, const char *id, struct srv_job ***out, int *n,
                         struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    sqlite3_stmt *st = NULL;
    struct srv_job **jobs = NULL;
    int cnt = 0, cap = 0;
    *out = NULL;
    *n = 0;
    char cols[1024], sql[1400];
    snprintf(cols, sizeof cols, JOB_COLS, "NULL");
    snprintf(sql, sizeof sql, "SELECT %s FROM jobs WHERE sweep_id=?1 ORDER BY sweep_index", cols);
    CHECK(rget(q, &r, err));
    if (sqlite3_prepare_v2(r->db, sql, -1, &st, NULL) != SQLITE_OK)
        FAIL(err, VL_EIO, "sweep jobs: %s", sqlite3_errmsg(r->db));
    if (bind_text(st, 1, id) != SQLITE_OK)
        FAIL(err, VL_EIO, "sweep jobs: %s", sqlite3_errmsg(r->db));
    int s;
    while ((s = sqlite3_step(st)) == SQLITE_ROW) {
        if (cnt == cap) {
            int nc = cap ? cap * 2 : 64;
            struct srv_job **nj = realloc(jobs, (size_t)nc * sizeof *nj);
            if (nj == NULL)
                FAIL(err, VL_ENOMEM, "out of memory");
            jobs = nj;
            cap = nc;
        }
        jobs[cnt] = job_from_row(st);
        if (jobs[cnt] == NULL)
            FAIL(err, VL_ENOMEM, "out of memory");
        cnt++;
    }
    if (s != SQLITE_DONE)
        FAIL(err, VL_EIO, "sweep jobs: %s", sqlite3_errmsg(r->db));
    *out = jobs;
    *n = cnt;
    jobs = NULL;
cleanup:
    srv_jobs_free(jobs, cnt);
    sqlite3_finalize(st);
    if (r != NULL)
        rput(q, r);
    return rc;
}

struct sweep_cancel_arg {
    const char *id;
    char *running;
    int n_running, n_canceled;
};

/* The ids of the sweep's running jobs into a->running. */
static int sweep_running(struct srv_queue *q, struct sweep_cancel_arg *a, struct vl_error *err)
{
    sqlite3_stmt *st = NULL;
    int rc = wprep_once(q, "SELECT id FROM jobs WHERE sweep_id=?1 AND state='running'", &st, err);
    if (rc != VL_OK)
        return rc;
    int cap = 0;
    int s = bind_text(st, 1, a->id) == SQLITE_OK ? SQLITE_ROW : SQLITE_ERROR;
    while (rc == VL_OK && s == SQLITE_ROW && (s = sqlite3_step(st)) == SQLITE_ROW) {
        if (a->n_running == cap) {
            cap = cap ? cap * 2 : 16;
            char *nr = realloc(a->running, (size_t)cap * (SRV_ID_LEN + 1));
            if (nr == NULL) {
                rc = VL_FAIL(err, VL_ENOMEM, "out of memory");
                break;
            }
            a->running = nr;
        }
        snprintf(a->running + (size_t)a->n_running * (SRV_ID_LEN + 1), SRV_ID_LEN + 1, "%s",
                 col_text(st, 0));
        a->n_running++;
    }
    if (rc == VL_OK && s != SQLITE_DONE)
        rc = db_fail(q->w, err, "sweep cancel");
    sqlite3_finalize(st);
    return rc;
}

static int op_sweep_cancel(struct srv_queue *q, struct op *op)
{
    struct sweep_cancel_arg *a = op->arg;
    sqlite3_stmt *st = NULL;
    op->changed_all = 1;
    int rc = wprep_once(q, "SELECT 1 FROM sweeps WHERE id=?1", &st, &op->err);
    if (rc != VL_OK)
        return rc;
    int s = bind_text(st, 1, a->id) == SQLITE_OK ? sqlite3_step(st) : SQLITE_ERROR;
    sqlite3_finalize(st);
    if (s == SQLITE_DONE)
        return SRV_Q_NOTFOUND;
    if (s != SQLITE_ROW)
        return db_fail(q->w, &op->err, "sweep cancel");
    rc = sweep_running(q, a, &op->err);
    if (rc == VL_OK)
        rc = wprep_once(q, "UPDATE jobs SET state='canceled', finished_ms=?2, cancel_requested=1,"
                        " row_version=row_version+1 WHERE sweep_id=?1 AND state='queued'",
                        &st, &op->err);
    if (rc != VL_OK)
        return rc;
    int b = bind_text(st, 1, a->id) | sqlite3_bind_int64(st, 2, srv_now_ms());
    s = b == SQLITE_OK ? sqlite3_step(st) : SQLITE_ERROR;
    sqlite3_finalize(st);
    if (s != SQLITE_DONE)
        return db_fail(q->w, &op->err, "sweep cancel");
    a->n_canceled = sqlite3_changes(q->w);
    op->dq = -(long)a->n_canceled;
    rc = wprep_once(q, "UPDATE jobs SET state='canceling', cancel_requested=1, "
                    "row_version=row_version+1 WHERE sweep_id=?1 AND state='running'",
                    &st, &op->err);
    if (rc != VL_OK)
        return rc;
    s = bind_text(st, 1, a->id) == SQLITE_OK ? sqlite3_step(st) : SQLITE_ERROR;
    sqlite3_finalize(st);
    return s == SQLITE_DONE ? VL_OK : db_fail(q->w, &op->err, "sweep cancel");
}

int srv_queue_sweep_cancel(struct srv_queue *q, const char *id, char **running, int *n_running,
                           int *n_canceled, struct vl_error *err)
{
    struct sweep_cancel_arg a = {id, NULL, 0, 0};
    int rc = run_op_x(q, op_sweep_cancel, &a, err, 0);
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

int srv_queue_finished(struct srv_queue *q, const struct srv_finished_ref *after, int64_t before,
                       int limit, struct srv_finished_ref **out, int *n, struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    sqlite3_stmt *st = NULL;
    struct srv_finished_ref *f = NULL;
    int cnt = 0;
    *out = NULL;
    *n = 0;
    CHECK(rget(q, &r, err));
    if (sqlite3_prepare_v2(r->db,
                           "SELECT id, finished_ms, seq FROM jobs WHERE state IN "
                           "('succeeded','failed','canceled') AND finished_ms < ?1 AND "
                           "(finished_ms, seq) > (?2, ?3) ORDER BY finished_ms, seq LIMIT ?4",
                           -1, &st, NULL) != SQLITE_OK)
        FAIL(err, VL_EIO, "finished: %s", sqlite3_errmsg(r->db));
    int b = sqlite3_bind_int64(st, 1, before);
    b |= sqlite3_bind_int64(st, 2, after->finished_ms);
    b |= sqlite3_bind_int64(st, 3, after->seq);
    b |= sqlite3_bind_int(st, 4, limit);
    if (b != SQLITE_OK)
        FAIL(err, VL_EIO, "finished: %s", sqlite3_errmsg(r->db));
    f = calloc((size_t)limit, sizeof *f);
    if (f == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    int s = SQLITE_DONE;
    while (cnt < limit && (s = sqlite3_step(st)) == SQLITE_ROW) {
        snprintf(f[cnt].id, sizeof f[cnt].id, "%s", col_text(st, 0));
        f[cnt].finished_ms = sqlite3_column_int64(st, 1);
        f[cnt].seq = sqlite3_column_int64(st, 2);
        cnt++;
    }
    if (cnt < limit && s != SQLITE_DONE)
        FAIL(err, VL_EIO, "finished: %s", sqlite3_errmsg(r->db));
    *out = f;
    *n = cnt;
    f = NULL;
cleanup:
    free(f);
    sqlite3_finalize(st);
    if (r != NULL)
        rput(q, r);
    return rc;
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

int srv_queue_deliveries_due(struct srv_queue *q, int64_t now_ms, int limit,
                             struct srv_delivery **out, int *n, struct vl_error *err)
{
    int rc = VL_OK;
    struct rconn *r = NULL;
    sqlite3_stmt *st = NULL;
    struct srv_delivery *d = NULL;
    int cnt = 0;
    *out = NULL;
    *n = 0;
    CHECK(rget(q, &r, err));
    if (sqlite3_prepare_v2(r->db,
                           "SELECT seq, job_id, event, url, body, attempts FROM deliveries "
                           "WHERE state = 'pending' AND next_ms <= ?1 ORDER BY next_ms, seq "
                           "LIMIT ?2",
                           -1, &st, NULL) != SQLITE_OK)
        FAIL(err, VL_EIO, "deliveries: %s", sqlite3_errmsg(r->db));
    if ((sqlite3_bind_int64(st, 1, now_ms) | sqlite3_bind_int(st, 2, limit)) != SQLITE_OK)
        FAIL(err, VL_EIO, "deliveries: %s", sqlite3_errmsg(r->db));
    d = calloc((size_t)limit, sizeof *d);
    if (d == NULL)
        FAIL(err, VL_ENOMEM, "out of memory");
    int s = SQLITE_DONE;
    while (cnt < limit && (s = sqlite3_step(st)) == SQLITE_ROW) {
        struct srv_delivery *x = &d[cnt++];
        x->seq = sqlite3_column_int64(st, 0);
        snprintf(x->job_id, sizeof x->job_id, "%s", col_text(st, 1));
        x->event = col_dup(st, 2);
        x->url = col_dup(st, 3);
        x->body = col_dup(st, 4);
        x->attempts = sqlite3_column_int(st, 5);
        if (x->event == NULL || x->url == NULL || x->body == NULL)
            FAIL(err, VL_ENOMEM, "out of memory");
    }
    if (cnt < limit && s != SQLITE_DONE)
        FAIL(err, VL_EIO, "deliveries: %s", sqlite3_errmsg(r->db));
    *out = d;
    *n = cnt;
    d = NULL;
cleanup:
    srv_deliveries_free(d, cnt);
    sqlite3_finalize(st);
    if (r != NULL)
        rput(q, r);
    return rc;
}

struct delivery_arg {
    const struct srv_delivery *d;
    const char *state;
    int status;
    const char *error;
    int64_t next_ms;
};

static int op_delivery(struct srv_queue *q, struct op *op)
{
    struct delivery_arg *a = op->arg;
    sqlite3_stmt *st = NULL;
    snprintf(op->changed, sizeof op->changed, "%s", a->d->job_id);
    int rc = wprep_once(q,
                        "UPDATE deliveries SET state = ?2, attempts = attempts + 1, last_ms = ?3,"
                        " last_status = ?4, last_error = ?5, next_ms = ?6 WHERE seq = ?1 AND"
                        " state = 'pending'",
                        &st, &op->err);
    if (rc != VL_OK)
        return rc;
    int b = sqlite3_bind_int64(st, 1, a->d->seq);
    b |= bind_text(st, 2, a->state);
    b |= sqlite3_bind_int64(st, 3, srv_now_ms());
    b |= a->status > 0 ? sqlite3_bind_int(st, 4, a->status) : sqlite3_bind_null(st, 4);
    b |= bind_text(st, 5, a->error);
    b |= sqlite3_bind_int64(st, 6, a->next_ms);
    int s = b == SQLITE_OK ? sqlite3_step(st) : SQLITE_ERROR;
    sqlite3_finalize(st);
    if (s != SQLITE_DONE)
        return db_fail(q->w, &op->err, "delivery");
    /* the job's resource shows the log: a new version; a removed job's finished delivery
     * goes with it */
    rc = wprep_once(q,
                    "UPDATE jobs SET row_version = row_version + 1 WHERE id = ?1", &st, &op->err);
    if (rc != VL_OK)
        return rc;
    s = bind_text(st, 1, a->d->job_id) == SQLITE_OK ? sqlite3_step(st) : SQLITE_ERROR;
    sqlite3_finalize(st);
    if (s != SQLITE_DONE)
        return db_fail(q->w, &op->err, "delivery");
    rc = wprep_once(q,
                    "DELETE FROM deliveries WHERE seq = ?1 AND state <> 'pending' AND NOT EXISTS"
                    " (SELECT 1 FROM jobs WHERE id = ?2)",
                    &st, &op->err);
    if (rc != VL_OK)
        return rc;
    b = sqlite3_bind_int64(st, 1, a->d->seq) | bind_text(st, 2, a->d->job_id);
    s = b == SQLITE_OK ? sqlite3_step(st) : SQLITE_ERROR;
    sqlite3_finalize(st);
    return s == SQLITE_DONE ? VL_OK : db_fail(q->w, &op->err, "delivery");
}

int srv_queue_delivery_result(struct srv_queue *q, const struct srv_delivery *d,
                              const char *state, int status, const char *error, int64_t next_ms,
                              struct vl_error *err)
{
    struct delivery_arg a = {d, state, status, error, next_ms};
    return run_op(q, op_delivery, &a, err);
}

/* A running job whose worker died alone goes back to queued with attempt + 1 while attempts
 * remain (the next attempt resumes from its checkpoint). */
static int op_retry(struct srv_queue *q, struct op *op)
{
    const char *id = op->arg;
    snprintf(op->changed, sizeof op->changed, "%s", id);
    sqlite3_stmt *st = NULL;
    int rc = wprep_once(q,
                        "UPDATE jobs SET state='queued', attempt=attempt+1, started_ms=NULL, "
                        "finished_ms=NULL, worker_pid=NULL, worker_start_ticks=NULL, "
                        "backend_job_id=NULL, progress_fraction=NULL, progress_step=NULL, "
                        "progress_message=NULL, progress_ms=NULL, row_version=row_version+1 "
                        "WHERE id=?1 AND state='running' AND attempt<max_attempts",
                        &st, &op->err);
    if (rc != VL_OK)
        return rc;
    if (bind_text(st, 1, id) != SQLITE_OK) {
        rc = db_fail(q->w, &op->err, "retry bind");
    } else if (sqlite3_step(st) != SQLITE_DONE) {
        rc = db_fail(q->w, &op->err, "retry");
    } else if (sqlite3_changes(q->w) == 0) {
        rc = SRV_Q_STATE;
    } else {
        op->dq = 1;
    }
    sqlite3_finalize(st);
    return rc;
}

int srv_queue_retry(struct srv_queue *q, const char *id, struct vl_error *err)
{
    return run_op(q, op_retry, (void *)id, err);
}
