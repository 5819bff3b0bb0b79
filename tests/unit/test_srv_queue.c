/* SPDX-License-Identifier: MIT */
/* test_srv_queue.c: the SQLite job store on a real database file: submission, idempotency
 * (replay and conflict), the queue-depth limit, FIFO claims, cancel and delete by state,
 * finish, keyset pagination, start-up recovery (requeue with attempt + 1, `lost` after the
 * last attempt, canceling -> canceled, stray callback), migration from schema v1, refusal of
 * a newer schema, durability across close/reopen, and group commit under concurrent writers. */
#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sha256.h"
#include "srv_queue.h"
#include "srv_util.h"
#include "unit.h"
#include "velum/fault.h"

static char dir[64];
static char dbpath[128];

static void fresh(void)
{
    if (dir[0] != '\0')
        srv_rmtree(dir, NULL);
    snprintf(dir, sizeof dir, "/tmp/velum-q-XXXXXX");
    if (mkdtemp(dir) == NULL)
        abort();
    snprintf(dbpath, sizeof dbpath, "%s/velum.db", dir);
}

static struct srv_queue *open_q(long max_queued, int max_attempts)
{
    struct srv_queue_opts o = {dbpath, max_queued, max_attempts, 3600};
    struct srv_queue *q = NULL;
    struct vl_error err = {0};
    int rc = srv_queue_open(&o, &q, &err);
    if (rc != VL_OK)
        fprintf(stderr, "open: %s\n", err.msg);
    return q;
}

static int submit(struct srv_queue *q, const char *spec, const char *key, char id[27],
                  char existing[27])
{
    struct srv_submit s;
    memset(&s, 0, sizeof s);
    char sha[65];
    srv_sha256_hex_of(spec, strlen(spec), sha);
    if (srv_id_new(id, NULL) != VL_OK)
        return -1;
    s.id = id;
    s.name = "t";
    s.spec_json = spec;
    s.spec_len = strlen(spec);
    s.spec_sha256 = sha;
    s.idem_key = key;
    struct vl_error err = {0};
    return srv_queue_submit(q, &s, existing, &err);
}

/* Submits "{}" with a priority. */
static int submit_prio(struct srv_queue *q, int priority, char id[27])
{
    struct srv_submit s;
    memset(&s, 0, sizeof s);
    char sha[65], ex[27];
    srv_sha256_hex_of("{}", 2, sha);
    if (srv_id_new(id, NULL) != VL_OK)
        return -1;
    s.id = id;
    s.name = "p";
    s.spec_json = "{}";
    s.spec_len = 2;
    s.spec_sha256 = sha;
    s.priority = priority;
    struct vl_error err = {0};
    return srv_queue_submit(q, &s, ex, &err);
}

static enum srv_state state_of(struct srv_queue *q, const char *id)
{
    struct srv_job *j = NULL;
    struct vl_error err = {0};
    if (srv_queue_get(q, id, &j, &err) != VL_OK)
        return SRV_NSTATES;
    enum srv_state s = j->state;
    srv_job_free(j);
    return s;
}

TEST(submit_get_idempotency)
{
    fresh();
    struct srv_queue *q = open_q(100, 3);
    EXPECT(q != NULL);
    if (q == NULL)
        return;
    char id[27], ex[27], id2[27], id3[27];
    EXPECT(submit(q, "{\"a\":1}", "key-1", id, ex) == VL_OK);
    struct srv_job *j = NULL;
    struct vl_error err = {0};
    EXPECT(srv_queue_get(q, id, &j, &err) == VL_OK);
    if (j != NULL) {
        EXPECT(j->state == SRV_QUEUED);
        EXPECT(j->attempt == 1 && j->max_attempts == 3);
        EXPECT(strcmp(j->spec_json, "{\"a\":1}") == 0);
        EXPECT(j->created_ms > 0 && j->started_ms == 0);
        EXPECT(j->row_version == 1);
    }
    srv_job_free(j);
    EXPECT(submit(q, "{\"a\":1}", "key-1", id2, ex) == SRV_Q_REPLAY);
    EXPECT(strcmp(ex, id) == 0);
    EXPECT(submit(q, "{\"a\":2}", "key-1", id3, ex) == SRV_Q_CONFLICT);
    EXPECT(strcmp(ex, id) == 0);
    char lid[27], lsha[65];
    EXPECT(srv_queue_idem_lookup(q, "key-1", lid, lsha, &err) == VL_OK);
    EXPECT(strcmp(lid, id) == 0);
    EXPECT(srv_queue_idem_lookup(q, "key-2", lid, lsha, &err) == SRV_Q_NOTFOUND);
    EXPECT(srv_queue_get(q, id2, &j, &err) == SRV_Q_NOTFOUND);
    long counts[SRV_NSTATES];
    EXPECT(srv_queue_counts(q, counts, &err) == VL_OK);
    EXPECT(counts[SRV_QUEUED] == 1);
    srv_queue_close(q);
}

