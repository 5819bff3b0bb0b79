/* SPDX-License-Identifier: MIT */
/* srv_metrics.h: the daemon's counters for GET /metrics (Prometheus text exposition, prefix
 * velum_). Lock-free C11 atomics: any thread may count; the renderer reads a snapshot that is
 * consistent per counter (not across counters, which Prometheus does not need). */
#ifndef VELUM_SRV_METRICS_H
#define VELUM_SRV_METRICS_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#define SRV_HTTP_BUCKETS 12
#define SRV_FAIL_KINDS 8 /* index 0 = no failure kind */
/* Why a finished job's data was removed (velum_jobs_removed_total{reason}). */
enum { SRV_REMOVED_AGE, SRV_REMOVED_SIZE, SRV_REMOVED_DELETE, SRV_REMOVED_N };
/* Outcomes of webhook attempts (velum_webhook_attempts_total{result}). */
enum { SRV_WEBHOOK_DELIVERED, SRV_WEBHOOK_RETRY, SRV_WEBHOOK_FAILED, SRV_WEBHOOK_N };

struct srv_metrics {
    atomic_uint_fast64_t http_by_code[600];
    atomic_uint_fast64_t http_bucket[SRV_HTTP_BUCKETS]; /* cumulative at render time */
    atomic_uint_fast64_t http_count, http_sum_us;
    atomic_uint_fast64_t submitted, replayed, rejected_invalid, rejected_full, rejected_draining;
    atomic_uint_fast64_t started, spawn_failures, strays_killed, recovered, lost;
    atomic_uint_fast64_t finished[3][SRV_FAIL_KINDS]; /* succeeded, failed, canceled x kind */
    atomic_uint_fast64_t job_seconds_us, job_count;
    atomic_int workers_busy;
    atomic_uint_fast64_t data_bytes;           /* job folders, as last measured */
    atomic_uint_fast64_t removed[SRV_REMOVED_N]; /* jobs removed, by reason */
    atomic_uint_fast64_t webhooks[SRV_WEBHOOK_N];  /* delivery attempts, by outcome */
};

/* Upper bounds (seconds) of the request-duration buckets; the last is +Inf. */
extern const double srv_http_bucket_le[SRV_HTTP_BUCKETS];
/* Failure kind names by index (index 0 = ""). */
extern const char *const srv_fail_kind_names[SRV_FAIL_KINDS];
int srv_fail_kind_index(const char *kind);

void srv_metrics_http(struct srv_metrics *m, unsigned code, double seconds);
/* state: 0 succeeded, 1 failed, 2 canceled. */
void srv_metrics_finished(struct srv_metrics *m, int state, const char *kind, double seconds);

#endif
