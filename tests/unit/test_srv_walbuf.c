/* SPDX-License-Identifier: MIT */
/* test_srv_walbuf.c: the job database's VFS (server/srv_walbuf.c) on real database files, in
 * WAL mode with synchronous=FULL as velumd runs it: a reader on the default VFS sees every
 * commit as soon as it returns; a transaction larger than the buffer and than the page cache
 * (spilled to the WAL and read back from it) and checkpoints keep every byte; the WAL writes
 * of a commit reach the kernel as one write; and a process killed with SIGKILL in the middle
 * of its commits loses none that returned. */
#include <signal.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "srv_util.h"
#include "srv_walbuf.h"
#include "unit.h"

static char dir[64];
static char dbpath[128];

static void fresh(void)
{
    if (dir[0] != '\0')
        srv_rmtree(dir, NULL);
    snprintf(dir, sizeof dir, "/tmp/velum-wb-XXXXXX");
    if (mkdtemp(dir) == NULL)
        abort();
    snprintf(dbpath, sizeof dbpath, "%s/t.db", dir);
}

static sqlite3 *open_db(const char *vfs)
{
    sqlite3 *db = NULL;
    if (sqlite3_open_v2(dbpath, &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, vfs) !=
        SQLITE_OK) {
        fprintf(stderr, "open: %s\n", db ? sqlite3_errmsg(db) : "out of memory");
        abort();
    }
    return db;
}

static int exec(sqlite3 *db, const char *sql)
{
    char *msg = NULL;
    int rc = sqlite3_exec(db, sql, NULL, NULL, &msg);
    if (rc != SQLITE_OK)
        fprintf(stderr, "%s: %s\n", sql, msg ? msg : "?");
    sqlite3_free(msg);
    return rc;
}

static long long one(sqlite3 *db, const char *sql)
{
    sqlite3_stmt *st = NULL;
    long long v = -1;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
        v = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return v;
}

static sqlite3 *writer(void)
{
    const char *vfs = srv_walbuf_vfs();
    EXPECT(vfs != NULL);
    sqlite3 *db = open_db(vfs);
    EXPECT(exec(db, "PRAGMA journal_mode=WAL") == SQLITE_OK);
    EXPECT(exec(db, "PRAGMA synchronous=FULL") == SQLITE_OK);
    EXPECT(exec(db, "CREATE TABLE IF NOT EXISTS t(k INTEGER PRIMARY KEY, v BLOB NOT NULL)") ==
           SQLITE_OK);
    return db;
}