TEST(queue_limit_and_claim)
{
    fresh();
    struct srv_queue *q = open_q(3, 3);
    if (q == NULL)
        return;
    char ids[5][27], ex[27];
    EXPECT(submit(q, "{}", NULL, ids[0], ex) == VL_OK);
    EXPECT(submit(q, "{}", NULL, ids[1], ex) == VL_OK);
    EXPECT(submit(q, "{}", NULL, ids[2], ex) == VL_OK);
    EXPECT(submit(q, "{}", NULL, ids[3], ex) == SRV_Q_FULL);
    struct srv_job *j = NULL;
    struct vl_error err = {0};
    EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
    EXPECT(j != NULL && strcmp(j->id, ids[0]) == 0); /* oldest first */
    if (j != NULL)
        EXPECT(j->state == SRV_RUNNING && j->started_ms > 0);
    srv_job_free(j);
    /* a claim frees a queue slot */
    EXPECT(submit(q, "{}", NULL, ids[4], ex) == VL_OK);
    EXPECT(submit(q, "{}", NULL, ids[3], ex) == SRV_Q_FULL);
    /* cancel: queued -> canceled, running -> canceling, again -> canceling */
    EXPECT(srv_queue_cancel(q, ids[1], &err) == SRV_Q_CANCELED);
    EXPECT(state_of(q, ids[1]) == SRV_CANCELED);
    EXPECT(srv_queue_cancel(q, ids[1], &err) == SRV_Q_STATE);
    EXPECT(srv_queue_cancel(q, ids[0], &err) == SRV_Q_CANCELING);
    EXPECT(srv_queue_cancel(q, ids[0], &err) == SRV_Q_CANCELING);
    EXPECT(state_of(q, ids[0]) == SRV_CANCELING);
    EXPECT(srv_queue_cancel(q, "aaaaaaaaaaaaaaaaaaaaaaaaaa", &err) == SRV_Q_NOTFOUND);
    /* delete only when finished */
    EXPECT(srv_queue_delete(q, ids[0], &err) == SRV_Q_STATE);
    struct srv_finish f = {SRV_CANCELED, NULL, NULL, "{\"steps\":3}", 1, 5, 0};
    EXPECT(srv_queue_finish(q, ids[0], &f, &err) == VL_OK);
    EXPECT(srv_queue_finish(q, ids[0], &f, &err) == SRV_Q_STATE); /* only once */
    EXPECT(srv_queue_get(q, ids[0], &j, &err) == VL_OK);
    if (j != NULL) {
        EXPECT(j->state == SRV_CANCELED && j->finished_ms > 0);
        EXPECT(j->has_exit && j->exit_code == 5);
        EXPECT(j->summary_json != NULL && strcmp(j->summary_json, "{\"steps\":3}") == 0);
    }
    srv_job_free(j);
    EXPECT(srv_queue_delete(q, ids[0], &err) == VL_OK);
    EXPECT(state_of(q, ids[0]) == SRV_NSTATES);
    EXPECT(srv_queue_delete(q, ids[0], &err) == SRV_Q_NOTFOUND);
    /* claim the rest, then the queue is empty */
    EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
    EXPECT(j != NULL && strcmp(j->id, ids[2]) == 0);
    srv_job_free(j);
    EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
    srv_job_free(j);
    EXPECT(srv_queue_claim(q, &j, &err) == SRV_Q_NOTFOUND);
    /* failure kinds are checked by the table */
    struct srv_finish bad = {SRV_FAILED, "exploded", "x", NULL, 0, 0, 0};
    EXPECT(srv_queue_finish(q, ids[2], &bad, &err) == VL_EIO);
    struct srv_finish ok = {SRV_FAILED, "diverged", "non-finite residual", NULL, 1, 3, 0};
    struct vl_error err2 = {0};
    EXPECT(srv_queue_finish(q, ids[2], &ok, &err2) == VL_OK);
    EXPECT(srv_queue_progress(q, ids[4], 0.5, 10, "half", &err2) == VL_OK);
    EXPECT(srv_queue_get(q, ids[4], &j, &err2) == VL_OK);
    if (j != NULL) {
        EXPECT(j->has_progress && j->fraction == 0.5 && j->step == 10);
        EXPECT(j->message != NULL && strcmp(j->message, "half") == 0);
    }
    srv_job_free(j);
    srv_queue_close(q);
}

