/* SPDX-License-Identifier: MIT */
/* srv_retention.h: removal of finished jobs' data (docs/service.md, "Retention").
 *
 * A thread wakes every `interval` seconds: it measures the job folders (DATA/jobs, the sum
 * of the files' sizes), removes every finished job that finished more than `max_age`
 * seconds ago, then, while the folders hold more than `max_bytes`, the finished job that
 * finished first. Removing a job deletes its database row in the writer (which refuses a job
 * that is not finished, so a queued or running job is never touched, even one that a
 * concurrent request changed), then moves its folder to DATA/trash and deletes it there.
 * DELETE /v1/jobs/{id} uses the same removal. Counts go to the metrics (bytes used, jobs
 * removed by reason). */
#ifndef VELUM_SRV_RETENTION_H
#define VELUM_SRV_RETENTION_H

#include <stdint.h>

#include "srv_metrics.h"
#include "srv_queue.h"
#include "velum/common.h"

struct srv_retention_opts {
    const char *data_dir; /* borrowed */
    double max_age;       /* seconds; 0 = no age limit */
    uint64_t max_bytes;   /* 0 = no size limit */
    double interval;      /* seconds between two passes */
};

struct srv_retention;

/* Starts the thread (also when both limits are 0: it then only measures). Queue and metrics
 * are borrowed and must outlive it. */
int srv_retention_start(const struct srv_retention_opts *o, struct srv_queue *q,
                        struct srv_metrics *m, struct srv_retention **out, struct vl_error *err);
/* Stops the thread and frees it. NULL allowed. */
void srv_retention_stop(struct srv_retention *r);

/* Removes a finished job (row, then folder); reason is one of SRV_REMOVED_*. Returns VL_OK,
 * SRV_Q_STATE (not finished), SRV_Q_NOTFOUND, SRV_Q_BUSY or VL_EIO. Any thread. */
int srv_job_remove(struct srv_queue *q, struct srv_metrics *m, const char *data_dir,
                   const char *id, int reason, struct vl_error *err);

/* Bytes of the regular files under path (no link followed); 0 when it does not exist. */
uint64_t srv_tree_bytes(const char *path);

#endif
