/* SPDX-License-Identifier: MIT */
/* srv_webhook.h: callbacks on job events (docs/api.md "Webhooks", docs/service.md).
 *
 * A job (or every job of a sweep) may name callback_url, an http:// URL whose host is in
 * the config's webhook_hosts (default: loopback only), checked at submission. The database
 * queues a delivery in the same transaction as each terminal state (and the start, when
 * asked); this module's thread POSTs each due delivery's JSON body with
 *   Content-Type: application/json
 *   Velum-Event: job.succeeded            (job.started, job.failed, job.canceled)
 *   Velum-Delivery: 42                    (the delivery's id; a retry repeats it)
 *   Velum-Signature: sha256=<hex HMAC-SHA256 of the body under webhook_secret>
 * A 2xx answer delivers it; anything else (refused, timeout, other status) retries it after
 * webhook_retry_base * 2^(attempts-1) seconds, at most webhook_retry_max, until
 * webhook_max_attempts, then it is failed. Deliveries are at least once: one in flight when
 * the daemon dies is sent again after the restart, with the same id.
 *
 * The client is a small HTTP/1.1 client on plain sockets (docs/design-notes.md says why):
 * no TLS, no redirects, one connection per attempt, bounded by webhook_timeout. */
#ifndef VELUM_SRV_WEBHOOK_H
#define VELUM_SRV_WEBHOOK_H

#include <stddef.h>

#include "srv_config.h"
#include "srv_metrics.h"
#include "srv_queue.h"
#include "velum/common.h"

#define SRV_WEBHOOK_URL_MAX 2048

/* The parts of an http:// URL. */
struct srv_url {
    char host[256]; /* without brackets for IPv6 */
    char port[8];
    char path[SRV_WEBHOOK_URL_MAX];
};
/* Parses http://HOST[:PORT][/PATH]. Returns 0, or -1 with what is wrong in why. */
int srv_url_parse(const char *url, struct srv_url *u, char *why, size_t cap);
/* Whether cfg allows url as a callback (webhooks on, URL sound, host in webhook_hosts).
 * Returns 1, or 0 with the reason in why. */
int srv_webhook_allowed(const struct srv_config *cfg, const char *url, char *why, size_t cap);

struct srv_webhook;
/* Starts the delivery thread. cfg, q and m are borrowed and must outlive it. */
int srv_webhook_start(const struct srv_config *cfg, struct srv_queue *q, struct srv_metrics *m,
                      struct srv_webhook **out, struct vl_error *err);
/* Stops the thread (an attempt in flight finishes or times out first) and frees it. */
void srv_webhook_stop(struct srv_webhook *w);

#endif