TEST(pagination)
{
    fresh();
    struct srv_queue *q = open_q(1000, 3);
    if (q == NULL)
        return;
    char ids[25][27], ex[27];
    for (int i = 0; i < 25; i++)
        EXPECT(submit(q, "{}", NULL, ids[i], ex) == VL_OK);
    struct vl_error err = {0};
    for (int i = 0; i < 5; i++)
        EXPECT(srv_queue_cancel(q, ids[i * 5], &err) == SRV_Q_CANCELED);
    /* all, 10 per page, newest first, every id once */
    int seen = 0, pages = 0;
    int64_t before = 0;
    int more = 1;
    while (more) {
        struct srv_job **jobs = NULL;
        int n = 0;
        EXPECT(srv_queue_list(q, before, 0, 10, &jobs, &n, &more, &err) == VL_OK);
        for (int i = 0; i < n; i++) {
            EXPECT(strcmp(jobs[i]->id, ids[24 - seen]) == 0);
            EXPECT(jobs[i]->spec_json == NULL); /* summaries carry no spec */
            seen++;
        }
        if (n > 0)
            before = jobs[n - 1]->seq;
        srv_jobs_free(jobs, n);
        pages++;
        if (pages > 10)
            break;
    }
    EXPECT(seen == 25 && pages == 3);
    /* filtered */
    struct srv_job **jobs = NULL;
    int n = 0;
    EXPECT(srv_queue_list(q, 0, 1u << SRV_CANCELED, 100, &jobs, &n, &more, &err) == VL_OK);
    EXPECT(n == 5 && !more);
    for (int i = 0; i < n; i++)
        EXPECT(jobs[i]->state == SRV_CANCELED);
    srv_jobs_free(jobs, n);
    srv_queue_close(q);
}

static int strays;
static void on_stray(int64_t pid, int64_t ticks, void *ctx)
{
    (void)ctx;
    if (pid == 4242 && ticks == 77)
        strays++;
}

TEST(recovery)
{
    fresh();
    struct srv_queue *q = open_q(100, 2);
    if (q == NULL)
        return;
    char a[27], b[27], c[27], ex[27];
    EXPECT(submit(q, "{}", NULL, a, ex) == VL_OK);
    EXPECT(submit(q, "{}", NULL, b, ex) == VL_OK);
    EXPECT(submit(q, "{}", NULL, c, ex) == VL_OK);
    struct srv_job *j = NULL;
    struct vl_error err = {0};
    for (int i = 0; i < 3; i++) {
        EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
        srv_job_free(j);
    }
    EXPECT(srv_queue_set_worker(q, a, 4242, 77, &err) == VL_OK);
    EXPECT(srv_queue_cancel(q, c, &err) == SRV_Q_CANCELING);
    srv_queue_close(q); /* the "daemon" dies with a, b running and c canceling */

    q = open_q(100, 2);
    if (q == NULL)
        return;
    int requeued = 0, lost = 0, canceled = 0;
    strays = 0;
    EXPECT(srv_queue_recover(q, on_stray, NULL, &requeued, &lost, &canceled, &err) == VL_OK);
    EXPECT(requeued == 2 && lost == 0 && canceled == 1 && strays == 1);
    EXPECT(state_of(q, c) == SRV_CANCELED);
    EXPECT(srv_queue_get(q, a, &j, &err) == VL_OK);
    if (j != NULL)
        EXPECT(j->state == SRV_QUEUED && j->attempt == 2 && j->worker_pid == 0);
    srv_job_free(j);
    /* second death while running: attempts (2) are used up -> failed/lost */
    EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
    srv_job_free(j);
    srv_queue_close(q);
    q = open_q(100, 2);
    if (q == NULL)
        return;
    EXPECT(srv_queue_recover(q, on_stray, NULL, &requeued, &lost, &canceled, &err) == VL_OK);
    EXPECT(requeued == 0 && lost == 1 && canceled == 0);
    EXPECT(srv_queue_get(q, a, &j, &err) == VL_OK);
    if (j != NULL) {
        EXPECT(j->state == SRV_FAILED && j->finished_ms > 0);
        EXPECT(j->failure_kind != NULL && strcmp(j->failure_kind, "lost") == 0);
    }
    srv_job_free(j);
    EXPECT(state_of(q, b) == SRV_QUEUED); /* b is still queued: the queue count includes it */
    long counts[SRV_NSTATES];
    EXPECT(srv_queue_counts(q, counts, &err) == VL_OK);
    EXPECT(counts[SRV_QUEUED] == 1 && counts[SRV_RUNNING] == 0);
    /* requeue on drain keeps the attempt */
    EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
    int att = j ? j->attempt : -1;
    srv_job_free(j);
    EXPECT(srv_queue_requeue(q, b, &err) == VL_OK);
    EXPECT(srv_queue_get(q, b, &j, &err) == VL_OK);
    if (j != NULL)
        EXPECT(j->state == SRV_QUEUED && j->attempt == att);
    srv_job_free(j);
    srv_queue_close(q);
}

