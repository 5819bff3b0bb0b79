/* SPDX-License-Identifier: MIT */
/* srv_retention.c: the retention thread and job removal (see srv_retention.h). */
#define _GNU_SOURCE /* openat/fdopendir flags */
#include "srv_retention.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "srv_log.h"
#include "srv_util.h"

#define PASS_BATCH 256 /* finished jobs looked at per query */
#define TREE_DEPTH 16

struct srv_retention {
    struct srv_retention_opts o;
    struct srv_queue *q;
    struct srv_metrics *m;
    char jobs_dir[SRV_PATH_BYTES];
    pthread_t thread;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int stop;
};

static uint64_t dir_bytes(int dfd, int depth)
{
    uint64_t total = 0;
    DIR *d = fdopendir(dfd);
    if (d == NULL) {
        close(dfd);
        return 0;
    }
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        struct stat st;
        if (fstatat(dirfd(d), e->d_name, &st, AT_SYMLINK_NOFOLLOW) != 0)
            continue;
        if (S_ISREG(st.st_mode)) {
            total += (uint64_t)st.st_size;
        } else if (S_ISDIR(st.st_mode) && depth < TREE_DEPTH) {
            int sub = openat(dirfd(d), e->d_name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
            if (sub >= 0)
                total += dir_bytes(sub, depth + 1);
        }
    }
    closedir(d);
    return total;
}

uint64_t srv_tree_bytes(const char *path)
{
    int fd = open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0)
        return 0;
    return dir_bytes(fd, 0);
}

int srv_job_remove(struct srv_queue *q, struct srv_metrics *m, const char *data_dir,
                   const char *id, int reason, struct vl_error *err)
{
    int rc = srv_queue_delete(q, id, err);
    if (rc != VL_OK)
        return rc;
    /* The row is gone: the folder goes out of sight first (rename), then is removed. */
    char src[SRV_PATH_BYTES], dst[SRV_PATH_BYTES + 64], rnd[SRV_ID_LEN + 1];
    if (srv_id_new(rnd, NULL) != VL_OK)
        snprintf(rnd, sizeof rnd, "x");
    if (srv_fmt(src, sizeof src, "%s/jobs/%s", data_dir, id) == 0 &&
        srv_fmt(dst, sizeof dst, "%s/trash/%s.%s", data_dir, id, rnd) == 0) {
        struct vl_error e = {0};
        if ((rename(src, dst) == 0 ? srv_rmtree(dst, &e) : srv_rmtree(src, &e)) != VL_OK)
            srv_warn("job_folder_left", "id=%s msg=\"%s\"", id, e.msg);
    }
    if (reason >= 0 && reason < SRV_REMOVED_N)
        atomic_fetch_add(&m->removed[reason], 1);
    static const char *names[SRV_REMOVED_N] = {"age", "size", "delete"};
    srv_info("job_deleted", "id=%s reason=%s", id,
             reason >= 0 && reason < SRV_REMOVED_N ? names[reason] : "other");
    return VL_OK;
}

/* Removes finished jobs oldest first: those finished before `before` (age), or while the
 * folders hold more than max_bytes (size). A keyset scan, so a job that cannot be removed now
 * (the database busy) is passed over until the next pass. */
static void remove_pass(struct srv_retention *r, int64_t before, int by_size, uint64_t *bytes)
{
    struct srv_finished_ref after = {"", 0, 0};
    for (;;) {
        struct srv_finished_ref *f = NULL;
        int n = 0;
        struct vl_error err = {0};
        if (srv_queue_finished(r->q, &after, before, PASS_BATCH, &f, &n, &err) != VL_OK) {
            srv_warn("retention_failed", "msg=\"%s\"", err.msg);
            return;
        }
        int more = n == PASS_BATCH;
        for (int i = 0; i < n; i++) {
            after = f[i];
            if (by_size && *bytes <= r->o.max_bytes) {
                more = 0;
                break;
            }
            char dir[SRV_PATH_BYTES];
            uint64_t b = 0;
            if (srv_fmt(dir, sizeof dir, "%s/%s", r->jobs_dir, f[i].id) == 0)
                b = srv_tree_bytes(dir);
            struct vl_error e2 = {0};
            int rc = srv_job_remove(r->q, r->m, r->o.data_dir, f[i].id,
                                    by_size ? SRV_REMOVED_SIZE : SRV_REMOVED_AGE, &e2);
            if (rc == VL_OK)
                *bytes = *bytes > b ? *bytes - b : 0;
            else if (rc != SRV_Q_NOTFOUND && rc != SRV_Q_STATE)
                srv_warn("retention_failed", "id=%s msg=\"%s\"", f[i].id, e2.msg);
        }
        free(f);
        if (!more)
            return;
    }
}

static void pass(struct srv_retention *r)
{
    uint64_t bytes = srv_tree_bytes(r->jobs_dir);
    if (r->o.max_age > 0) {
        int64_t before = srv_now_ms() - (int64_t)(r->o.max_age * 1000.0);
        remove_pass(r, before, 0, &bytes);
    }
    if (r->o.max_bytes > 0 && bytes > r->o.max_bytes) {
        remove_pass(r, INT64_MAX, 1, &bytes);
        bytes = srv_tree_bytes(r->jobs_dir);
    }
    atomic_store(&r->m->data_bytes, bytes);
}

static void *ret_main(void *arg)
{
    struct srv_retention *r = arg;
    pthread_mutex_lock(&r->mu);
    while (!r->stop) {
        pthread_mutex_unlock(&r->mu);
        pass(r);
        pthread_mutex_lock(&r->mu);
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        double t = (double)ts.tv_sec + ts.tv_nsec * 1e-9 + r->o.interval;
        ts.tv_sec = (time_t)t;
        ts.tv_nsec = (long)((t - (double)ts.tv_sec) * 1e9);
        while (!r->stop && pthread_cond_timedwait(&r->cv, &r->mu, &ts) != ETIMEDOUT)
            ;
    }
    pthread_mutex_unlock(&r->mu);
    return NULL;
}

int srv_retention_start(const struct srv_retention_opts *o, struct srv_queue *q,
                        struct srv_metrics *m, struct srv_retention **out, struct vl_error *err)
{
    *out = NULL;
    struct srv_retention *r = calloc(1, sizeof *r);
    if (r == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    r->o = *o;
    r->q = q;
    r->m = m;
    if (srv_fmt(r->jobs_dir, sizeof r->jobs_dir, "%s/jobs", o->data_dir) != 0) {
        free(r);
        return VL_FAIL(err, VL_EIO, "data path too long");
    }
    pthread_mutex_init(&r->mu, NULL);
    pthread_cond_init(&r->cv, NULL);
    if (pthread_create(&r->thread, NULL, ret_main, r) != 0) {
        pthread_cond_destroy(&r->cv);
        pthread_mutex_destroy(&r->mu);
        free(r);
        return VL_FAIL(err, VL_EIO, "cannot start the retention thread");
    }
    *out = r;
    return VL_OK;
}

void srv_retention_stop(struct srv_retention *r)
{
    if (r == NULL)
        return;
    pthread_mutex_lock(&r->mu);
    r->stop = 1;
    pthread_cond_broadcast(&r->cv);
    pthread_mutex_unlock(&r->mu);
    pthread_join(r->thread, NULL);
    pthread_cond_destroy(&r->cv);
    pthread_mutex_destroy(&r->mu);
    free(r);
}
