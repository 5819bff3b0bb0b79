/* SPDX-License-Identifier: MIT */
/* srv_metrics.c: counter updates (see srv_metrics.h); rendering lives in srv_http.c next to
 * the other representations. */
#include "srv_metrics.h"

#include <string.h>

const double srv_http_bucket_le[SRV_HTTP_BUCKETS] = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                     0.05,   0.1,   0.25,   0.5,   1.0,  1e300};

const char *const srv_fail_kind_names[SRV_FAIL_KINDS] = {
    "", "diverged", "not_converged", "timeout", "out_of_memory", "crashed", "lost",
    "system_error"};

int srv_fail_kind_index(const char *kind)
{
    if (kind == NULL)
        return 0;
    for (int i = 1; i < SRV_FAIL_KINDS; i++) {
        if (strcmp(kind, srv_fail_kind_names[i]) == 0)
            return i;
    }
    return 0;
}

void srv_metrics_http(struct srv_metrics *m, unsigned code, double seconds)
{
    if (code < 600)
        atomic_fetch_add(&m->http_by_code[code], 1);
    int b = 0;
    while (b < SRV_HTTP_BUCKETS - 1 && seconds > srv_http_bucket_le[b])
        b++;
    atomic_fetch_add(&m->http_bucket[b], 1);
    atomic_fetch_add(&m->http_count, 1);
    atomic_fetch_add(&m->http_sum_us, (uint_fast64_t)(seconds * 1e6));
}

void srv_metrics_finished(struct srv_metrics *m, int state, const char *kind, double seconds)
{
    if (state < 0 || state > 2)
        return;
    atomic_fetch_add(&m->finished[state][srv_fail_kind_index(kind)], 1);
    if (seconds >= 0) {
        atomic_fetch_add(&m->job_seconds_us, (uint_fast64_t)(seconds * 1e6));
        atomic_fetch_add(&m->job_count, 1);
    }
}