TEST(migrations)
{
    fresh();
    /* a version-1 database made by hand, with one job in it */
    sqlite3 *db = NULL;
    EXPECT(sqlite3_open(dbpath, &db) == SQLITE_OK);
    EXPECT(sqlite3_exec(db, srv_queue_migration_sql(1), NULL, NULL, NULL) == SQLITE_OK);
    EXPECT(sqlite3_exec(db,
                        "INSERT INTO jobs(id,state,spec_json,spec_sha256,max_attempts,created_ms)"
                        " VALUES('aaaaaaaaaaaaaaaaaaaaaaaaaa','queued','{}','x',3,1);"
                        "PRAGMA user_version=1;",
                        NULL, NULL, NULL) == SQLITE_OK);
    sqlite3_close(db);
    struct srv_queue *q = open_q(100, 3);
    EXPECT(q != NULL);
    EXPECT(state_of(q, "aaaaaaaaaaaaaaaaaaaaaaaaaa") == SRV_QUEUED);
    {
        struct srv_job *j = NULL;
        struct vl_error e0 = {0};
        EXPECT(srv_queue_get(q, "aaaaaaaaaaaaaaaaaaaaaaaaaa", &j, &e0) == VL_OK);
        EXPECT(j != NULL && j->priority == 0); /* migrated rows get the default */
        srv_job_free(j);
    }
    srv_queue_close(q);
    EXPECT(sqlite3_open(dbpath, &db) == SQLITE_OK);
    sqlite3_stmt *st = NULL;
    EXPECT(sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &st, NULL) == SQLITE_OK);
    EXPECT(sqlite3_step(st) == SQLITE_ROW);
    EXPECT(sqlite3_column_int(st, 0) == srv_queue_schema_version());
    sqlite3_finalize(st);
    EXPECT(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &st, NULL) == SQLITE_OK);
    EXPECT(sqlite3_step(st) == SQLITE_ROW);
    EXPECT(strcmp((const char *)sqlite3_column_text(st, 0), "wal") == 0);
    sqlite3_finalize(st);
    /* a STRICT table refuses a wrong type */
    EXPECT(sqlite3_exec(db, "UPDATE jobs SET attempt='many'", NULL, NULL, NULL) != SQLITE_OK);
    /* a database from the future is refused */
    EXPECT(sqlite3_exec(db, "PRAGMA user_version=999", NULL, NULL, NULL) == SQLITE_OK);
    sqlite3_close(db);
    struct srv_queue_opts o = {dbpath, 100, 3, 3600};
    struct vl_error err = {0};
    q = NULL;
    EXPECT(srv_queue_open(&o, &q, &err) == VL_EIO);
    EXPECT(q == NULL && strstr(err.msg, "newer") != NULL);
}

/* Claims take the highest priority first and FIFO within one priority; the bounds are
 * enforced by the table itself as well. */
TEST(priority_order)
{
    fresh();
    struct srv_queue *q = open_q(100, 3);
    if (q == NULL)
        return;
    static const int prio[6] = {0, 5, -3, 5, 0, 1000};
    static const int order[6] = {5, 1, 3, 0, 4, 2}; /* indices into prio, as claimed */
    char ids[6][27];
    for (int i = 0; i < 6; i++)
        EXPECT(submit_prio(q, prio[i], ids[i]) == VL_OK);
    for (int k = 0; k < 6; k++) {
        struct srv_job *j = NULL;
        struct vl_error err = {0};
        EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
        EXPECT(j != NULL && strcmp(j->id, ids[order[k]]) == 0);
        EXPECT(j != NULL && j->priority == prio[order[k]]);
        srv_job_free(j);
    }
    char bad[27];
    EXPECT(submit_prio(q, SRV_PRIORITY_MAX + 1, bad) == VL_EIO); /* CHECK constraint */
    srv_queue_close(q);
}

