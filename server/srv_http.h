/* SPDX-License-Identifier: MIT */
/* srv_http.h: the REST API of docs/api.md on libmicrohttpd.
 *
 * libmicrohttpd runs its own thread pool (MHD_USE_AUTO_INTERNAL_THREAD, epoll on Linux) with
 * connection, per-address, timeout and per-connection memory limits. A request's memory hangs
 * off one struct freed when MHD reports the request completed (also on aborts). Responses are
 * queued on the second or a later call of the access handler, never the first (except early
 * 401/413/415 refusals of an upload, which close the connection), so keep-alive works on
 * libmicrohttpd 0.9.75. Files are served from file descriptors. */
#ifndef VELUM_SRV_HTTP_H
#define VELUM_SRV_HTTP_H

#include <stdatomic.h>
#include <stdint.h>

#include "srv_config.h"
#include "srv_metrics.h"
#include "srv_queue.h"
#include "srv_supervisor.h"
#include "velum/common.h"

struct srv_http; /* opaque: the running MHD daemon and the API's caches */

/* What the API needs; all borrowed for the lifetime of the server. */
struct srv_app {
    const struct srv_config *cfg;
    struct srv_queue *q;
    struct srv_supervisor *sup;
    struct srv_metrics *m;
    atomic_int draining;   /* POST /v1/jobs answers 503 draining */
    int64_t started_ms;
};

/* Binds cfg->listen and starts serving. *port receives the bound port (useful with port 0). */
int srv_http_start(struct srv_app *app, struct srv_http **out, int *port, struct vl_error *err);
/* Stops accepting connections (the listen socket is closed) while open ones finish. */
void srv_http_quiesce(struct srv_http *h);
/* Open connections now. */
unsigned srv_http_connections(struct srv_http *h);
/* Stops the daemon and frees everything. NULL allowed. */
void srv_http_stop(struct srv_http *h);

#endif