/* Rows of n bytes with k = first .. first + count - 1, v = bytes (k * 31 + i) mod 251. */
static int insert(sqlite3 *db, int first, int count, int n)
{
    sqlite3_stmt *st = NULL;
    unsigned char *b = malloc((size_t)n);
    int rc = sqlite3_prepare_v2(db, "INSERT INTO t(k, v) VALUES (?, ?)", -1, &st, NULL);
    for (int k = first; rc == SQLITE_OK && k < first + count; k++) {
        for (int i = 0; i < n; i++)
            b[i] = (unsigned char)((k * 31 + i) % 251);
        sqlite3_bind_int(st, 1, k);
        sqlite3_bind_blob(st, 2, b, n, SQLITE_TRANSIENT);
        rc = sqlite3_step(st) == SQLITE_DONE ? SQLITE_OK : SQLITE_ERROR;
        if (rc != SQLITE_OK)
            fprintf(stderr, "insert %d: %s\n", k, sqlite3_errmsg(db));
        sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    free(b);
    return rc;
}

/* 1 when every row holds the bytes insert() gave it. */
static int rows_intact(sqlite3 *db)
{
    sqlite3_stmt *st = NULL;
    int ok = sqlite3_prepare_v2(db, "SELECT k, v FROM t", -1, &st, NULL) == SQLITE_OK;
    while (ok && sqlite3_step(st) == SQLITE_ROW) {
        int k = sqlite3_column_int(st, 0), n = sqlite3_column_bytes(st, 1);
        const unsigned char *v = sqlite3_column_blob(st, 1);
        for (int i = 0; ok && i < n; i++)
            ok = v[i] == (unsigned char)((k * 31 + i) % 251);
    }
    sqlite3_finalize(st);
    return ok;
}

TEST(commits_visible_and_gathered)
{
    fresh();
    sqlite3 *w = writer();
    sqlite3 *r = open_db(NULL);
    unsigned long long w0, k0, w1, k1;
    int ok = 1;
    srv_walbuf_counts(&w0, &k0);
    for (int c = 0; c < 50 && ok; c++) {
        /* 20 rows of 600 bytes: several table pages per commit */
        ok = exec(w, "BEGIN IMMEDIATE") == SQLITE_OK && insert(w, c * 20, 20, 600) == SQLITE_OK &&
             exec(w, "COMMIT") == SQLITE_OK;
        ok = ok && one(r, "SELECT count(*) FROM t") == (c + 1) * 20;
    }
    srv_walbuf_counts(&w1, &k1);
    EXPECT(ok);
    /* SQLite writes each frame as two writes (header, page); a commit's frames go out as one
     * write, and the WAL's own header once more at its start */
    EXPECT(w1 - w0 >= 2 * 50 * 3);
    EXPECT(k1 - k0 <= 50 + 2);
    EXPECT(rows_intact(r));
    sqlite3_close(r);
    sqlite3_close(w);
}

TEST(spill_and_checkpoint)
{
    fresh();
    sqlite3 *w = writer();
    /* a page cache of 8 pages spills a large transaction's pages to the WAL before its commit,
     * and reads them back from there; 4 MB is more than the buffer */
    EXPECT(exec(w, "PRAGMA cache_size=8") == SQLITE_OK);
    EXPECT(exec(w, "PRAGMA wal_autocheckpoint=16") == SQLITE_OK);
    EXPECT(exec(w, "BEGIN IMMEDIATE") == SQLITE_OK);
    EXPECT(insert(w, 0, 1000, 4000) == SQLITE_OK);
    EXPECT(one(w, "SELECT sum(length(v)) FROM t") == 4000000);
    EXPECT(exec(w, "COMMIT") == SQLITE_OK);
    for (int c = 0; c < 40; c++)
        EXPECT(insert(w, 1000 + c * 10, 10, 900) == SQLITE_OK);
    EXPECT(exec(w, "PRAGMA wal_checkpoint(TRUNCATE)") == SQLITE_OK);
    sqlite3 *r = open_db(NULL);
    EXPECT(one(r, "SELECT count(*) FROM t") == 1400);
    EXPECT(rows_intact(r));
    sqlite3_stmt *st = NULL;
    EXPECT(sqlite3_prepare_v2(r, "PRAGMA integrity_check", -1, &st, NULL) == SQLITE_OK);
    EXPECT(sqlite3_step(st) == SQLITE_ROW &&
           strcmp((const char *)sqlite3_column_text(st, 0), "ok") == 0);
    sqlite3_finalize(st);
    sqlite3_close(r);
    sqlite3_close(w);
}

/* Child: commits of 5 rows each, forever; after each COMMIT returns it writes the number of
 * committed rows to fd. */
static void commit_forever(int fd)
{
    sqlite3 *w = writer();
    for (int c = 0;; c++) {
        if (exec(w, "BEGIN IMMEDIATE") != SQLITE_OK || insert(w, c * 5, 5, 700) != SQLITE_OK ||
            exec(w, "COMMIT") != SQLITE_OK)
            _exit(3);
        int n = (c + 1) * 5;
        if (write(fd, &n, sizeof n) != sizeof n)
            _exit(4);
    }
}

TEST(sigkill_loses_no_commit)
{
    for (int round = 0; round < 3; round++) {
        fresh();
        int p[2];
        EXPECT(pipe(p) == 0);
        pid_t pid = fork();
        if (pid == 0) {
            close(p[0]);
            commit_forever(p[1]);
        }
        close(p[1]);
        int n = 0, last = 0;
        /* kill it after a number of commits that differs by round, mid-way through the next */
        while (last < 100 + 70 * round && read(p[0], &n, sizeof n) == sizeof n)
            last = n;
        kill(pid, SIGKILL);
        int status = 0;
        waitpid(pid, &status, 0);
        while (read(p[0], &n, sizeof n) == sizeof n)
            last = n; /* commits reported before the kill landed */
        close(p[0]);
        EXPECT(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
        sqlite3 *r = open_db(NULL);
        long long have = one(r, "SELECT count(*) FROM t");
        EXPECT(have >= last);
        EXPECT(have % 5 == 0); /* whole transactions only */
        EXPECT(rows_intact(r));
        sqlite3_close(r);
    }
}

int main(void)
{
    RUN(commits_visible_and_gathered);
    RUN(spill_and_checkpoint);
    RUN(sigkill_loses_no_commit);
    if (dir[0] != '\0')
        srv_rmtree(dir, NULL);
    UNIT_END();
}