struct thr {
    struct srv_queue *q;
    int ok;
};

static void *submitter(void *arg)
{
    struct thr *t = arg;
    for (int i = 0; i < 200; i++) {
        char id[27], ex[27];
        if (submit(t->q, "{\"x\":1}", NULL, id, ex) == VL_OK)
            t->ok++;
    }
    return NULL;
}

TEST(group_commit)
{
    fresh();
    struct srv_queue *q = open_q(100000, 3);
    if (q == NULL)
        return;
    struct thr t[8];
    pthread_t th[8];
    for (int i = 0; i < 8; i++) {
        t[i].q = q;
        t[i].ok = 0;
        pthread_create(&th[i], NULL, submitter, &t[i]);
    }
    int total = 0;
    for (int i = 0; i < 8; i++) {
        pthread_join(th[i], NULL);
        total += t[i].ok;
    }
    EXPECT(total == 1600);
    struct srv_queue_stats s;
    srv_queue_stats(q, &s);
    EXPECT(s.ops == 1600);
    /* 8 concurrent writers share commits: fewer transactions than operations */
    EXPECT(s.batches < s.ops);
    printf("group commit: %llu ops in %llu transactions\n", (unsigned long long)s.ops,
           (unsigned long long)s.batches);
    srv_queue_close(q);
    /* durable: all there after reopening */
    q = open_q(100000, 3);
    long counts[SRV_NSTATES];
    struct vl_error err = {0};
    EXPECT(q != NULL && srv_queue_counts(q, counts, &err) == VL_OK);
    EXPECT(counts[SRV_QUEUED] == 1600);
    srv_queue_close(q);
    srv_rmtree(dir, NULL);
}

/* A recovery whose scan fails part-way (an I/O error on its second row) fails as a whole:
 * VL_EIO with the trace, no counts, every job still as the dead daemon left it; a later
 * recovery then does all of it. */
TEST(recovery_fails_loudly)
{
    fresh();
    struct srv_queue *q = open_q(100, 3);
    if (q == NULL)
        return;
    char a[27], b[27], ex[27];
    EXPECT(submit(q, "{}", NULL, a, ex) == VL_OK);
    EXPECT(submit(q, "{}", NULL, b, ex) == VL_OK);
    struct srv_job *j = NULL;
    struct vl_error err = {0};
    for (int i = 0; i < 2; i++) {
        EXPECT(srv_queue_claim(q, &j, &err) == VL_OK);
        srv_job_free(j);
    }
    srv_queue_close(q);
    q = open_q(100, 3);
    if (q == NULL)
        return;
    int requeued = -1, lost = -1, canceled = -1;
    vl_fault_arm(VL_FAULT_SQLITE_STEP, 2); /* the scan's first row is read, the second fails */
    EXPECT(srv_queue_recover(q, NULL, NULL, &requeued, &lost, &canceled, &err) == VL_EIO);
    vl_fault_arm(VL_FAULT_SQLITE_STEP, 0);
    EXPECT(requeued == 0 && lost == 0 && canceled == 0);
    EXPECT(strstr(err.msg, "recovery scan") != NULL);
    char trace[256];
    vl_error_trace(&err, trace, sizeof trace);
    EXPECT(strstr(trace, "recover_scan:") != NULL && strstr(trace, "srv_queue_recover") != NULL);
    EXPECT(state_of(q, a) == SRV_RUNNING && state_of(q, b) == SRV_RUNNING);
    err = (struct vl_error){0};
    EXPECT(srv_queue_recover(q, NULL, NULL, &requeued, &lost, &canceled, &err) == VL_OK);
    EXPECT(requeued == 2 && lost == 0 && canceled == 0);
    EXPECT(state_of(q, a) == SRV_QUEUED && state_of(q, b) == SRV_QUEUED);
    srv_queue_close(q);
}

int main(void)
{
    RUN(submit_get_idempotency);
    RUN(queue_limit_and_claim);
    RUN(pagination);
    RUN(recovery);
    RUN(recovery_fails_loudly);
    RUN(migrations);
    RUN(priority_order);
    RUN(group_commit);
    UNIT_END();
}
